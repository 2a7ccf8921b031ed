"""Charging stations, in SimPy's test style: small inline processes and exact event logs."""

import re

import pytest
import simpy

from stations import CcCvCharge, ChargingStation, LinearCharge, Preemptive


@pytest.fixture
def env():
    return simpy.Environment()


@pytest.fixture
def log():
    return []


def visit(env, station, log, name, level, at=0):
    """Arrive at ``at`` with ``level``; log ``(name, env.now)`` when the visit is over."""
    yield env.timeout(at)
    session = station.arrive(name, level)
    yield session.process
    log.append((name, env.now))


def starts(station):
    """``(robot, t)`` of every time a robot got a charger."""
    return [(robot, t) for t, robot, what in station.stats.events if what == "charging"]


def test_fifo_one_charger(env, log):
    station = ChargingStation(env, (9, 5), charge_model=LinearCharge(10))
    env.process(visit(env, station, log, "a", 20))  # 8 ticks
    env.process(visit(env, station, log, "b", 50))  # 5 ticks
    env.process(visit(env, station, log, "c", 90, at=1))  # 1 tick
    env.run()
    assert starts(station) == [("a", 0), ("b", 8), ("c", 13)]
    assert log == [("a", 8), ("b", 13), ("c", 14)]
    assert [r.wait for r in station.stats.records()] == [0, 8, 12]


def test_fifo_two_chargers(env, log):
    station = ChargingStation(env, (9, 5), chargers=2, charge_model=LinearCharge(10))
    for name, level in [("a", 20), ("b", 50), ("c", 90), ("d", 60)]:
        env.process(visit(env, station, log, name, level))
    env.run()
    # a and b charge at once; c takes b's charger at 5, d takes it again at 6.
    assert starts(station) == [("a", 0), ("b", 0), ("c", 5), ("d", 6)]
    assert log == [("b", 5), ("c", 6), ("a", 8), ("d", 10)]


def test_lowest_battery_first(env, log):
    station = ChargingStation(
        env, (9, 5), charge_model=LinearCharge(10), discipline="lowest_battery_first"
    )
    env.process(visit(env, station, log, "a", 50))  # on the charger 0..5
    for name, level in [("b", 60), ("c", 30), ("d", 30)]:
        env.process(visit(env, station, log, name, level, at=1))

    def look():
        yield env.timeout(2)
        log.append({robot: s.queue_position for robot, s in station.sessions.items()})

    env.process(look())
    env.run()
    assert log.pop(0) == {"a": None, "b": 2, "c": 0, "d": 1}
    # c and d tie at 30 %: arrival order breaks it.
    assert starts(station) == [("a", 0), ("c", 5), ("d", 12), ("b", 19)]
    assert log == [("a", 5), ("c", 12), ("d", 19), ("b", 23)]


@pytest.mark.parametrize(
    ("discipline", "first"),
    [("fifo", "full"), ("lowest_battery_first", "empty"), ("preemptive", "empty")],
)
def test_arrivals_of_one_instant_take_a_free_charger_in_the_disciplines_order(
    env, discipline, first
):
    # SimPy grants the first request made to a free charger: arrive_all makes them in the
    # discipline's order, so under lowest_battery_first and preemptive (critical 20 %) the
    # empty robot charges, and nobody is granted a charger only to be displaced from it.
    station = ChargingStation(
        env, (0, 0), charge_model=LinearCharge(10), discipline=discipline, critical=20.0
    )
    full, empty = station.arrive_all([("full", 60.0, 100.0), ("empty", 10.0, 100.0)])
    assert (full.robot, empty.robot) == ("full", "empty")  # in the order given
    env.run(until=1)
    second = "full" if first == "empty" else "empty"
    assert [station.sessions[r].state for r in (first, second)] == ["charging", "queued"]
    assert starts(station) == [(first, 0)]
    assert [s.preemptions for s in (full, empty)] == [0, 0]


def test_arrivals_of_one_instant_tie_in_the_order_given(env):
    station = ChargingStation(env, (0, 0), charge_model=LinearCharge(10), discipline="preemptive")
    station.arrive_all([(name, 50.0, 100.0) for name in "bca"])  # none critical: all equal
    env.run(until=1)
    assert starts(station) == [("b", 0)]
    assert [station.sessions[r].queue_position for r in "ca"] == [0, 1]


def test_arrivals_of_one_instant_arrive_all_or_none(env):
    station = ChargingStation(env, (0, 0))
    with pytest.raises(ValueError, match=re.escape('"level" must be in [0, 100.0], got 120.')):
        station.arrive_all([("a", 50.0, 100.0), ("b", 120.0, 100.0)])
    with pytest.raises(ValueError, match="robot 'a' arrives twice"):
        station.arrive_all([("a", 50.0, 100.0), ("a", 40.0, 100.0)])
    assert not station.sessions and not station.stats.sessions


def test_critical_robot_preempts_and_the_preempted_one_resumes(env, log):
    station = ChargingStation(env, (9, 5), charge_model=LinearCharge(10), discipline="preemptive")
    env.process(visit(env, station, log, "a", 50))
    env.process(visit(env, station, log, "n", 60, at=1))
    env.process(visit(env, station, log, "c", 5, at=2))  # critical: under 10 %
    env.run()
    events = [(t, robot, what) for t, robot, what in station.stats.events if what != "arrived"]
    assert events == [
        (0, "a", "charging"),
        (2, "a", "preempted"),  # at 70 %
        (2, "c", "charging"),
        (12, "c", "done"),  # 5 -> 100 at 10 %/tick: 10 ticks
        (12, "a", "charging"),  # ahead of n, who waited longer but was never preempted
        (15, "a", "done"),  # 70 -> 100: 3 ticks, the partial charge kept
        (15, "n", "charging"),
        (19, "n", "done"),
    ]
    a = station.stats.records()[0]
    assert (a.wait, a.charge_time, a.energy, a.preemptions) == (10, 5, 50.0, 1)
    assert log == [("c", 12), ("a", 15), ("n", 19)]


def test_a_critical_robot_never_preempts_a_critical_one(env, log):
    station = ChargingStation(env, (9, 5), charge_model=LinearCharge(10), discipline="preemptive")
    env.process(visit(env, station, log, "a", 5))  # 95 % to go: 10 ticks
    env.process(visit(env, station, log, "b", 3, at=1))
    env.run()
    assert starts(station) == [("a", 0), ("b", 10)]
    assert station.stats.records()[0].preemptions == 0


def test_preemption_displaces_the_last_non_critical_requester(env, log):
    station = ChargingStation(
        env, (9, 5), chargers=2, charge_model=LinearCharge(10), discipline="preemptive"
    )
    env.process(visit(env, station, log, "a", 50))
    env.process(visit(env, station, log, "b", 50, at=1))
    env.process(visit(env, station, log, "c", 0, at=2))
    env.run()
    assert [(t, robot) for t, robot, what in station.stats.events if what == "preempted"] == [
        (2, "b")
    ]
    assert log == [("a", 5), ("b", 9), ("c", 12)]  # b: 60 % at 2, back on at 5, 4 more ticks


@pytest.mark.parametrize(
    ("discipline", "resource"),
    [
        ("fifo", simpy.Resource),
        ("lowest_battery_first", simpy.PriorityResource),
        ("preemptive", simpy.PreemptiveResource),
        (Preemptive(critical=20.0), simpy.PreemptiveResource),
    ],
)
def test_disciplines_by_name_or_instance(env, discipline, resource):
    station = ChargingStation(env, (0, 0), chargers=2, discipline=discipline)
    assert type(station.chargers) is resource
    assert (station.capacity, station.free_chargers) == (2, 2)


def test_a_discipline_instance_sets_its_own_critical_level(env, log):
    station = ChargingStation(
        env, (9, 5), charge_model=LinearCharge(10), discipline=Preemptive(critical=20.0)
    )
    env.process(visit(env, station, log, "a", 50))
    env.process(visit(env, station, log, "c", 15, at=1))  # critical at 20 %, not at 10 %
    env.run()
    assert starts(station) == [("a", 0), ("c", 1), ("a", 10)]


def test_leaving_while_queued_cancels_the_request(env, log):
    station = ChargingStation(env, (9, 5), charge_model=LinearCharge(10))
    env.process(visit(env, station, log, "a", 20))

    def impatient():
        yield env.timeout(1)
        session = station.arrive("b", 50)
        yield env.timeout(2)
        assert (session.state, session.queue_position, station.queue_length) == ("queued", 0, 1)
        station.leave("b")
        log.append(("b left", env.now))
        assert (session.state, session.wait, session.energy) == ("left", 2, 0.0)

    env.process(impatient())
    env.process(visit(env, station, log, "c", 90, at=4))
    env.run()
    assert log == [("b left", 3), ("a", 8), ("c", 9)]
    assert starts(station) == [("a", 0), ("c", 8)]
    assert len(station.chargers.queue) == 0


def test_leaving_while_charging_releases_the_charger(env, log):
    station = ChargingStation(env, (9, 5), charge_model=LinearCharge(10))
    env.process(visit(env, station, log, "b", 50, at=1))

    def hasty():
        session = station.arrive("a", 20)
        yield env.timeout(3)
        station.leave("a")
        log.append(("a left", env.now))
        assert (session.state, session.level, session.charge_time) == ("left", 50.0, 3)

    env.process(hasty())
    env.run()
    assert starts(station) == [("a", 0), ("b", 3)]
    assert log == [("a left", 3), ("b", 8)]
    assert station.summary().busy_time == 8


@pytest.mark.parametrize(
    ("model", "level", "ticks"),
    [(LinearCharge(10), 20, 8), (CcCvCharge(10, 2, knee=80), 20, 16), (CcCvCharge(10, 2), 75, 11)],
)
def test_charge_time_on_the_station(env, log, model, level, ticks):
    station = ChargingStation(env, (9, 5), charge_model=model)
    env.process(visit(env, station, log, "a", level, at=2))
    env.run()
    assert log == [("a", 2 + ticks)]
    assert station.stats.records()[0].charge_time == ticks
    assert station.ticks_to_full(level) == ticks


def test_instant_charge_is_full_in_the_tick_of_arrival(env, log):
    station = ChargingStation(env, (9, 5))  # the paper's instant recharge
    env.process(visit(env, station, log, "a", 20, at=3))
    env.process(visit(env, station, log, "b", 40, at=3))  # the one charger serves both at 3
    env.run()
    assert log == [("a", 3), ("b", 3)]
    a, b = station.stats.records()
    assert (a.started, a.finished, a.charge_time, a.wait, a.energy) == (3, 3, 0, 0, 80.0)
    assert (b.started, b.finished, b.wait) == (3, 3, 0)
    assert station.stats.events == [
        (3, "a", "arrived"),
        (3, "b", "arrived"),
        (3, "a", "charging"),
        (3, "a", "done"),
        (3, "b", "charging"),
        (3, "b", "done"),
    ]


def test_done_releases_the_charger_and_the_robot_stays_until_it_leaves(env):
    station = ChargingStation(env, (9, 5), charge_model=LinearCharge(50))
    session = station.arrive("a", 20)
    env.run(until=5)
    assert (session.state, session.level, session.finished) == ("done", 100.0, 2)
    assert (station.chargers_in_use, station.free_chargers, station.chargers.count) == (0, 1, 0)
    assert "a" in station
    with pytest.raises(ValueError, match="robot 'a' is already at the station"):
        station.arrive("a", 50)
    assert station.leave("a") is session
    assert session.state == "done"
    again = station.arrive("a", 90)  # a new visit: one tick, 5 -> 6
    env.run(until=7)
    assert again.state == "done"
    assert len(station.stats.records()) == 2


def test_arriving_full_takes_no_charger(env):
    station = ChargingStation(env, (9, 5), charge_model=LinearCharge(10))
    station.arrive("a", 20)
    full = station.arrive("b", 100.0)
    assert (full.state, full.finished, full.started) == ("done", 0, None)
    env.run(until=1)
    assert station.queue_length == 0


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"chargers": 0}, '"chargers" must be an int >= 1, got 0.'),
        ({"chargers": 1.5}, '"chargers" must be an int >= 1, got 1.5.'),
        ({"discipline": "lifo"}, "unknown \"discipline\": 'lifo'"),
        ({"critical": -1}, '"critical" must be in [0, 100], got -1.'),
        ({"critical": 100.5}, '"critical" must be in [0, 100], got 100.5.'),
    ],
)
def test_bad_station_parameters_are_named(env, kwargs, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        ChargingStation(env, (0, 0), **kwargs)


@pytest.mark.parametrize(
    ("level", "capacity", "message"),
    [
        (-5, 100.0, '"level" must be in [0, 100.0], got -5.'),
        (120, 100.0, '"level" must be in [0, 100.0], got 120.'),
        (0, 0, '"capacity" must be > 0, got 0.'),
    ],
)
def test_bad_arrivals_are_named(env, level, capacity, message):
    station = ChargingStation(env, (0, 0))
    with pytest.raises(ValueError, match=re.escape(message)):
        station.arrive("a", level, capacity=capacity)
    assert "a" not in station


def test_leaving_when_not_there_is_a_key_error(env):
    station = ChargingStation(env, (0, 0))
    with pytest.raises(KeyError, match="robot 'ghost' is not at the station"):
        station.leave("ghost")
    station.arrive("a", 50)
    station.leave("a")
    with pytest.raises(KeyError, match="robot 'a' is not at the station"):
        station.leave("a")


@pytest.mark.parametrize("discipline", ["fifo", "lowest_battery_first", "preemptive"])
def test_occupancy_reads_the_three_counts_at_every_tick(env, discipline):
    # occupancy() is what the fleet env reads of every station each step: it must be the
    # queue, the chargers in use and the chargers, as the three properties give them.
    station = ChargingStation(
        env, (0, 0), chargers=2, charge_model=LinearCharge(10), discipline=discipline
    )
    for k, (name, level) in enumerate([("a", 20), ("b", 50), ("c", 5), ("d", 90), ("e", 1)]):
        env.process(visit(env, station, [], name, level, at=k))
    seen = set()
    for t in range(1, 25):
        env.run(until=t)
        if t == 3:
            station.leave("b")
        counts = (station.queue_length, station.chargers_in_use, station.capacity)
        assert station.occupancy() == counts
        seen.add(counts)
    assert (0, 0, 2) in seen and any(queued > 0 for queued, _, _ in seen)
