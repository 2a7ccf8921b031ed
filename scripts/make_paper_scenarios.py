"""Draw the obstacle maps of scenarios/paper.yaml and scenarios/long_trip.yaml, once.

The paper runs 15 scenarios on a 10x10 grid with 20 obstacles each, R at (0, 0), D at (5, 9)
and the BCS at (9, 5), but does not publish where the obstacles are. This script draws them
from a fixed seed, keeps only maps where D and the BCS can be reached, and writes the YAML
files with an ASCII picture of every map. The output is then frozen in the tree: the files,
not this script, are the scenarios (a numpy upgrade may change the stream).

    python scripts/make_paper_scenarios.py            # write both files
    python scripts/make_paper_scenarios.py --check    # exit 1 if the files differ
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import networkx as nx
import numpy as np

Cell = tuple[int, int]

SEED = 2022
"""Seed of every draw; each file has its own generator so one can change without the other."""
ROOT = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class Layout:
    """The fixed part of a scenario: everything but the obstacles."""

    size: int
    start: Cell
    destination: Cell
    station: Cell


PAPER = Layout(size=10, start=(0, 0), destination=(5, 9), station=(9, 5))
PAPER_SCENARIOS = 15
PAPER_OBSTACLES = 20


@dataclass(frozen=True)
class LongTrip:
    """A scenario one battery cannot finish without a detour to the station."""

    name: str
    layout: Layout
    obstacles: int
    drain: float
    max_steps: int


LONG_TRIPS = (
    LongTrip("long-20x20", Layout(20, (0, 0), (19, 19), (12, 8)), 40, 3.0, 200),
    LongTrip("long-16x16", Layout(16, (0, 0), (15, 15), (9, 6)), 25, 3.5, 200),
)
CAPACITY = 100.0
"""Full battery, in % (AgentConfig's default)."""
LEG_BUDGET = 75.0
"""Most charge a leg via the station may use: leaves a margin of a quarter of the battery."""


def free_graph(size: int, obstacles: frozenset[Cell]) -> nx.Graph:
    """The 4-connected graph of the free cells."""
    graph = nx.grid_2d_graph(size, size)
    graph.remove_nodes_from(obstacles)
    return graph


def draw_obstacles(
    rng: np.random.Generator,
    layout: Layout,
    count: int,
    accept: Callable[[nx.Graph], bool],
) -> list[Cell]:
    """Draw ``count`` distinct obstacle cells off start, D and BCS until ``accept`` the map."""
    keep = {layout.start, layout.destination, layout.station}
    candidates = [
        (x, y) for y in range(layout.size) for x in range(layout.size) if (x, y) not in keep
    ]
    while True:
        picks = rng.choice(len(candidates), size=count, replace=False)
        obstacles = sorted(candidates[i] for i in picks)
        if accept(free_graph(layout.size, frozenset(obstacles))):
            return obstacles


def reachable(layout: Layout) -> Callable[[nx.Graph], bool]:
    """Accept maps where D and the BCS can be reached from the start, and D from the BCS."""

    def accept(graph: nx.Graph) -> bool:
        return (
            nx.has_path(graph, layout.start, layout.destination)
            and nx.has_path(graph, layout.start, layout.station)
            and nx.has_path(graph, layout.station, layout.destination)
        )

    return accept


def legs(graph: nx.Graph, layout: Layout) -> tuple[int, int, int]:
    """Shortest path lengths start->D, start->BCS, BCS->D (the graph must connect them)."""
    length = nx.shortest_path_length
    return (
        length(graph, layout.start, layout.destination),
        length(graph, layout.start, layout.station),
        length(graph, layout.station, layout.destination),
    )


def needs_station(trip: LongTrip) -> Callable[[nx.Graph], bool]:
    """Accept maps where the direct trip drains more than a battery but each leg via the
    station fits in :data:`LEG_BUDGET`."""
    connected = reachable(trip.layout)

    def accept(graph: nx.Graph) -> bool:
        if not connected(graph):
            return False
        direct, to_station, onward = legs(graph, trip.layout)
        return (
            direct * trip.drain > CAPACITY
            and to_station * trip.drain <= LEG_BUDGET
            and onward * trip.drain <= LEG_BUDGET
        )

    return accept


def ascii_map(layout: Layout, obstacles: list[Cell]) -> list[str]:
    """The map as lines (y = 0 first, x along the line): . free, # obstacle, S, D, C."""
    marks = {layout.start: "S", layout.destination: "D", layout.station: "C"}
    marks.update((cell, "#") for cell in obstacles)
    return ["".join(marks.get((x, y), ".") for x in range(layout.size)) for y in range(layout.size)]


def flow_cells(cells: list[Cell], indent: int, width: int = 100) -> str:
    """``[[x, y], ...]`` wrapped so no line passes ``width``; continuation lines at ``indent``."""
    rows: list[list[str]] = [[]]
    used = indent + 1  # the opening bracket
    for x, y in cells:
        item = f"[{x}, {y}]"
        if rows[-1] and used + len(item) + 2 > width:  # ", " or "]," after it
            rows.append([])
            used = indent + 1
        rows[-1].append(item)
        used += len(item) + 2
    return "[" + f",\n{' ' * (indent + 1)}".join(", ".join(row) for row in rows) + "]"


def header(what: str) -> list[str]:
    return [
        f"# {what}",
        f"# Generated once by `python scripts/make_paper_scenarios.py` with seed {SEED}",
        "# (numpy default_rng) and then frozen: these coordinates, not the script, are the",
        "# scenarios. Maps: one line per y (y = 0 first), x along the line; . free,",
        "# # obstacle, S start, D destination, C charging station.",
    ]


def scenario_block(
    name: str, layout: Layout, obstacles: list[Cell], notes: list[str], merge: str | None = None
) -> list[str]:
    """One scenario item: its map as a comment, its name, ``<<: *merge`` if given, its grid."""
    lines = [f"  # {row}" for row in ascii_map(layout, obstacles)]
    lines += [f"  # {note}" for note in notes]
    lines.append(f"  - name: {name}")
    if merge:
        lines.append(f"    <<: *{merge}")
    indent = len("      obstacles: ")
    return [
        *lines,
        "    grid:",
        f"      size: {layout.size}",
        f"      obstacles: {flow_cells(obstacles, indent)}",
    ]


def paper_yaml() -> str:
    """The text of scenarios/paper.yaml."""
    rng = np.random.default_rng(SEED)
    accept = reachable(PAPER)
    lines = header("The paper's 15 scenarios (section 6): 10x10 grid, 20 obstacles each.")
    lines += [
        "",
        "x-paper: &paper",
        "  robots:",
        f"    - {{start: {list(PAPER.start)}, destination: {list(PAPER.destination)}}}",
        "  stations:",
        f"    - {{position: {list(PAPER.station)}, chargers: 1}}",
        "",
        "scenarios:",
    ]
    for k in range(1, PAPER_SCENARIOS + 1):
        obstacles = draw_obstacles(rng, PAPER, PAPER_OBSTACLES, accept)
        direct, to_station, onward = legs(free_graph(PAPER.size, frozenset(obstacles)), PAPER)
        notes = [f"shortest paths: S->D {direct}, S->C {to_station}, C->D {onward}"]
        lines += scenario_block(f"paper-{k:02d}", PAPER, obstacles, notes, merge="paper")
        lines.append("")
    return "\n".join(lines[:-1]) + "\n"


def long_trip_yaml() -> str:
    """The text of scenarios/long_trip.yaml."""
    lines = header("Long trips: one battery cannot reach D, a detour to the station can.")
    lines += [
        f"# Accepted only if, with BFS shortest paths on the true map, S->D * drain > {CAPACITY:g}",
        f"# and S->C * drain <= {LEG_BUDGET:g} and C->D * drain <= {LEG_BUDGET:g}.",
        "",
        "scenarios:",
    ]
    for trip in LONG_TRIPS:
        rng = np.random.default_rng(SEED)
        layout = trip.layout
        obstacles = draw_obstacles(rng, layout, trip.obstacles, needs_station(trip))
        direct, to_station, onward = legs(free_graph(layout.size, frozenset(obstacles)), layout)
        notes = [
            f"shortest paths: S->D {direct} steps = {direct * trip.drain:g} % (> {CAPACITY:g}),",
            f"S->C {to_station} = {to_station * trip.drain:g} %, "
            f"C->D {onward} = {onward * trip.drain:g} % (each <= {LEG_BUDGET:g})",
        ]
        lines += scenario_block(trip.name, layout, obstacles, notes)
        lines += [
            "    robots:",
            f"      - {{start: {list(layout.start)}, destination: {list(layout.destination)}}}",
            "    stations:",
            f"      - {{position: {list(layout.station)}, chargers: 1}}",
            "    agent:",
            "      battery:",
            f"        drain_per_step: {trip.drain}",
            "      # Not in the paper: eq 12 alone never tells a learner that running out is bad,",
            "      # and here running out is the whole risk (docs/reproduction.md, long trips).",
            "      reward:",
            "        depleted: -10.0",
            "    training:",
            f"      max_steps: {trip.max_steps}",
            "",
        ]
    return "\n".join(lines[:-1]) + "\n"


def main(argv: list[str] | None = None) -> int:
    """Write (or with ``--check`` compare) the two scenario files."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out-dir", type=Path, default=ROOT / "scenarios")
    parser.add_argument("--check", action="store_true", help="compare, do not write")
    args = parser.parse_args(argv)
    outputs = {"paper.yaml": paper_yaml(), "long_trip.yaml": long_trip_yaml()}
    stale = []
    for name, text in outputs.items():
        path = args.out_dir / name
        if args.check:
            if not path.exists() or path.read_text(encoding="utf-8") != text:
                stale.append(str(path))
        else:
            path.write_text(text, encoding="utf-8")
            print(f"wrote {path}")
    for path in stale:
        print(f"{path} differs from what the script draws")
    return 1 if stale else 0


if __name__ == "__main__":
    sys.exit(main())
