"""Who does which task: a :class:`Dispatcher` turns the waiting tasks and the free robots into
orders, each robot taking a task or going to charge. Dispatchers are found by name in
:data:`DISPATCHERS` (a scenario's ``dispatch:``); :func:`register_dispatcher` adds one."""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from typing import TYPE_CHECKING, NamedTuple, Protocol

import numpy as np

from arp_agent.world import Cell
from fleet.scheduling.task import Task

if TYPE_CHECKING:  # (the core is compiled code: the scenario schema, which names the
    # dispatchers, loads without it)
    from fleet.scheduling.routes import Routes

OWN = "own"
"""No dispatcher: every robot keeps its own destinations (the scenario's robots' lists)."""


class Candidate(NamedTuple):
    """A robot free for a task: alive, with no task, not queued or charging at a station."""

    robot: int
    """Its number: ``robot_{robot}`` in the env."""
    cell: Cell
    level: float
    """Its battery now, in %."""
    drain: float
    """Charge lost per move, in %."""
    capacity: float
    reserve: float
    """The battery it must keep after a task and the route to its nearest station: its
    agent's ``policy.reserve`` (Open-RMF's: 1.2 x 10 % by default)."""


class Order(NamedTuple):
    """What a dispatcher tells a free robot: take task ``task`` (its id), or (None) go and
    charge at its nearest station."""

    robot: int
    task: int | None


class Dispatcher(Protocol):
    """Assigns waiting tasks to free robots, every tick that has both."""

    def dispatch(
        self, waiting: Sequence[Task], free: Sequence[Candidate], routes: Routes
    ) -> list[Order]:
        """Orders for some of ``free`` (each robot at most once, each task at most once):
        ``waiting`` (the oldest waiting tasks, at most ``fleet.env.dispatching.LOOKAHEAD``)
        in order of release, ``free`` in order of robot number."""
        ...


DISPATCHERS: dict[str, Callable[[], Dispatcher]] = {}
"""Every dispatcher a scenario can name, by name (``own`` aside: no dispatcher)."""


def register_dispatcher(name: str) -> Callable[[type], type]:
    """Class decorator: make a dispatcher (built with no arguments) known as ``name``."""

    def register(cls: type) -> type:
        if name == OWN or name in DISPATCHERS:
            raise ValueError(f"a dispatcher named {name!r} is known already")
        DISPATCHERS[name] = cls
        return cls

    return register


def dispatcher_names() -> tuple[str, ...]:
    """The names a scenario's ``dispatch:`` may take: ``own``, then the registered ones."""
    return (OWN, *sorted(DISPATCHERS))


class Candidates:
    """The free robots of one dispatch as arrays, and which of them are still without an order."""

    def __init__(self, free: Sequence[Candidate], routes: Routes) -> None:
        self.free, self.routes = free, routes
        self.cells = np.array([x * routes.size + y for x, y in (c.cell for c in free)], np.int64)
        self.level, self.drain, self.capacity, self.reserve = (
            np.array([getattr(c, name) for c in free], np.float64)
            for name in ("level", "drain", "capacity", "reserve")
        )
        self.open = np.ones(len(free), np.bool_)

    def tasks(self, waiting: Sequence[Task]) -> Iterator[tuple[Task, np.ndarray]]:
        """Each of ``waiting`` in turn, while a candidate is without an order, with every
        candidate's route length to its first cell (``inf`` for those ordered already)."""
        for task in waiting:
            if not self.open.any():
                return
            yield task, np.where(self.open, self.routes.field(task.legs[0])[self.cells], np.inf)

    def order(self, k: int, task: int | None) -> Order:
        """Candidate ``k``'s order, taking it out of the pool."""
        self.open[k] = False
        return Order(self.free[k].robot, task)


@register_dispatcher("nearest_idle")
class NearestIdle:
    """Each waiting task, oldest first, to the free robot with the shortest route to its
    first cell (ties: the lower robot number); the battery is the robots' own business."""

    def dispatch(
        self, waiting: Sequence[Task], free: Sequence[Candidate], routes: Routes
    ) -> list[Order]:
        pool, orders = Candidates(free, routes), []
        for task, lengths in pool.tasks(waiting):
            k = int(np.argmin(lengths))  # (the first of equals: the lower robot number)
            if np.isfinite(lengths[k]):
                orders.append(pool.order(k, task.id))
        return orders


@register_dispatcher("battery_aware")
class BatteryAware:
    """Open-RMF's rule: each waiting task, oldest first, to the nearest free robot whose
    battery after the task and the route on to its nearest station stays above its reserve;
    a robot nearer the task that falls short goes to charge first, unless a full battery
    would not do either (it stays free for a shorter task)."""

    def dispatch(
        self, waiting: Sequence[Task], free: Sequence[Candidate], routes: Routes
    ) -> list[Order]:
        from arp_agent.core.decisions import short_of_reserve

        pool, orders = Candidates(free, routes), []
        for task, lengths in pool.tasks(waiting):
            after = routes.legs(task.legs) + routes.nearest_station(task.legs[-1])[1]
            moves = lengths + after
            short = short_of_reserve(pool.level, pool.drain, moves, pool.reserve)
            hopeless = short_of_reserve(pool.capacity, pool.drain, moves, pool.reserve)
            nearest = np.argsort(lengths, kind="stable")  # (ties: the lower robot number)
            for k in nearest[: np.count_nonzero(np.isfinite(lengths))].tolist():
                if not short[k]:
                    orders.append(pool.order(k, task.id))
                    break
                if not hopeless[k]:
                    orders.append(pool.order(k, None))
        return orders
