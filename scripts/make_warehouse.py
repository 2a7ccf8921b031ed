"""Write scenarios/warehouse_fleet.yaml, the scheduling study's warehouse (docs/scheduling.md).

A 32 x 32 floor: five double racks (x = 3-4, 9-10, ..., 27-28) in two banks (y = 5-13 and
17-25) with a cross aisle between them, four-cell aisles, the charging stations along the
north wall and five packing stations (the drop-offs) along the south wall. A task is a pickup
at a rack's face (either side, every third cell), then a drop-off. The file, not this
script, is the scenario; the script keeps the map and the cell lists in step.

    python scripts/make_warehouse.py            # write the file
    python scripts/make_warehouse.py --check    # exit 1 if the file differs
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

SIZE = 32
RACKS = [(x, x + 1) for x in range(3, 29, 6)]
BANKS = [range(5, 14), range(17, 26)]
STATIONS = [(16, 1), (6, 1), (26, 1), (11, 1)]
"""In the order ``stations.count`` keeps them: 1 in the middle, 2 and 4 spread out."""
DROPOFFS = [(x, 30) for x in (4, 10, 16, 22, 28)]
HALLS = [range(0, 4), range(14, 17), range(27, 32)]
"""The rows of the charging hall (north) and the packing hall (south): open floor, where robots
pass each other; in the aisles and the cross aisle they wait for each other."""
PATH = Path(__file__).resolve().parents[1] / "scenarios" / "warehouse_fleet.yaml"


def shelves() -> set[tuple[int, int]]:
    return {(x, y) for rack in RACKS for x in rack for bank in BANKS for y in bank}


def pickups() -> list[tuple[int, int]]:
    faces = [(left - 1, right + 1) for left, right in RACKS]
    return sorted((x, y) for pair in faces for x in pair for bank in BANKS for y in bank[1::3])


def text() -> str:
    blocked = shelves()
    halls = {y for rows in HALLS for y in rows}

    def mark(x: int, y: int) -> str:
        return "#" if (x, y) in blocked else "o" if y in halls else "."

    rows = ["".join(mark(x, y) for x in range(SIZE)) for y in range(SIZE)]
    ascii_map = "\n".join("    " + row for row in rows)

    def cells(items: list[tuple[int, int]]) -> str:
        return "[" + ", ".join(f"[{x}, {y}]" for x, y in items) + "]"

    stations = "\n".join(
        f"  - {{position: [{x}, {y}], chargers: 2, charge_model: {{model: linear, rate: 5.0}}}}"
        for x, y in STATIONS
    )
    return f"""\
# The scheduling study's warehouse (docs/scheduling.md), written by scripts/make_warehouse.py.
#
# 32 x 32: five double racks in two banks with a cross aisle (y = 14-16) between them, four-cell
# aisles, four charging stations in the north hall (two chargers each, 5 % a tick: 20 ticks from
# empty to full) and five packing stations in the south hall. The halls and the cross aisle are
# open floor ('o': robots pass each other); in the aisles robots wait for each other. Tasks
# arrive as a Poisson stream: a pickup at a rack face, then a drop-off at a packing station,
# due 300 ticks after release.
# Robots start at cells drawn from the free floor and wait there for their first task; a robot
# that finishes one goes back to its start (starts, pickups and drop-offs are cells robots may
# share).
# A battery lasts 200 moves (0.5 % a move), about four tasks, and takes 20 ticks to fill from
# empty: a robot that works all the time charges for a tenth of it, so 2 chargers serve about
# 20 robots. Robots know the map and take shortest routes: the study is about scheduling, not
# about finding the racks.
name: warehouse
description: A 32x32 warehouse; tasks from rack faces to packing stations; 1 to 4 stations.
grid:
  size: {SIZE}
  ascii: |
{ascii_map}
robots: {{count: 64, seed: 1}}
stations:
{stations}
agent:
  sensing: full
  planner: shortest
  battery: {{drain_per_step: 0.5}}
policy: threshold
episode: {{mode: lifelong, horizon: 800}}
tasks:
  rate: 0.2
  seed: 7
  due: 300
  pickups: {cells(pickups())}
  dropoffs: {cells(DROPOFFS)}
dispatch: nearest_idle
"""


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="exit 1 if the file differs")
    args = parser.parse_args()
    if args.check:
        same = PATH.exists() and PATH.read_text() == text()
        print(f"{PATH}: {'up to date' if same else 'differs'}")
        return 0 if same else 1
    PATH.write_text(text())
    print(f"wrote {PATH}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
