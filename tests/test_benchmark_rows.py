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
