"""How fast a battery fills on a charger: pure functions of the level and the ticks charged.

Levels are in the battery's own unit (% with the default capacity of 100). Every model satisfies
``charge(level, ticks_to_full(level)) == capacity`` exactly, and charging in pieces equals
charging at once (up to rounding), so a preempted robot loses nothing."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal, Protocol

ChargeModelName = Literal["instant", "linear", "cccv"]

_EPS = 1e-9
"""Slack, in ticks, that absorbs float rounding: 8.000000000001 ticks to full is 8 ticks."""


class ChargeModel(Protocol):
    """What a charging station needs of a charge model; ``charge`` must not fall as ``ticks``
    grow. The first full tick is remembered for this module's (frozen) models only."""

    def charge(self, level: float, ticks: float, capacity: float = 100.0) -> float:
        """The level after charging for ``ticks`` from ``level`` (never above ``capacity``)."""

    def ticks_to_full(self, level: float, capacity: float = 100.0) -> int:
        """Whole ticks of charging until full from ``level``: 0 when already full."""


def _check(level: float, capacity: float, ticks: float = 0.0) -> None:
    """Fail fast on a level outside ``[0, capacity]``, a bad capacity or negative ticks."""
    if not capacity > 0:
        raise ValueError(f'"capacity" must be > 0, got {capacity}.')
    if not 0 <= level <= capacity:
        raise ValueError(f'"level" must be in [0, {capacity}], got {level}.')
    if not ticks >= 0:
        raise ValueError(f'"ticks" must be >= 0, got {ticks}.')


def _positive(name: str, value: float) -> float:
    """``value`` if it is a rate > 0 (``inf`` allowed), else a ValueError naming it."""
    if not value > 0:
        raise ValueError(f'"{name}" must be > 0, got {value}.')
    return value


def _time_to(level: float, target: float, rate: float) -> float:
    """Continuous time to go from ``level`` up to ``target`` at ``rate`` (0 if already there)."""
    return max(target - level, 0.0) / rate


def _whole_ticks(t_full: float) -> int:
    """``t_full`` in whole ticks, rounded up past the float slack: at least 1 unless 0."""
    return 0 if t_full == 0 else max(math.ceil(t_full - _EPS), 1)


@dataclass(frozen=True, slots=True)
class InstantCharge:
    """The paper's recharge: the battery is full the moment the robot gets a charger (0 ticks)."""

    def charge(self, level: float, ticks: float, capacity: float = 100.0) -> float:
        """Always ``capacity``, even for 0 ticks."""
        _check(level, capacity, ticks)
        return capacity

    def ticks_to_full(self, level: float, capacity: float = 100.0) -> int:
        """Always 0."""
        _check(level, capacity)
        return 0


@dataclass(frozen=True, slots=True)
class LinearCharge:
    """A constant ``rate`` in level units (%) per tick; ``inf`` charges instantly."""

    rate: float

    def __post_init__(self) -> None:
        _positive("rate", self.rate)

    # The two-rate taper with both rates ``rate`` and the knee at the capacity, written out;
    # unlike the taper, never NaN at an infinite capacity.

    def charge(self, level: float, ticks: float, capacity: float = 100.0) -> float:
        """``min(level + rate * ticks, capacity)``."""
        _check(level, capacity, ticks)
        t_full = _time_to(level, capacity, self.rate)
        if t_full == 0 or (ticks > 0 and ticks >= t_full - _EPS):
            return capacity
        return min(level + self.rate * ticks, capacity)

    def ticks_to_full(self, level: float, capacity: float = 100.0) -> int:
        """``ceil((capacity - level) / rate)``."""
        _check(level, capacity)
        return _whole_ticks(_time_to(level, capacity, self.rate))


@dataclass(frozen=True, slots=True)
class CcCvCharge:
    """Constant current to the ``knee`` at ``fast_rate``, then a ``slow_rate`` taper to full;
    time is continuous inside a tick, so a tick crossing the knee uses both rates."""

    fast_rate: float
    """Charge per tick below the knee."""
    slow_rate: float
    """Charge per tick from the knee to full; at most ``fast_rate``."""
    knee: float = 80.0
    """Level where the slow phase starts; at or above the capacity there is no slow phase."""

    def __post_init__(self) -> None:
        _positive("fast_rate", self.fast_rate)
        _positive("slow_rate", self.slow_rate)
        if self.slow_rate > self.fast_rate:
            raise ValueError(
                f'"slow_rate" must be <= "fast_rate" ({self.fast_rate}), got {self.slow_rate}.'
            )
        if not 0 <= self.knee < math.inf:
            raise ValueError(f'"knee" must be >= 0 and finite, got {self.knee}.')

    def _phases(self, level: float, capacity: float) -> tuple[float, float, float]:
        """The knee (at most ``capacity``) and the times from ``level`` to it and to full."""
        knee = min(self.knee, capacity)
        t_knee = _time_to(level, knee, self.fast_rate)
        return knee, t_knee, t_knee + _time_to(max(level, knee), capacity, self.slow_rate)

    def charge(self, level: float, ticks: float, capacity: float = 100.0) -> float:
        """Fast up to the knee, slow after it, never above ``capacity``."""
        _check(level, capacity, ticks)
        knee, t_knee, t_full = self._phases(level, capacity)
        if t_full == 0 or (ticks > 0 and ticks >= t_full - _EPS):
            return capacity
        if ticks < t_knee:
            return min(level + self.fast_rate * ticks, knee)
        return min(max(level, knee) + self.slow_rate * (ticks - t_knee), capacity)

    def ticks_to_full(self, level: float, capacity: float = 100.0) -> int:
        """``ceil(time to the knee + time from the knee to full)``."""
        _check(level, capacity)
        return _whole_ticks(self._phases(level, capacity)[2])


def make_charge_model(name: ChargeModelName, **params: Any) -> ChargeModel:
    """A charge model by name, from its fields (unknown ones raise ``TypeError``)."""
    for kind, model in (("instant", InstantCharge), ("linear", LinearCharge), ("cccv", CcCvCharge)):
        if name == kind:
            return model(**params)
    raise ValueError(f'unknown charge model "name": {name!r} (known: instant, linear, cccv).')
