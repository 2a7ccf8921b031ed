# The scheduling study (docs/scheduling.md): which scheduling keeps the most tasks flowing in
# the warehouse of scenarios/warehouse_fleet.yaml, as the task rate grows past what the fleet
# can do. 4 fleet sizes x 5 task rates x 2 station counts x 4 methods x 2 dispatchers x 3
# task streams = 960 runs. Run it with
#   fleet sweep scenarios/scheduling.yaml --out out/scheduling --workers 2
#
# The methods: per-robot fql, threshold and reserve, each robot deciding for itself when to
# charge, and the reservation planner, which books charger slots for the whole fleet. Each
# runs with both dispatchers: nearest_idle (the nearest free robot takes a task) and
# battery_aware (Open-RMF's rule: a robot takes a task only if it keeps its reserve after it
# and the way to a station, else it charges first). The replicates are three task streams
# (tasks.seed); runs that differ only in their method share their env seed and their stream.
# FQL trains each robot until 5 episodes without running out, or 10 episodes, and is judged on
# its last training episode; the other methods run one episode.
name: scheduling
description: Throughput, task waits and depletions against the task rate, per fleet size and method.
base: warehouse_fleet.yaml
seed: 0
set:
  training.max_episodes: 10
grid:
  robots.count: [8, 16, 32, 64]
  tasks.rate: [0.05, 0.1, 0.2, 0.4, 0.6]
  stations.count: [1, 4]
  policy: [fql, threshold, reserve, reservation]
  dispatch: [nearest_idle, battery_aware]
  tasks.seed: [1, 2, 3]
