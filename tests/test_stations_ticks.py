"""Driving a station from outside, one tick per step, as the fleet env will:
act at ``env.now``, then ``env.run(until=env.now + 1)``, then observe."""

import pytest
import simpy

from stations import ChargingStation, LinearCharge


@pytest.fixture
def env():
    return simpy.Environment()


def step(env):
    env.run(until=env.now + 1)


def test_linear_charge_tick_by_tick(env):
    station = ChargingStation(env, (9, 5), charge_model=LinearCharge(10))
    a = station.arrive("a", 20)
    b = station.arrive("b", 50)
    assert (a.state, station.queue_length, station.free_chargers) == ("queued", 2, 1)
    trace = []
    for _ in range(14):
        step(env)
        trace.append((env.now, a.state, a.level, b.state, b.level, b.queue_position))
    assert trace == [
        (1, "charging", 30.0, "queued", 50, 0),
        (2, "charging", 40.0, "queued", 50, 0),
        (3, "charging", 50.0, "queued", 50, 0),
        (4, "charging", 60.0, "queued", 50, 0),
        (5, "charging", 70.0, "queued", 50, 0),
        (6, "charging", 80.0, "queued", 50, 0),
        (7, "charging", 80.0 + 10.0, "queued", 50, 0),
        # Full at 8; the release at 8 is an event at the stop time, so it runs next step.
        (8, "charging", 100.0, "queued", 50, 0),
        (9, "done", 100.0, "charging", 60.0, None),
        (10, "done", 100.0, "charging", 70.0, None),
        (11, "done", 100.0, "charging", 80.0, None),
        (12, "done", 100.0, "charging", 90.0, None),
        (13, "done", 100.0, "charging", 100.0, None),
        (14, "done", 100.0, "done", 100.0, None),
    ]
    assert (a.finished, a.charge_time, b.started, b.finished, b.wait) == (8, 8, 8, 13, 8)


def test_instant_charge_with_one_robot_is_full_in_the_step_it_arrives(env):
    station = ChargingStation(env, (9, 5))
    for _ in range(4):  # the robot drives to the station
        step(env)
    session = station.arrive("r", 12.3)
    step(env)
    assert (session.state, session.level, session.started, session.finished) == ("done", 100, 4, 4)
    assert (station.free_chargers, station.queue_length) == (1, 0)
    step(env)  # standby at the station
    assert station.leave("r").state == "done"
    assert "r" not in station
    assert station.summary().busy_time == 0


def test_leaving_full_before_the_release_is_processed_counts_as_done(env):
    station = ChargingStation(env, (9, 5), charge_model=LinearCharge(10))
    a = station.arrive("a", 70)
    b = station.arrive("b", 50)
    for _ in range(3):
        step(env)
    assert (env.now, a.state, a.level) == (3, "charging", 100.0)
    station.leave("a")
    assert (a.state, a.finished, station.free_chargers) == ("done", 3, 1)
    step(env)
    assert (b.state, b.started, b.level) == ("charging", 3, 60.0)


def test_leaving_from_outside_updates_counts_at_once(env):
    station = ChargingStation(env, (9, 5), charge_model=LinearCharge(10))
    a = station.arrive("a", 20)
    b = station.arrive("b", 50)
    step(env)
    step(env)
    station.leave("b")  # queued
    assert (b.state, b.wait, station.queue_length) == ("left", 2, 0)
    step(env)
    assert len(station.chargers.queue) == 0
    station.leave("a")  # charging
    assert (a.state, a.level, a.charge_time, station.free_chargers) == ("left", 50.0, 3, 1)
    step(env)
    assert station.chargers.count == 0
    assert station.summary().busy_time == 3


def test_arriving_and_leaving_in_the_same_step(env):
    station = ChargingStation(env, (9, 5), charge_model=LinearCharge(10))
    session = station.arrive("a", 20)
    station.leave("a")
    step(env)
    assert (session.state, session.wait, session.started) == ("left", 0, None)
    assert session.request is None  # the process stopped before asking for a charger
    assert station.chargers.count == 0


def test_preemption_tick_by_tick_keeps_the_partial_charge(env):
    station = ChargingStation(env, (9, 5), charge_model=LinearCharge(10), discipline="preemptive")
    a = station.arrive("a", 50)
    step(env)
    step(env)
    c = station.arrive("c", 8)  # critical
    step(env)
    assert (a.state, a.level, a.preemptions, a.queue_position) == ("queued", 70.0, 1, 0)
    assert (c.state, c.level) == ("charging", 18.0)
    levels = []
    while a.state != "done":
        step(env)
        levels.append(a.level)
    # c needs 10 ticks (2..12); a resumes at 12 and needs 3 more: done at 15, seen at 16.
    assert env.now == 16
    assert levels == [70.0] * 9 + [80.0, 90.0, 100.0, 100.0]  # now = 4, 5, ..., 16
    assert (a.wait, a.charge_time, a.energy) == (10, 5, 50.0)
