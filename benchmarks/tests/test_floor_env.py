"""The bare-API floor of the benchmarks is a correct PettingZoo env, in both of its step modes."""

from __future__ import annotations

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test, parallel_seed_test

from benchmarks.fleet_step import run
from benchmarks.floor_env import FloorEnv, parallel_env
from fleet.env import FleetEnv

MODES = [False, True]
"""Agent by agent, and on whole arrays."""


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("vectorise", MODES, ids=["agents", "arrays"])
@pytest.mark.parametrize("robots", [1, 4, 40])
def test_parallel_api(robots: int, vectorise: bool) -> None:
    parallel_api_test(parallel_env(robots=robots, size=10, vectorise=vectorise), 40)


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("vectorise", MODES, ids=["agents", "arrays"])
def test_parallel_seed(vectorise: bool) -> None:
    parallel_seed_test(lambda: parallel_env(robots=4, vectorise=vectorise), num_cycles=40)


def test_same_names_and_spaces_as_the_fleet_env() -> None:
    fleet = FleetEnv()  # the four-robot demo
    floor = FloorEnv(robots=len(fleet.possible_agents))
    assert floor.possible_agents == fleet.possible_agents
    for agent in fleet.possible_agents:
        assert floor.observation_space(agent) == fleet.observation_space(agent)
        assert floor.action_space(agent) == fleet.action_space(agent)


def rollout(env: FloorEnv, seed: int) -> list[dict[str, np.ndarray]]:
    rng = np.random.default_rng(seed)
    seen = [env.reset(seed=seed)[0]]
    while env.agents:
        actions = {a: int(rng.integers(2)) for a in env.agents}
        seen.append(env.step(actions)[0])
    return seen


def test_both_modes_and_same_seeds_give_the_same_observations() -> None:
    runs = [rollout(FloorEnv(8, 10, 30, vectorise=v), seed=3) for v in (False, True, False)]
    assert len(runs[0]) == 31  # the reset, then 30 steps to truncation
    for other in runs[1:]:
        for mine, theirs in zip(runs[0], other, strict=True):
            assert mine.keys() == theirs.keys()
            for agent in mine:
                np.testing.assert_array_equal(mine[agent], theirs[agent])


@pytest.mark.parametrize("vectorise", MODES, ids=["agents", "arrays"])
def test_moves_one_cell_by_the_action_and_truncates_at_max_cycles(vectorise: bool) -> None:
    env = FloorEnv(robots=2, size=5, max_cycles=3, vectorise=vectorise)
    start = env.reset(seed=0)[0]
    scale = 100.0 / 4
    observations, rewards, terminations, truncations, infos = env.step({"robot_0": 0, "robot_1": 1})
    x0, y0 = start["robot_0"][:2] / scale
    x1, y1 = start["robot_1"][:2] / scale
    assert observations["robot_0"][:2] * (1 / scale) == pytest.approx([(x0 + 1) % 5, y0])
    assert observations["robot_1"][:2] * (1 / scale) == pytest.approx([x1, (y1 + 1) % 5])
    assert rewards == {"robot_0": 0.0, "robot_1": 0.0}
    assert not any(terminations.values()) and not any(truncations.values())
    assert infos["robot_0"] == {"step": "move"}
    env.step({"robot_0": 0, "robot_1": 0})
    truncations = env.step({"robot_0": 0, "robot_1": 0})[3]
    assert all(truncations.values()) and env.agents == []


@pytest.mark.parametrize("vectorise", MODES, ids=["agents", "arrays"])
def test_rejects_an_action_other_than_0_or_1(vectorise: bool) -> None:
    env = FloorEnv(robots=2, vectorise=vectorise)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="0 or 1"):
        env.step({"robot_0": 0, "robot_1": 2})


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [({"robots": 0}, "robots"), ({"robots": 5, "size": 2}, "size"), ({"max_cycles": 0}, "max")],
)
def test_rejects_bad_arguments(kwargs: dict, name: str) -> None:
    with pytest.raises(ValueError, match=name):
        FloorEnv(**kwargs)


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("vectorise", MODES, ids=["agents", "arrays"])
def test_parallel_api_with_the_fleet_envs_infos(vectorise: bool) -> None:
    parallel_api_test(parallel_env(robots=4, size=10, vectorise=vectorise, infos="fleet"), 40)


@pytest.mark.parametrize("vectorise", MODES, ids=["agents", "arrays"])
def test_fleet_infos_have_the_fleet_envs_keys_and_types(vectorise: bool) -> None:
    fleet = FleetEnv()  # the four-robot demo
    floor = FloorEnv(robots=4, vectorise=vectorise, infos="fleet")
    theirs = [fleet.reset(seed=0)[1], fleet.step(dict.fromkeys(fleet.agents, 0))[4]]
    ours = [floor.reset(seed=0)[1], floor.step(dict.fromkeys(floor.agents, 0))[4]]
    for mine, real in zip(ours, theirs, strict=True):
        assert mine.keys() == real.keys()
        for agent, info in mine.items():
            assert {k: type(v) for k, v in info.items()} == {
                k: type(v) for k, v in real[agent].items()
            }
    assert [i["step"] for i in (ours[0]["robot_0"], ours[1]["robot_0"])] == ["reset", "move"]
    # Each info holds its agent's cell after the step's move, as its observation scales it.
    scale = 100.0 / (floor.size - 1)
    for _ in range(3):
        observations, *_, infos = floor.step(dict.fromkeys(floor.agents, 1))
        for agent, seen in observations.items():
            assert np.allclose(np.array(infos[agent]["position"]) * scale, seen[:2])
        assert len({id(info) for info in infos.values()}) == len(infos)  # one dict each


def test_rejects_an_unknown_kind_of_infos() -> None:
    with pytest.raises(ValueError, match="infos"):
        FloorEnv(infos="all")  # type: ignore[arg-type]


EPISODES = [[4, 4, 3, 1], [4, 2]]
"""A recorded fleet's live agents a step: two episodes, the first with robots leaving."""


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("infos", ["step", "fleet"])
def test_parallel_api_with_agents_leaving_as_recorded(infos: str) -> None:
    parallel_api_test(parallel_env(robots=4, infos=infos, episodes=EPISODES), 40)


def test_agents_leave_as_the_recorded_episodes_say_and_the_episodes_come_round() -> None:
    env = FloorEnv(robots=4, episodes=EPISODES)
    seen = []
    for k in range(4):  # the two episodes, the first again, and it again from a seed
        observations, _ = env.reset(seed=0 if k in (0, 3) else None)
        steps = [(len(observations), None, None)]
        while env.agents:
            before = list(env.agents)
            _, rewards, terminations, truncations, _ = env.step(dict.fromkeys(before, 0))
            assert list(rewards) == before  # this step's dicts: the agents live in it
            ended = [a for a in before if terminations[a] or truncations[a]]
            assert env.agents == [a for a in before if a not in ended]
            steps.append((len(before), sum(terminations.values()), sum(truncations.values())))
        seen.append(steps)
    assert seen[0] == [(4, None, None), (4, 0, 0), (4, 1, 0), (3, 2, 0), (1, 0, 1)]
    assert seen[1] == [(4, None, None), (4, 2, 0), (2, 0, 2)]
    assert seen[2] == seen[0] and seen[3] == seen[0]


def test_the_driver_steps_the_recorded_robot_steps() -> None:
    env = FloorEnv(robots=4, episodes=EPISODES)
    env.reset(seed=0)
    done, steps, resets, moves = run(env, np.random.default_rng(0), 16)  # 12, then 4
    assert (done, steps, resets, moves) == (16, 5, 1, 16)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"episodes": []},
        {"episodes": [[]]},
        {"episodes": [[5, 4]]},
        {"episodes": [[3, 3]]},
        {"episodes": [[4, 3, 4]]},
        {"episodes": [[4, 0]]},
        {"episodes": [[4, True]]},
        {"episodes": [[4]], "vectorise": True},
    ],
)
def test_rejects_a_schedule_that_is_no_recorded_fleets(kwargs: dict) -> None:
    with pytest.raises(ValueError, match="episodes"):
        FloorEnv(robots=4, **kwargs)
