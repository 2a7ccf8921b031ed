"""The search's distance to the paper (scripts/search_readings.py): zero for runs that repeat
the paper's cells, and a hand-computed value for one cell off."""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
import search_readings as search

from arp_agent.records import EpisodeRecord, RunResult
from fleet.reports.paper_values import load_paper_tables

PAPER = load_paper_tables()


def paper_run(method: str, k: int, bl_shift: float = 0.0) -> RunResult:
    """A run whose epochs and 5th success are the paper's cells for map ``k``."""
    cell = {m: PAPER.value(t, k, method, m) for t, ms in search.TABLE_METRICS.items() for m in ms}
    won = EpisodeRecord(
        1, "success", int(cell["steps"]), cell["final_bl"] + bl_shift, int(cell["a1"]),
        int(cell["a2"]), 0.0, 0, 0,
    )  # fmt: skip
    lost = EpisodeRecord(1, "truncated", 100, 0.0, 100, 0, 0.0, 0, 0)
    epochs = int(cell["epochs"] or 1)
    episodes = [lost] * (epochs - 5) + [won] * 5 if cell["epochs"] else [won]
    return RunResult(method, 0, episodes, cell["epochs"] is not None, True, 0)


def by_map(shift_fql_bl_on_map_1: float = 0.0) -> list[dict[str, list[RunResult]]]:
    return [
        {m: [paper_run(m, k, shift_fql_bl_on_map_1 if (m, k) == ("fql", 1) else 0.0)]
         for m in search.METHODS}
        for k in range(1, 16)
    ]  # fmt: skip


def test_the_papers_own_cells_are_at_distance_zero() -> None:
    assert search.table_distances(by_map(), PAPER) == [0.0, 0.0, 0.0, 0.0]
    head = search.headline(by_map(), PAPER)
    assert head["distance"] == 0.0 and head["QL median epochs"] == 24
    assert (head["FIS min steps"], head["FIS max steps"]) == (14, 18)


def test_one_cell_ten_percent_off() -> None:
    # Table 3 FQL map 1 is 74.4: 7.44 off is 0.1 of one of the table's 45 cells.
    t2, t3, t4, t5 = search.table_distances(by_map(7.44), PAPER)
    assert (t2, t4, t5) == (0.0, 0.0, 0.0) and t3 == pytest.approx(0.1 / 45)
    # ...and of the headline's 13 numbers it moves FQL's mean BL by 7.44 / 15.
    fql_mean = sum(PAPER.value(3, k, "FQL", "final_bl") for k in range(1, 16)) / 15
    expected = (7.44 / 15) / fql_mean / 13
    assert search.headline(by_map(7.44), PAPER)["distance"] == pytest.approx(expected)


# Stage 3 on a fake scorer: each override adds its own number to the distance (lower is closer).
COST = {"a=1": -0.3, "b=1": -0.1, "b=2": -0.2, "c=1": 0.05, "d=1": -0.05}
SINGLES = [(o, (o,)) for o in COST]


def fake(calls: list[list[str]]) -> Callable[[list[search.Reading]], list[float]]:
    def evaluate(readings: list[search.Reading]) -> list[float]:
        calls.append([label for label, _ in readings])
        return [1.0 + sum(COST[o] for o in sets) for _, sets in readings]

    return evaluate


def test_greedy_adds_the_closest_change_each_round_and_stops_when_none_lowers() -> None:
    calls: list[list[str]] = []
    path = search.forward_select(("a=1", ("a=1",)), 0.7, SINGLES, fake(calls), rounds=9)
    kept = [(sets, round(score, 6)) for (_, sets), score in path]
    # b=2 (-0.2) beats b=1 (-0.1); then b=1 is out (knob b taken), d=1 lowers, c=1 does not.
    assert kept == [(("a=1",), 0.7), (("a=1", "b=2"), 0.5), (("a=1", "b=2", "d=1"), 0.45)]
    assert calls == [
        ["a=1 + b=1", "a=1 + b=2", "a=1 + c=1", "a=1 + d=1"],
        ["a=1 + b=2 + c=1", "a=1 + b=2 + d=1"],
        ["a=1 + b=2 + d=1 + c=1"],  # raises the distance: stop
    ]


def test_greedy_keeps_its_start_when_no_change_helps_and_honours_the_round_bound() -> None:
    calls: list[list[str]] = []
    assert search.forward_select(("", ()), 0.0, SINGLES, fake(calls), rounds=9) == [(("", ()), 0.0)]
    assert len(calls) == 1 and len(calls[0]) == len(COST)  # every single change, from the default
    path = search.forward_select(("", ()), 1.0, SINGLES, fake([]), rounds=1)
    assert [sets for (_, sets), _ in path] == [(), ("a=1",)]


def test_the_noise_marks_rows_within_one_sd_of_the_closest() -> None:
    rows = [
        {"stage": "design", "overall": 0.5},
        {"stage": "seeds", "overall": 0.6},  # default's sd over 0.5, 0.6, 0.7: 0.1
        {"stage": "maps", "overall": 0.7},
        {"stage": "single", "overall": 0.25},
        {"stage": "greedy", "overall": 0.2},
    ]
    assert search.mark_noise(rows) == pytest.approx((0.2, 0.1))
    assert [r["within_sd"] for r in rows] == ["no", "no", "no", "yes", "yes"]
    assert rows[3]["behind"] == pytest.approx(0.05)


def test_stage_two_combines_the_closest_single_changes_better_than_the_default() -> None:
    (a, sa), (b, _), (c, sc) = search.SINGLES[:3]
    rows = [{"stage": "design", "overall": 0.5}]
    rows += [
        {"stage": "single", "label": x, "overall": v} for x, v in ((a, 0.4), (b, 0.6), (c, 0.3))
    ]
    assert search.stage_two(rows, 4) == [(f"{c} + {a}", sc + sa)]  # b is behind the default
    assert len(search.stage_two([{**r, "overall": 0.1} for r in rows[1:]] + rows[:1], 3)) == 4


def test_the_one_sd_rule_takes_the_fewest_changes_within_the_noise_ties_by_overall() -> None:
    rows = [
        {"stage": "design", "set": "", "overall": 0.5},
        {"stage": "seeds", "set": "", "overall": 0.3},  # a rerun of the default: never chosen
        {"stage": "maps", "set": "", "overall": 0.7},  # sd over 0.5, 0.3, 0.7: 0.2
        {"stage": "single", "set": "a=1", "overall": 0.35},  # 0.25 behind: outside
        {"stage": "factor", "set": "a=1 b=1", "overall": 0.3},
        {"stage": "factor", "set": "a=1 c=1", "overall": 0.25},  # as few changes, closer
        {"stage": "greedy", "set": "a=1 c=1 d=1", "overall": 0.1},  # the closest
    ]
    assert search.mark_noise(rows) == pytest.approx((0.1, 0.2))
    assert search.choose(rows) is rows[5]
    assert [r["chosen"] for r in rows] == ["no"] * 5 + ["yes", "no"]
    rows[3]["overall"] = 0.3  # now within one sd, with one change
    search.mark_noise(rows)
    assert search.choose(rows) is rows[3]


def test_from_csv_ranks_and_chooses_again_without_runs(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    table = tmp_path / "in.csv"
    table.write_text(
        (Path(__file__).resolve().parents[1] / "docs" / "readings_search.csv").read_text()
    )
    assert search.main(["--from-csv", str(table), "--out", str(tmp_path / "out")]) == 0
    again = search.read_rows(tmp_path / "out" / "search.csv")
    assert again == search.read_rows(table)  # the docs' table is this ranking's output
    assert "Chosen by the one-standard-error rule" in capsys.readouterr().out
    assert search.main(["--from-csv", str(tmp_path / "none.csv")]) == 2
    assert capsys.readouterr().err.startswith(f"--from-csv: {tmp_path / 'none.csv'}: ")
