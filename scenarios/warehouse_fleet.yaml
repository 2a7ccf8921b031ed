# The scheduling study's warehouse (docs/scheduling.md), written by scripts/make_warehouse.py.
#
# 32 x 32: five double racks in two banks with a cross aisle (y = 14-16) between them, four-cell
# aisles, four charging stations in the north hall (two chargers each, 5 % a tick: 20 ticks from
# empty to full) and five packing stations in the south hall. The halls and the cross aisle are
# open floor ('o': robots pass each other); in the aisles robots wait for each other. Tasks
# arrive as a Poisson stream: a pickup at a rack face, then a drop-off at a packing station,
# due 300 ticks after release.
# Robots start at cells drawn from the free floor and wait there for their first task; a robot
# that finishes one goes back to its start (starts, pickups and drop-offs are cells robots may
# share).
# A battery lasts 200 moves (0.5 % a move), about four tasks, and takes 20 ticks to fill from
# empty: a robot that works all the time charges for a tenth of it, so 2 chargers serve about
# 20 robots. Robots know the map and take shortest routes: the study is about scheduling, not
# about finding the racks.
name: warehouse
description: A 32x32 warehouse; tasks from rack faces to packing stations; 1 to 4 stations.
grid:
  size: 32
  ascii: |
    oooooooooooooooooooooooooooooooo
    oooooooooooooooooooooooooooooooo
    oooooooooooooooooooooooooooooooo
    oooooooooooooooooooooooooooooooo
    ................................
    ...##....##....##....##....##...
    ...##....##....##....##....##...
    ...##....##....##....##....##...
    ...##....##....##....##....##...
    ...##....##....##....##....##...
    ...##....##....##....##....##...
    ...##....##....##....##....##...
    ...##....##....##....##....##...
    ...##....##....##....##....##...
    oooooooooooooooooooooooooooooooo
    oooooooooooooooooooooooooooooooo
    oooooooooooooooooooooooooooooooo
    ...##....##....##....##....##...
    ...##....##....##....##....##...
    ...##....##....##....##....##...
    ...##....##....##....##....##...
    ...##....##....##....##....##...
    ...##....##....##....##....##...
    ...##....##....##....##....##...
    ...##....##....##....##....##...
    ...##....##....##....##....##...
    ................................
    oooooooooooooooooooooooooooooooo
    oooooooooooooooooooooooooooooooo
    oooooooooooooooooooooooooooooooo
    oooooooooooooooooooooooooooooooo
    oooooooooooooooooooooooooooooooo
robots: {count: 64, seed: 1}
stations:
  - {position: [16, 1], chargers: 2, charge_model: {model: linear, rate: 5.0}}
  - {position: [6, 1], chargers: 2, charge_model: {model: linear, rate: 5.0}}
  - {position: [26, 1], chargers: 2, charge_model: {model: linear, rate: 5.0}}
  - {position: [11, 1], chargers: 2, charge_model: {model: linear, rate: 5.0}}
agent:
  sensing: full
  planner: shortest
  battery: {drain_per_step: 0.5}
policy: threshold
episode: {mode: lifelong, horizon: 800}
tasks:
  rate: 0.2
  seed: 7
  due: 300
  pickups: [[2, 6], [2, 9], [2, 12], [2, 18], [2, 21], [2, 24], [5, 6], [5, 9], [5, 12], [5, 18], [5, 21], [5, 24], [8, 6], [8, 9], [8, 12], [8, 18], [8, 21], [8, 24], [11, 6], [11, 9], [11, 12], [11, 18], [11, 21], [11, 24], [14, 6], [14, 9], [14, 12], [14, 18], [14, 21], [14, 24], [17, 6], [17, 9], [17, 12], [17, 18], [17, 21], [17, 24], [20, 6], [20, 9], [20, 12], [20, 18], [20, 21], [20, 24], [23, 6], [23, 9], [23, 12], [23, 18], [23, 21], [23, 24], [26, 6], [26, 9], [26, 12], [26, 18], [26, 21], [26, 24], [29, 6], [29, 9], [29, 12], [29, 18], [29, 21], [29, 24]]
  dropoffs: [[4, 30], [10, 30], [16, 30], [22, 30], [28, 30]]
dispatch: nearest_idle
