# fleet_one_charger.yaml, a new episode every reset: each reset(seed) draws the 10 obstacles,
# the four robots' starts and destinations and their starting battery levels anew from the
# env's generator (episode.redraw), so that a policy trained here meets many maps and trips
# and an evaluation over N seeds plays N different episodes. The robots, the station and the
# agent are fleet_one_charger's; the map written here (a draw from seed 0) is the one used
# before the first reset and by `fleet validate`'s checks.
name: fleet-one-charger-varied
grid:
  size: 12
  random: {count: 10, seed: 0}
robots:
  - {start: [0, 0], destination: [11, 11]}
  - {start: [11, 0], destination: [0, 11]}
  - {start: [0, 11], destination: [11, 1]}
  - {start: [11, 10], destination: [1, 0]}
stations:
  - {position: [6, 5], chargers: 1, charge_model: {model: linear, rate: 10.0}}
episode:
  redraw: {starts: true, destinations: true, obstacles: true, battery: [50, 100]}
agent:
  battery:
    drain_per_step: 5.5
  reward:
    depleted: -10.0
training:
  max_steps: 120
