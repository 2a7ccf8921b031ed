"""The suite's driver with the actions drawn ahead, and the rows it adds beside the target's."""

from __future__ import annotations

import numpy as np

from benchmarks.fleet_step import DrawnAhead, run
from benchmarks.floor_env import FloorEnv
from benchmarks.suite_rows import ahead_rows
from benchmarks.throughput import Rate


class Small(DrawnAhead):
    SIZE = 10


def test_drawn_ahead_actions_come_in_order_and_start_again_at_the_front() -> None:
    pool = Small(np.random.default_rng(3))
    drawn = np.random.default_rng(3).integers(0, 2, size=10).tolist()
    assert pool.actions == drawn
    assert pool.take(4) + pool.take(4) == drawn[:8]
    assert pool.take(4) == drawn[:4]  # two left: not enough, so from the front


def test_a_drawn_ahead_run_steps_as_many_robots() -> None:
    env = FloorEnv(16, 10, 100)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    done, steps, _, moves = run(env, rng, 1_000, DrawnAhead(rng))
    assert done >= 1_000 and steps * 16 == done and moves == done


def rate(env: str, seconds: float) -> Rate:
    return Rate("10x10", 16, 1_000, 63, 0, 600, seconds, env, 0.01)


def test_the_drawn_ahead_rows_give_the_ratio_and_judge_nothing() -> None:
    fleet, ratio = ahead_rows([rate("fleet", 0.024), rate("floor", 0.003)])
    assert fleet.value == 1_000 / 0.024 and fleet.floor == ratio.value
    assert abs(ratio.value - 8.0) < 1e-9
    assert all(r.target == "" and r.met is None for r in (fleet, ratio))
    assert ahead_rows([]) == [] and len(ahead_rows([rate("fleet", 0.024)])) == 1


def test_the_drawn_ahead_rows_follow_the_case_they_repeat_even_without_a_floor() -> None:
    from benchmarks.suite import FULL, Results
    from benchmarks.suite_rows import rows_of

    results = Results(seed=0, budget=FULL)
    results.fleet = [rate("fleet", 0.025)]
    results.ahead = [rate("fleet", 0.022)]
    keys = [r.key for r in rows_of(results)]
    assert keys.index("fleet_10x10_n16_drawn_ahead") == keys.index("fleet_10x10_n16") + 1
    results.floor = [rate("floor", 0.004)]
    results.ahead = [rate("fleet", 0.022), rate("floor", 0.003)]
    keys = [r.key for r in rows_of(results)]
    assert keys[:4] == [
        "fleet_10x10_n16",
        "fleet_10x10_n16_vs_floor",
        "fleet_10x10_n16_drawn_ahead",
        "fleet_10x10_n16_drawn_ahead_vs_floor",
    ]


def test_the_pair_rows_give_the_median_pair_and_every_pair_in_order() -> None:
    from benchmarks.suite_rows import pair_rows

    pairs = [(rate("fleet", s), rate("floor", 0.004)) for s in (0.020, 0.018, 0.024)]
    (row,) = pair_rows(pairs)
    assert abs(row.value - 5.0) < 1e-9  # 4.5, 5.0, 6.0
    assert row.note.endswith("4.50, 5.00, 6.00") and row.met is None and row.target == ""
    assert pair_rows([]) == []


def test_the_pair_rows_follow_the_judged_ratio() -> None:
    from benchmarks.suite import FULL, Results
    from benchmarks.suite_rows import rows_of

    results = Results(seed=0, budget=FULL)
    results.fleet, results.floor = [rate("fleet", 0.025)], [rate("floor", 0.004)]
    results.pairs = [(rate("fleet", 0.024), rate("floor", 0.004))]
    keys = [r.key for r in rows_of(results)]
    assert (
        keys.index("fleet_10x10_n16_vs_floor_pairs") == keys.index("fleet_10x10_n16_vs_floor") + 1
    )


def test_pairs_step_both_envs_in_turn_and_warm_up_once(monkeypatch) -> None:
    from benchmarks import throughput
    from benchmarks.fleet_step import Case
    from benchmarks.throughput import Limits, measure_pairs

    driven = []

    def recorded(env, rng, limits, ahead=False):
        driven.append((type(env).__name__, id(env), limits.warmup))
        return drive(env, rng, limits, ahead)

    drive = throughput.drive
    monkeypatch.setattr(throughput, "drive", recorded)
    pairs = measure_pairs(
        Case(10, 4, obstacles=20), Limits(40, 100, 60.0), Limits(40, 200, 60.0), 0, 3
    )
    assert [(a.env, b.env) for a, b in pairs] == [("fleet", "floor")] * 3
    assert all(a.robot_steps >= 100 and b.robot_steps >= 200 for a, b in pairs)
    assert [(kind, warmup) for kind, _, warmup in driven] == [
        ("FleetEnv", 40),
        ("FloorEnv", 40),
        *[("FleetEnv", 0), ("FloorEnv", 0)] * 2,
    ]
    assert len({env for _, env, _ in driven}) == 2  # one env each, carried on


def test_a_benchmarked_station_visit_charges_to_full_and_leaves_done() -> None:
    from benchmarks.station_visit import TICKS, visited

    seconds, station = visited(8)
    assert seconds > 0 and not station.sessions  # every robot left
    records = station.stats.records()
    assert len(records) == 8
    assert all(r.state == "done" and r.energy == 50.0 and r.wait == 0 for r in records)
    assert all(r.finished - r.arrived == TICKS - 1 for r in records)  # 50 % at 10 % a tick


def test_the_visit_rows_give_ours_and_the_bare_cycle() -> None:
    from benchmarks.station_visit import VisitCost
    from benchmarks.suite_rows import visit_rows

    ours, bare = visit_rows(VisitCost(70.0, 22.0, 20_000))
    assert (ours.value, bare.value) == (70.0, 22.0) and "20,000 visits" in ours.note
    assert visit_rows(None) == []
