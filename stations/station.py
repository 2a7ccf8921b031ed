"""A charging station: a cell, a SimPy resource of chargers, a charge model and a discipline.

Each arriving robot gets a :class:`~stations.session.ChargingSession` whose SimPy process
requests a charger, charges until full (one timeout) and releases it at once (``"done"``; the
robot stays until :meth:`~ChargingStation.leave`). Timing, with SimPy run one tick per step:

- ``arrive`` and ``leave`` act at ``env.now``, and ``queue_length`` and ``chargers_in_use`` at
  once; the request (``queue_position`` is None until then), its cancelling or the release
  happen when SimPy next runs, at the same instant, before the timeouts and grants due then.
- An instant charge takes 0 ticks: a robot is ``"done"``, full, the instant it gets a free
  charger; one arriving full is ``"done"`` at once and takes no charger.
- A charge of ``n`` ticks from ``g`` releases at ``g + n``: right after ``env.run(until=g + n)``
  it shows ``"charging"``, full; the release and the next robot's start come in the next run
  (leaving in between is ``"done"``). ``level``, ``wait`` and ``charge_time`` never lag.
- :meth:`~ChargingStation.arrive_all` makes simultaneous arrivals request in the discipline's
  order; a preempted robot keeps its charge and queues again, its spells adding up.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Generator, Hashable, Mapping, Sequence
from types import MappingProxyType
from typing import Any

import simpy
from simpy.events import Event
from simpy.resources.resource import Preempted, Request

from stations.charge_models import ChargeModel, InstantCharge, _check
from stations.disciplines import Discipline, DisciplineName, make_discipline
from stations.session import ChargingSession, SessionState
from stations.stats import StationStats, StationSummary


class _Leave:
    """Cause of the interrupt that ``leave`` sends to a session's process."""

    def __repr__(self) -> str:
        return "leave"


_LEAVE = _Leave()


class ChargingStation:
    """A battery charging station with ``chargers`` chargers shared under a queue discipline."""

    def __init__(
        self,
        env: simpy.Environment,
        position: tuple[int, int],
        chargers: int = 1,
        charge_model: ChargeModel | None = None,
        discipline: DisciplineName | Discipline = "fifo",
        critical: float = 10.0,
        records: bool = True,
    ) -> None:
        """``charge_model`` None is the paper's :class:`InstantCharge`; ``critical`` (%) is the
        level under which a robot preempts, used by the ``"preemptive"`` discipline;
        ``records`` False: the statistics keep no record, event or sample per visit
        (:class:`~stations.stats.StationStats`), so memory does not grow with the visits."""
        if isinstance(chargers, bool) or not isinstance(chargers, int) or chargers < 1:
            raise ValueError(f'"chargers" must be an int >= 1, got {chargers!r}.')
        self.env = env
        self.position = position
        """The station's cell ``(x, y)``, carried as data."""
        self.charge_model: ChargeModel = charge_model or InstantCharge()
        if isinstance(discipline, str):
            discipline = make_discipline(discipline, critical)
        self.discipline: Discipline = discipline
        self.chargers: simpy.Resource = discipline.make_resource(env, chargers)
        """The SimPy resource whose ``capacity`` is the number of chargers."""
        self.stats = StationStats(chargers, start=env.now, records=records)
        self._present: dict[Hashable, ChargingSession] = {}
        self._leaving: list[ChargingSession] = []
        """Visits over whose process may still be running (it ends when SimPy next runs)."""
        self._counts: Counter[SessionState] = Counter()
        """How many present sessions are in each state."""

    def check_copyable(self) -> None:
        """Raise a ``TypeError`` saying why while a visit's SimPy process (a generator) runs."""
        visits = [*self._present.values(), *self._leaving]
        running = [s.robot for s in visits if s.process and s.process.is_alive]
        if running:
            raise TypeError(
                f"the station at {self.position} cannot be copied while a visit runs (of "
                f"{', '.join(map(repr, running))}: a SimPy process is a generator); copy when "
                "no robot is queued or charging"
            )

    def __getstate__(self) -> dict[str, Any]:
        self.check_copyable()
        # A SimPy resource cannot be pickled; with no visit under way a fresh one is the same.
        return {**self.__dict__, "chargers": self.chargers.capacity}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self.chargers = self.discipline.make_resource(self.env, state["chargers"])

    def arrive(self, robot: Hashable, level: float, capacity: float = 100.0) -> ChargingSession:
        """Robot ``robot`` arrives with ``level`` (of ``capacity``) and queues for a charger;
        the SimPy process of its visit starts. Returns the visit's handle."""
        self._check_arrival(robot, level, capacity)
        return self._admit(robot, level, capacity)

    def _admit(self, robot: Hashable, level: float, capacity: float) -> ChargingSession:
        """:meth:`arrive`, its arguments already checked."""
        session = ChargingSession(self.env, robot, level, capacity, self.charge_model)
        self._present[robot] = session
        self._counts[session.state] += 1
        self.stats.begin(session)
        self.stats.log(self.env.now, robot, "arrived")
        self._sample()
        if session.full:  # nothing to charge: done at once, no charger taken
            self._enter(session, "done")
        session.process = self.env.process(self._visit(session))
        return session

    def arrive_all(
        self, arrivals: Sequence[tuple[Hashable, float, float]]
    ) -> list[ChargingSession]:
        """Robots arriving at one instant, each ``(robot, level, capacity)``, :meth:`arrive` in
        the discipline's order (``admission_key``, ties as given), so a free charger goes to the
        one served first; none arrives unless all are valid. The sessions, in the order given."""
        for i, (robot, level, capacity) in enumerate(arrivals):
            self._check_arrival(robot, level, capacity)
            if any(robot == other for other, _, _ in arrivals[:i]):
                raise ValueError(f"robot {robot!r} arrives twice.")
        key = self.discipline.admission_key  # of the level in %, as ChargingSession.percent
        keys = [key(100.0 * level / capacity) for _, level, capacity in arrivals]
        order = sorted(range(len(arrivals)), key=keys.__getitem__)
        sessions: dict[int, ChargingSession] = {i: self._admit(*arrivals[i]) for i in order}
        return [sessions[i] for i in range(len(arrivals))]

    def _check_arrival(self, robot: Hashable, level: float, capacity: float) -> None:
        if robot in self._present:
            raise ValueError(f"robot {robot!r} is already at the station.")
        _check(level, capacity)

    def leave(self, robot: Hashable) -> ChargingSession:
        """Robot ``robot`` leaves: its request is cancelled or its charger released. A robot
        already full (``"done"``, or full on a tick not yet processed) stays ``"done"``; one
        leaving before full becomes ``"left"`` and keeps its charge. ``KeyError`` if absent."""
        try:
            session = self._present.pop(robot)
        except KeyError:
            raise KeyError(f"robot {robot!r} is not at the station.") from None
        self._counts[session.state] -= 1
        if session.open:
            self._enter(session, "done" if session.full else "left")
            if session.process is not None and session.process.is_alive:
                session.process.interrupt(_LEAVE)
        self._leaving = [s for s in self._leaving if s.process and s.process.is_alive]
        if session.process is not None and session.process.is_alive:
            self._leaving.append(session)
        self.stats.end(session)
        return session

    @property
    def capacity(self) -> int:
        """Number of chargers."""
        return self.chargers.capacity

    @property
    def sessions(self) -> Mapping[Hashable, ChargingSession]:
        """The robots at the station (queued, charging, or done and not yet left)."""
        return MappingProxyType(self._present)

    @property
    def queue_length(self) -> int:
        """Robots waiting for a charger."""
        return self._counts["queued"]

    @property
    def chargers_in_use(self) -> int:
        """Robots on a charger."""
        return self._counts["charging"]

    @property
    def free_chargers(self) -> int:
        """Chargers nobody is using."""
        return self.capacity - self.chargers_in_use

    def occupancy(self) -> tuple[int, int, int]:
        """``(queue_length, chargers_in_use, capacity)`` in one call."""
        counts = self._counts
        return counts["queued"], counts["charging"], self.chargers.capacity

    def summary(self, until: float | None = None) -> StationSummary:
        """Statistics from the station's creation until now. ``until``, if given, must be now
        (the visits are read as they are now); anything else raises ``ValueError``."""
        now = self.env.now
        if until is not None and until != now:
            raise ValueError(
                f"a station's summary is taken now (t = {now}), not at {until}: the visits "
                "are read as they are now; call summary() at the time you want it"
            )
        return self.stats.summary(now)

    def ticks_to_full(self, level: float, capacity: float = 100.0) -> int:
        """Ticks on a charger from ``level`` to full, with this station's charge model."""
        return self.charge_model.ticks_to_full(level, capacity)

    def __contains__(self, robot: object) -> bool:
        return robot in self._present

    def __repr__(self) -> str:
        return (
            f"ChargingStation(position={self.position}, chargers={self.capacity}, "
            f"discipline={self.discipline.name!r}, in_use={self.chargers_in_use}, "
            f"queued={self.queue_length})"
        )

    def _visit(self, session: ChargingSession) -> Generator[Event, Any, None]:
        """Queue and charge until full, queueing again after each preemption; stop on leave."""
        try:
            while session.open and not (yield from self._queue_and_charge(session)):
                pass
        except simpy.Interrupt as interrupt:
            if interrupt.cause is not _LEAVE:
                raise
            return
        if session.open:
            self._enter(session, "done")

    def _queue_and_charge(self, session: ChargingSession) -> Generator[Event, Any, bool]:
        """One spell: request a charger, charge until full; False if preempted on the way."""
        with self._request(session) as req:
            session.request = req
            try:
                yield req
                self._enter(session, "charging")
                # One timeout for the whole charge: a tick's timeouts still come in the order
                # the robots started charging, before what that tick schedules.
                ticks = session.ticks_until_full()
                if ticks:
                    yield self.env.timeout(ticks)
                while not session.full:  # (only a charge that is never full gets here)
                    yield self.env.timeout(1)
            except simpy.Interrupt as interrupt:
                if not isinstance(interrupt.cause, Preempted):
                    raise
                if not session.open or session.full:  # gone, or full at this very instant
                    return True
                session.preemptions += 1
                self._enter(session, "queued")
                return False
        return True

    def _request(self, session: ChargingSession) -> Request:
        """The session's charger request, per the discipline (call it inside its process)."""
        return self.discipline.request(self.chargers, session.percent, session.preemptions > 0)

    def _enter(self, session: ChargingSession, state: SessionState) -> None:
        """Move a session to ``state`` now, and log and sample the change."""
        what = "preempted" if state == "queued" else state
        if self._present.get(session.robot) is session:
            self._counts[session.state] -= 1
            self._counts[state] += 1
        session._enter(state)
        self.stats.log(self.env.now, session.robot, what)
        self._sample()

    def _sample(self) -> None:
        self.stats.series.record(self.env.now, self.queue_length, self.chargers_in_use)
