# The contention study's fleet: scenarios/contention.yaml varies it, docs/contention.md reports.
#
# A wall (x = 9) splits the grid; its one door, (9, 9), holds the charging station. Sixteen
# robots start on the west side, each 10 moves from the door, and all deliver to the dock
# (13, 9), 4 moves east of it. So every trip (14 moves) passes through the station's cell, and
# all traffic flows one way, west to east: robots queue behind each other but never meet
# head-on (the env refuses swaps, so two robots facing each other would wait for ever). A
# robot that enters the station's cell joins its queue; one that chooses a1 there walks on.
#
# Batteries come in four grades, 8.0, 8.5, 7.5 and 9.0 % per move down the list (the first 2
# robots and every first 4k average 8.25 %). A trip needs 105-126 %: one charge. The 10 moves
# to the door leave 20, 15, 25 or 10 %, so robots arrive with different levels, which is what
# lowest_battery_first and preemptive (critical: below 20 %) act on. The charger adds 10 % per
# tick (linear): a robot charging from 15 % to full holds a charger for 9 ticks, so a queue
# forms as soon as robots outnumber chargers. The starts are listed so that the first 1, 2, 4
# and 8 robots (what robots.count keeps) spread over both halves of the west side.
#
# Robots know the map and take shortest routes (sensing: full, planner: shortest): the study
# is about the charger, not about finding the door. Episodes last 100 ticks (the default).
name: contention-door
description: Sixteen robots pass one door; its station has k chargers; the dock is beyond.
grid:
  size: 19
  ascii: |
    .........#.........
    .........#.........
    .........#.........
    .........#.........
    .........#.........
    .........#.........
    .........#.........
    .........#.........
    .........#.........
    ...................
    .........#.........
    .........#.........
    .........#.........
    .........#.........
    .........#.........
    .........#.........
    .........#.........
    .........#.........
    .........#.........
robots:
  - {start: [5,  3], destination: [13, 9], agent: {battery: {drain_per_step: 8.0}}}
  - {start: [4, 14], destination: [13, 9], agent: {battery: {drain_per_step: 8.5}}}
  - {start: [7, 17], destination: [13, 9], agent: {battery: {drain_per_step: 7.5}}}
  - {start: [2,  6], destination: [13, 9], agent: {battery: {drain_per_step: 9.0}}}
  - {start: [3,  5], destination: [13, 9], agent: {battery: {drain_per_step: 8.0}}}
  - {start: [6, 16], destination: [13, 9], agent: {battery: {drain_per_step: 8.5}}}
  - {start: [1, 11], destination: [13, 9], agent: {battery: {drain_per_step: 7.5}}}
  - {start: [8,  0], destination: [13, 9], agent: {battery: {drain_per_step: 9.0}}}
  - {start: [5, 15], destination: [13, 9], agent: {battery: {drain_per_step: 8.0}}}
  - {start: [4,  4], destination: [13, 9], agent: {battery: {drain_per_step: 8.5}}}
  - {start: [7,  1], destination: [13, 9], agent: {battery: {drain_per_step: 7.5}}}
  - {start: [2, 12], destination: [13, 9], agent: {battery: {drain_per_step: 9.0}}}
  - {start: [3, 13], destination: [13, 9], agent: {battery: {drain_per_step: 8.0}}}
  - {start: [6,  2], destination: [13, 9], agent: {battery: {drain_per_step: 8.5}}}
  - {start: [1,  7], destination: [13, 9], agent: {battery: {drain_per_step: 7.5}}}
  - {start: [8, 18], destination: [13, 9], agent: {battery: {drain_per_step: 9.0}}}
stations:
  - position: [9, 9]
    chargers: 1
    charge_model: {model: linear, rate: 10.0}
    discipline: fifo
    critical: 20.0
agent:
  sensing: full
  planner: shortest
  # Not in the paper: eq 12 alone never tells a learner that running out is bad (as in
  # scenarios/long_trip.yaml; docs/reproduction.md, long trips).
  reward: {depleted: -10.0}
training:
  max_steps: 100
