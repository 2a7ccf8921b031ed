"""The paper's problem for single-agent learners: one robot of the fleet env as a Gymnasium
``Env``, registered as ``arp_fleet/SingleRobot-v0`` (``gymnasium.make`` it after importing
:mod:`fleet.env`)."""

from __future__ import annotations

import copy
from typing import Any, ClassVar

import gymnasium
import numpy as np

from fleet.env.fleet_env import FleetEnv
from fleet.scenario.demo import SINGLE

ENV_ID = "arp_fleet/SingleRobot-v0"


class SingleRobotEnv(gymnasium.Env):
    """A scenario with one robot (default: the paper's robot on its first map) as a Gymnasium
    env: the fleet env's observation, action, reward, infos and ends for that robot, the same
    numbers as :class:`FleetEnv` gives it."""

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["ansi", "rgb_array"], "render_fps": 4}

    def __init__(
        self, scenario: Any = None, max_cycles: int | None = None, render_mode: str | None = None
    ) -> None:
        self.fleet = FleetEnv(SINGLE if scenario is None else scenario, max_cycles, render_mode)
        if len(self.fleet.possible_agents) != 1:
            n = len(self.fleet.possible_agents)
            raise ValueError(f"a single-robot env needs a scenario of one robot, got {n}")
        self.robot = self.fleet.possible_agents[0]
        self.observation_space = self.fleet.observation_space(self.robot)
        self.action_space = self.fleet.action_space(self.robot)
        self.render_mode = render_mode

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        observations, infos = self.fleet.reset(seed=seed, options=options)
        return observations[self.robot], copy.deepcopy(infos[self.robot])

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        observations, rewards, terminations, truncations, infos = self.fleet.step(
            {self.robot: action}
        )
        robot = self.robot
        return (
            observations[robot],
            float(rewards[robot]),
            bool(terminations[robot]),
            bool(truncations[robot]),
            copy.deepcopy(infos[robot]),  # (Gymnasium's checker: no object shared between calls)
        )

    def render(self) -> str | np.ndarray | None:
        return self.fleet.render()


if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point=SingleRobotEnv)
