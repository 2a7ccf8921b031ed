# Lifelong mode: a robot that reaches its destination goes on to the next one of its task
# list; past its end (or with no list) it gets new destinations drawn from the free cells
# by a generator seeded with episode.task_seed. The episode lasts episode.horizon ticks.
name: lifelong-warehouse
grid:
  size: 8
  obstacles: [[2, 2], [2, 3], [5, 4], [5, 5]]
robots:
  - start: [0, 0]
    destination: [7, 7]
    tasks: [[0, 7], [7, 0], [3, 3]]       # then drawn destinations
  - start: [7, 7]
    destination: [0, 0]                   # then drawn destinations
stations:
  - {position: [4, 0], chargers: 1, charge_model: {model: linear, rate: 20}}
agent:
  battery: {drain_per_step: 2.0}
episode:
  mode: lifelong
  horizon: 400
  task_seed: 42
