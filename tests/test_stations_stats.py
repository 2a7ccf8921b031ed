"""Station statistics by hand, the occupancy integral, and invariants under random schedules."""

import math

import pytest
import simpy
from hypothesis import given, settings
from hypothesis import strategies as st

from stations import (
    DISCIPLINES,
    CcCvCharge,
    ChargingStation,
    InstantCharge,
    LinearCharge,
    OccupancySeries,
    nearest_rank,
)


@pytest.fixture
def env():
    return simpy.Environment()


def test_summary_of_a_small_schedule_by_hand(env):
    # One charger at 10 %/tick: a (20 %) charges 0..8, b (50 %) waits 8 and charges 8..13,
    # c (90 %) arrives at 2, waits 11 and charges 13..14. Observed until 20.
    station = ChargingStation(env, (9, 5), charge_model=LinearCharge(10))

    def late():
        yield env.timeout(2)
        station.arrive("c", 90)

    station.arrive("a", 20)
    station.arrive("b", 50)
    env.process(late())
    env.run(until=20)
    summary = station.summary()
    assert [r.wait for r in station.stats.records()] == [0, 8, 11]
    assert summary.sessions == 3
    assert summary.mean_wait == pytest.approx(19 / 3)
    assert summary.p95_wait == 11
    assert summary.max_wait == 11
    assert summary.busy_time == 14
    assert summary.utilisation == 14 / 20
    assert summary.mean_queue_length == 19 / 20
    assert summary.energy == 80 + 50 + 10
    assert station.stats.series.samples == [(0, 1, 1), (2, 2, 1), (8, 1, 1), (13, 0, 1), (14, 0, 0)]


def test_utilisation_with_two_chargers(env):
    station = ChargingStation(env, (9, 5), chargers=2, charge_model=LinearCharge(10))
    station.arrive("a", 60)  # 4 ticks
    station.arrive("b", 80)  # 2 ticks
    env.run(until=4)
    assert station.summary().utilisation == station.summary(until=4).utilisation == 6 / 8
    env.run(until=10)
    assert station.summary().utilisation == (4 + 2) / (2 * 10)


@pytest.mark.parametrize("until", [5, 40])
def test_a_summary_is_taken_now_not_for_another_window(env, until):
    # The visits' waits and charges read the clock: a window ending before or after now would
    # cut the occupancy there and read the visits now.
    station = ChargingStation(env, (0, 0), charge_model=LinearCharge(10))
    station.arrive("a", 0)
    station.arrive("b", 0)
    env.run(until=20)
    with pytest.raises(ValueError, match=f"taken now \\(t = 20\\), not at {until}"):
        station.summary(until=until)
    assert station.summary().mean_wait == 5.0  # b waited 10 ticks, a none


def test_summary_without_visits_or_time_is_nan(env):
    station = ChargingStation(env, (0, 0))
    summary = station.summary()
    assert summary.sessions == 0
    assert math.isnan(summary.mean_wait) and math.isnan(summary.p95_wait)
    assert math.isnan(summary.utilisation)


def test_unfinished_visits_count_their_wait_so_far(env):
    station = ChargingStation(env, (0, 0), charge_model=LinearCharge(1))
    station.arrive("a", 0)
    station.arrive("b", 0)
    env.run(until=30)
    assert [r.wait for r in station.stats.records()] == [0, 30]
    assert [r.finished for r in station.stats.records()] == [None, None]
    assert station.summary().mean_wait == 15


def test_series_keeps_the_last_value_at_an_instant_and_integrates_exactly():
    series = OccupancySeries(start=0)
    series.record(0, 1, 0)
    series.record(2, 0, 1)
    series.record(2, 1, 1)  # overrides the sample at 2
    series.record(5, 1, 1)  # no change: no sample
    series.record(6, 0, 0)
    series.record(6, 1, 1)  # back to the values before 6: the sample merges away
    series.record(9, 0, 0)
    assert series.samples == [(0, 1, 0), (2, 1, 1), (9, 0, 0)]
    assert series.integral(12) == (9, 7)
    assert series.integral(4) == (4, 2)
    with pytest.raises(ValueError, match='"t" must be >= the last sample time 9, got 3'):
        series.record(3, 0, 0)
    with pytest.raises(ValueError, match='"until" must be >= the start 0, got -1'):
        series.integral(-1)


def test_nearest_rank():
    assert nearest_rank([5, 1, 3, 2, 4], 0.95) == 5
    assert nearest_rank(range(1, 21), 0.95) == 19
    assert nearest_rank([7], 0.5) == 7
    assert math.isnan(nearest_rank([], 0.95))


MODELS = st.sampled_from(
    [InstantCharge(), LinearCharge(7.5), LinearCharge(40), CcCvCharge(20, 5), CcCvCharge(10, 2)]
)
# Per tick, a few actions: (robot, level) arrives with that level, (robot, None) leaves.
ACTIONS = st.lists(st.tuples(st.integers(0, 5), st.none() | st.floats(0, 100)), max_size=3)


@settings(max_examples=60, deadline=None)
@given(
    chargers=st.integers(1, 3),
    discipline=st.sampled_from(DISCIPLINES),
    model=MODELS,
    schedule=st.lists(ACTIONS, min_size=1, max_size=25),
)
def test_random_schedules_keep_the_invariants(chargers, discipline, model, schedule):
    env = simpy.Environment()
    station, tallied = (
        ChargingStation(
            env, (0, 0), chargers=chargers, charge_model=model, discipline=discipline, records=k
        )
        for k in (True, False)
    )
    seen = {}  # session -> (level, charge_time) at the previous observation
    for actions in schedule:
        for robot, level in actions:
            for one in (station, tallied):  # the same visits, kept or tallied
                if level is None and robot in one:
                    one.leave(robot)
                elif level is not None and robot not in one:
                    one.arrive(robot, level)
        env.run(until=env.now + 1)
        # Tallied, a station keeps its visits under way only, and summarises them the same.
        assert len(tallied.stats.sessions) == len(tallied.sessions) <= 6
        assert len(tallied.stats.series.samples) <= 2 and not tallied.stats.events
        ours, theirs = station.summary(), tallied.summary()
        assert math.isnan(theirs.p95_wait)
        for name in ("sessions", "busy_time", "elapsed", "mean_queue_length", "max_wait"):
            assert repr(getattr(ours, name)) == repr(getattr(theirs, name)), name
        assert theirs.energy == pytest.approx(ours.energy) and repr(ours.mean_wait) == repr(
            theirs.mean_wait
        )
        # Never more on a charger than there are chargers; sessions and SimPy agree.
        assert station.chargers_in_use <= station.capacity
        assert station.chargers_in_use == station.chargers.count
        assert station.queue_length == len(station.chargers.queue)
        for session in station.sessions.values():  # (a visit over is a frozen record)
            level, charge_time = seen.get(session, (session.initial_level, 0))
            # Energy only goes up, and only on a charger (for no time at all if instant).
            assert session.level >= level
            if session.level > level:
                assert session.started is not None
                assert session.charge_time > charge_time or model == InstantCharge()
            assert 0 <= session.level <= session.capacity
            seen[session] = (session.level, session.charge_time)
    # The occupancy integral is exact: busy time is the charge time, queue area the waits.
    records = station.stats.records()
    queue_area, busy_area = station.stats.series.integral(env.now)
    assert busy_area == sum(r.charge_time for r in records)
    assert queue_area == sum(r.wait for r in records)
    assert 0 <= station.summary().utilisation <= 1
