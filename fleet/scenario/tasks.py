"""A scenario's shared task stream (``tasks:``): a Poisson stream drawn from its own seed, or a
list with release times; each task one destination, or a pickup then a drop-off."""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from typing import Annotated, Self

import networkx as nx
import numpy as np
from pydantic import Field, StrictFloat, StrictInt, model_validator

from arp_agent.world import Cell
from fleet.scenario.base import Frozen, GridCell, Loc, Problem, position_problem, raise_problems
from fleet.scheduling.task import Task

MAX_TASKS = 200_000
"""Tasks a stream may release in one episode (rate x horizon, for a Poisson stream): each is
kept, with its times, until the episode ends."""

Rate = Annotated[StrictFloat | StrictInt, Field(gt=0, allow_inf_nan=False)]


class ListedTask(Frozen):
    """One task of a list: ``{release: 5, destination: [3, 4]}`` or ``{release: 5, pickup:
    [1, 2], dropoff: [8, 8], deadline: 60}``."""

    release: StrictInt = Field(0, ge=0)
    """The tick it enters the pool."""
    destination: GridCell | None = None
    pickup: GridCell | None = None
    dropoff: GridCell | None = None
    deadline: StrictInt | None = Field(None, ge=0)
    """The tick it is due by."""

    @model_validator(mode="after")
    def _check(self) -> Self:
        given = (self.destination, self.pickup, self.dropoff)
        problems = list(_leg_problems(*(cell is not None for cell in given)))
        if self.pickup is not None and self.pickup == self.dropoff:
            message = f"{self.dropoff} is the pickup: a drop-off must be elsewhere"
            problems.append(Problem(("dropoff",), message))
        raise_problems(problems)
        if self.deadline is not None and self.deadline < self.release:
            message = f"{self.deadline} is before the release ({self.release})"
            raise_problems([Problem(("deadline",), message)])
        return self

    def legs(self) -> tuple[Cell, ...]:
        """The cells to reach in order."""
        if self.destination is not None:
            return (self.destination,)
        assert self.pickup is not None and self.dropoff is not None  # checked at validation
        return self.pickup, self.dropoff


class TaskArrivals(Frozen):
    """``{rate: 0.2, seed: 1, destinations: [...]}``, or ``pickups`` and ``dropoffs`` in
    place of ``destinations``: a Poisson stream of ``rate`` tasks per tick, each one of the
    ``destinations``, or one of the ``pickups`` then one of the ``dropoffs``, drawn uniformly
    by ``np.random.default_rng(seed)``; due ``due`` ticks after release if given."""

    rate: Rate
    """Tasks per tick, on average."""
    seed: Annotated[StrictInt, Field(ge=0)]
    destinations: tuple[GridCell, ...] = ()
    pickups: tuple[GridCell, ...] = ()
    dropoffs: tuple[GridCell, ...] = ()
    due: StrictInt | None = Field(None, ge=1)
    """Each task's deadline, in ticks after its release."""

    @model_validator(mode="after")
    def _check(self) -> Self:
        problems = list(_leg_problems(*(bool(cells) for cells in self._lists()), "s"))
        pickups = set(self.pickups)
        problems += [
            Problem(("dropoffs", j), f"{cell} is also a pickup: a drop-off must be elsewhere")
            for j, cell in enumerate(self.dropoffs)
            if cell in pickups
        ]
        raise_problems(problems)
        return self

    def _lists(self) -> tuple[tuple[GridCell, ...], ...]:
        return self.destinations, self.pickups, self.dropoffs

    def draw(self, horizon: int) -> list[Task]:
        """The stream's tasks released in ticks ``0 .. horizon - 1``: exponential gaps of mean
        ``1 / rate``, each released at the first tick at or after its time."""
        # (two streams of one seed: the cells drawn do not depend on the horizon)
        rng, cells = (np.random.default_rng(s) for s in np.random.SeedSequence(self.seed).spawn(2))
        times: list[float] = []
        now = 0.0
        while True:
            gaps = rng.exponential(1.0 / self.rate, size=max(16, int(self.rate * horizon) // 4))
            for gap in gaps.tolist():
                now += gap
                if now > horizon - 1:
                    return self._tasks(times, cells)
                times.append(now)

    def _tasks(self, times: list[float], rng: np.random.Generator) -> list[Task]:
        first = self.destinations or self.pickups
        picks = rng.integers(len(first), size=len(times)).tolist()
        drops = (
            rng.integers(len(self.dropoffs), size=len(times)).tolist() if self.dropoffs else None
        )
        tasks = []
        for k, (time, pick) in enumerate(zip(times, picks, strict=True)):
            release = int(np.ceil(time))
            legs = (first[pick],) if drops is None else (first[pick], self.dropoffs[drops[k]])
            deadline = release + self.due if self.due is not None else None
            tasks.append(Task(k, release, legs, deadline))
        return tasks


TaskStream = TaskArrivals | tuple[ListedTask, ...]
"""What ``tasks:`` holds: a Poisson stream (a mapping) or a list of tasks."""


def stream_tasks(stream: TaskStream, horizon: int) -> list[Task]:
    """Every task of ``stream`` in an episode of ``horizon`` ticks, in order of release (a
    list's ties in the order written)."""
    if isinstance(stream, TaskArrivals):
        return stream.draw(horizon)
    order = sorted(range(len(stream)), key=lambda j: stream[j].release)
    return [
        Task(k, stream[j].release, stream[j].legs(), stream[j].deadline)
        for k, j in enumerate(order)
    ]


def stream_cells(stream: TaskStream) -> Iterator[tuple[Loc, Cell]]:
    """Every cell ``stream`` names, with where it is written (below ``tasks``)."""
    if isinstance(stream, TaskArrivals):
        for name, cells in zip(
            ("destinations", "pickups", "dropoffs"), stream._lists(), strict=True
        ):
            for j, cell in enumerate(cells):
                yield ("tasks", name, j), cell
        return
    for j, task in enumerate(stream):
        for name in ("destination", "pickup", "dropoff"):
            if (cell := getattr(task, name)) is not None:
                yield ("tasks", j, name), cell


def placement_problems(
    stream: TaskStream, size: int, blocked: frozenset[Cell], stations: Sequence[Cell]
) -> Iterator[Problem]:
    """Every task cell on the grid, off the written obstacles and the stations."""
    at = set(stations)
    for loc, cell in stream_cells(stream):
        if problem := position_problem(cell, size, blocked):
            yield Problem(loc, problem)
        elif cell in at:
            yield Problem(loc, f"{cell} is a station: a task is done away from the chargers")


def reach_problems(
    stream: TaskStream, graph: nx.Graph, stations: Sequence[Cell]
) -> Iterator[Problem]:
    """Every task cell reachable from some station on the true map."""
    reached = set().union(*(nx.node_connected_component(graph, s) for s in stations if s in graph))
    for loc, cell in stream_cells(stream):
        if cell not in reached:
            yield Problem(loc, f"{cell} is not reachable from any station")


def horizon_problems(stream: TaskStream, horizon: int) -> Iterator[Problem]:
    """Every release within the horizon; no more than :data:`MAX_TASKS` tasks."""
    if isinstance(stream, TaskArrivals):
        if stream.rate * horizon > MAX_TASKS:
            message = (
                f"{stream.rate} tasks a tick over a horizon of {horizon} ticks is about "
                f"{stream.rate * horizon:.3g} tasks, past the {MAX_TASKS:,} an episode holds: "
                "lower the rate or the horizon"
            )
            yield Problem(("tasks", "rate"), message)
        return
    if len(stream) > MAX_TASKS:
        yield Problem(("tasks",), f"{len(stream)} tasks, past the {MAX_TASKS:,} an episode holds")
    for j, task in enumerate(stream):
        if task.release >= horizon:
            message = (
                f"{task.release} is not before the horizon ({horizon}): it would never be released"
            )
            yield Problem(("tasks", j, "release"), message)


def _leg_problems(
    destination: bool, pickup: bool, dropoff: bool, plural: str = ""
) -> Iterator[Problem]:
    """One destination, or a pickup and a drop-off (each given or not; ``plural``: the
    fields' names end in ``s``)."""
    names = [f"destination{plural}", f"pickup{plural}", f"dropoff{plural}"]
    if destination and (pickup or dropoff):
        yield Problem((), f"give {names[0]}, or {names[1]} and {names[2]}, not both")
    elif not destination and pickup != dropoff:
        given, missing = (names[1], names[2]) if pickup else (names[2], names[1])
        yield Problem((missing,), f"required with {given}")
    elif not (destination or pickup):
        yield Problem((), f"give {names[0]}, or {names[1]} and {names[2]}")
