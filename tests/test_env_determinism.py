"""Same seed, same actions, same episode: every observation, reward, flag and info, every step.

PettingZoo's ``parallel_seed_test`` may stop after one step and never compares the reset; these
tests compare whole episodes, reset included (STYLE.md's caution), and check that the seed
matters where it should (the order conflicts are settled in) and nothing else leaks from one
episode into the next.
"""

from __future__ import annotations

import copy
import pickle
from typing import Any

import numpy as np
import pytest
from conftest import DISCIPLINES, assert_same, fleet_scenario, paper_scenario

from fleet.env import FleetEnv

Record = tuple[Any, ...]
"""One step of an episode: (actions, observations, rewards, terminations, truncations, infos);
the reset has no actions, rewards or flags."""


def test_assert_same_sees_differences() -> None:
    info = {"position": (1, 2), "mask": np.array([1, 1], np.int8), "inputs": (1.0, 2.0)}
    assert_same(info, {**info})
    for changed in (
        {**info, "position": (1, 3)},
        {**info, "mask": np.array([1, 0], np.int8)},
        {**info, "mask": np.array([1, 1], np.int64)},
        {**info, "inputs": (1.0, 2.0000001)},
        {**info, "inputs": [1.0, 2.0]},
    ):
        with pytest.raises(AssertionError):
            assert_same(info, changed)


def rollout(env: FleetEnv, seed: int | None, action_seed: int) -> list[Record]:
    """A whole episode with actions drawn from ``action_seed`` (a2 with probability 0.4)."""
    rng = np.random.default_rng(action_seed)
    observations, infos = env.reset(seed=seed)
    records: list[Record] = [(None, observations, None, None, None, infos)]
    while env.agents:
        actions = {a: int(rng.random() < 0.4) for a in env.agents}
        records.append((actions, *env.step(actions)))
    assert len(records) - 1 <= env.max_cycles
    return records


def fingerprint(records: list[Record]) -> list[Any]:
    """Where every robot was and what it did, step by step: enough to tell rollouts apart."""
    return [
        {a: (info["position"], info["status"], info["step"]) for a, info in r[5].items()}
        for r in records
    ]


def scenario(n: int, discipline: str = "fifo") -> dict:
    # One charger, a charge of several ticks: robots queue, so the discipline matters.
    return fleet_scenario(n, chargers=1, discipline=discipline, charge_model="linear", seed=n)


@pytest.mark.parametrize("discipline", DISCIPLINES)
@pytest.mark.parametrize("n", [1, 4, 8])
def test_same_seed_same_episode(n: int, discipline: str) -> None:
    first, second = FleetEnv(scenario(n, discipline)), FleetEnv(scenario(n, discipline))
    for seed in (0, 1, 2):
        a, b = rollout(first, seed, 100 + seed), rollout(second, seed, 100 + seed)
        assert_same(a, b, f"seed {seed}")
        assert len(a) > 2  # more than a step: the comparison covered an episode


def test_same_seed_same_episode_with_route_info() -> None:
    first, second = (FleetEnv(scenario(4), route_info=True) for _ in range(2))
    a, b = rollout(first, 5, 5), rollout(second, 5, 5)
    assert "routes" in a[0][5]["robot_0"]
    assert_same(a, b)


@pytest.mark.parametrize("discipline", DISCIPLINES)
@pytest.mark.parametrize("n", [4, 8])
def test_the_seed_changes_the_conflict_order(n: int, discipline: str) -> None:
    # A crowded 5x5 grid, so robots do get in each other's way.
    env = FleetEnv(fleet_scenario(n, discipline=discipline, size=5, seed=1))
    episodes = [fingerprint(rollout(env, seed, action_seed=7)) for seed in range(20)]
    steps = [what for episode in episodes for robots in episode for *_, what in robots.values()]
    assert "blocked" in steps
    assert len({repr(episode) for episode in episodes}) > 1


def test_one_robot_has_nothing_to_draw() -> None:
    # No conflicts to settle: the single-robot run, whatever the seed.
    env = FleetEnv(paper_scenario("paper-01"))
    reference = rollout(env, 0, action_seed=3)
    for seed in (1, 2, None):
        assert_same(rollout(env, seed, action_seed=3), reference, f"seed {seed}")


@pytest.mark.parametrize("n", [1, 4, 8])
def test_reset_with_a_seed_forgets_the_episodes_before(n: int) -> None:
    env = FleetEnv(scenario(n, "preemptive"))
    first = rollout(env, 11, action_seed=1)
    assert_same(rollout(env, 11, action_seed=1), first, "again at once")
    rollout(env, 12, action_seed=2)  # another episode in between, other seed, other actions
    rollout(env, None, action_seed=3)  # and one on the generator as it was left
    assert_same(rollout(env, 11, action_seed=1), first, "after other episodes")
    assert_same(rollout(FleetEnv(scenario(n, "preemptive")), 11, action_seed=1), first, "new env")


def test_reset_without_a_seed_goes_on_with_the_generator() -> None:
    # The generator is made in reset(seed) and only advanced by reset(): two envs seeded alike
    # then reset without a seed agree with each other.
    first, second = FleetEnv(scenario(8)), FleetEnv(scenario(8))
    rollout(first, 3, action_seed=0)
    rollout(second, 3, action_seed=0)
    assert_same(rollout(first, None, action_seed=4), rollout(second, None, action_seed=4))


@pytest.mark.parametrize(
    "copy_of", [copy.deepcopy, lambda env: pickle.loads(pickle.dumps(env))], ids=["deep", "pickle"]
)
@pytest.mark.parametrize("discipline", DISCIPLINES)
def test_an_env_copied_between_visits_goes_on_as_the_original(copy_of, discipline: str) -> None:
    env = FleetEnv(scenario(4, discipline))
    env.reset(seed=3)
    rng = np.random.default_rng(7)
    copied = None
    while env.agents:
        at_station = any(r.session is not None for r in env.robots.values())
        visited = any(station.stats.sessions for station in env.stations)
        if visited and not at_station:  # a visit is over, none runs: it copies
            copied = copy_of(env)
            break
        env.step({a: int(rng.random() < 0.4) for a in env.agents})
    assert copied is not None, "no step between visits"
    actions = np.random.default_rng(8)
    while env.agents:
        chosen = {a: int(actions.random() < 0.4) for a in env.agents}
        assert_same(env.step(chosen), copied.step(chosen))
    assert not copied.agents


@pytest.mark.parametrize("chargers", [1, 2])
def test_an_env_with_a_visit_under_way_says_why_it_cannot_be_copied(chargers: int) -> None:
    env = FleetEnv(fleet_scenario(8, chargers=chargers, charge_model="linear", seed=0))
    env.reset(seed=0)
    rng = np.random.default_rng(7)
    refused = 0
    while env.agents:
        running = any(  # (a visit over is a frozen record, without a process)
            getattr(s, "process", None) is not None and s.process.is_alive
            for station in env.stations
            for s in station.stats.sessions
        )
        for copy_of in (copy.deepcopy, pickle.dumps):
            if running:
                with pytest.raises(TypeError, match="cannot be copied while a visit runs"):
                    copy_of(env)
            else:
                copy_of(env)
        refused += running
        env.step({a: int(rng.random() < 0.4) for a in env.agents})
    assert refused > 0  # the episode had visits to refuse
