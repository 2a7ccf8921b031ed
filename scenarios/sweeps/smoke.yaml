# A tiny contention sweep, for the tests and the docs: 3 fleet sizes x 2 charger counts x
# 3 policies = 18 short runs (well under a second in all). Run it with
#   fleet sweep scenarios/sweeps/smoke.yaml --out out/smoke --workers 2
#
# Four robots start together in one corner, their destinations in the other; one charge at
# the station in the middle is needed on the way (18 moves x 6 % > 100 %). A charger adds
# 10 % per tick, so robots that arrive together queue. Note: fis leaves a slow charger as
# soon as its rules say "go", and comes back (its rules were made for the paper's instant
# recharge); threshold stays until full (agent.policy.charge_to) and reserve until it has
# enough (docs/contention.md).
name: smoke
description: Queueing at one station as the fleet grows, with one or two chargers.
seed: 0
scenario:
  name: smoke-corner-to-corner
  grid:
    size: 10
    obstacles: [[3, 3], [6, 2], [2, 6], [7, 7]]
  robots:
    - {start: [0, 0], destination: [9, 9]}
    - {start: [1, 0], destination: [9, 8]}
    - {start: [0, 1], destination: [8, 9]}
    - {start: [2, 0], destination: [9, 7]}
  stations:
    - {position: [5, 5], chargers: 1, charge_model: {model: linear, rate: 10.0}}
  agent:
    battery: {drain_per_step: 6.0}
set:
  training.max_steps: 80
grid:
  robots.count: [1, 2, 4]
  stations[0].chargers: [1, 2]
  policy: [fis, threshold, reserve]
