"""The robots' visits to the charging stations: SimPy's sessions, and what they make of a
robot's status, battery and waits. SimPy stays the truth for the stations and their queues;
this is where a fleet step hands it the robots arriving and leaving, and reads it back."""

from __future__ import annotations

import numpy as np

from fleet.env.kernel.step import STATUSES
from stations import ChargingSession, ChargingStation

MOVING, QUEUED, CHARGING, CHARGED, DONE, DEPLETED = range(len(STATUSES))
"""Status codes: the index of each status in :data:`~fleet.env.kernel.STATUSES`."""
_STATUS_OF_VISIT = {"queued": QUEUED, "charging": CHARGING}


def _status_of(session: ChargingSession) -> int:
    """A robot's status by its visit's state: queued, charging, else (full) charged."""
    return _STATUS_OF_VISIT.get(session.state, CHARGED)


def station_view(station: ChargingStation, robots: int) -> tuple[float, float]:
    """A station's part of the observation: its queue over the fleet's size (at most 1), and
    its free chargers over its chargers."""
    queued, in_use, chargers = station.occupancy()
    return min(queued / robots, 1.0), (chargers - in_use) / chargers


def station_load(station: ChargingStation) -> int:
    """A station's robots charging or queued: what ``least_queued`` compares stations by."""
    queued, in_use, _ = station.occupancy()
    return queued + in_use


class Visits:
    """Each robot's visit (a :class:`~stations.ChargingSession`, or None) to the stations of
    one episode, kept in step with the robots' :data:`~fleet.env.kernel.FLEET` records."""

    def __init__(self, names: list[str], fleet: np.ndarray, stations: list[ChargingStation]):
        self.names = names
        self.fleet = fleet
        self.stations = stations
        self.sessions: list[ChargingSession | None] = [None] * len(names)
        """Each robot's visit under way, by its row."""
        self._view_fields()

    def _view_fields(self) -> None:
        # The records' fields, one view each: a robot's field is read and written far quicker
        # through its field's view than through its record.
        fleet = self.fleet
        self._station, self._visiting, self._status = (
            fleet[f] for f in ("station", "visiting", "status")
        )
        self._arrivals, self._tasks_done, self._waited = (
            fleet[f] for f in ("arrivals", "tasks_done", "waited")
        )

    def __getstate__(self) -> dict:
        return {
            k: v
            for k, v in self.__dict__.items()
            if k in ("names", "fleet", "stations", "sessions")
        }

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._view_fields()  # (views of the copy's records, not the original's)

    def wait(self, i: int) -> float:
        """Ticks robot ``i`` has queued this episode, over its visits so far."""
        session = self.sessions[i]
        waited = float(self._waited[i])
        return waited + session.wait if session is not None else waited

    def arrive(self, arrivals: list[tuple[int, float, float]]) -> None:
        """Robots that moved into their station's cell with charge left, each with its level
        and capacity, join its queue, a station's arrivals together: its discipline, not the
        robots' order, says which of them a free charger serves first."""
        groups: dict[int, list[tuple[int, float, float]]] = {}
        for arrival in arrivals:
            groups.setdefault(int(self._station[arrival[0]]), []).append(arrival)
        for k, group in groups.items():
            named = [(self.names[i], level, capacity) for i, level, capacity in group]
            station = self.stations[k]
            found = station.arrive_all(named) if len(named) > 1 else [station.arrive(*named[0])]
            for (i, _, _), session in zip(group, found, strict=True):
                self.sessions[i] = session
                self._visiting[i], self._status[i] = True, QUEUED
                self._arrivals[i] += 1

    def leave(self, i: int) -> None:
        """Robot ``i`` leaves its station (its request cancelled or its charger released)."""
        session = self.sessions[i]
        if session is not None:
            self._waited[i] += session.wait
            if session.state in ("queued", "charging", "done"):
                self.stations[int(self._station[i])].leave(self.names[i])
            self.sessions[i] = None
        self._visiting[i], self._status[i] = False, MOVING

    def begin_task(self, i: int) -> None:
        """Robot ``i`` goes on to its next task where it stands (lifelong mode): its status
        is its visit's, if it is at its station, else moving."""
        session = self.sessions[i]
        self._status[i] = MOVING if session is None else _status_of(session)

    def settle(self, i: int, ending: tuple[bool, bool, bool], level: float) -> float | None:
        """After the tick: robot ``i``'s status, given whether its move ``ending`` reached D,
        ran out, and ends its episode; and the level a station charged its battery (at
        ``level`` now) to, if it did (None if not)."""
        reached, depleted, ends = ending
        charge = None
        session = self.sessions[i]
        if session is not None:
            charged = session.level
            if charged > level:
                charge = charged
            self._status[i] = _status_of(session)
        else:
            self._status[i] = MOVING
        if reached or depleted:
            if reached:
                self._tasks_done[i] += 1
            if ends and session is not None:
                self.leave(i)
            self._status[i] = DONE if reached else DEPLETED
        return charge
