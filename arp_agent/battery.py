"""Battery models behind one small interface; the paper's linear BL(t) is the default."""

from __future__ import annotations

from typing import Protocol

from arp_agent.config import BatteryConfig


class Battery(Protocol):
    """What a robot needs of its battery."""

    level: float
    """Charge in %, between 0 and ``capacity``."""
    capacity: float

    def drain(self) -> None:
        """Spend the energy of one move."""

    def recharge(self) -> None:
        """Fill up (the paper's instant recharge at the station)."""

    def charge_to(self, level: float) -> None:
        """Set the charge a charger brought it to (a charging station's own model)."""

    def reset(self) -> None:
        """Back to a full battery, as at the start of an episode."""

    @property
    def depleted(self) -> bool:
        """Whether the robot has run out (BL <= 0)."""


class LinearBattery:
    """BL(t) = charged - drain_per_step * t, t the moves made since the last charge.

    ``charged`` is the level the last charge left (the capacity for a full one). The level is
    recomputed from the move count rather than decremented, so it carries no accumulated
    floating-point error: after 14 moves from full it is exactly ``100 - 14 * 1.8245``.
    """

    def __init__(self, capacity: float = 100.0, drain_per_step: float = 1.8245) -> None:
        if capacity <= 0:
            raise ValueError(f'"capacity" must be > 0, got {capacity}.')
        if drain_per_step <= 0:
            raise ValueError(f'"drain_per_step" must be > 0, got {drain_per_step}.')
        self.capacity = capacity
        self.drain_per_step = drain_per_step
        self.moves = 0
        """Moves since the last charge."""
        self.charged = capacity
        """Level the last charge left."""
        self.level = capacity

    def drain(self) -> None:
        self.moves += 1
        level = self.charged - self.drain_per_step * self.moves
        self.level = 0.0 if level < 0.0 else level  # max(level, 0.0), without the call

    def recharge(self) -> None:
        self.charge_to(self.capacity)

    def charge_to(self, level: float) -> None:
        if not 0.0 <= level <= self.capacity:
            raise ValueError(f'"level" must be in [0, {self.capacity}], got {level}.')
        self.moves = 0
        self.charged = level
        self.level = level

    def reset(self) -> None:
        self.recharge()

    @property
    def depleted(self) -> bool:
        return self.level <= 0.0


def make_battery(config: BatteryConfig) -> LinearBattery:
    """Build the battery a config describes."""
    if config.model == "linear":
        return LinearBattery(config.capacity, config.drain_per_step)
    raise ValueError(f'unknown battery "model": {config.model!r}.')
