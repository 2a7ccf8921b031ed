"""The search's distance to the paper (scripts/search_readings.py): zero for runs that repeat
the paper's cells, and a hand-computed value for one cell off."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
import search_readings as search

from arp_agent.records import EpisodeRecord, RunResult
from fleet.reports.paper_values import load_paper_tables

PAPER = load_paper_tables()


def paper_run(method: str, k: int, bl_shift: float = 0.0) -> RunResult:
    """A run whose epochs and 5th success are the paper's cells for map ``k``."""
    cell = {m: PAPER.value(t, k, method, m) for t, ms in search.TABLES.items() for m in ms}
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
