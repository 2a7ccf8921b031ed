"""The shared task stream at work: the dispatchers' choices worked out by hand (in the env and
called directly), the task board's books kept at every tick of random episodes, PettingZoo's
API tests with a stream, determinism, ``fleet run``'s task metrics, a depleted robot's task
going back to the pool, and the env without a stream as before.

Route lengths on an obstacle-free grid are Manhattan distances; every battery number below
is written out (drain 1 or 2 per move, the reserve ``policy.reserve_safety *
policy.reserve_threshold`` = 1.2 x 10 = 12 by default).
"""

from __future__ import annotations

import copy
import itertools
import json
import math
from pathlib import Path
from typing import Any

import networkx as nx
import numpy as np
import pytest
import yaml
from conftest import assert_same
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pettingzoo.test import api_test, parallel_api_test, parallel_seed_test

import fleet.env
from fleet.cli.commands import main
from fleet.env import FleetEnv, parallel_env
from fleet.experiments.metrics import METRICS, fleet_episode, summarise
from fleet.experiments.run_command import run_scenario, write_outputs
from fleet.scenario.loader import load_scenario
from fleet.scheduling import (
    DISPATCHERS,
    Candidate,
    Order,
    Task,
    TaskBoard,
    dispatcher_names,
    register_dispatcher,
)
from fleet.scheduling.board import CHARGE, IDLE, TASK_METRICS
from fleet.scheduling.dispatchers import BatteryAware, NearestIdle
from fleet.scheduling.routes import Routes

DISPATCHER_NAMES = ("nearest_idle", "battery_aware")
JOB_NAMES = {IDLE: "idle", CHARGE: "charge"}


def stream_scenario(
    starts: list[tuple[int, int]],
    tasks: Any,
    dispatch: str = "nearest_idle",
    *,
    size: int = 10,
    obstacles: list[tuple[int, int]] | None = None,
    stations: list[tuple[int, int]] | None = None,
    drain: float = 1.0,
    horizon: int = 100,
    **extra: Any,
) -> dict[str, Any]:
    """A scenario mapping: robots waiting at ``starts``, one instant charger per station
    (default one at (0, 9)), ``tasks`` (a list or a Poisson mapping) dispatched by
    ``dispatch`` over a lifelong episode of ``horizon`` ticks."""
    return {
        "name": "stream",
        "grid": {"size": size, "obstacles": [list(c) for c in obstacles or []]},
        "robots": [{"start": list(s)} for s in starts],
        "stations": [{"position": list(s)} for s in stations or [(0, 9)]],
        "agent": {"battery": {"drain_per_step": drain}},
        "episode": {"mode": "lifelong", "horizon": horizon},
        "dispatch": dispatch,
        "tasks": tasks,
        **extra,
    }


def stand_by(env: FleetEnv) -> dict[str, int]:
    """a1 for every robot: an idle robot whose destination is its own cell stays there."""
    return dict.fromkeys(env.agents, 0)


def jobs(infos: dict[str, dict[str, Any]]) -> dict[str, tuple[str, int | None]]:
    return {
        name: (info["job"], None if info["task"] is None else info["task"].id)
        for name, info in infos.items()
    }


# A wall down column x = 5 from y = 0 to y = 8: the way across is through (5, 9).
WALL = [(5, y) for y in range(9)]


def manhattan_routes(size: int, stations: list[tuple[int, int]]) -> Routes:
    """Routes on an obstacle-free grid: every length is the Manhattan distance."""
    routes = Routes(size, (), stations)
    manhattan = [
        [abs(x - sx) + abs(y - sy) for x in range(size) for y in range(size)] for sx, sy in stations
    ]
    assert routes.to_stations.tolist() == manhattan
    return routes


# --- 1. hand-computed dispatches: nearest_idle ---------------------------------------------


def test_nearest_idle_goes_by_route_not_by_straight_line() -> None:
    # robot_0 at (4, 0) is 2 cells from the task at (6, 0) as the crow flies, but the wall
    # sends its route round by (5, 9): 9 up + 2 across + 9 down = 20 moves. robot_1 at (9, 9)
    # has 3 + 9 = 12 moves: it gets the task.
    scenario = stream_scenario([(4, 0), (9, 9)], [{"release": 0, "destination": [6, 0]}])
    scenario["grid"]["obstacles"] = [list(c) for c in WALL]
    env = FleetEnv(scenario)
    assert env.dispatching is not None
    routes = env.dispatching.routes
    assert routes.length((4, 0), (6, 0)) == 20
    assert routes.length((9, 9), (6, 0)) == 12
    _, infos = env.reset(seed=0)
    assert jobs(infos) == {"robot_0": ("idle", None), "robot_1": ("task", 0)}
    assert infos["robot_1"]["task"] == Task(0, 0, ((6, 0),))
    assert infos["robot_1"]["leg"] == 0
    assert env.robots["robot_1"].destination == (6, 0)
    assert env.robots["robot_0"].destination == (4, 0)  # waits where it is
    board = env.dispatching.board
    assert board.job.tolist() == [IDLE, 0]
    assert board.started.tolist() == [0] and board.waiting == []
    assert board.counts() == (1, 0, 1, 0)
    assert env.state()[-4:].tolist() == [1.0, 0.0, 1.0, 0.0]


def test_nearest_idle_hand_computed_orders_in_the_env() -> None:
    # Tasks at tick 0, oldest first: task 0 at (1, 0) and task 1 at (0, 1) are each 1 move
    # from robot_0 at (0, 0): the older, task 0, takes it. Task 1 then goes to the nearest
    # of the others: robot_1 at (9, 9) is 9 + 8 = 17 away, robot_2 at (2, 7) 2 + 6 = 8,
    # robot_3 at (6, 3) 6 + 2 = 8: a tie, the lower number (robot_2) wins.
    tasks = [
        {"release": 0, "destination": [1, 0]},
        {"release": 0, "destination": [0, 1]},
        {"release": 1, "destination": [8, 8]},
    ]
    starts = [(0, 0), (9, 9), (2, 7), (6, 3)]
    env = FleetEnv(stream_scenario(starts, tasks))
    _, infos = env.reset(seed=0)
    assert jobs(infos) == {
        "robot_0": ("task", 0),
        "robot_1": ("idle", None),
        "robot_2": ("task", 1),
        "robot_3": ("idle", None),
    }
    assert env.dispatching.board.counts() == (2, 0, 2, 0)
    # Tick 1: task 2 at (8, 8); robot_1 stood by at (9, 9), 2 away (robot_3 at (6, 3): 7).
    _, _, _, _, infos = env.step(stand_by(env))
    assert jobs(infos)["robot_1"] == ("task", 2)
    assert jobs(infos)["robot_3"] == ("idle", None)
    assert env.dispatching.board.started.tolist() == [0, 0, 1]


# --- 1. hand-computed dispatches: battery_aware --------------------------------------------

# robot_0 at (0, 0), robot_1 at (9, 9), the station at (0, 9); one task at (2, 2), released
# at tick 1 (after charge_robot has set robot_0's level). For robot_0: (0, 0) -> (2, 2) is 4
# moves, (2, 2) -> the station (0, 9) is 2 + 7 = 9: 13 moves, x 1 per move = 13 points.
# robot_1: 7 + 7 = 14 to the task, then 9: 23 points.
BATTERY_TASK = [{"release": 1, "destination": [2, 2]}]


def battery_env(level: float, tasks: Any = None, drain: float = 1.0, **extra: Any) -> FleetEnv:
    scenario = stream_scenario(
        [(0, 0), (9, 9)], tasks or BATTERY_TASK, "battery_aware", drain=drain, **extra
    )
    env = FleetEnv(scenario)
    env.reset(seed=0)
    env.charge_robot("robot_0", level)
    return env


@pytest.mark.parametrize(
    ("level", "expected"),
    [
        (24.0, "charge"),  # 24 - 13 = 11 < 12: to the station first
        (24.9, "charge"),  # 11.9 < 12
        (25.0, "task"),  # 25 - 13 = 12: the reserve exactly, not short of it
        (25.5, "task"),  # 12.5
    ],
)
def test_battery_aware_reserve_in_the_env(level: float, expected: str) -> None:
    env = battery_env(level)
    _, _, _, _, infos = env.step(stand_by(env))
    board = env.dispatching.board
    assert infos["robot_0"]["battery"] == level  # standing by drains nothing
    if expected == "charge":
        # robot_1 has 100 - 23 = 77 >= 12 left: the task is its.
        assert jobs(infos) == {"robot_0": ("charge", None), "robot_1": ("task", 0)}
        assert board.job.tolist() == [CHARGE, 0]
        assert env.robots["robot_0"].destination == (0, 9)
    else:
        assert jobs(infos) == {"robot_0": ("task", 0), "robot_1": ("idle", None)}
        assert board.job.tolist() == [0, IDLE]
        assert env.robots["robot_0"].destination == (2, 2)
    assert board.started.tolist() == [1]
    assert board.counts() == (1, 0, 1, 0)


@pytest.mark.parametrize(("level", "expected"), [(41.5, "charge"), (42.0, "task")])
def test_battery_aware_counts_every_leg(level: float, expected: str) -> None:
    # A pickup at (3, 0), a drop-off at (3, 5), drain 2 per move. robot_0: (0, 0) -> (3, 0)
    # 3 moves, the leg 5, then (3, 5) -> the station (0, 9) 3 + 4 = 7: 15 moves = 30 points.
    # 41.5 - 30 = 11.5 < 12; 42 - 30 = 12.
    tasks = [{"release": 1, "pickup": [3, 0], "dropoff": [3, 5]}]
    env = battery_env(level, tasks, drain=2.0)
    _, _, _, _, infos = env.step(stand_by(env))
    if expected == "charge":
        # robot_1: (9, 9) -> (3, 0) 6 + 9 = 15, + 5 + 7 = 27 moves, 54 points: 46 left.
        assert jobs(infos) == {"robot_0": ("charge", None), "robot_1": ("task", 0)}
    else:
        assert jobs(infos) == {"robot_0": ("task", 0), "robot_1": ("idle", None)}
        assert infos["robot_0"]["leg"] == 0
        assert env.robots["robot_0"].destination == (3, 0)


@pytest.mark.parametrize(("level", "expected"), [(42.5, "charge"), (43.0, "task")])
def test_battery_aware_reads_each_robots_reserve(level: float, expected: str) -> None:
    # robot_0's own reserve: 1.5 x 20 = 30; 13 moves (as above): 42.5 - 13 = 29.5 < 30,
    # 43 - 13 = 30. robot_1 keeps the scenario's 1.2 x 10 = 12.
    policy = {"reserve_threshold": 20.0, "reserve_safety": 1.5}
    scenario = stream_scenario([(0, 0), (9, 9)], BATTERY_TASK, "battery_aware")
    scenario["robots"][0]["agent"] = {"policy": policy}
    env = FleetEnv(scenario)
    assert env.dispatching.reserves == [30.0, pytest.approx(12.0)]
    env.reset(seed=0)
    env.charge_robot("robot_0", level)
    _, _, _, _, infos = env.step(stand_by(env))
    assert infos["robot_0"]["job"] == expected


def test_a_robot_sent_to_charge_comes_back_and_is_free_again() -> None:
    env = battery_env(24.0)
    env.step(stand_by(env))
    board = env.dispatching.board
    for _ in range(40):
        _, _, _, _, infos = env.step(stand_by(env))
        if infos["robot_0"]["job"] != "charge":
            break
    # The order is carried out at the station: full (an instant charger), robot_0 heads back
    # to where it was sent from, idle.
    assert infos["robot_0"]["job"] == "idle" and infos["robot_0"]["task"] is None
    assert env.robots["robot_0"].position == (0, 9)
    assert env.robots["robot_0"].level == 100.0
    assert env.robots["robot_0"].destination == (0, 0)
    assert board.job[0] == IDLE


def test_battery_aware_leaves_a_full_robot_short_of_reserve_free() -> None:
    # drain 10: robot_0 needs 13 x 10 = 130 points, robot_1 23 x 10 = 230; both are full, so
    # neither is sent to charge (it would gain nothing): the task waits.
    env = FleetEnv(stream_scenario([(0, 0), (9, 9)], BATTERY_TASK, "battery_aware", drain=10.0))
    env.reset(seed=0)
    _, _, _, _, infos = env.step(stand_by(env))
    assert jobs(infos) == {"robot_0": ("idle", None), "robot_1": ("idle", None)}
    assert env.dispatching.board.waiting == [0]
    assert env.dispatching.board.counts() == (1, 1, 0, 0)


# --- 1. the dispatchers called directly ------------------------------------------------------

ROUTES = manhattan_routes(10, [(0, 9)])


def candidate(robot: int, cell: tuple[int, int], level: float = 100.0) -> Candidate:
    return Candidate(robot, cell, level, drain=1.0, capacity=100.0, reserve=12.0)


def test_routes_hand_computed() -> None:
    assert ROUTES.length((0, 0), (2, 2)) == 4.0
    assert ROUTES.legs(((3, 0), (3, 5), (7, 5))) == 5.0 + 4.0
    assert ROUTES.legs(((3, 0),)) == 0.0
    assert ROUTES.nearest_station((2, 2)) == (0, 9.0)
    two = manhattan_routes(10, [(0, 9), (9, 0)])
    assert two.nearest_station((8, 2)) == (1, 3.0)  # (9, 0): 1 + 2; (0, 9): 8 + 7
    assert two.nearest_station((4, 4)) == (0, 9.0)  # 4 + 5 and 5 + 4: the first station
    routes = Routes(10, WALL, [(0, 9)])
    assert routes.length((4, 0), (6, 0)) == 20.0
    assert routes.length((5, 0), (6, 0)) == math.inf  # an obstacle: no route


def test_nearest_idle_direct() -> None:
    waiting = [Task(3, 0, ((8, 8),)), Task(4, 1, ((1, 1),)), Task(5, 2, ((5, 0),))]
    free = [candidate(0, (0, 0)), candidate(1, (5, 5)), candidate(2, (9, 9))]
    # task 3 (8, 8): robot_2 is 2 away (robot_1 6, robot_0 16); task 4 (1, 1): robot_0 2,
    # robot_1 8; task 5: only robot_1 is left.
    assert NearestIdle().dispatch(waiting, free, ROUTES) == [
        Order(2, 3),
        Order(0, 4),
        Order(1, 5),
    ]
    # A tie: (5, 0) is 5 from robot_0 at (0, 0) and 5 from robot_1 at (5, 5).
    assert NearestIdle().dispatch(waiting[2:], free[:2], ROUTES) == [Order(0, 5)]
    # More tasks than robots: the oldest are served; no robot, no order.
    assert NearestIdle().dispatch(waiting, free[:1], ROUTES) == [Order(0, 3)]
    assert NearestIdle().dispatch(waiting, [], ROUTES) == []
    # The battery is no business of nearest_idle's.
    assert NearestIdle().dispatch(waiting[:1], [candidate(0, (9, 8), 1.0)], ROUTES) == [Order(0, 3)]


def test_nearest_idle_skips_a_task_no_free_robot_can_reach() -> None:
    routes = Routes(10, [(5, y) for y in range(10)], [(0, 9)])  # a full wall: two halves
    waiting = [Task(0, 0, ((8, 0),)), Task(1, 0, ((1, 0),))]
    assert NearestIdle().dispatch(waiting, [candidate(0, (0, 0))], routes) == [Order(0, 1)]


def test_battery_aware_direct() -> None:
    task = Task(0, 0, ((2, 2),))  # 9 moves on to the station (0, 9)
    # robot_0 at (0, 0): 4 + 9 = 13 moves; robot_1 at (4, 4): 4 + 9 = 13 too (a tie, robot_0
    # first); robot_2 at (9, 9): 14 + 9 = 23.
    free = [candidate(0, (0, 0), 24.0), candidate(1, (4, 4), 24.0), candidate(2, (9, 9), 35.0)]
    # 24 - 13 = 11: robot_0 and robot_1 are sent to charge; 35 - 23 = 12: robot_2 takes it.
    assert BatteryAware().dispatch([task], free, ROUTES) == [
        Order(0, None),
        Order(1, None),
        Order(2, 0),
    ]
    free[2] = candidate(2, (9, 9), 34.0)  # 11: short too; nobody takes the task
    assert BatteryAware().dispatch([task], free, ROUTES) == [
        Order(0, None),
        Order(1, None),
        Order(2, None),
    ]
    # Full but short: stays free (no order), and the next robot is asked.
    full = Candidate(0, (0, 0), 100.0, drain=10.0, capacity=100.0, reserve=12.0)
    assert BatteryAware().dispatch([task], [full, candidate(2, (9, 9), 35.0)], ROUTES) == [
        Order(2, 0)
    ]
    # A full robot left free by a long task takes the next, shorter one. drain 8, robot_0 at
    # (0, 9): the far task (9, 0) is 9 + 9 = 18 moves there and 18 back to the station, 36 x 8
    # = 288 points, short (and full: no order); the near one (0, 5) is 4 + 4 = 8 moves, 64
    # points: 100 - 64 = 36 >= 12.
    full = Candidate(0, (0, 9), 100.0, drain=8.0, capacity=100.0, reserve=12.0)
    far, near = Task(0, 0, ((9, 0),)), Task(1, 1, ((0, 5),))
    assert BatteryAware().dispatch([far, near], [full], ROUTES) == [Order(0, 1)]


def test_battery_aware_sends_a_robot_to_charge_and_asks_it_no_more() -> None:
    # Task 0 (2, 2): robot_0 at (0, 0) has 22 - 13 = 9 < 12: sent to charge; robot_2 at
    # (9, 0), 7 + 2 = 9 away (robot_1 at (9, 9): 14), takes it. Task 1 (0, 7): robot_0 could
    # do it (7 moves, then 2 to the station: 22 - 9 = 13 >= 12) but has its order; robot_1:
    # 9 + 2 = 11 moves, + 2: 87 left, takes it.
    first, second = Task(0, 0, ((2, 2),)), Task(1, 0, ((0, 7),))
    free = [candidate(0, (0, 0), 22.0), candidate(1, (9, 9)), candidate(2, (9, 0))]
    assert BatteryAware().dispatch([first, second], free, ROUTES) == [
        Order(0, None),
        Order(2, 0),
        Order(1, 1),
    ]
    # Asked for task 1 alone, robot_0 takes it.
    assert BatteryAware().dispatch([second], free, ROUTES) == [Order(0, 1)]


# --- the registry ------------------------------------------------------------------------------


@pytest.fixture
def registered():
    """Register dispatchers for one test, then forget them."""
    names: list[str] = []

    def register(name: str, cls: type) -> type:
        register_dispatcher(name)(cls)
        names.append(name)
        return cls

    yield register
    for name in names:
        DISPATCHERS.pop(name, None)


def test_the_registry() -> None:
    assert DISPATCHERS["nearest_idle"] is NearestIdle
    assert DISPATCHERS["battery_aware"] is BatteryAware
    assert dispatcher_names() == ("own", "battery_aware", "nearest_idle")
    with pytest.raises(ValueError, match="'nearest_idle' is known already"):
        register_dispatcher("nearest_idle")(NearestIdle)
    with pytest.raises(ValueError, match="'own' is known already"):
        register_dispatcher("own")(NearestIdle)
    assert dispatcher_names() == ("own", "battery_aware", "nearest_idle")


class LastRobot:
    """Every waiting task to the free robot with the highest number, one at a time."""

    def dispatch(self, waiting, free, routes):
        return [Order(free[-1].robot, waiting[0].id)] if waiting and free else []


class Greedy:
    """A broken dispatcher: the first waiting task to every free robot."""

    def dispatch(self, waiting, free, routes):
        return [Order(c.robot, waiting[0].id) for c in free]


def test_a_registered_dispatcher_is_named_by_a_scenario(registered) -> None:
    registered("last_robot", LastRobot)
    assert dispatcher_names() == ("own", "battery_aware", "last_robot", "nearest_idle")
    tasks = [{"release": 0, "destination": [1, 0]}, {"release": 0, "destination": [1, 1]}]
    env = FleetEnv(stream_scenario([(0, 0), (9, 9), (5, 5)], tasks, "last_robot"))
    _, infos = env.reset(seed=0)
    assert jobs(infos)["robot_2"] == ("task", 0)  # one order per tick
    _, _, _, _, infos = env.step(stand_by(env))
    assert jobs(infos)["robot_1"] == ("task", 1)
    assert jobs(infos)["robot_0"] == ("idle", None)


def test_a_dispatcher_giving_a_task_twice_is_refused(registered) -> None:
    registered("greedy", Greedy)
    env = FleetEnv(
        stream_scenario([(0, 0), (9, 9)], [{"release": 0, "destination": [1, 0]}], "greedy")
    )
    with pytest.raises(ValueError, match="dispatcher Greedy assigned tasks not waiting, or twice"):
        env.reset(seed=0)


# --- 2. the board's books, every tick of random episodes ---------------------------------------


def check_books(env: FleetEnv, infos: dict[str, dict[str, Any]], done_before: np.ndarray) -> None:
    """Every released task exactly once waiting, in progress (one robot's) or done; the counts,
    the state and the infos say so; done stays done."""
    board = env.dispatching.board
    now = env.cycles
    tasks = board.tasks
    released = sum(t.release <= now for t in tasks)  # counted here, not by the board
    assert board.released == released
    assert all(t.release > now for t in tasks[released:])
    job = board.job.tolist()
    on_tasks = [t for t in job if t >= 0]
    assert len(set(on_tasks)) == len(on_tasks), f"a task on two robots: {job}"
    waiting = list(board.waiting)
    assert waiting == sorted(set(waiting)), waiting
    done = [t for t in range(len(tasks)) if board.done[t] >= 0]
    groups = [set(waiting), set(on_tasks), set(done)]
    assert sum(map(len, groups)) == len(set().union(*groups)), (waiting, on_tasks, done)
    assert set().union(*groups) == set(range(released)), "a task lost or not yet released"
    assert board.counts() == (released, len(waiting), len(on_tasks), len(done))
    assert len(done) + len(on_tasks) + len(waiting) == released
    assert env.state()[-4:].tolist() == [released, len(waiting), len(on_tasks), len(done)]
    for t in waiting:
        assert board.started[t] == -1 and board.done[t] == -1
    for t in on_tasks:
        assert tasks[t].release <= board.started[t] <= now and board.done[t] == -1
    for t in done:
        assert tasks[t].release <= board.started[t] <= board.done[t] <= now
    assert np.all(board.done[done_before >= 0] == done_before[done_before >= 0])
    for t in range(released, len(tasks)):
        assert board.started[t] == -1 and board.done[t] == -1
    for name, info in infos.items():
        i = env.possible_agents.index(name)
        assert info["job"] == JOB_NAMES.get(job[i], "task")
        assert info["task"] == (tasks[job[i]] if job[i] >= 0 else None)
        assert info["leg"] == (board.leg[i] if job[i] >= 0 else 0)
        if job[i] >= 0:
            assert 0 <= board.leg[i] < len(tasks[job[i]].legs)
            if name in env.agents:
                assert env.robots[name].destination == tasks[job[i]].legs[board.leg[i]]
        elif job[i] == CHARGE:
            assert env.robots[name].destination in env.station_cells
        elif name in env.agents:  # idle: back to its start, to wait there
            assert env.robots[name].destination == env.scenario.robots[i].start
    for i, name in enumerate(env.possible_agents):
        if name not in env.agents and name not in infos:
            assert job[i] == IDLE  # a robot out of the episode holds no task


@st.composite
def random_stream(draw) -> tuple[dict[str, Any], int, float]:
    size = draw(st.integers(8, 12))
    n = draw(st.integers(2, 4))
    seed = draw(st.integers(0, 2**16))
    rng = np.random.default_rng(seed)
    k = draw(st.integers(1, 2))
    n_cells = draw(st.integers(2, 4))
    picks = rng.choice(size * size, size=n + k + 2 * n_cells, replace=False).tolist()
    cells = [[c // size, c % size] for c in picks]
    starts, stations = cells[:n], cells[n : n + k]
    first, second = cells[n + k : n + k + n_cells], cells[n + k + n_cells :]
    rate = draw(st.sampled_from([0.05, 0.2, 0.5]))
    stream: dict[str, Any] = {"rate": rate, "seed": seed}
    if draw(st.booleans()):
        stream["destinations"] = first
    else:
        stream |= {"pickups": first, "dropoffs": second, "due": 25}
    charge = draw(st.sampled_from([{"model": "instant"}, {"model": "linear", "rate": 15.0}]))
    scenario = {
        "name": "random-stream",
        "grid": {"size": size, "random": {"count": size, "seed": seed}},
        "robots": [{"start": s} for s in starts],
        "stations": [{"position": s, "chargers": 1, "charge_model": charge} for s in stations],
        "agent": {"battery": {"drain_per_step": draw(st.sampled_from([2.0, 5.0, 9.0]))}},
        "episode": {"mode": "lifelong", "horizon": 80},
        "dispatch": draw(st.sampled_from(DISPATCHER_NAMES)),
        "tasks": stream,
    }
    return scenario, seed, draw(st.sampled_from([0.1, 0.4]))


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_stream())
def test_the_books_balance_every_tick(case: tuple[dict[str, Any], int, float]) -> None:
    scenario, seed, p_charge = case
    env = FleetEnv(scenario)
    assert env.dispatching.board.tasks == tuple(env.scenario.task_stream())
    rng = np.random.default_rng(seed)
    _, infos = env.reset(seed=seed)
    done = env.dispatching.board.done.copy()
    check_books(env, infos, done)
    graph = env.scenario.free_graph()  # for routes measured here, not by Routes
    while env.agents:
        actions = {a: int(rng.random() < p_charge) for a in env.agents}
        *_, infos = env.step(actions)
        check_books(env, infos, done)
        done = env.dispatching.board.done.copy()
        if scenario["dispatch"] == "battery_aware":
            check_reserves(env, infos, graph)
    if env.cycles == 80:  # the horizon: every robot's info has the summary
        summary = env.dispatching.board.summary(80)
        undefined = {k: None if math.isnan(v) else v for k, v in summary.items()}
        for info in infos.values():
            assert info["scheduling"] == undefined  # (None where nothing was done)
        released, waiting, _, completed = env.dispatching.board.counts()
        assert summary["tasks_released"] == released
        assert summary["tasks_completed"] == completed
        assert summary["tasks_waiting_at_end"] == waiting
        assert list(summary) == list(TASK_METRICS)


def check_reserves(env: FleetEnv, infos: dict[str, dict[str, Any]], graph: nx.Graph) -> None:
    """Every task battery_aware gave at this tick leaves its robot its reserve: the level,
    less the drain over the routes to the task, along its legs and on to the nearest station."""
    board = env.dispatching.board
    for name, info in infos.items():
        i = env.possible_agents.index(name)
        task = int(board.job[i])
        if task < 0 or board.started[task] != env.cycles or board.leg[i] != 0:
            continue  # (a leg done at once: the robot stood on it, its position moved on)
        legs = board.tasks[task].legs
        route = nx.shortest_path_length(graph, info["position"], legs[0])
        route += sum(nx.shortest_path_length(graph, a, b) for a, b in itertools.pairwise(legs))
        route += min(nx.shortest_path_length(graph, legs[-1], s) for s in env.station_cells)
        reserve = env.dispatching.reserves[i]
        assert info["battery"] - info["drain_per_step"] * route >= reserve - 1e-9, (name, task)


# --- 3. PettingZoo -------------------------------------------------------------------------------


def pettingzoo_scenario(dispatch: str) -> dict[str, Any]:
    return {
        "name": "pz",
        "grid": {"size": 8, "obstacles": [[3, 3], [3, 4]]},
        "robots": [{"start": [0, 0]}, {"start": [7, 7]}, {"start": [0, 7]}],
        "stations": [
            {"position": [4, 0], "chargers": 1, "charge_model": {"model": "linear", "rate": 20}}
        ],
        "agent": {"battery": {"drain_per_step": 4.0}},
        "episode": {"mode": "lifelong", "horizon": 60},
        "dispatch": dispatch,
        "tasks": {
            "rate": 0.3,
            "seed": 2,
            "pickups": [[2, 5], [6, 2]],
            "dropoffs": [[5, 5], [1, 3]],
            "due": 20,
        },
    }


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("dispatch", DISPATCHER_NAMES)
def test_parallel_api(dispatch: str) -> None:
    parallel_api_test(parallel_env(scenario=pettingzoo_scenario(dispatch)), num_cycles=60)


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("dispatch", DISPATCHER_NAMES)
def test_aec_api(dispatch: str) -> None:
    api_test(fleet.env.env(scenario=pettingzoo_scenario(dispatch)), num_cycles=60)


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("dispatch", DISPATCHER_NAMES)
def test_parallel_seed(dispatch: str) -> None:
    scenario = pettingzoo_scenario(dispatch)
    parallel_seed_test(lambda: parallel_env(scenario=scenario), num_cycles=60)


@pytest.mark.parametrize("dispatch", DISPATCHER_NAMES)
def test_state_space_holds_the_task_counts(dispatch: str) -> None:
    env = FleetEnv(pettingzoo_scenario(dispatch))
    n_tasks = len(env.dispatching.tasks)
    assert n_tasks == len(env.scenario.task_stream()) > 0
    assert env.state_space.shape == (3 * 5 + 2 + 4,)
    assert env.state_space.high[-4:].tolist() == [n_tasks] * 4
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    while env.agents:
        env.step({a: int(rng.random() < 0.3) for a in env.agents})
        assert env.state() in env.state_space


# --- 4. determinism ------------------------------------------------------------------------------


def rollout(env: FleetEnv, seed: int, action_seed: int, steps: int) -> list[Any]:
    rng = np.random.default_rng(action_seed)
    observations, infos = env.reset(seed=seed)
    records: list[Any] = [(observations, infos, env.state())]
    for _ in range(steps):
        if not env.agents:
            break
        actions = {a: int(rng.random() < 0.3) for a in env.agents}
        records.append((actions, *env.step(actions), env.state()))
    return records


def long_scenario(dispatch: str) -> dict[str, Any]:
    scenario = pettingzoo_scenario(dispatch)
    scenario["episode"]["horizon"] = 200
    scenario["agent"]["battery"]["drain_per_step"] = 0.5
    return scenario


@pytest.mark.parametrize("dispatch", DISPATCHER_NAMES)
def test_same_seed_same_actions_same_episode(dispatch: str) -> None:
    first, second = FleetEnv(long_scenario(dispatch)), FleetEnv(long_scenario(dispatch))
    a = rollout(first, 4, 9, 200)
    b = rollout(second, 4, 9, 200)
    assert len(a) == 201  # the reset and 200 steps: the whole episode
    assert_same(a, b)
    assert_same(rollout(first, 4, 9, 200), a)  # again, on the same env
    assert "scheduling" in a[-1][5]["robot_0"]
    assert first.dispatching.board.counts()[3] > 0  # tasks were done: the runs did something


def test_a_copy_mid_episode_goes_on_alike() -> None:
    env = FleetEnv(long_scenario("battery_aware"))
    rng = np.random.default_rng(1)
    env.reset(seed=1)
    for _ in range(50):
        env.step({a: int(rng.random() < 0.3) for a in env.agents})
    twin = copy.deepcopy(env)
    for _ in range(60):
        actions = {a: int(rng.random() < 0.3) for a in env.agents}
        assert_same(env.step(actions), twin.step(actions))
    assert_same(env.dispatching.board.counts(), twin.dispatching.board.counts())


RUN_SCENARIO = {
    "name": "runme",
    "grid": {"size": 8, "obstacles": [[3, 3]]},
    "robots": [{"start": [0, 0]}, {"start": [7, 7]}],
    "stations": [{"position": [4, 0]}],
    "agent": {"battery": {"drain_per_step": 1.0}},
    "episode": {"mode": "lifelong", "horizon": 80},
    "dispatch": "nearest_idle",
    "tasks": [
        {"release": 0, "destination": [2, 2]},
        {"release": 3, "pickup": [6, 6], "dropoff": [1, 6], "deadline": 30},
        {"release": 79, "destination": [5, 5]},
    ],
}
"""A stream worked out by hand (see :data:`RUN_METRICS`)."""

# task 0 (2, 2) at tick 0: robot_0 is 4 away (robot_1 10): done at tick 4, completion 4.
# task 1 at tick 3: robot_1 (7, 7) is free, 2 from (6, 6): there at 5, then 5 moves to
# (1, 6): done at 10 (by 30: no miss), completion 10 - 3 = 7. task 2 (5, 5) at tick 79:
# the robots are back at their starts, robot_1 (7, 7) 2 + 2 = 4 away, robot_0 (0, 0) 10:
# robot_1 takes it, not done by 80. Idle robot-ticks (on the way back counts as idle), over
# 80 ticks x 2 robots = 160 (the reset's snapshot is no tick): robot_0 ticks 4..80 (77),
# robot_1 ticks 1..2 and 10..78 (2 + 69): 148 / 160.
RUN_METRICS = {
    "tasks_released": 3.0,
    "tasks_completed": 2.0,
    "tasks_waiting_at_end": 0.0,
    "task_wait_mean": 0.0,
    "task_wait_p95": 0.0,
    "completion_time_mean": 5.5,
    "completion_time_p95": 7.0,
    "deadline_misses": 0.0,
    "idle_share": 148 / 160,
}


def test_fleet_run_writes_the_task_metrics(tmp_path: Path) -> None:
    scenario = load_scenario(copy.deepcopy(RUN_SCENARIO))
    report = run_scenario(scenario, "threshold", seed=0)
    files = write_outputs(report, tmp_path)
    assert files[-1] == tmp_path / "summary.json"
    metrics = json.loads((tmp_path / "summary.json").read_text(encoding="utf-8"))["metrics"]
    assert list(metrics) == [*METRICS, *TASK_METRICS]
    assert {key: metrics[key] for key in TASK_METRICS} == pytest.approx(RUN_METRICS)
    # The throughput counts the stream's tasks done: 2 x 100 / 80 ticks.
    assert metrics["throughput"] == pytest.approx(2.5)
    assert metrics["steps_per_task"] == pytest.approx(160 / 2)
    again = summarise(fleet_episode(scenario, "threshold", 0))
    assert {key: again[key] for key in TASK_METRICS} == pytest.approx(RUN_METRICS)


def test_fleet_run_command_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "runme.yaml"
    path.write_text(yaml.safe_dump(RUN_SCENARIO), encoding="utf-8")
    out = tmp_path / "out"
    assert main(["run", str(path), "--method", "threshold", "--out", str(out)]) == 0
    assert "tasks: 2 of 3 done, 2.50 per 100 ticks" in capsys.readouterr().out
    metrics = json.loads((out / "summary.json").read_text(encoding="utf-8"))["metrics"]
    assert metrics["tasks_completed"] == 2.0 and metrics["completion_time_p95"] == 7.0


# --- 5. a depleted robot's task goes back to the pool -------------------------------------------


def test_a_depleted_robots_task_goes_back_to_the_pool() -> None:
    # robot_0 at (0, 0) takes task 0 at (3, 3) (6 moves; robot_1 at (9, 9): 12), robot_1 task
    # 1 at (6, 6) (6 moves). robot_0 is left 2 points at 1 a move: it runs out at tick 2,
    # task 0 back in the pool. robot_1 is done with task 1 at tick 6 and takes task 0 there,
    # 3 + 3 = 6 moves: done at tick 12.
    tasks = [
        {"release": 0, "destination": [3, 3], "deadline": 10},
        {"release": 0, "destination": [6, 6], "deadline": 6},
    ]
    env = FleetEnv(stream_scenario([(0, 0), (9, 9)], tasks, horizon=30))
    _, infos = env.reset(seed=0)
    board = env.dispatching.board  # (each reset starts a new board)
    assert jobs(infos) == {"robot_0": ("task", 0), "robot_1": ("task", 1)}
    env.charge_robot("robot_0", 2.0)
    seen: dict[int, tuple] = {}
    while env.agents:
        _, _, terminations, _, infos = env.step(stand_by(env))
        seen[env.cycles] = (board.counts(), list(board.waiting), board.job.tolist(), jobs(infos))
        if env.cycles == 2:
            assert terminations["robot_0"] and infos["robot_0"]["status"] == "depleted"
    assert seen[1][0] == (2, 0, 2, 0)
    # released, waiting, in progress, done
    assert seen[2][:3] == ((2, 1, 1, 0), [0], [IDLE, 1])
    assert seen[2][3]["robot_0"] == ("idle", None)
    assert seen[5][:2] == ((2, 1, 1, 0), [0])
    assert seen[6][:3] == ((2, 0, 1, 1), [], [IDLE, 0])
    assert seen[6][3] == {"robot_1": ("task", 0)}
    assert seen[11][0] == (2, 0, 1, 1)
    assert seen[12][:3] == ((2, 0, 0, 2), [], [IDLE, IDLE])
    assert board.started.tolist() == [6, 0]  # task 0's assignment to robot_0 is forgotten
    assert board.done.tolist() == [12, 6]
    summary = infos["robot_1"]["scheduling"]
    assert env.cycles == 30
    # Waits 6 and 0; completions 12 and 6; task 0 missed its deadline (12 > 10), task 1 was
    # done at its deadline (6, not a miss). Idle: robot_1 from tick 12 to 30 (19 ticks) over
    # 2 + 29 = 31 live robot-ticks (both at tick 1, robot_1 alone after: robot_0 ran out at 2).
    assert summary == {
        "tasks_released": 2.0,
        "tasks_completed": 2.0,
        "tasks_waiting_at_end": 0.0,
        "task_wait_mean": 3.0,
        "task_wait_p95": 6.0,
        "completion_time_mean": 9.0,
        "completion_time_p95": 12.0,
        "deadline_misses": 1.0,
        "idle_share": 19 / 31,
    }
    assert env.state()[-4:].tolist() == [2, 0, 0, 2]


def test_a_task_nobody_is_left_for_waits_to_the_end() -> None:
    # task 0 (9, 0) to robot_0 at (0, 0) (9 moves; robot_1 at (1, 9): 17), task 1 (0, 5) to
    # robot_1 (1 + 4 = 5). robot_1 is left 1 point: it runs out at tick 1, and task 1 waits
    # in the pool, robot_0 being busy past the horizon (8 < 9 moves).
    tasks = [
        {"release": 0, "destination": [9, 0]},
        {"release": 0, "destination": [0, 5], "deadline": 5},
    ]
    env = FleetEnv(stream_scenario([(0, 0), (1, 9)], tasks, horizon=8))
    _, infos = env.reset(seed=0)
    assert jobs(infos) == {"robot_0": ("task", 0), "robot_1": ("task", 1)}
    env.charge_robot("robot_1", 1.0)
    while env.agents:
        _, _, _, _, infos = env.step(stand_by(env))
    board = env.dispatching.board
    assert env.cycles == 8
    assert board.counts() == (2, 1, 1, 0)
    assert board.waiting == [1]
    assert board.started.tolist() == [0, -1] and board.done.tolist() == [-1, -1]
    # Waits: 0, and 8 - 0 for task 1 (a lower bound: never assigned again); nothing done;
    # task 1 is past its deadline (5) undone: a miss. Never idle: robot_0 was on its task
    # all along (robot_0 alone at ticks 1..8). No completion time: None in the infos.
    summary = infos["robot_0"]["scheduling"]
    assert {k: v for k, v in summary.items() if v is not None} == {
        "tasks_released": 2.0,
        "tasks_completed": 0.0,
        "tasks_waiting_at_end": 1.0,
        "task_wait_mean": 4.0,
        "task_wait_p95": 8.0,
        "deadline_misses": 1.0,
        "idle_share": 0.0,
    }
    assert summary["completion_time_mean"] is summary["completion_time_p95"] is None


def test_the_board_alone() -> None:
    tasks = [Task(0, 0, ((1, 1),)), Task(1, 2, ((2, 2), (3, 3)), 5), Task(2, 2, ((4, 4),), 3)]
    board = TaskBoard(tasks, robots=2)
    board.release(1)
    assert board.waiting == [0] and board.counts() == (1, 1, 0, 0)
    board.assign(0, 0, 1)
    board.release(2)
    assert board.waiting == [1, 2] and board.counts() == (3, 2, 1, 0)
    board.assign(1, 2, 2)
    board.drop(0)  # robot_0 runs out: task 0 back, ahead of the younger task 1
    assert board.waiting == [0, 1] and board.started.tolist() == [-1, -1, 2]
    board.assign(0, 1, 3)
    assert board.target(0) == (2, 2)
    assert board.reached(0, 4) == (3, 3) and board.counts() == (3, 1, 2, 0)
    assert board.reached(0, 6) is None and board.job.tolist() == [IDLE, 2]
    assert board.reached(1, 7) is None
    # Waits: task 0 never assigned again, 8 - 0; task 1 3 - 2; task 2 0. Completions: task 1
    # 6 - 2 = 4, task 2 7 - 2 = 5; misses: task 1 (6 > 5) and task 2 (7 > 3).
    summary = board.summary(8)
    assert summary["tasks_released"] == 3 and summary["tasks_completed"] == 2
    assert summary["task_wait_mean"] == pytest.approx(9 / 3)
    assert summary["task_wait_p95"] == 8.0
    assert summary["completion_time_mean"] == 4.5
    assert summary["deadline_misses"] == 2.0
    assert math.isnan(summary["idle_share"])  # no tick counted
    board.send_to_charge(1)
    assert board.job[1] == CHARGE
    assert board.charged(1) and board.job[1] == IDLE  # the order carried out
    assert not board.charged(1)  # a robot at a station on its own account


# --- 6. without a stream, as before -----------------------------------------------------------


@pytest.mark.parametrize("mode", ["episodic", "lifelong"])
def test_no_stream_no_job_and_the_old_state(mode: str) -> None:
    scenario: dict[str, Any] = {
        "name": "plain",
        "grid": {"size": 8, "obstacles": []},
        "robots": [
            {"start": [0, 0], "destination": [7, 7]},
            {"start": [7, 0], "destination": [0, 7]},
        ],
        "stations": [{"position": [4, 0]}, {"position": [4, 7]}],
    }
    if mode == "lifelong":
        scenario["episode"] = {"mode": "lifelong", "horizon": 30}
    env = FleetEnv(scenario)
    assert env.dispatching is None
    assert env.scenario.dispatch == "own" and env.scenario.tasks is None
    assert env.state_space.shape == (2 * 5 + 2 * 2,)
    _, infos = env.reset(seed=0)
    assert env.state().shape == (14,)
    rng = np.random.default_rng(0)
    while env.agents:
        _, _, _, _, infos = env.step({a: int(rng.random() < 0.3) for a in env.agents})
        assert env.state().shape == (14,)
        for info in infos.values():
            assert not {"job", "task", "leg", "scheduling"} & set(info)
    metrics = summarise(fleet_episode(env.scenario, "threshold", 0))
    assert list(metrics) == list(METRICS)
