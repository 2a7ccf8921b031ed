"""The paper's published results (Tables 2-5), read from ``fleet/reports/data/paper_tables.csv``.

The CSV has one row per cell (``table,scenario,method,metric,value``), Table 2's FIS column
``NA`` (FIS does not learn, so it has no epochs).
"""

from __future__ import annotations

import csv
import functools
import io
from dataclasses import dataclass
from importlib import resources
from typing import Literal

PaperMethod = Literal["FIS", "QL", "FQL"]
Metric = Literal["epochs", "final_bl", "steps", "a1", "a2"]

PAPER_METHODS: tuple[PaperMethod, ...] = ("FIS", "QL", "FQL")
"""The paper's methods, in its column order."""

TABLE_METRICS: dict[int, tuple[Metric, ...]] = {
    2: ("epochs",),
    3: ("final_bl",),
    4: ("steps",),
    5: ("a1", "a2"),
}
"""Which metric each table reports: epochs to five successes, then final BL, steps and action
counts of the fifth successful episode."""

N_SCENARIOS = 15
"""The paper's scenarios, numbered 1 to 15."""

_CSV_NAME = "paper_tables.csv"


@dataclass(frozen=True)
class PaperTables:
    """Every published cell, looked up by table, scenario (1-based), method and metric."""

    cells: dict[tuple[int, int, str, str], float | None]
    """``(table, scenario, METHOD, metric) -> value``; ``None`` where the paper prints NA."""

    def value(self, table: int, scenario: int, method: str, metric: str) -> float | None:
        """The published value, ``None`` for NA; ``method`` in any case ("fql" or "FQL").
        Raises ``KeyError`` naming the cell when the paper has no such cell."""
        key = (table, scenario, method.upper(), metric)
        if key not in self.cells:
            cell = f"table={table} scenario={scenario} method={method!r} metric={metric!r}"
            raise KeyError(f"the paper has no cell {cell}")
        return self.cells[key]

    def scenarios(self, table: int) -> list[int]:
        """The scenario numbers present in ``table``, sorted."""
        return sorted({s for t, s, _m, _k in self.cells if t == table})


def parse_paper_tables(text: str) -> PaperTables:
    """Read the CSV text; a malformed row raises ``ValueError`` naming its line."""
    cells: dict[tuple[int, int, str, str], float | None] = {}
    for line, row in enumerate(csv.DictReader(io.StringIO(text)), start=2):
        try:
            key = (int(row["table"]), int(row["scenario"]), row["method"], row["metric"])
            if key[2] not in PAPER_METHODS or key[3] not in TABLE_METRICS.get(key[0], ()):
                raise ValueError(f"unknown method or metric for table {key[0]}")
            if key in cells:
                raise ValueError("duplicate cell")
            value = row["value"]
            cells[key] = None if value.strip().upper() == "NA" else float(value)
        except (KeyError, TypeError, ValueError) as err:
            raise ValueError(f"{_CSV_NAME} line {line}: {err}") from err
    return PaperTables(cells)


@functools.cache
def load_paper_tables() -> PaperTables:
    """The paper's Tables 2-5, read once from the package data."""
    text = resources.files("fleet.reports").joinpath("data", _CSV_NAME).read_text(encoding="utf-8")
    return parse_paper_tables(text)
