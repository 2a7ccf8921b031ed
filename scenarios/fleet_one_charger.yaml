# Four robots, one station, one charger that takes ticks: every trip needs one recharge,
# and the robots queue for it.
# Map: one line per y (y = 0 first), x along the line; '.' free, '#' obstacle. The station
# is at (6, 5); robots start near the corners and cross the map to the opposite side.
# With BFS shortest paths on the true map and 5.5 % drained per step: each S->D costs
# more than 100 %, each S->C and C->D at most 75 %, so a full battery never reaches D but a
# robot that charges on its way does. The linear charger (10 % a tick) fills a robot that
# arrives with 34-45 % in 6 or 7 ticks; robots that all charge to full make the last in the
# queue wait for three of them, so when to leave the charger matters as much as when to go.
name: fleet-one-charger
grid:
  size: 12
  ascii: |
    ............
    ..#......#..
    ............
    ...#....#...
    ............
    .........#..
    ..#.........
    ............
    ....#..#....
    ............
    ..#......#..
    ............
robots:
  - {start: [0, 0], destination: [11, 11]}
  - {start: [11, 0], destination: [0, 11]}
  - {start: [0, 11], destination: [11, 1]}
  - {start: [11, 10], destination: [1, 0]}
stations:
  - {position: [6, 5], chargers: 1, charge_model: {model: linear, rate: 10.0}}
agent:
  battery:
    drain_per_step: 5.5
  # As in long_trip.yaml: eq 12 alone never tells a learner that running out is bad.
  reward:
    depleted: -10.0
training:
  max_steps: 120
