"""The shortcuts of ``FleetEnv.step`` and what it calls, each against the plain version it
replaced: the same draws, grants, rewards, labels, fields, charges and observations."""

from __future__ import annotations

import math

import numpy as np
import simpy
from hypothesis import given, settings
from hypothesis import strategies as st
from simpy.resources.resource import Preempted

from arp_agent.config import FuzzyConfig
from arp_agent.fields import FieldMaker
from arp_agent.fuzzy import BATTERY_SETS, DISTANCE_SETS, FuzzyRuleBase
from arp_agent.reward import PaperRewards, paper_reward
from benchmarks.fleet_step import Case, make_scenario
from fleet.conflicts import grant_moves
from fleet.env import FleetEnv
from stations import ChargingStation, make_charge_model
from stations.clock import TickClock


@settings(max_examples=200, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(2, 40))
def test_shuffling_names_draws_what_permutation_draws(seed, n):
    by_permutation, by_shuffle = np.random.default_rng(seed), np.random.default_rng(seed)
    names = [f"robot_{i}" for i in range(n)]
    expected = [names[i] for i in by_permutation.permutation(n).tolist()]
    by_shuffle.shuffle(names)
    assert names == expected
    assert by_shuffle.bit_generator.state == by_permutation.bit_generator.state


def reference_grants(order, positions, wanted, shared):
    """The conflict pass as first written: every crossing checked, every grant noted."""
    occupant = {cell: robot for robot, cell in positions.items() if cell not in shared}
    waiting = [robot for robot in order if robot in wanted]
    granted, crossings, progress = set(), set(), True
    while progress and waiting:
        progress, still = False, []
        for robot in waiting:
            cell, here = wanted[robot], positions[robot]
            swap = (cell, here) in crossings
            if not swap and (cell in shared or cell not in occupant):
                granted.add(robot)
                crossings.add((here, cell))
                progress = True
                if occupant.get(here) == robot:
                    del occupant[here]
                if cell not in shared:
                    occupant[cell] = robot
            else:
                still.append(robot)
        waiting = still
    return granted


cells = st.tuples(st.integers(0, 3), st.integers(0, 3))


@settings(max_examples=500, deadline=None)
@given(st.data())
def test_grants_are_the_plain_pass_s_even_with_robots_sharing_a_plain_cell(data):
    n = data.draw(st.integers(1, 8))
    names = [f"r{i}" for i in range(n)]
    # Not unique: the env never puts two robots on a plain cell, but the function must not
    # lean on that.
    positions = dict(zip(names, data.draw(st.lists(cells, min_size=n, max_size=n)), strict=True))
    shared = data.draw(st.sets(cells, max_size=3))
    wanted = {}
    for name in names:
        if data.draw(st.booleans()):
            x, y = positions[name]
            dx, dy = data.draw(st.sampled_from([(1, 0), (-1, 0), (0, 1), (0, -1)]))
            wanted[name] = (x + dx, y + dy)
    order = data.draw(st.permutations(names))
    assert grant_moves(order, positions, wanted, shared) == reference_grants(
        order, positions, wanted, shared
    )


def labels_by_memberships(rules: FuzzyRuleBase, bl: float, drd: float, drc: float):
    """Eq 12's strongest sets straight from the memberships, first of equals."""
    m = rules.memberships(bl, drd, drc)

    def first_max(values):
        return max(range(3), key=values.__getitem__)

    return (
        BATTERY_SETS[first_max(m.battery)],
        DISTANCE_SETS[first_max(m.drd)],
        DISTANCE_SETS[first_max(m.drc)],
    )


inputs = st.tuples(*(st.floats(0.0, 100.0) for _ in range(3)))
# Values on and around the default sets' breakpoints, where ties decide the label.
edges = st.sampled_from([0.0, 10.0, 20.0, 25.0, 30.0, 40.0, 50.0, 60.0, 70.0, 75.0, 100.0])
near_edges = st.tuples(edges, edges, edges)


@settings(max_examples=300, deadline=None)
@given(st.lists(st.one_of(inputs, near_edges), min_size=1, max_size=40))
def test_remembered_labels_and_rewards_are_eq_12_of_the_memberships(vectors):
    rules = FuzzyRuleBase(FuzzyConfig())
    rewards = PaperRewards(rules)
    rewards.LIMIT = 7  # start afresh often, so both paths run
    for _ in range(2):  # the second pass reads what the first remembered
        for bl, drd, drc in vectors:
            assert rules.strongest(bl, drd, drc) == labels_by_memberships(rules, bl, drd, drc)
            assert rewards[(bl, drd, drc)] == paper_reward(rules, bl, drd, drc)
    assert len(rewards) <= rewards.LIMIT


def test_a_field_is_the_same_whatever_was_made_before_it():
    """Fields start from a remembered attraction: making one must not change the next."""
    goal, others = (4, 5), [np.array([3, 14, 25]), np.array([44, 46, 54, 56]), np.array([], int)]
    fresh = [FieldMaker(10, 2.3, 61.5, 2.0).scores(goal, obstacles) for obstacles in others]
    shared = FieldMaker(10, 2.3, 61.5, 2.0)
    for _ in range(2):
        for obstacles, expected in zip(others, fresh, strict=True):
            assert shared.scores(goal, obstacles).tobytes() == expected.tobytes()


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


def test_observations_are_the_inputs_and_the_station_s_view():
    rng = np.random.default_rng(3)
    env = FleetEnv(make_scenario(Case(10, 12, obstacles=20, stations=2, chargers=1), rng))
    observations, infos = env.reset(seed=4)
    n = len(env.possible_agents)
    for _ in range(300):
        if not env.agents:
            observations, infos = env.reset()
        for agent, observation in observations.items():
            station = env.stations[infos[agent]["station"]]
            view = (min(station.queue_length / n, 1.0), station.free_chargers / station.capacity)
            expected = np.array((*infos[agent]["inputs"], *view), dtype=np.float32)
            assert observation.dtype == np.float32 and observation.shape == (5,)
            assert observation.tobytes() == expected.tobytes()
            assert math.isclose(float(observation[0]), infos[agent]["battery"], rel_tol=1e-6)
        actions = rng.integers(0, 2, size=len(env.agents)).tolist()
        observations, _, _, _, infos = env.step(dict(zip(env.agents, actions, strict=True)))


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


def station_run(station_class, chargers, model, discipline, schedule):
    """What a station shows after every tick of ``schedule`` (per robot: stay, arrive with a
    level, or leave), its event log and its summary."""
    clock = TickClock()
    name, params = model
    station = station_class(
        clock, (0, 0), chargers, make_charge_model(name, **params), discipline, critical=30.0
    )
    seen = []
    for tick in [*schedule, *([[None] * 4] * 40)]:  # then quiet ticks: every charge ends
        for robot, move in enumerate(tick):
            if move == "leave" and robot in station:
                station.leave(robot)
            elif isinstance(move, float) and robot not in station:
                station.arrive(robot, move)
        clock.tick()
        sessions = sorted(
            (r, s.state, s.level, s.wait, s.charge_time, s.queue_position)
            for r, s in station.sessions.items()
        )
        seen.append((clock.now, station.queue_length, station.chargers_in_use, sessions))
    return seen, list(station.stats.events), repr(station.summary())


slow_models = st.sampled_from(
    [
        ("instant", {}),
        ("linear", {"rate": 2.5}),
        ("linear", {"rate": 7.5}),
        ("cccv", {"fast_rate": 20.0, "slow_rate": 2.0, "knee": 70.0}),
    ]
)
visits = st.one_of(st.none(), st.none(), st.floats(0.0, 100.0), st.just("leave"))


@settings(max_examples=300, deadline=None)
@given(
    st.integers(1, 2),
    slow_models,
    st.sampled_from(["fifo", "lowest_battery_first", "preemptive"]),
    st.lists(st.lists(visits, min_size=4, max_size=4), max_size=50),
)
def test_one_timeout_a_charge_is_a_timeout_a_tick(chargers, model, discipline, schedule):
    assert station_run(ChargingStation, chargers, model, discipline, schedule) == station_run(
        TickByTick, chargers, model, discipline, schedule
    )
