# Generated robots on a random map: nothing here is a coordinate but the stations.
# Order of the draws: the 15 obstacles first (np.random.default_rng(7), off the station
# cells, drawn again until the stations are connected with room for the robots), then the
# 6 robots (np.random.default_rng(11), 12 distinct free cells connected to the stations:
# the first 6 are the starts, the last 6 the destinations).
name: generated-6-robots
description: Six generated robots share two stations on a random 10x10 map.
grid:
  size: 10
  random: {count: 15, seed: 7}
robots:
  count: 6
  seed: 11
  policy: threshold          # every generated robot; the scenario's policy otherwise
  agent:                     # merged onto the scenario's agent for every generated robot
    policy: {threshold: 40}
stations:
  - {position: [0, 9], chargers: 2, charge_model: {model: linear, rate: 25}}
  - {position: [9, 0], chargers: 1}
agent:
  battery: {drain_per_step: 4.0}
episode:
  max_cycles: 150
seeds: [0, 1, 2]
