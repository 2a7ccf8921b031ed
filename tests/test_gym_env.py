"""One robot as a Gymnasium env: registered, Gymnasium's own checker passes, and it gives the
fleet env's numbers for that robot."""

from __future__ import annotations

import re
from pathlib import Path

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from fleet.env import ENV_ID, FleetEnv, SingleRobotEnv
from fleet.scenario.demo import DEMO, SINGLE


def test_it_is_registered_and_passes_gymnasiums_checker() -> None:
    env = gymnasium.make(ENV_ID)
    assert isinstance(env.unwrapped, SingleRobotEnv)
    check_env(env.unwrapped)


def same_info(a: dict, b: dict) -> bool:
    mask_a, mask_b = a.pop("action_mask"), b.pop("action_mask")
    return a == b and np.array_equal(mask_a, mask_b)


def test_it_steps_as_the_fleet_env_steps_its_one_robot() -> None:
    single, fleet = SingleRobotEnv(), FleetEnv(SINGLE)
    observation, info = single.reset(seed=3)
    observations, infos = fleet.reset(seed=3)
    assert np.array_equal(observation, observations["robot_0"])
    assert same_info(info, infos["robot_0"])
    rng = np.random.default_rng(0)
    for _ in range(200):
        action = int(rng.integers(2))
        got = single.step(action)
        want = fleet.step({"robot_0": action})
        assert np.array_equal(got[0], want[0]["robot_0"])
        assert got[1:4] == (want[1]["robot_0"], want[2]["robot_0"], want[3]["robot_0"])
        assert same_info(got[4], dict(want[4]["robot_0"]))
        if got[2] or got[3]:
            single.reset()
            fleet.reset()


def test_a_fleet_of_several_is_refused() -> None:
    with pytest.raises(ValueError, match="one robot, got 4"):
        SingleRobotEnv(DEMO)


def test_the_docs_example_runs() -> None:
    doc = (Path(__file__).resolve().parents[1] / "docs" / "fleet.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", doc, re.DOTALL)
    (block,) = [b for b in blocks if "gymnasium.make" in b]
    namespace: dict = {}
    exec(compile(block, "docs/fleet.md", "exec"), namespace)
    assert namespace["info"]["step"] == "move" and not namespace["terminated"]
