# A tiny scheduling sweep, for the tests and the docs: 2 task rates x 2 methods x 2
# dispatchers = 8 short runs of the warehouse (scenarios/warehouse_fleet.yaml) with 8 robots.
#   fleet sweep scenarios/sweeps/scheduling_smoke.yaml --out out/scheduling_smoke
name: scheduling-smoke
description: The warehouse with 8 robots for 200 ticks, two task rates, two methods, two dispatchers.
base: ../warehouse_fleet.yaml
seed: 0
set:
  robots.count: 8
  episode.horizon: 200
grid:
  tasks.rate: [0.05, 0.2]
  policy: [threshold, reservation]
  dispatch: [nearest_idle, battery_aware]
