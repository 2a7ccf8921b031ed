"""Station statistics: one record per robot visit, occupancy over time (a step function whose
busy and queue integrals are the sums of the visits' ``charge_time`` and ``wait``), a summary."""

from __future__ import annotations

import math
from collections.abc import Hashable, Iterable
from dataclasses import dataclass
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


class Recordable(Protocol):
    """Anything that can describe itself as a :class:`SessionRecord` (a charging session)."""

    def record(self) -> SessionRecord:
        """A snapshot of the visit so far."""


Sample = tuple[SimTime, int, int]
"""``(t, queue_length, in_use)``: values from ``t`` until the next sample."""


class OccupancySeries:
    """Queue length and chargers in use as right-continuous step functions of time: a sample
    at each change (several at one instant keep the last)."""

    def __init__(self, start: SimTime = 0) -> None:
        self.start = start
        """When the series begins (both values 0 before the first change)."""
        self.samples: list[Sample] = [(start, 0, 0)]
        """The change points, in time order, no two consecutive with equal values."""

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

    def integral(self, until: SimTime) -> tuple[SimTime, SimTime]:
        """``(queue_length, in_use)`` integrated over ``[start, until]``."""
        if until < self.start:
            raise ValueError(f'"until" must be >= the start {self.start}, got {until}.')
        queue_area: SimTime = 0
        busy_area: SimTime = 0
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


def summarise(
    records: Iterable[SessionRecord], series: OccupancySeries, chargers: int, until: SimTime
) -> StationSummary:
    """Summarise visits (waits so far for unfinished ones) and the occupancy up to ``until``."""
    records = list(records)
    waits = [r.wait for r in records]
    elapsed = until - series.start
    queue_area, busy_area = series.integral(until)
    return StationSummary(
        sessions=len(records),
        mean_wait=sum(waits) / len(waits) if waits else math.nan,
        p95_wait=nearest_rank(waits, 0.95),
        max_wait=max(waits, default=math.nan),
        utilisation=busy_area / (chargers * elapsed) if elapsed > 0 else math.nan,
        mean_queue_length=queue_area / elapsed if elapsed > 0 else math.nan,
        busy_time=busy_area,
        elapsed=elapsed,
        energy=sum(r.energy for r in records),
    )


class StationStats:
    """Everything a station records: its visits, an event log and the occupancy series."""

    def __init__(self, chargers: int, start: SimTime = 0) -> None:
        self.chargers = chargers
        """Chargers at the station, the denominator of the utilisation."""
        self.series = OccupancySeries(start)
        self.events: list[tuple[SimTime, Hashable, str]] = []
        """``(t, robot, what)``, what in arrived, charging, preempted, done, left."""
        self.sessions: list[Recordable] = []
        """Every visit, in arrival order."""

    def log(self, t: SimTime, robot: Hashable, what: str) -> None:
        """Append an event to the log."""
        self.events.append((t, robot, what))

    def records(self) -> list[SessionRecord]:
        """A snapshot of every visit."""
        return [session.record() for session in self.sessions]

    def summary(self, until: SimTime) -> StationSummary:
        """The summary over ``[series.start, until]``, ``until`` being now (visits are read now)."""
        return summarise(self.records(), self.series, self.chargers, until)
