"""A robot of the fleet as a caller sees it between steps: a read-only view of the env's
arrays and of its station visit, read at every access, so it never falls behind."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from arp_agent.config import AgentConfig
from fleet.env.kernel.step import STATUSES
from stations import ChargingSession

if TYPE_CHECKING:
    from fleet.env.fleet_env import FleetEnv


class RobotView:
    """One robot of a :class:`~fleet.env.FleetEnv`, as it is now. Read-only: the env's arrays
    are the truth (``env.charge_robot`` sets a battery between steps)."""

    __slots__ = ("_env", "_i", "config", "name")

    def __init__(self, env: FleetEnv, i: int, name: str, config: AgentConfig) -> None:
        object.__setattr__(self, "_env", env)
        object.__setattr__(self, "_i", i)
        object.__setattr__(self, "name", name)
        object.__setattr__(self, "config", config)

    def __reduce__(self) -> tuple:
        # (a view is rebuilt from its env, row, name and config: its __setattr__ refuses)
        return RobotView, (self._env, self._i, self.name, self.config)

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(
            f"{self.name}'s {name} is read-only: the env's arrays are the truth between steps "
            "(env.charge_robot sets a battery)"
        )

    def __delattr__(self, name: str) -> None:
        raise AttributeError(f"{self.name}'s {name} cannot be deleted: a view is read-only")

    def _cell(self, field: str) -> tuple[int, int]:
        return self._env.cells[int(self._env.robots_array[self._i][field])]

    @property
    def position(self) -> tuple[int, int]:
        """The cell it stands on."""
        return self._cell("position")

    @property
    def destination(self) -> tuple[int, int]:
        """D of its current task."""
        return self._cell("destination")

    @property
    def start(self) -> tuple[int, int]:
        """Where its current task began."""
        return self._cell("start")

    @property
    def station_cell(self) -> tuple[int, int]:
        """The cell of the station it charges at."""
        return self._cell("station")

    @property
    def station(self) -> int:
        """The index of the station it charges at."""
        return int(self._env.fleet[self._i]["station"])

    @property
    def level(self) -> float:
        """Its battery level, %."""
        return float(self._env.robots_array[self._i]["level"])

    @property
    def status(self) -> str:
        """One of :data:`~fleet.env.kernel.STATUSES`."""
        return STATUSES[int(self._env.fleet[self._i]["status"])]

    @property
    def session(self) -> ChargingSession | None:
        """Its visit to its station under way, if any."""
        return self._env.visits.sessions[self._i]

    @property
    def wait(self) -> float:
        """Ticks queued so far this episode."""
        return self._env.visits.wait(self._i)

    @property
    def arrivals(self) -> int:
        """Times it entered its station's cell this episode."""
        return int(self._env.fleet[self._i]["arrivals"])

    @property
    def tasks_done(self) -> int:
        """Destinations reached this episode."""
        return int(self._env.fleet[self._i]["tasks_done"])

    @property
    def known(self) -> frozenset[tuple[int, int]]:
        """The obstacles it knows of."""
        cells = self._env.cells
        return frozenset(cells[c] for c in np.flatnonzero(self._env.known[self._i]).tolist())

    def __repr__(self) -> str:
        return f"RobotView({self.name}: {self.status} at {self.position}, BL {self.level:g})"
