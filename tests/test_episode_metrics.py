"""A robot's info carries its episode's numbers on the step its episode ends, and only then."""

from __future__ import annotations

from fleet.env import FleetEnv

CORRIDOR = {
    "name": "corridor",
    "grid": {"size": 5, "obstacles": []},
    "robots": [{"start": [0, 0], "destination": [0, 4]}, {"start": [4, 0], "destination": [4, 4]}],
    "stations": [{"position": [2, 2], "chargers": 1}],
    "agent": {"battery": {"drain_per_step": 30.0}, "planner": "shortest", "sensing": "full"},
}


def run(scenario: dict, max_cycles: int | None = None) -> dict[str, tuple[int, dict]]:
    """Every robot's step of its episode's end and its metrics; a1 all along."""
    env = FleetEnv(scenario, max_cycles=max_cycles)
    _, infos = env.reset(seed=0)
    assert not any("metrics" in info for info in infos.values())
    found: dict[str, tuple[int, dict]] = {}
    while env.agents:
        *_, infos = env.step(dict.fromkeys(env.agents, 0))
        for name, info in infos.items():
            if "metrics" in info:
                assert name not in found  # (once)
                found[name] = (env.cycles, info["metrics"])
    return found


def test_a_robot_at_d_or_out_of_charge_reports_its_episode() -> None:
    # robot_0's D is 4 moves away: at 20 % a move it arrives with 20 % left; at 30 % (the
    # corridor's) it runs out on the 4th move (100 - 4 x 30 < 0).
    scenario = {**CORRIDOR, "agent": {**CORRIDOR["agent"], "battery": {"drain_per_step": 20.0}}}
    found = run(scenario)
    assert found["robot_0"] == (
        4,
        {
            "completed": 1.0,
            "depleted": 0.0,
            "steps": 4.0,
            "wait": 0.0,
            "charges": 0.0,
            "tasks_done": 1.0,
        },
    )
    depleting = run(CORRIDOR)
    assert (
        depleting["robot_0"][1]["depleted"] == 1.0 and depleting["robot_0"][1]["completed"] == 0.0
    )
    assert depleting["robot_0"][0] == 4


def test_a_truncated_robot_reports_too() -> None:
    found = run(CORRIDOR, max_cycles=2)
    assert {name: step for name, (step, _) in found.items()} == {"robot_0": 2, "robot_1": 2}
    assert found["robot_1"][1]["completed"] == 0.0 and found["robot_1"][1]["steps"] == 2.0


def test_a_lifelong_robot_that_lasts_is_complete() -> None:
    lifelong = {**CORRIDOR, "episode": {"mode": "lifelong", "horizon": 3}}
    lifelong["agent"] = {**CORRIDOR["agent"], "battery": {"drain_per_step": 1.0}}
    found = run(lifelong)
    assert all(step == 3 and m["completed"] == 1.0 for step, m in found.values())
