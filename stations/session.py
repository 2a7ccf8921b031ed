"""A charging session: the handle of one robot's visit to a station, readable at any time (its
``level``, ``wait`` and ``charge_time`` are functions of the clock, exact at any ``env.now``)."""

from __future__ import annotations

import functools
from collections.abc import Hashable
from typing import TYPE_CHECKING, Literal

import simpy
from simpy.core import SimTime

from stations.charge_models import CcCvCharge, ChargeModel, InstantCharge, LinearCharge
from stations.stats import SessionRecord

if TYPE_CHECKING:
    from simpy.events import Process
    from simpy.resources.resource import Request

SessionState = Literal["queued", "charging", "done", "left"]

NEVER = 1 << 53
"""Ticks past which a charge counts as never full (floats stop counting whole ticks there)."""


def _first_full_tick(model: ChargeModel, level: float, charged: SimTime, capacity: float) -> int:
    """Ticks until full after ``charged`` ticks from ``level`` (see ``ticks_until_full``)."""

    def full_after(ticks: int) -> bool:
        return model.charge(level, charged + ticks, capacity) >= capacity

    try:
        most = model.ticks_to_full(level, capacity)
    except (OverflowError, ValueError):
        most = -1
    if most == 0 or (most > 0 and full_after(most) and not full_after(most - 1)):
        return most
    if full_after(0):
        return 0
    short, long = 0, 1  # not full after ``short`` ticks; full after ``long``, once found
    while not full_after(long):
        if long > NEVER:
            return 0  # never full: the station asks every tick, and it never is
        short, long = long, 2 * long
    while long - short > 1:
        middle = (short + long) // 2
        short, long = (short, middle) if full_after(middle) else (middle, long)
    return long


_remembered_first_full_tick = functools.lru_cache(maxsize=1 << 14)(_first_full_tick)
""":func:`_first_full_tick` remembered, for :data:`REMEMBERED_MODELS` only."""

REMEMBERED_MODELS = (InstantCharge, LinearCharge, CcCvCharge)
"""Frozen models whose answers depend on their fields and arguments alone; any other type (a
subclass too) is asked every time."""


class ChargingSession:
    """One robot's visit to a station, from arrival until it is full or leaves."""

    def __init__(
        self,
        env: simpy.Environment,
        robot: Hashable,
        level: float,
        capacity: float,
        charge_model: ChargeModel,
    ) -> None:
        self.robot = robot
        self.capacity = capacity
        """The robot's full level."""
        self.initial_level = level
        self.arrived: SimTime = env.now
        self.started: SimTime | None = None  # these three as in SessionRecord
        self.finished: SimTime | None = None
        self.preemptions = 0
        self.process: Process | None = None
        """The SimPy process driving the visit; ``yield session.process`` waits for its end."""
        self.request: Request | None = None
        """The current charger request (None before the process has made one)."""
        self._env = env
        self._model = charge_model
        self._state: SessionState = "queued"
        self._since: SimTime = env.now
        self._level = level
        self._waited: SimTime = 0
        self._charged: SimTime = 0
        self._read_at: SimTime | None = None  # when ``level`` last worked out ``_read``
        self._read = level

    @property
    def state(self) -> SessionState:
        """``"queued"``, ``"charging"``, ``"done"`` (full; the charger released) or ``"left"``."""
        return self._state

    @property
    def open(self) -> bool:
        """Whether the robot is still queued or charging."""
        return self._state in ("queued", "charging")

    @property
    def level(self) -> float:
        """The battery level now: it rises with every tick on a charger, else stays."""
        if self._state != "charging":
            return self._level
        now = self._env.now
        if now != self._read_at:  # the charge is a pure function of the time charged
            self._read = self._model.charge(self._level, now - self._since, self.capacity)
            self._read_at = now
        return self._read

    @property
    def percent(self) -> float:
        """The level as % of the capacity."""
        return 100.0 * self.level / self.capacity

    @property
    def full(self) -> bool:
        """Whether the battery is at capacity."""
        return self.level >= self.capacity

    def ticks_until_full(self) -> int:
        """Ticks from now until ``full`` as a reading once a tick finds them (0 unless charging,
        or if never full): the model's ``ticks_to_full`` when right, else found by bisection."""
        if self._state != "charging":
            return 0
        model = self._model
        first_full_tick = (
            _remembered_first_full_tick if type(model) in REMEMBERED_MODELS else _first_full_tick
        )
        return first_full_tick(model, self._level, self._env.now - self._since, self.capacity)

    @property
    def energy(self) -> float:
        """Charge added since arrival."""
        return self.level - self.initial_level

    @property
    def wait(self) -> SimTime:
        """Time spent queued so far, over every queueing spell."""
        queued = self._state == "queued"
        return self._waited + self._env.now - self._since if queued else self._waited

    @property
    def charge_time(self) -> SimTime:
        """Time spent on a charger so far."""
        charging = self._state == "charging"
        return self._charged + self._env.now - self._since if charging else self._charged

    @property
    def queue_position(self) -> int | None:
        """Robots ahead of this one in the queue (0: next served); None unless queued, and
        before the robot's process has made its request. Read from SimPy's queue, so a robot
        ahead that has just left counts until SimPy next runs (``queue_length`` does not)."""
        if self._state != "queued" or self.request is None:
            return None
        queue = self.request.resource.queue
        return queue.index(self.request) if self.request in queue else None

    def _enter(self, state: SessionState) -> None:
        """Move to ``state`` now, closing the current spell (the station calls this)."""
        now = self._env.now
        self._level = self.level
        if self._state == "queued":
            self._waited += now - self._since
        elif self._state == "charging":
            self._charged += now - self._since
        if state == "charging" and self.started is None:
            self.started = now
        if state in ("done", "left"):
            self.finished = now
        self._state = state
        self._since = now
        self._read_at = None  # a new spell: the charge so far is in _level now

    def __getstate__(self) -> dict[str, object]:
        # A SimPy process is a generator, which cannot be copied; once the visit is over, a
        # copy goes without it (and its request).
        if self.process is not None and self.process.is_alive:
            raise TypeError(
                f"the charging session of {self.robot!r} cannot be copied while its visit runs "
                "(a SimPy process is a generator): copy when no robot is at a station"
            )
        return {**self.__dict__, "process": None, "request": None}

    def record(self) -> SessionRecord:
        """A snapshot of the visit so far."""
        return SessionRecord(
            robot=self.robot,
            arrived=self.arrived,
            started=self.started,
            finished=self.finished,
            state=self._state,
            wait=self.wait,
            charge_time=self.charge_time,
            energy=self.energy,
            preemptions=self.preemptions,
        )

    def __repr__(self) -> str:
        return (
            f"ChargingSession(robot={self.robot!r}, state={self._state!r}, "
            f"level={self.level:g}, wait={self.wait}, charge_time={self.charge_time})"
        )
