"""The fleet as a PettingZoo ``ParallelEnv``: :class:`FleetEnv`, ``parallel_env(...)`` (its
arguments), ``env(...)`` (the same in PettingZoo's AEC form, order enforced) and ``raw_env(...)``
(the AEC form unwrapped), as PettingZoo's own envs name them; and one robot as a Gymnasium env,
``arp_fleet/SingleRobot-v0`` (:class:`SingleRobotEnv`). ``docs/fleet.md`` is its manual."""

from __future__ import annotations

from typing import Any

from pettingzoo.utils import parallel_to_aec
from pettingzoo.utils.conversions import parallel_to_aec_wrapper

from fleet.env.fleet_env import ACTION_MASK, OBSERVATION_SIZE, FleetEnv, parallel_env
from fleet.env.gym_env import ENV_ID, SingleRobotEnv
from fleet.env.kernel.step import PATIENCE, STATUSES
from fleet.env.views import RobotView
from fleet.env.visits import station_load, station_view
from fleet.scenario.loader import load_scenario

__all__ = [
    "ACTION_MASK",
    "ENV_ID",
    "OBSERVATION_SIZE",
    "PATIENCE",
    "STATUSES",
    "FleetEnv",
    "RobotView",
    "SingleRobotEnv",
    "env",
    "load_scenario",
    "parallel_env",
    "raw_env",
    "station_load",
    "station_view",
]


def raw_env(**kwargs: Any) -> parallel_to_aec_wrapper:
    """The fleet in PettingZoo's AEC form, with no wrapper; arguments as ``parallel_env``."""
    return parallel_to_aec_wrapper(parallel_env(**kwargs))


def env(**kwargs: Any):
    """The fleet in PettingZoo's AEC form (through ``parallel_to_aec``, which enforces the
    order of calls); arguments as ``parallel_env``."""
    return parallel_to_aec(parallel_env(**kwargs))
