"""Tasks sent to workers in chunks, each chunk sized from what the tasks have cost so far.

A chunk holds about :data:`TARGET_SECONDS` of work at the mean time of the tasks done so far (one
task until one is timed); near the end chunks shrink, so that the workers finish together.
Chunks change where tasks run, never what a task computes.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterator
from itertools import islice, takewhile
from typing import TypeVar

T = TypeVar("T")
R = TypeVar("R")

TARGET_SECONDS = 0.2
"""Work per chunk aimed at."""

IN_FLIGHT_PER_WORKER = 2
"""Chunks handed out ahead per worker: one running, one waiting."""


def run_chunk(fn: Callable[[T], R], chunk: list[T]) -> tuple[list[R], float]:
    """``fn`` over ``chunk`` in order, and the seconds it took (top level: workers pickle it)."""
    start = time.perf_counter()
    return [fn(task) for task in chunk], time.perf_counter() - start


class ChunkSizer:
    """Cuts the next chunk off a queue of tasks, sized from the tasks timed so far."""

    def __init__(self, tasks: Iterator[T], workers: int, total: int | None) -> None:
        """``total`` is the number of tasks in ``tasks`` if known (it lets the last chunks
        shrink so the workers finish together); ``None`` for an iterator of unknown length."""
        self.tasks, self.workers, self.remaining = tasks, workers, total
        self.timed, self.seconds = 0, 0.0  # tasks timed so far, and their total seconds

    @property
    def in_flight(self) -> int:
        """Chunks to keep handed out."""
        return self.workers * IN_FLIGHT_PER_WORKER

    def size(self) -> int:
        """Tasks in the next chunk: :data:`TARGET_SECONDS` of work at the mean so far (one
        until a task is timed), and no more than an even share of what is left."""
        size = 1
        if self.timed and self.seconds > 0:
            size = max(1, int(TARGET_SECONDS * self.timed / self.seconds))
        elif self.timed:  # too fast for the clock: the share of what is left bounds it
            size = self.remaining or 1
        if self.remaining is not None:
            size = min(size, max(1, math.ceil(self.remaining / self.in_flight)))
        return size

    def take(self) -> list[T]:
        """The next chunk (``[]`` when the tasks are all handed out)."""
        chunk = list(islice(self.tasks, self.size()))
        if self.remaining is not None:
            self.remaining -= len(chunk)
        return chunk

    def chunks(self, count: int) -> Iterator[list[T]]:
        """Up to ``count`` more chunks, fewer when the tasks run out."""
        return takewhile(bool, (self.take() for _ in range(count)))

    def record(self, tasks: int, seconds: float) -> None:
        """A chunk of ``tasks`` took ``seconds``."""
        self.timed += tasks
        self.seconds += seconds
