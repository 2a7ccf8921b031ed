"""``TickClock.tick`` is ``run(until=now + 1)``: stations driven by either, robots arriving and
leaving at the same ticks, go through the very same states, levels, waits, logs and clock."""

from __future__ import annotations

import simpy
from hypothesis import given, settings
from hypothesis import strategies as st

from stations import ChargingStation, make_charge_model
from stations.clock import TickClock

ROBOTS = 4

models = st.sampled_from(
    [
        ("instant", {}),
        ("linear", {"rate": 7.5}),
        ("linear", {"rate": 40.0}),
        ("cccv", {"fast_rate": 20.0, "slow_rate": 5.0, "knee": 80.0}),
    ]
)
disciplines = st.sampled_from(["fifo", "lowest_battery_first", "preemptive"])
# Per tick, per robot: stay as it is, arrive (with this level) or leave.
moves = st.one_of(st.none(), st.floats(0.0, 100.0), st.just("leave"))
schedules = st.lists(st.lists(moves, min_size=ROBOTS, max_size=ROBOTS), max_size=40)


def run_schedule(env: simpy.Environment, advance, chargers, model, discipline, schedule):
    """What the station shows after every tick of ``schedule``."""
    name, params = model
    station = ChargingStation(
        env, (0, 0), chargers, make_charge_model(name, **params), discipline, critical=30.0
    )
    seen = []
    for tick in [*schedule, [None] * ROBOTS, [None] * ROBOTS]:  # two quiet ticks at the end
        for robot, move in enumerate(tick):
            if move == "leave" and robot in station:
                station.leave(robot)
            elif isinstance(move, float) and robot not in station:
                station.arrive(robot, move)
        advance(env)
        sessions = station.sessions
        seen.append(
            (
                env.now,
                type(env.now),
                station.queue_length,
                station.chargers_in_use,
                sorted(
                    (r, s.state, s.level, s.wait, s.charge_time, s.queue_position)
                    for r, s in sessions.items()
                ),
            )
        )
    return seen, list(station.stats.events), station.summary()


@settings(max_examples=300, deadline=None)
@given(st.integers(1, 3), models, disciplines, schedules)
def test_tick_is_run_until_the_next_tick(chargers, model, discipline, schedule):
    by_run = run_schedule(
        simpy.Environment(),
        lambda env: env.run(until=env.now + 1),
        chargers,
        model,
        discipline,
        schedule,
    )
    by_tick = run_schedule(TickClock(), TickClock.tick, chargers, model, discipline, schedule)
    assert by_tick == by_run


def test_a_quiet_tick_only_moves_the_clock():
    clock = TickClock()
    clock.tick()
    clock.tick()
    assert clock.now == 2 and isinstance(clock.now, int)
    fired: list[float] = []
    clock.timeout(0.5).callbacks.append(lambda event: fired.append(clock.now))
    clock.timeout(1).callbacks.append(lambda event: fired.append(clock.now))  # at 3: waits
    clock.tick()
    assert fired == [2.5] and clock.now == 3
    clock.tick()
    assert fired == [2.5, 3] and clock.now == 4
