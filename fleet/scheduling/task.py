"""A task of the shared stream: released at a tick, then one destination or a pickup and a
drop-off, optionally due by a deadline."""

from __future__ import annotations

from dataclasses import dataclass

from arp_agent.world import Cell


@dataclass(frozen=True)
class Task:
    """One task: ``legs`` are the cells a robot must reach in order (one destination, or a
    pickup then a drop-off); it waits in the pool from ``release`` until it is assigned."""

    id: int
    """Its number in the stream, in order of release."""
    release: int
    """The tick it enters the pool: its wait and completion time count from here."""
    legs: tuple[Cell, ...]
    deadline: int | None = None
    """The tick it is due by (None: no deadline); done later, or not done by then, is a miss."""
