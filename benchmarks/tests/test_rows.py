"""The suite's driver with the actions drawn ahead, and the rows it adds beside the target's."""

from __future__ import annotations

import numpy as np
import pytest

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


def test_the_shape_rows_give_the_floors_rate_and_what_the_target_leaves_the_rules() -> None:
    from benchmarks.suite_rows import shape_rows

    judged = Rate("10x10", 16, 1_000, 100, 1, 1_000, 0.006, "floor, fleet infos", 0.0)
    ahead = Rate("10x10", 16, 1_000, 100, 1, 1_000, 0.004, "floor, fleet infos", 0.0)
    bare = Rate("10x10", 16, 1_000, 100, 1, 1_000, 0.005, "floor", 0.0)
    rows = shape_rows([judged, ahead, bare])
    assert [r.key for r in rows] == [
        "floor_10x10_n16_shape",
        "floor_10x10_n16_shape_left_for_rules",
        "floor_10x10_n16_shape_drawn_ahead",
        "floor_10x10_n16_shape_drawn_ahead_left_for_rules",
        "floor_10x10_n16_shape_step_infos",
        "floor_10x10_n16_shape_step_infos_left_for_rules",
    ]
    assert "10x10 n=16's robots a step (10.0)" in rows[0].figure and "one-key" in rows[4].figure
    assert [r.value for r in rows] == pytest.approx(
        [1e6 / 6, 5.0 - 6.0, 2.5e5, 5.0 - 4.0, 2e5, 0.0]
    )
    assert len(shape_rows([judged])) == 2
    assert all(r.target == "" and r.met is None for r in rows)
    assert shape_rows([]) == []


def test_the_shape_rows_follow_the_drawn_ahead_rows() -> None:
    from benchmarks.suite import FULL, Results
    from benchmarks.suite_rows import rows_of

    results = Results(seed=0, budget=FULL)
    results.fleet, results.ahead = [rate("fleet", 0.025)], [rate("fleet", 0.022)]
    results.shaped = [Rate("10x10", 16, 1_000, 100, 1, 1_000, 0.006, "floor, fleet infos", 0.0)]
    keys = [r.key for r in rows_of(results)]
    assert keys.index("floor_10x10_n16_shape") == keys.index("fleet_10x10_n16_drawn_ahead") + 1


def test_the_recorded_robots_are_whole_episodes_of_the_fleets_run() -> None:
    from benchmarks.fleet_step import Case
    from benchmarks.throughput import Limits, live_robots

    case = Case(10, 6, obstacles=20)
    episodes = live_robots(case, Limits(warmup=50, measured=400, seconds=1.0), 0)
    assert sum(map(sum, episodes)) >= 400
    FloorEnv(6, episodes=episodes)  # each from all six robots, only falling: or it raises
    assert any(e[-1] < 6 for e in episodes)  # robots left at D (else the shape is the floor's)
    assert all(len(e) <= 100 for e in episodes)  # the default episode's 100 steps at most
    again = live_robots(case, Limits(warmup=50, measured=400, seconds=1.0), 0)
    assert again == episodes  # one seed, one recording


def test_the_recording_is_the_fleets_run_step_for_step() -> None:
    from benchmarks.fleet_step import Case, random_step
    from benchmarks.throughput import Limits, built_fleet, live_robots

    case, limits = Case(10, 6, obstacles=20), Limits(warmup=50, measured=400, seconds=1.0)
    episodes = live_robots(case, limits, 3)
    env, rng, _ = built_fleet(case, 3)  # the same fleet, stepped by hand: warm-up, then on
    run(env, rng, limits.warmup)
    while env.agents:
        random_step(env, rng)
    for episode in episodes:
        env.reset()
        counts = []
        while env.agents:
            counts.append(len(env.agents))
            random_step(env, rng)
        assert counts == episode


def test_a_quick_floor_section_measures_the_floor_at_the_target_cases_shape(
    tmp_path, capsys
) -> None:
    import json

    from benchmarks.suite import main

    out = tmp_path / "suite.json"
    assert main(["--quick", "--only", "floor", "--json", str(out)]) == 0
    payload = json.loads(out.read_text())
    shaped = payload["rates_floor_at_target_shape"]
    assert [r["env"] for r in shaped] == [
        "floor, replayed, fleet infos",
        "floor, replayed, fleet infos, drawn ahead",
        "floor, replayed",
    ]
    assert all(r["grid"] == "10x10" and r["n"] == 16 for r in shaped)
    assert all(r["robot_steps"] < 16 * r["env_steps"] for r in shaped)  # robots leave at D
    keys = {r["key"]: r["value"] for r in payload["rows"]}
    for ahead in ("", "_drawn_ahead", "_step_infos"):
        rate = keys[f"floor_10x10_n16_shape{ahead}"]
        assert keys[f"floor_10x10_n16_shape{ahead}_left_for_rules"] == pytest.approx(5 - 1e6 / rate)
    assert "the floor at the target case's shape" in capsys.readouterr().out


def test_the_ratio_to_the_floor_at_the_cases_shape_divides_by_the_bare_replay() -> None:
    from benchmarks.suite_rows import shape_ratio_rows

    fleet = Rate("10x10", 16, 1_000, 100, 1, 600, 0.016, "fleet", 0.0)
    shaped = [
        Rate("10x10", 16, 1_000, 100, 1, 1_000, 0.005, "floor, replayed, fleet infos", 0.0),
        Rate("10x10", 16, 1_000, 100, 1, 1_000, 0.003, "floor, replayed, ...", 0.0),
        Rate("10x10", 16, 1_000, 100, 1, 1_000, 0.004, "floor, replayed", 0.0),
    ]
    (row,) = shape_ratio_rows([fleet], shaped)
    assert row.key == "fleet_10x10_n16_vs_floor_shape" and row.value == pytest.approx(4.0)
    assert row.target == "" and row.met is None
    assert shape_ratio_rows([fleet], shaped[:2]) == [] and shape_ratio_rows([], shaped) == []
