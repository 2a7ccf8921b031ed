"""The fleet as a PettingZoo ``ParallelEnv``: :class:`FleetEnv`, and its builders.

``parallel_env(...)`` builds the env (arguments as :class:`FleetEnv`); ``env(...)`` is the same
in PettingZoo's AEC form. The env steps every robot by the core's rules (:mod:`arp_agent.core`)
through :mod:`fleet.env.kernel`, and hands the stations' arrivals and leavers to SimPy
(:mod:`fleet.env.visits`).
"""

from __future__ import annotations

from typing import Any

from pettingzoo.utils import parallel_to_aec

from fleet.env.fleet_env import ACTION_MASK, OBSERVATION_SIZE, FleetEnv, parallel_env
from fleet.env.kernel.step import PATIENCE, STATUSES
from fleet.env.scenarios import load_scenario, nearest_station, station_distances
from fleet.env.views import RobotView
from fleet.env.visits import station_load, station_view

__all__ = [
    "ACTION_MASK",
    "OBSERVATION_SIZE",
    "PATIENCE",
    "STATUSES",
    "FleetEnv",
    "RobotView",
    "env",
    "load_scenario",
    "nearest_station",
    "parallel_env",
    "station_distances",
    "station_load",
    "station_view",
]


def env(**kwargs: Any):
    """The fleet in PettingZoo's AEC form (through ``parallel_to_aec``)."""
    return parallel_to_aec(parallel_env(**kwargs))
