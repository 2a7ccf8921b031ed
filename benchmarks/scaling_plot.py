"""Microseconds per robot-step against fleet size, from the suite's JSON, as a PNG.

One line per env and grid of the suite's dict-API cases (the fleet env on 10x10 and 64x64, the
floor), one for fresh fleets' first episodes on 64x64 and one for the numpy step, on log-log
axes: a flat line is a per-robot cost that does
not grow with n. ``python -m benchmarks.scaling_plot suite.json scaling.png``.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import defaultdict
from pathlib import Path
from typing import Any

from fleet.reports.figures import new_figure, save_figure

STYLES: dict[str, dict[str, Any]] = {
    "fleet": {"marker": "o", "color": "tab:blue"},
    "floor": {"marker": "s", "color": "tab:green"},
    "numpy": {"marker": "^", "color": "tab:purple"},
    "first": {"marker": "D", "color": "tab:orange"},
}
"""One colour and marker per env; the grid sets the line (10x10 solid, larger dashed)."""
LABELS = {
    "fleet": "FleetEnv.step",
    "floor": "dict floor",
    "numpy": "numpy step",
    "first": "FleetEnv.step, first episodes",
}


def series(payload: dict[str, Any]) -> dict[tuple[str, str], list[tuple[int, float]]]:
    """(env, grid) -> [(n, us per robot-step)], sorted by n, from a suite JSON payload."""
    lines: dict[tuple[str, str], list[tuple[int, float]]] = defaultdict(list)
    for rate in payload.get("rates", []):
        lines[(rate["env"], rate["grid"])].append((rate["n"], rate["us_per_robot_step"]))
    for f in payload.get("first_episodes", []):
        lines[("first", f["grid"])].append((f["n"], f["us_per_robot_step"]))
    for m in payload.get("numpy", []):
        lines[("numpy", m["grid"])].append((m["n"], 1e6 * m["seconds"] / m["robot_steps"]))
    return {key: sorted(points) for key, points in sorted(lines.items())}


def plot(payload: dict[str, Any], path: Path) -> Path:
    """Draw every series of ``payload`` into ``path`` (PNG); return the path."""
    fig = new_figure(6.4, 4.2)
    ax = fig.add_subplot()
    sizes: set[int] = set()
    for (env, grid), points in series(payload).items():
        ns, us = zip(*points, strict=True)
        sizes.update(ns)
        line = "-" if grid == "10x10" else "--"
        ax.plot(ns, us, line, label=f"{LABELS.get(env, env)}, {grid}", **STYLES.get(env, {}))
    ax.set_xscale("log", base=2)
    ax.set_xticks(sorted(sizes), [str(n) for n in sorted(sizes)])
    ax.set_yscale("log")
    ax.set_xlabel("robots n")
    ax.set_ylabel("us per robot-step")
    where = payload.get("machine", {})
    ax.set_title(
        f"Per-robot cost of a step ({where.get('processor', '?')}, {where.get('python', '?')})",
        fontsize=9,
    )
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return save_figure(fig, path)


def main(argv: list[str] | None = None) -> int:
    """Read the suite's JSON, write the PNG; 0."""
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks.scaling_plot", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument("json", type=Path, help="written by python -m benchmarks.suite --json")
    parser.add_argument("png", type=Path, help="the figure to write")
    args = parser.parse_args(argv)
    payload = json.loads(args.json.read_text(encoding="utf-8"))
    print(plot(payload, args.png))
    return 0


if __name__ == "__main__":
    sys.exit(main())
