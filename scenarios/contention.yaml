# The contention study (docs/contention.md): how waiting, depletions and completions grow as
# robots outnumber chargers, for each queue discipline and decision method. 5 fleet sizes x
# 3 charger counts x 3 disciplines x 4 policies x 3 seeds = 540 runs. Run it with
#   fleet sweep scenarios/contention.yaml --out out/contention --workers 2
#
# The fleet is scenarios/contention_fleet.yaml: up to sixteen robots whose every trip passes
# through one door holding the station, and needs one charge there. Runs of one cell that
# differ only in the policy share their seed (fleet.experiments.sweep_spec: paired runs), so the methods
# start from the same env seed. FQL trains each robot until 5 successes or 100 episodes (the
# default is 500; with 100 the study takes under 3 minutes on two free cores, 96 % of it FQL's)
# and is judged on its last training episode; the other methods run one episode.
name: contention
description: n in {1, 2, 4, 8, 16} robots against k in {1, 2, 4} chargers, per discipline and policy.
base: contention_fleet.yaml
seed: 0
set:
  training.max_episodes: 100
grid:
  robots.count: [1, 2, 4, 8, 16]
  stations[0].chargers: [1, 2, 4]
  stations[0].discipline: [fifo, lowest_battery_first, preemptive]
  policy: [fql, fis, threshold, reserve]
  seed: [0, 1, 2]
