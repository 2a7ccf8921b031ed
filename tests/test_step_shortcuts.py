"""Shortcuts the step (and what it calls) takes, each against the plain rule it stands for:
the order drawn, the env's grants in that order, eq 12's labels and rewards, the stations'
one timeout a charge and remembered charges, QL's levels.

(The conflict pass against its plain version is in test_conflicts.py; the observations
against the inputs and the stations' views, every step, in test_env_views.py; the APF field
against eq 1-3 in test_grid_paths.py.)
"""

from __future__ import annotations

import math
from unittest.mock import patch

import numpy as np
import simpy
from hypothesis import example, given, settings
from hypothesis import strategies as st
from simpy.resources.resource import Preempted

from arp_agent.config import FuzzyConfig
from arp_agent.core.decisions import ql_level
from arp_agent.core.fuzzy import BATTERY_SETS, DISTANCE_SETS, paper_reward, strongest, trapezoid
from arp_agent.core.world_arrays import rule_sets
from fleet.env import FleetEnv
from stations import ChargingStation, LinearCharge, make_charge_model
from stations import session as session_module
from stations.clock import TickClock
from stations.session import ChargingSession


@settings(max_examples=200, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(2, 40))
def test_shuffling_the_order_draws_what_permutation_draws(seed, n):
    """The env shuffles ``list(range(n))`` for the order conflicts are settled in: the same
    order, and the same state left, as ``permutation(n)`` (the order runs were made with)."""
    by_permutation, by_shuffle = np.random.default_rng(seed), np.random.default_rng(seed)
    order = list(range(n))
    expected = by_permutation.permutation(n).tolist()
    by_shuffle.shuffle(order)
    assert order == expected
    assert by_shuffle.bit_generator.state == by_permutation.bit_generator.state


def test_the_env_grants_a_contested_cell_in_permutation_order():
    """Two robots facing one free cell: the one first in ``permutation(2)`` of the env's
    generator gets it, and the generator moves on exactly as ``permutation`` moves it."""
    scenario = {
        "name": "contest",
        "grid": {"size": 3, "obstacles": [[0, 1], [2, 1], [0, 2], [1, 2], [2, 2]]},
        "robots": [
            {"start": [0, 0], "destination": [1, 1]},
            {"start": [2, 0], "destination": [1, 1]},
        ],
        "stations": [{"position": [1, 1]}],
    }
    winners = set()
    for seed in range(40):
        env = FleetEnv(scenario)
        env.reset(seed=seed)
        reference = np.random.default_rng(seed)
        first = env.possible_agents[reference.permutation(2)[0]]
        # Both step towards (1, 0), the only way on; (1, 1) is shared, (1, 0) is not.
        infos = env.step(dict.fromkeys(env.agents, 0))[4]
        moved = [a for a, info in infos.items() if info["step"] == "move"]
        assert moved == [first]
        assert env.rng.bit_generator.state == reference.bit_generator.state
        winners.add(first)
    assert winners == set(env.possible_agents)  # both orders were drawn


def labels_by_memberships(sets: np.ndarray, bl: float, drd: float, drc: float):
    """Eq 12's strongest sets straight from the memberships, first of equals."""

    def first_max(x: float, three: np.ndarray) -> int:
        memberships = [trapezoid(x, three[k]) for k in range(3)]
        return max(range(3), key=memberships.__getitem__)

    return (
        BATTERY_SETS[first_max(bl, sets[0])],
        DISTANCE_SETS[first_max(drd, sets[1])],
        DISTANCE_SETS[first_max(drc, sets[1])],
    )


def reward_by_labels(labels: tuple[str, str, str]) -> float:
    """Eq 12 from the labels, as the paper writes it."""
    battery, to_destination, to_station = labels
    if to_destination == "C":
        return 1.0
    if to_station == "C":
        return 0.1
    if to_station == "F" and battery == "VLB":
        return -1.0
    return 0.0


inputs = st.tuples(*(st.floats(0.0, 100.0) for _ in range(3)))
odd = st.sampled_from([-0.0, math.nan, math.inf, -1.0, 101.0, 1e-300])
OTHER_SETS = FuzzyConfig(  # triangles and shoulders, crossing elsewhere than the defaults
    battery={
        "VLB": (0.0, 0.0, 30.0, 30.0),
        "LB": (20.0, 30.0, 30.0, 80.0),
        "FB": (30.0, 80.0, 100.0, 100.0),
    },
    distance={
        "C": (0.0, 0.0, 5.0, 50.0),
        "N": (5.0, 50.0, 50.0, 95.0),
        "F": (50.0, 95.0, 100.0, 100.0),
    },
)
# Values on and around the default sets' breakpoints, where ties decide the label.
edges = st.sampled_from([0.0, 10.0, 20.0, 25.0, 30.0, 40.0, 50.0, 60.0, 70.0, 75.0, 100.0])
near_edges = st.tuples(edges, edges, edges)


@settings(max_examples=300, deadline=None)
@given(
    st.sampled_from([FuzzyConfig(), OTHER_SETS]),
    st.lists(st.one_of(inputs, near_edges, st.tuples(odd, odd, odd)), min_size=1, max_size=40),
)
def test_labels_and_rewards_are_eq_12_of_the_memberships(config, vectors):
    sets = rule_sets(config)
    for bl, drd, drc in vectors:
        labels = labels_by_memberships(sets, bl, drd, drc)
        found = (strongest(bl, sets[0]), strongest(drd, sets[1]), strongest(drc, sets[1]))
        assert (BATTERY_SETS[found[0]], DISTANCE_SETS[found[1]], DISTANCE_SETS[found[2]]) == labels
        assert paper_reward(bl, drd, drc, sets) == reward_by_labels(labels)


@settings(max_examples=150, deadline=None)
@given(
    st.sampled_from(
        [
            ("instant", {}),
            ("linear", {"rate": 7.5}),
            ("cccv", {"fast_rate": 20.0, "slow_rate": 5.0}),
        ]
    ),
    st.lists(st.lists(st.sampled_from([None, 5.0, 60.0, "leave"]), min_size=3, max_size=3)),
)
def test_reading_a_charge_often_changes_nothing(model, schedule):
    """A session remembers its charge for the tick it was read in: reading it again, before
    and after state changes, gives what a station read only once a tick shows."""
    seen = []
    for read_often in (False, True):
        clock = TickClock()
        name, params = model
        station = ChargingStation(
            clock, (0, 0), 1, make_charge_model(name, **params), "preemptive", critical=30.0
        )
        levels = []
        for tick in [*schedule, [None] * 3, [None] * 3]:
            for robot, move in enumerate(tick):
                if move == "leave" and robot in station:
                    station.leave(robot)
                elif isinstance(move, float) and robot not in station:
                    station.arrive(robot, move)
                if read_often:
                    _ = [s.level for s in station.sessions.values()]
            clock.tick()
            levels.append(sorted((r, s.state, s.level) for r, s in station.sessions.items()))
            if read_often:
                _ = [s.full for s in station.sessions.values()]
        seen.append((levels, station.summary()))
    assert seen[0][0] == seen[1][0]
    assert repr(seen[0][1]) == repr(seen[1][1])  # NaN-safe


class TickByTick(ChargingStation):
    """The station as first written: a charging robot's process wakes every tick to ask
    whether it is full."""

    def _queue_and_charge(self, session):
        with self._request(session) as req:
            session.request = req
            try:
                yield req
                self._enter(session, "charging")
                while not session.full:
                    yield self.env.timeout(1)
            except simpy.Interrupt as interrupt:
                if not isinstance(interrupt.cause, Preempted):
                    raise
                if not session.open or session.full:
                    return True
                session.preemptions += 1
                self._enter(session, "queued")
                return False
        return True


def level_read_afresh(session: ChargingSession) -> float:
    """``ChargingSession.level`` as first written: the charge model asked on every read."""
    if session.state != "charging":
        return session._level
    return session._model.charge(
        session._level, session._env.now - session._since, session.capacity
    )


class Sloppy:
    """A charge model whose ``ticks_to_full`` is one short below 50 %: the station must not
    trust it."""

    def __init__(self) -> None:
        self.model = LinearCharge(10.0)

    def charge(self, level: float, ticks: float, capacity: float = 100.0) -> float:
        return self.model.charge(level, ticks, capacity)

    def ticks_to_full(self, level: float, capacity: float = 100.0) -> int:
        n = self.model.ticks_to_full(level, capacity)
        return n - 1 if level < 50 and n > 1 else n


class Unhashable(Sloppy):
    """A right charge model that cannot be a dict key: the station asks it every time."""

    __hash__ = None  # type: ignore[assignment]

    def ticks_to_full(self, level: float, capacity: float = 100.0) -> int:
        return self.model.ticks_to_full(level, capacity)


MODELS = {"sloppy": Sloppy, "unhashable": Unhashable}


def station_run(reference, chargers, model, discipline, schedule, capacity=100.0):
    """What a station shows after every tick of ``schedule`` (per robot: stay, arrive with a
    level, or leave), its event log and its summary: with this change's station, or
    (``reference``) the first one, run by ``simpy.Environment.run`` a tick at a time."""
    name, params = model
    charge_model = MODELS[name]() if name in MODELS else make_charge_model(name, **params)
    clock = simpy.Environment() if reference else TickClock()
    station = (TickByTick if reference else ChargingStation)(
        clock, (0, 0), chargers, charge_model, discipline, critical=30.0
    )
    seen = []
    for tick in [*schedule, *([[None] * 4] * 40)]:  # then quiet ticks: most charges end
        for robot, move in enumerate(tick):
            if move == "leave" and robot in station:
                station.leave(robot)
            elif isinstance(move, float) and robot not in station:
                station.arrive(robot, move * capacity / 100.0, capacity)
        clock.run(until=clock.now + 1) if reference else clock.tick()
        sessions = sorted(
            (r, s.state, s.level, s.wait, s.charge_time, s.queue_position)
            for r, s in station.sessions.items()
        )
        seen.append((clock.now, station.queue_length, station.chargers_in_use, sessions))
    return seen, list(station.stats.events), repr(station.summary())


def reference_run(*args, **kwargs):
    with patch.object(ChargingSession, "level", property(level_read_afresh)):
        return station_run(True, *args, **kwargs)


slow_models = st.sampled_from(
    [
        ("instant", {}),
        ("linear", {"rate": 2.5}),
        ("linear", {"rate": 7.5}),
        ("linear", {"rate": 1e-3}),
        ("cccv", {"fast_rate": 20.0, "slow_rate": 2.0, "knee": 70.0}),
        ("sloppy", {}),
        ("unhashable", {}),
    ]
)
moves = st.one_of(st.none(), st.none(), st.floats(0.0, 100.0), st.just("leave"))
"""What a robot does at a tick: stay, arrive with a level, or leave."""


@settings(max_examples=300, deadline=None)
@given(
    st.integers(1, 3),
    slow_models,
    st.sampled_from(["fifo", "lowest_battery_first", "preemptive"]),
    st.lists(st.lists(moves, min_size=4, max_size=4), max_size=50),
    st.sampled_from([100.0, 40.0, 250.0]),
)
def test_one_timeout_a_charge_is_a_timeout_a_tick(chargers, model, discipline, schedule, capacity):
    assert station_run(False, chargers, model, discipline, schedule, capacity) == reference_run(
        chargers, model, discipline, schedule, capacity
    )


def test_a_charge_too_slow_to_count_in_ticks_goes_tick_by_tick():
    """At 5e-324 % a tick the ticks to full overflow an integer: the station then waits tick
    by tick, as it always did, instead of failing."""
    model = ("linear", {"rate": 5e-324})
    schedule = [[50.0, None, None, None], *([[None] * 4] * 5), ["leave", None, None, None]]
    assert station_run(False, 1, model, "fifo", schedule) == reference_run(
        1, model, "fifo", schedule
    )
    infinite = [[50.0, 20.0, None, None], *([[None] * 4] * 5)]
    assert station_run(False, 2, ("linear", {"rate": 10.0}), "fifo", infinite, math.inf) == (
        reference_run(2, ("linear", {"rate": 10.0}), "fifo", infinite, math.inf)
    )


def test_a_model_short_of_full_does_not_reorder_robots_full_in_one_tick():
    """Sloppy's ticks_to_full is one short for A (0 %), right for B (60 %, six ticks later):
    both are full at tick 10, and A, on its charger first, must be done first."""
    schedule = [[0.0, None, None, None], *([[None] * 4] * 5), [None, 60.0, None, None]]
    ours = station_run(False, 2, ("sloppy", {}), "fifo", schedule)
    assert ours == reference_run(2, ("sloppy", {}), "fifo", schedule)
    done = [(t, robot) for t, robot, what in ours[1] if what == "done"]
    assert done == [(10, 0), (10, 1)]


def visits(model, levels, ticks=8):
    """A station's sessions, one robot after another arriving with each of ``levels``: how
    long each took to be full."""
    clock = TickClock()
    station = ChargingStation(clock, (0, 0), 1, model)
    took = []
    for robot, level in enumerate(levels):
        station.arrive(robot, level)
        start = clock.now
        while station.sessions[robot].state != "done":
            clock.tick()
        took.append(clock.now - start)
        station.leave(robot)
    return took


def test_a_built_in_model_s_first_full_tick_is_worked_out_once_per_level():
    """Robots arriving with the same level: the model's ticks_to_full is asked once."""
    session_module._remembered_first_full_tick.cache_clear()
    asked = []
    ticks_to_full = LinearCharge.ticks_to_full

    def counted(self, level, capacity=100.0):
        asked.append(level)
        return ticks_to_full(self, level, capacity)

    with patch.object(LinearCharge, "ticks_to_full", counted):
        assert visits(LinearCharge(10.0), [42.0, 42.0, 42.0, 91.0]) == [7, 7, 7, 2]
    assert asked == [42.0, 91.0]


def test_any_other_model_is_asked_every_time():
    """A model of the user's own may change (here its rate): the station asks it afresh."""

    class Dial(Sloppy):
        def ticks_to_full(self, level: float, capacity: float = 100.0) -> int:
            return self.model.ticks_to_full(level, capacity)

    dial = Dial()
    clock_ticks = visits(dial, [40.0])
    dial.model = LinearCharge(50.0)
    assert clock_ticks + visits(dial, [40.0]) == [7, 3]  # 6 ticks at 10 %, 2 at 50 %, +1 each


@given(st.floats(-1e9, 1e9))
@example(-0.5)
@example(-0.50000001)
@example(-0.0)
@example(99.5)
@example(100.49999)
@example(100.5)
def test_a_ql_level_is_the_rounding_clipped_by_min_and_max(value):
    assert ql_level(value) == min(max(math.floor(value + 0.5), 0), 100)
