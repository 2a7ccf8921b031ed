"""The fleet through SuperSuit's vector wrappers, as a learner on many copies would use it.

``pettingzoo_env_to_vec_env_v1`` makes one gymnasium vector entry per robot and requires every
robot to stay alive until the episode ends; our robots leave when they reach D or run out, so
``black_death_v3`` goes first (it keeps finished robots with zero observations and rewards).
"""

from __future__ import annotations

import numpy as np
import pytest
import supersuit as ss
from conftest import fleet_scenario

from fleet.env import OBSERVATION_SIZE, parallel_env

N = 4
COPIES = 2
EARLY_FINISH = fleet_scenario(N, size=6, obstacles=[], seed=0) | {
    "robots": [
        {"start": [0, 0], "destination": [1, 0]},
        {"start": [5, 0], "destination": [5, 5]},
        {"start": [0, 5], "destination": [3, 5]},
        {"start": [5, 2], "destination": [0, 2]},
    ],
    "stations": [{"position": [3, 3]}],
}
"""Four robots, robot_0 one step from its destination."""


def vector_env(max_steps: int = 60, seed: int = 0):
    scenario = fleet_scenario(N, chargers=2, max_steps=max_steps, seed=seed)
    vec = ss.pettingzoo_env_to_vec_env_v1(ss.black_death_v3(parallel_env(scenario=scenario)))
    return ss.concat_vec_envs_v1(vec, COPIES, num_cpus=0, base_class="gymnasium")


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("max_steps", [60, 12])
def test_vector_env_steps_with_random_actions(max_steps: int) -> None:
    venv = vector_env(max_steps)
    assert venv.num_envs == N * COPIES
    assert venv.observation_space.shape == (OBSERVATION_SIZE,)
    assert venv.action_space.n == 2
    observations, infos = venv.reset(seed=3)
    assert observations.shape == (N * COPIES, OBSERVATION_SIZE)
    assert observations.dtype == np.float32
    np.testing.assert_array_equal(observations[:, :3], 100)  # full, and at the start
    assert len(infos) == N * COPIES and all(info["status"] == "moving" for info in infos)
    rng = np.random.default_rng(0)
    resets = 0
    for _ in range(50):
        actions = rng.integers(0, 2, size=N * COPIES)
        observations, rewards, terminations, truncations, infos = venv.step(actions)
        assert observations.shape == (N * COPIES, OBSERVATION_SIZE)
        assert observations.dtype == np.float32
        assert rewards.shape == terminations.shape == truncations.shape == (N * COPIES,)
        assert len(infos) == N * COPIES
        assert ((observations >= 0) & (observations <= venv.observation_space.high)).all()
        for copy in range(COPIES):
            rows = slice(copy * N, (copy + 1) * N)
            done = terminations[rows] | truncations[rows]
            assert done.all() or not done.any()  # a copy ends for all its robots at once
            if done.all():
                resets += 1  # and starts again at once: full batteries at the start
                np.testing.assert_array_equal(observations[rows, :3], 100)
    if max_steps < 50:
        assert resets >= COPIES  # every copy ended and started again


def test_black_death_keeps_finished_robots_as_zeros() -> None:
    # robot_0 is one step from D: it finishes first and then shows zeros until the copy ends.
    env = ss.black_death_v3(parallel_env(scenario=EARLY_FINISH))
    env.reset(seed=0)
    observations, rewards, *_ = env.step(dict.fromkeys(env.possible_agents, 0))
    assert "robot_0" not in env.unwrapped.agents
    observations, rewards, *_ = env.step(dict.fromkeys(env.possible_agents, 0))
    assert set(observations) == set(env.possible_agents)
    np.testing.assert_array_equal(observations["robot_0"], np.zeros(OBSERVATION_SIZE))
    assert rewards["robot_0"] == 0.0


def test_without_black_death_an_early_finish_is_refused() -> None:
    vec = ss.pettingzoo_env_to_vec_env_v1(parallel_env(scenario=EARLY_FINISH))
    vec.reset(seed=0)
    with pytest.raises(AssertionError, match="varying numbers of active agents"):
        vec.step(np.zeros(N, dtype=np.int64))


@pytest.mark.xfail(
    strict=True,
    reason="SuperSuit 3.11.0 black_death_par.step: `(terminations & truncations).all()` is "
    "False when robots are only truncated (Farama-Foundation/SuperSuit#254, fixed by #265): "
    "a copy ends one step late, after a step with no robot left.",
)
def test_vector_env_ends_the_episode_at_max_cycles() -> None:
    venv = vector_env(max_steps=5)
    venv.reset(seed=0)
    # a2 everywhere: in 5 steps nobody reaches D, so the episodes end by truncation.
    for step in range(1, 6):
        _, _, terminations, truncations, _ = venv.step(np.ones(N * COPIES, dtype=np.int64))
        assert (terminations | truncations).all() == (step == 5), f"step {step}"
