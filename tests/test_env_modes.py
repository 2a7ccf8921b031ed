"""Lifelong tasks, the station a robot picks, and robots with settings of their own."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fleet.env import FleetEnv
from fleet.experiments.fleet_runs import train
from fleet.scenario.loader import load_scenarios

EXAMPLES = Path(__file__).resolve().parents[1] / "scenarios" / "examples"


def lifelong():
    [scenario] = load_scenarios(EXAMPLES / "lifelong.yaml")
    return scenario


def destinations_reached(seed: int, steps: int = 400) -> list[tuple[str, tuple[int, int]]]:
    """Every (robot, destination) in the order they were reached, going to D always."""
    env = FleetEnv(lifelong())
    env.reset(seed=seed)
    reached = []
    for _ in range(steps):
        if not env.agents:
            break
        goals = {a: env.robots[a].destination for a in env.agents}
        _, _, terminations, _, infos = env.step(dict.fromkeys(env.agents, 0))
        for agent, info in infos.items():
            if info["step"] == "move" and info["position"] == goals[agent]:
                assert not terminations[agent]  # reaching D ends a task, not the episode
                reached.append((agent, goals[agent]))
    return reached


def test_lifelong_robots_follow_their_task_list_then_drawn_tasks_deterministically():
    reached = destinations_reached(seed=0)
    first = [cell for agent, cell in reached if agent == "robot_0"]
    assert first[:4] == [(7, 7), (0, 7), (7, 0), (3, 3)]  # destination, then the task list
    assert len(first) > 4  # then drawn destinations
    assert reached == destinations_reached(seed=0)  # the same tasks for the same seed
    # The task draws come from episode.task_seed, so the env's seed does not change them.
    assert [c for a, c in destinations_reached(seed=5) if a == "robot_0"][:6] == first[:6]


def test_lifelong_episodes_last_to_the_horizon_and_count_tasks():
    scenario = lifelong().model_copy(
        update={"episode": lifelong().episode.model_copy(update={"horizon": 60})}
    )
    env = FleetEnv(scenario)
    env.reset(seed=0)
    steps = 0
    while env.agents:
        _, _, terminations, truncations, infos = env.step(dict.fromkeys(env.agents, 0))
        steps += 1
    assert steps == 60 and all(truncations.values()) and not any(terminations.values())
    assert infos["robot_0"]["tasks_done"] >= 2
    run = train(scenario, "fis", 0)
    outcomes = {a: r.episodes[0] for a, r in run.robots.items()}
    # FIS charges only on a very low battery near the station: robot_1 runs out, robot_0 lasts.
    assert (outcomes["robot_0"].outcome, outcomes["robot_0"].steps) == ("success", 60)
    assert outcomes["robot_1"].outcome == "depleted" and outcomes["robot_1"].steps < 60


TWO_STATIONS = {
    "name": "two-stations",
    "grid": {"size": 7, "obstacles": []},
    "robots": [
        {"start": [1, 0], "destination": [6, 6]},
        {"start": [2, 0], "destination": [6, 5]},
    ],
    "stations": [
        {"position": [0, 0], "charge_model": {"model": "linear", "rate": 1.0}},
        {"position": [6, 0], "charge_model": {"model": "linear", "rate": 1.0}},
    ],
}


def test_least_queued_sends_a_robot_past_a_busy_station():
    for choice, expected in (("nearest", 0), ("least_queued", 1)):
        env = FleetEnv({**TWO_STATIONS, "station_choice": choice})
        env.reset(seed=0)
        env.step({"robot_0": 1, "robot_1": 0})  # robot_0 reaches station 0 and charges
        _, _, _, _, infos = env.step({"robot_0": 1, "robot_1": 1})
        assert infos["robot_0"]["status"] == "charging"
        assert infos["robot_1"]["station"] == expected, choice
        # It keeps that station for the whole trip.
        for _ in range(3):
            _, _, _, _, infos = env.step({"robot_0": 1, "robot_1": 1})
            assert infos["robot_1"]["station"] == expected


def test_robots_can_have_settings_of_their_own():
    heavy = {
        **TWO_STATIONS,
        "robots": [
            {
                "start": [1, 0],
                "destination": [6, 6],
                "agent": {"battery": {"drain_per_step": 10.0}},
            },
            {"start": [2, 0], "destination": [6, 5]},
        ],
    }
    env = FleetEnv(heavy)
    env.reset(seed=0)
    _, _, _, _, infos = env.step({"robot_0": 0, "robot_1": 0})
    assert infos["robot_0"]["battery"] == 90.0
    assert np.isclose(infos["robot_1"]["battery"], 100 - 1.8245)


def test_a_robot_reads_its_own_drain():
    # The reserve rule predicts with the drain per move: it must be this robot's.
    [scenario] = load_scenarios(EXAMPLES / "heterogeneous.yaml")
    env = FleetEnv(scenario, route_info=True)
    _, infos = env.reset(seed=0)
    assert [env.percept(infos[a]).drain_per_step for a in env.agents] == [3.0, 3.0, 6.0]


def test_lifelong_throughput_counts_destinations_reached():
    from fleet.experiments.metrics import fleet_episode, summarise

    scenario = lifelong().model_copy(
        update={"episode": lifelong().episode.model_copy(update={"horizon": 60})}
    )
    result = fleet_episode(scenario, "fis", 0)
    tasks = sum(result.tasks.values())
    assert tasks >= 2
    metrics = summarise(result)
    assert metrics["makespan"] == 60
    assert metrics["throughput"] == tasks * 100 / 60
    steps = sum(r.steps for r in result.records.values())
    assert metrics["steps_per_task"] == steps / tasks
