"""The fleet as a PettingZoo ``ParallelEnv``: :class:`FleetEnv`, ``parallel_env(...)`` (its
arguments) and ``env(...)`` (the same in PettingZoo's AEC form); ``docs/fleet.md`` is its
manual."""

from __future__ import annotations

from typing import Any

from pettingzoo.utils import parallel_to_aec

from fleet.env.fleet_env import ACTION_MASK, OBSERVATION_SIZE, FleetEnv, parallel_env
from fleet.env.kernel.step import PATIENCE, STATUSES
from fleet.env.views import RobotView
from fleet.env.visits import station_load, station_view
from fleet.scenario.loader import load_scenario

__all__ = [
    "ACTION_MASK",
    "OBSERVATION_SIZE",
    "PATIENCE",
    "STATUSES",
    "FleetEnv",
    "RobotView",
    "env",
    "load_scenario",
    "parallel_env",
    "station_load",
    "station_view",
]


def env(**kwargs: Any):
    """The fleet in PettingZoo's AEC form (through ``parallel_to_aec``)."""
    return parallel_to_aec(parallel_env(**kwargs))
