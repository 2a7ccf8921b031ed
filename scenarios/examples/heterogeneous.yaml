# A heterogeneous fleet: each robot may name its own decision method (policy) and change
# part of the scenario's agent config (merged field by field; the result must be a valid
# AgentConfig). Scenario.agent_for(i) and Scenario.policy_for(i) give what robot i uses.
name: mixed-fleet
grid:
  size: 8
  obstacles: [[3, 2], [3, 3], [3, 4], [5, 5]]
robots:
  - start: [0, 0]
    destination: [7, 7]                   # the scenario's policy (fql) and agent
  - start: [7, 0]
    destination: [0, 7]
    policy: ql
    agent:
      learning: {alpha: 0.05}             # the rest of learning stays the scenario's
  - start: [0, 7]
    destination: [7, 3]
    policy: reserve
    agent:
      battery: {drain_per_step: 6.0}      # a thirstier robot
      policy: {reserve_safety: 1.5}
stations:
  - {position: [4, 0], chargers: 1, discipline: lowest_battery_first}
  - {position: [4, 7], chargers: 2, charge_model: {model: cccv, fast_rate: 20, slow_rate: 5}}
agent:
  battery: {drain_per_step: 3.0}
policy: fql                               # the default method of every robot
station_choice: least_queued              # a2 goes to the station with the shortest queue
seeds: [3, 5]
outputs: {dir: out/mixed-fleet, animate: true}
