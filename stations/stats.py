"""Station statistics: a tally of the visits (and, if kept, one record per visit), occupancy
over time (a step function whose busy and queue integrals are the sums of the visits'
``charge_time`` and ``wait``), a summary."""

from __future__ import annotations

import math
from collections.abc import Hashable, Iterable
from dataclasses import dataclass, replace
from typing import Protocol

from simpy.core import SimTime


@dataclass(frozen=True, slots=True)
class SessionRecord:
    """A snapshot of one robot's visit to a station."""

    robot: Hashable
    arrived: SimTime
    started: SimTime | None
    """When it first got a charger (None: never)."""
    finished: SimTime | None
    """When it was full or left (None: still queued or charging)."""
    state: str
    """``"queued"``, ``"charging"``, ``"done"`` or ``"left"``."""
    wait: SimTime
    """Time spent queued, over every queueing spell."""
    charge_time: SimTime
    energy: float
    """Charge added (level now minus level on arrival)."""
    preemptions: int
    """How many times the robot was displaced from a charger."""

    def record(self) -> SessionRecord:
        """Itself: the record of a visit over is final."""
        return self


class Recordable(Protocol):
    """Anything that can describe itself as a :class:`SessionRecord` (a charging session)."""

    def record(self) -> SessionRecord:
        """A snapshot of the visit so far."""


Sample = tuple[SimTime, int, int]
"""``(t, queue_length, in_use)``: values from ``t`` until the next sample."""


class OccupancySeries:
    """Queue length and chargers in use as right-continuous step functions of time: a sample
    at each change (several at one instant keep the last). ``keep`` False: only the last two
    samples are kept, the spans before them integrated as they close (the integral is then
    taken from the earlier of the two on)."""

    def __init__(self, start: SimTime = 0, keep: bool = True) -> None:
        self.start = start
        """When the series begins (both values 0 before the first change)."""
        self.keep = keep
        self.samples: list[Sample] = [(start, 0, 0)]
        """The change points, in time order, no two consecutive with equal values (only the
        last two unless :attr:`keep`)."""
        self._closed: tuple[SimTime, SimTime] = (0, 0)
        """``(queue, busy)`` integrated over the spans of samples no longer kept, in order."""

    def record(self, t: SimTime, queue_length: int, in_use: int) -> None:
        """Note the values from ``t`` on; a later call at the same ``t`` overrides this one."""
        samples = self.samples
        last_t, queued, using = samples[-1]
        if t < last_t:
            raise ValueError(f'"t" must be >= the last sample time {last_t}, got {t}.')
        if t == last_t:
            if len(samples) == 1:
                samples[0] = (t, queue_length, in_use)
                return
            samples.pop()
            _, queued, using = samples[-1]
        if queued != queue_length or using != in_use:
            samples.append((t, queue_length, in_use))
            if not self.keep and len(samples) > 2:  # (a sample two back is never popped)
                (t0, q0, b0), (t1, _, _) = samples[0], samples[1]
                self._closed = (self._closed[0] + q0 * (t1 - t0), self._closed[1] + b0 * (t1 - t0))
                del samples[0]

    def integral(self, until: SimTime) -> tuple[SimTime, SimTime]:
        """``(queue_length, in_use)`` integrated over ``[start, until]``."""
        first, what = (
            (self.start, "the start") if self.keep else (self.samples[0][0], "the first kept")
        )
        if until < first:
            raise ValueError(f'"until" must be >= {what} {first}, got {until}.')
        queue_area, busy_area = self._closed  # (in order: the same sums as with every sample)
        ends = [t for t, _, _ in self.samples[1:]] + [until]
        for (t, queue_length, in_use), end in zip(self.samples, ends, strict=True):
            span = max(min(end, until) - t, 0)
            queue_area += queue_length * span
            busy_area += in_use * span
        return queue_area, busy_area


@dataclass(frozen=True, slots=True)
class StationSummary:
    """Summary statistics of a station over ``[start, until]``."""

    sessions: int
    """Visits counted (finished or not)."""
    mean_wait: float
    """Mean queueing time per visit (NaN without visits)."""
    p95_wait: float
    """95th percentile of the queueing time, nearest rank (NaN without visits)."""
    max_wait: float
    """Longest queueing time (NaN without visits)."""
    utilisation: float
    """Charger-busy time / (chargers * elapsed), in [0, 1] (NaN when nothing elapsed)."""
    mean_queue_length: float
    """Time-averaged number of robots waiting (NaN when nothing elapsed)."""
    busy_time: SimTime
    """Charger-busy time, the integral of chargers in use."""
    elapsed: SimTime
    """``until - start``."""
    energy: float


def nearest_rank(values: Iterable[float], q: float) -> float:
    """The ``q`` quantile (0 < q <= 1) by nearest rank: the smallest value with at least
    ``q * n`` values at or below it; NaN for no values."""
    ordered = sorted(values)
    if not ordered:
        return math.nan
    return ordered[max(math.ceil(q * len(ordered)) - 1, 0)]


@dataclass(slots=True)
class VisitTally:
    """Visits counted and summed as they are added: what a summary needs of them but the
    95th percentile (the sums in the order added, as ``sum`` over the same records gives)."""

    sessions: int = 0
    wait: SimTime = 0
    max_wait: float = math.nan
    energy: float = 0  # (an int 0 until a visit adds to it, as sum() of none is)

    def add(self, record: SessionRecord) -> None:
        """Count one visit."""
        self.max_wait = record.wait if not self.sessions else max(self.max_wait, record.wait)
        self.sessions += 1
        self.wait += record.wait
        self.energy += record.energy

    def copy(self) -> VisitTally:
        """A tally of the same visits, to add to without changing this one."""
        return replace(self)


def summarise(
    records: Iterable[SessionRecord],
    series: OccupancySeries,
    chargers: int,
    until: SimTime,
    earlier: VisitTally | None = None,
) -> StationSummary:
    """Summarise visits (waits so far for unfinished ones) and the occupancy up to ``until``;
    ``earlier``: visits tallied before ``records`` and no longer kept (the 95th percentile of
    the waits is then NaN: it needs every one)."""
    tally = earlier.copy() if earlier is not None else VisitTally()
    waits = []
    for record in records:
        tally.add(record)
        waits.append(record.wait)
    elapsed = until - series.start
    queue_area, busy_area = series.integral(until)
    return StationSummary(
        sessions=tally.sessions,
        mean_wait=tally.wait / tally.sessions if tally.sessions else math.nan,
        p95_wait=nearest_rank(waits, 0.95) if earlier is None else math.nan,
        max_wait=tally.max_wait,
        utilisation=busy_area / (chargers * elapsed) if elapsed > 0 else math.nan,
        mean_queue_length=queue_area / elapsed if elapsed > 0 else math.nan,
        busy_time=busy_area,
        elapsed=elapsed,
        energy=tally.energy,
    )


class StationStats:
    """Everything a station records: its visits, an event log and the occupancy series.

    ``records`` True: every visit in :attr:`sessions` (a visit over as its frozen
    :class:`SessionRecord`), every event in :attr:`events`, every sample in :attr:`series`.
    False: memory that does not grow with the visits: a visit over is only tallied, no event
    is logged, the series keeps its last two samples, and the summary's ``p95_wait`` is NaN."""

    def __init__(self, chargers: int, start: SimTime = 0, records: bool = True) -> None:
        self.chargers = chargers
        """Chargers at the station, the denominator of the utilisation."""
        self.keep = records
        """Whether every visit's record, the event log and every sample are kept."""
        self.series = OccupancySeries(start, keep=records)
        self.events: list[tuple[SimTime, Hashable, str]] = []
        """``(t, robot, what)``, what in arrived, charging, preempted, done, left (if kept)."""
        self.sessions: list[Recordable] = []
        """Every visit, in arrival order, if kept (else those under way): the session of a
        robot still at the station, the record of one that left."""
        self._at: dict[Recordable, int] = {}
        """Where each visit under way is in :attr:`sessions`."""
        self.tally = VisitTally()
        """The visits over and no longer kept."""

    def begin(self, session: Recordable) -> None:
        """A visit starts."""
        self._at[session] = len(self.sessions)
        self.sessions.append(session)

    def end(self, session: Recordable) -> None:
        """A visit is over (the robot left): its record replaces it, or is tallied."""
        at = self._at.pop(session)
        if self.keep:
            self.sessions[at] = session.record()
            return
        self.tally.add(session.record())
        last = self.sessions.pop()  # (the last one fills the gap)
        if last is not session:
            self.sessions[at] = last
            self._at[last] = at

    def log(self, t: SimTime, robot: Hashable, what: str) -> None:
        """Append an event to the log (if kept)."""
        if self.keep:
            self.events.append((t, robot, what))

    def records(self) -> list[SessionRecord]:
        """A snapshot of every visit kept (every one, if :attr:`keep`)."""
        return [session.record() for session in self.sessions]

    def summary(self, until: SimTime) -> StationSummary:
        """The summary over ``[series.start, until]``, ``until`` being now (visits are read now)."""
        earlier = None if self.keep else self.tally
        return summarise(self.records(), self.series, self.chargers, until, earlier)
