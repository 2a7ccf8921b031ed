"""A fleet env's task stream at work: after each tick, tasks released into the pool, robots'
legs and tasks done, and the dispatcher's orders carried out on the robots' records. A robot
with no task goes back to its start (its parking place, a cell robots may share) and waits."""

from __future__ import annotations

from typing import Any

import numpy as np

from arp_agent.core import robots as core
from arp_agent.core.navigation import DEPLETED, REACHED
from arp_agent.world import Cell
from fleet.env.visits import CHARGED, CHARGING, QUEUED, Visits
from fleet.scheduling.board import CHARGE, IDLE, TaskBoard
from fleet.scheduling.dispatchers import Candidate, Dispatcher, Order
from fleet.scheduling.routes import Routes
from fleet.scheduling.task import Task

LOOKAHEAD = 128
"""Waiting tasks a dispatcher is shown a tick, the oldest: past saturation the pool grows
without end, and a tick's work must not grow with it."""

JOBS = {IDLE: "idle", CHARGE: "charge"}
"""A robot's ``job`` in its info: ``task``, or one of these."""


class Dispatching:
    """The task stream of one env: its board over an episode, and the dispatcher's orders
    written onto the robots' core and fleet records (``robots``, ``fleet``)."""

    def __init__(
        self,
        dispatcher: Dispatcher,
        tasks: list[Task],
        records: tuple[np.ndarray, np.ndarray],
        routes: Routes,
        reserves: list[float],
    ) -> None:
        self.dispatcher, self.tasks, self.routes = dispatcher, tasks, routes
        self.robots, self.fleet = records
        self.reserves = reserves
        """Each robot's reserve (:attr:`~fleet.scheduling.dispatchers.Candidate.reserve`)."""
        self.size = routes.size
        self.reset()

    def reset(self) -> None:
        """A new episode: every task unreleased, every robot idle."""
        self.board = TaskBoard(self.tasks, len(self.robots))
        self._jobs = [self._job_of(i) for i in range(len(self.robots))]
        """What each robot's info says of its job (a step merges it into the info)."""

    def after_tick(self, step: np.ndarray, now: int, visits: Visits) -> list[int]:
        """The step's rows whose destination changed at tick ``now``: legs and tasks done,
        tasks back in the pool from robots that ran out, charge orders carried out, then the
        tasks released by ``now`` and the dispatcher's orders."""
        board, changed = self.board, set()
        endings, ids = step["ending"], step["robot"].tolist()
        events = np.flatnonzero(endings & (REACHED | DEPLETED)).tolist()
        for j in events:
            i, ending = ids[j], int(endings[j])
            if ending & DEPLETED:
                board.drop(i)
                self.fleet[i]["ordered"] = False
                continue
            if ending & REACHED:
                visits.begin_task(i)  # (its status is its visit's, or moving: not "done")
                on_task = board.job[i] >= 0
                cell = board.reached(i, now)  # (the next leg; None: done, back to its start)
                if cell is not None or on_task:
                    self._go(i, cell)
                changed.add(j)  # (observed again: its status, perhaps its destination)
        alive = step["robot"][endings & DEPLETED == 0]
        charged = self._charged(alive)
        board.release(now)
        ordered = self._dispatch(alive, now) if board.waiting else []
        touched = [*(ids[j] for j in events), *charged, *ordered]
        if charged or ordered:
            row_of = {i: j for j, i in enumerate(ids)}
            changed.update(row_of[i] for i in [*charged, *ordered])
        for i in touched:
            self._jobs[i] = self._job_of(i)
        if now > 0:  # (ticks of the episode, not the reset's snapshot)
            idle = (board.job[alive] == IDLE) & ~self.fleet["visiting"][alive]
            board.count(len(alive), int(np.count_nonzero(idle)))
        return sorted(changed)

    def _charged(self, alive: np.ndarray) -> list[int]:
        """The robots of ``alive`` sent to charge that are now full at a station: their order
        is carried out, and they go back to their starts."""
        sent = alive[self.board.job[alive] == CHARGE]
        done = sent[self.fleet["status"][sent] == CHARGED].tolist() if sent.size else []
        for i in done:
            self.board.charged(i)
            self.fleet[i]["ordered"] = False
            self._go(i, None)
        return done

    def _dispatch(self, alive: np.ndarray, now: int) -> list[int]:
        """The dispatcher's orders to the free robots of ``alive``, carried out: the robots
        given one."""
        board = self.board
        status = self.fleet["status"][alive]
        idle = (board.job[alive] == IDLE) & (status != QUEUED) & (status != CHARGING)
        free = alive[idle].tolist()
        if not free:
            return []
        candidates = [self._candidate(i) for i in free]
        waiting = [board.tasks[t] for t in board.waiting[:LOOKAHEAD]]
        orders = self.dispatcher.dispatch(waiting, candidates, self.routes)
        self._check(orders, set(free), {task.id for task in waiting})
        for order in orders:
            if order.task is None:
                self._send_to_charge(order.robot)
            else:
                board.assign(order.robot, order.task, now)
                self._start_leg(order.robot, now)
        return [order.robot for order in orders]

    def _candidate(self, i: int) -> Candidate:
        robot = self.robots[i]
        cell = divmod(int(robot["position"]), self.size)
        level, drain, capacity = (float(robot[f]) for f in ("level", "drain", "capacity"))
        return Candidate(i, cell, level, drain, capacity, self.reserves[i])

    def _check(self, orders: list[Order], free: set[int], waiting: set[int]) -> None:
        """A list of :class:`Order`, each of whole numbers; every order to a free robot, once;
        every task ordered waiting, once."""
        name = type(self.dispatcher).__name__
        if not isinstance(orders, list) or not all(_whole_order(order) for order in orders):
            raise ValueError(
                f"dispatcher {name} must return a list of Order(robot, task): {orders!r}"
            )
        robots = [order.robot for order in orders]
        tasks = [order.task for order in orders if order.task is not None]
        if not set(robots) <= free or len(set(robots)) < len(robots):
            raise ValueError(
                f"dispatcher {name} gave orders to robots not free, or twice: {orders}"
            )
        if not set(tasks) <= waiting or len(set(tasks)) < len(tasks):
            raise ValueError(f"dispatcher {name} assigned tasks not waiting, or twice: {orders}")

    def summary(self, horizon: int) -> dict[str, float]:
        """The episode's scheduling metrics over its whole stream: the tasks released up to
        the horizon counted too when the episode ended before it (every robot ran out)."""
        self.board.release(horizon - 1)
        return self.board.summary(horizon)

    def _start_leg(self, i: int, now: int) -> None:
        """Robot ``i`` heads for its task's cell; a leg it stands on is done at once."""
        cell = self.board.target(i)
        while cell is not None and not self._go(i, cell):
            cell = self.board.reached(i, now)
            if cell is None:
                self._go(i, None)

    def _go(self, i: int, cell: Cell | None) -> bool:
        """Robot ``i``'s destination is ``cell`` (None: its start) from now; False if it
        stands there."""
        robot = self.robots[i]
        number = robot["home"] if cell is None else cell[0] * self.size + cell[1]
        if number == robot["position"]:
            return False
        core.assign_task(self.robots, i, number, int(robot["station"]), self.size)
        return True

    def _send_to_charge(self, i: int) -> None:
        """Robot ``i`` heads for its nearest station (by route) and comes back once there."""
        robot = self.robots[i]
        here = divmod(int(robot["position"]), self.size)
        k, _ = self.routes.nearest_station(here)
        x, y = self.routes.stations[k]
        station = x * self.size + y
        if station == robot["position"]:
            return
        self.board.send_to_charge(i)
        me = self.fleet[i]
        me["station"], me["heading"], me["ordered"] = k, True, True
        core.assign_task(self.robots, i, station, station, self.size)

    def _job_of(self, i: int) -> dict[str, Any]:
        """What robot ``i``'s info says of its job: ``job`` (``task``, ``charge`` or ``idle``),
        its ``task`` (a :class:`Task`, or None) and the ``leg`` of the task it is on (0 without
        one)."""
        job = int(self.board.job[i])
        if job < 0:
            return {"job": JOBS[job], "task": None, "leg": 0}
        return {"job": "task", "task": self.tasks[job], "leg": int(self.board.leg[i])}

    def add_infos(self, infos: list[dict[str, Any]], ids: list[int]) -> None:
        """Each robot's job (:meth:`_job_of`) into its info, robots ``ids``."""
        jobs = self._jobs
        for info, i in zip(infos, ids, strict=True):
            info |= jobs[i]


def _whole_order(order: object) -> bool:
    """Whether ``order`` is an :class:`Order` of a robot's number and a task's (or None)."""
    if not isinstance(order, Order) or type(order.robot) is not int:
        return False
    return order.task is None or type(order.task) is int
