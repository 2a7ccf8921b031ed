"""The task board of one episode: the stream's tasks released into the pool, each robot's job,
and when each task was assigned and done; what the scheduling metrics are made of."""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence

import numpy as np

from arp_agent.world import Cell
from fleet.scheduling.task import Task
from stations.stats import nearest_rank

IDLE, CHARGE = -1, -2
"""A robot's job besides a task's id: none, or a dispatcher's order to go and charge."""

TASK_METRICS: tuple[str, ...] = tuple(
    "tasks_released tasks_completed tasks_waiting_at_end task_wait_mean task_wait_p95 "
    "completion_time_mean completion_time_p95 deadline_misses idle_share".split()
)
"""The keys of :meth:`TaskBoard.summary`, in the order a table shows them."""


class TaskBoard:
    """Every task of the stream and every robot's job, over one episode (ticks from 0)."""

    def __init__(self, tasks: Sequence[Task], robots: int) -> None:
        self.tasks = tuple(tasks)
        """The stream, in order of release (a task's id is its index)."""
        self.released = 0
        """Tasks released so far: the first ``released`` of :attr:`tasks`."""
        self.waiting: list[int] = []
        """The ids of the tasks released and not assigned, oldest first."""
        self.started = np.full(len(tasks), -1, np.int64)
        """The tick each task was (last) assigned, -1 if it is not."""
        self.done = np.full(len(tasks), -1, np.int64)
        """The tick each task was done, -1 if it is not."""
        self.job = np.full(robots, IDLE, np.int64)
        """Each robot's job: a task's id, :data:`IDLE` or :data:`CHARGE`."""
        self.leg = np.zeros(robots, np.int64)
        """The leg of its task each robot is on."""
        self.live_ticks = self.idle_ticks = 0
        """Robot-ticks of live robots, and of those with no job and no visit to a station."""

    def release(self, now: int) -> None:
        """Put the tasks released by tick ``now`` into the pool."""
        tasks, k = self.tasks, self.released
        while k < len(tasks) and tasks[k].release <= now:
            self.waiting.append(k)
            k += 1
        self.released = k

    def assign(self, robot: int, task: int, now: int) -> None:
        """Robot ``robot`` takes waiting task ``task`` (its first leg) at tick ``now``."""
        self.waiting.remove(task)
        self.job[robot], self.leg[robot] = task, 0
        self.started[task] = now

    def send_to_charge(self, robot: int) -> None:
        """Robot ``robot`` goes to charge."""
        self.job[robot] = CHARGE

    def target(self, robot: int) -> Cell | None:
        """The cell robot ``robot``'s task sends it to now (None: it has no task)."""
        task = int(self.job[robot])
        return self.tasks[task].legs[int(self.leg[robot])] if task >= 0 else None

    def reached(self, robot: int, now: int) -> Cell | None:
        """Robot ``robot`` reached its task's cell at tick ``now``: the next leg's cell, or
        None when that was the last (the task is done and the robot idle) or it has no task."""
        task = int(self.job[robot])
        if task < 0:
            return None
        self.leg[robot] += 1
        if self.leg[robot] < len(self.tasks[task].legs):
            return self.target(robot)
        self.done[task], self.job[robot] = now, IDLE
        return None

    def charged(self, robot: int) -> bool:
        """Robot ``robot`` is full at a station: whether a dispatcher had sent it there (its
        charge order is carried out, and it is idle)."""
        if self.job[robot] != CHARGE:
            return False
        self.job[robot] = IDLE
        return True

    def drop(self, robot: int) -> None:
        """Robot ``robot`` ran out of charge: its task goes back to the pool, as it was."""
        task = int(self.job[robot])
        if task >= 0:
            self.started[task] = -1
            bisect.insort(self.waiting, task)
        self.job[robot] = IDLE

    def count(self, live: int, idle: int) -> None:
        """One tick of ``live`` robots, ``idle`` of them idle."""
        self.live_ticks += live
        self.idle_ticks += idle

    def counts(self) -> tuple[int, int, int, int]:
        """Tasks released, waiting, in progress and done: released = the other three."""
        done = int(np.count_nonzero(self.done >= 0))
        return self.released, len(self.waiting), self.released - len(self.waiting) - done, done

    def summary(self, now: int) -> dict[str, float]:
        """The episode's scheduling metrics at tick ``now``, keyed as :data:`TASK_METRICS`.

        A task's wait runs from its release to its (last) assignment, or to ``now`` if it
        was never assigned (a lower bound); its completion time from its release to done,
        over the tasks done. A deadline is missed by a task done after it, or not done by
        ``now`` once it has passed.
        """
        released = self.tasks[: self.released]
        ends = [int(s) if s >= 0 else now for s in self.started[: self.released]]
        waits = [end - task.release for end, task in zip(ends, released, strict=True)]
        finished = [(task, int(self.done[task.id])) for task in released if self.done[task.id] >= 0]
        times = [done - task.release for task, done in finished]
        misses = sum(
            task.deadline is not None
            and (
                self.done[task.id] > task.deadline or (self.done[task.id] < 0 < now - task.deadline)
            )
            for task in released
        )
        return {
            "tasks_released": float(self.released),
            "tasks_completed": float(len(finished)),
            "tasks_waiting_at_end": float(len(self.waiting)),
            "task_wait_mean": _mean(waits),
            "task_wait_p95": float(nearest_rank(waits, 0.95)),
            "completion_time_mean": _mean(times),
            "completion_time_p95": float(nearest_rank(times, 0.95)),
            "deadline_misses": float(misses),
            "idle_share": self.idle_ticks / self.live_ticks if self.live_ticks else math.nan,
        }


def _mean(values: list[int]) -> float:
    return sum(values) / len(values) if values else math.nan
