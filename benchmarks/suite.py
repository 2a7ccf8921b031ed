"""Every speed and scale figure of the fleet in one run, each against its target and the floor.

``python -m benchmarks`` (or ``python -m benchmarks.suite``) measures, on one core with random
actions and the full rules: the fleet env's robot-steps/s through the PettingZoo dict API
(10x10 at n = 1 and 16; 64x64 at n = 16, 256 and 1,024), FQL decisions/s for 16 robots (own
tables and one shared table), the compute time of ``fleet reproduce``, the sweep-scaling
figures (not with ``--quick``), the peak memory of a 1,024-robot run and the QL table's size;
and, in the same run, the references: the bare-API floor env (:mod:`benchmarks.floor_env`) at
the same sizes and at the target case's shape (its robots a step replayed, its infos' keys),
one numpy step over all agents (:mod:`benchmarks.numpy_floor`) and one station visit against
the bare SimPy cycle (:mod:`benchmarks.station_visit`); and the target's ratio again from
windows of both envs in turn, to show its spread. It prints
one table (figure, ours, unit, target, met, x floor), the details of the dict-API cases, the
peers' figures quoted in the issue beside ours, the command and the machine; ``--json``
writes it all. With ``--peers PYTHON`` it also measures the peers themselves (POGEMA, rware)
in that interpreter, with the same driver (:mod:`benchmarks.peers`).
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np

from benchmarks import (
    decisions,
    dispatch_speed,
    first_episode,
    memory,
    numpy_floor,
    reproduce_time,
    station_visit,
)
from benchmarks.fleet_step import Case, Figure, machine
from benchmarks.peers import PeerRate, run_in
from benchmarks.report import PEERS, Row, details, peer_block, table
from benchmarks.suite_rows import SHAPE_VARIANTS, ours_by_n, rows_of
from benchmarks.sweep_hook import sweep_rows
from benchmarks.throughput import (
    Limits,
    Rate,
    live_robots,
    measure_fleet,
    measure_floor,
    measure_pairs,
)

BIG = round(0.2 * 64 * 64)
"""Obstacles of the 64x64 grid: 20 %."""

CASES: tuple[Case, ...] = (
    Case(10, 1, obstacles=20),
    Case(10, 16, obstacles=20),
    *(Case(64, n, obstacles=BIG, stations=4, chargers=4) for n in (16, 256, 1024)),
)
"""The dict-API cases, each run on the fleet env and on the floor."""

AHEAD_CASE = Case(10, 16, obstacles=20)
"""The target's case, run again on both envs with the actions drawn before the timed window."""

FIRST_EPISODE_CASES: tuple[Case, ...] = tuple(
    Case(64, n, obstacles=BIG, stations=4, chargers=4) for n in (16, 1024)
)
"""The fleets whose first episodes are compared (:mod:`benchmarks.first_episode`)."""

NUMPY_CASES: tuple[tuple[int, int], ...] = ((1, 10), (16, 10), (1024, 64))
"""(robots, grid side) of the numpy floor."""

SECTIONS = (
    "fleet",
    "first",
    "floor",
    "pairs",
    "numpy",
    "visit",
    "decisions",
    "reproduce",
    "sweep",
    "memory",
    "dispatch",
)
"""What ``python -m benchmarks`` runs; ``peers`` too, last, with ``--peers PYTHON``."""


@dataclass(frozen=True)
class Budget:
    """How long each figure may run."""

    fleet: Limits
    first: first_episode.FirstEpisodes
    floor: Limits
    pairs: tuple[Limits, Limits, int]
    """The target's case, fleet env and floor in turn: each one's window, and how many pairs."""
    numpy: tuple[int, float]
    """Robot-steps and seconds, at most."""
    visit: tuple[int, int]
    """Station visits timed, and the repeats of which the best counts."""
    record_steps: int
    """Env steps recorded for the decision percepts."""
    decisions: tuple[int, float]
    """Decisions and seconds, at most, per case."""
    reproduce: int | None
    """Scenarios of paper.yaml reproduced (``None``: all 15)."""
    memory_steps: int
    """Env steps of the 1,024-robot memory run."""


FULL = Budget(
    fleet=Limits(warmup=5_000, measured=60_000, seconds=10.0),
    first=first_episode.FULL,
    floor=Limits(warmup=1_000, measured=200_000, seconds=2.5),
    pairs=(
        Limits(warmup=5_000, measured=20_000, seconds=4.0),
        Limits(warmup=1_000, measured=60_000, seconds=1.0),
        5,
    ),
    numpy=(10_000_000, 2.0),
    visit=(20_000, 3),
    record_steps=1_000,
    decisions=(200_000, 4.0),
    reproduce=None,
    memory_steps=10,
)
QUICK = Budget(
    fleet=Limits(warmup=200, measured=3_000, seconds=0.8),
    first=first_episode.QUICK,
    floor=Limits(warmup=100, measured=20_000, seconds=0.3),
    pairs=(
        Limits(warmup=200, measured=1_000, seconds=0.3),
        Limits(warmup=100, measured=5_000, seconds=0.1),
        3,
    ),
    numpy=(1_000_000, 0.3),
    visit=(1_000, 1),
    record_steps=100,
    decisions=(10_000, 0.4),
    reproduce=1,
    memory_steps=1,
)


@dataclass
class Results:
    """What the sections measured so far."""

    seed: int
    budget: Budget
    fleet: list[Rate] = field(default_factory=list)
    first: list[Figure] = field(default_factory=list)
    floor: list[Rate] = field(default_factory=list)
    numpy: list[dict[str, Any]] = field(default_factory=list)
    visit: station_visit.VisitCost | None = None
    decisions: list[decisions.Decisions] = field(default_factory=list)
    reproduce: reproduce_time.ReproduceTime | None = None
    memory: dict[str, Any] = field(default_factory=dict)
    sweep: list[Row] = field(default_factory=list)
    sweep_line: str = ""
    ahead: list[Rate] = field(default_factory=list)
    """:data:`AHEAD_CASE` on the fleet env and on the floor, the actions drawn ahead."""
    pairs: list[tuple[Rate, Rate]] = field(default_factory=list)
    """:data:`AHEAD_CASE` on the fleet env then the floor, in turn (:func:`measure_pairs`)."""
    shaped: list[Rate] = field(default_factory=list)
    """The floor at the target case's shape (its robots a step replayed:
    :func:`~benchmarks.throughput.live_robots`), in
    :data:`~benchmarks.suite_rows.SHAPE_VARIANTS`' order."""
    peers_python: str = ""
    """The interpreter the peers are measured in (``--peers``)."""
    peers: list[PeerRate] = field(default_factory=list)
    """The peers measured in that interpreter (:mod:`benchmarks.peers`)."""
    dispatch: dict[str, list[float]] = field(default_factory=dict)
    """Robot-steps/s of each :mod:`benchmarks.dispatch_speed` variant, every round."""


def run_fleet(results: Results) -> None:
    results.fleet = [measure_fleet(c, results.budget.fleet, results.seed) for c in CASES]
    results.ahead.append(measure_fleet(AHEAD_CASE, results.budget.fleet, results.seed, ahead=True))


def run_first(results: Results) -> None:
    budget, seed = results.budget.first, results.seed
    results.first = [first_episode.measure(c, budget, seed) for c in FIRST_EPISODE_CASES]


def run_floor(results: Results) -> None:
    budget, seed = results.budget.floor, results.seed
    results.floor = [measure_floor(c, budget, seed) for c in CASES]
    results.ahead.append(measure_floor(AHEAD_CASE, budget, seed, ahead=True))
    # The dict API alone at the target case's shape: the fleet env's robots a step, replayed
    # from a recording of its run (they leave at D), no rules.
    episodes = live_robots(AHEAD_CASE, results.budget.fleet, seed)
    for infos, ahead in SHAPE_VARIANTS:
        rate = measure_floor(AHEAD_CASE, budget, seed, ahead=ahead, infos=infos, episodes=episodes)
        results.shaped.append(replace(rate, env=rate.env + ", drawn ahead") if ahead else rate)


def run_pairs(results: Results) -> None:
    fleet, floor, pairs = results.budget.pairs
    results.pairs = measure_pairs(AHEAD_CASE, fleet, floor, results.seed, pairs)


def run_numpy(results: Results) -> None:
    most, seconds = results.budget.numpy
    for robots, size in NUMPY_CASES:
        m = numpy_floor.measure(robots, size, most, seconds, results.seed)
        results.numpy.append({"grid": f"{size}x{size}", "n": robots, **asdict(m)})


def run_visit(results: Results) -> None:
    results.visit = station_visit.measure(*results.budget.visit)


def run_decisions(results: Results) -> None:
    budget, seed = results.budget, results.seed
    streams = decisions.record(Case(10, 16, obstacles=20), budget.record_steps, seed)
    steps = decisions.steps_of(streams, max(len(s) for s in streams))
    rng = np.random.default_rng(seed)
    cold = decisions.steps_of(decisions.uniform(16, len(steps), rng), len(steps))
    results.decisions = [
        decisions.measure("own tables", steps, False, budget.decisions, seed),
        decisions.measure("one shared table", steps, True, budget.decisions, seed),
        decisions.measure("own tables, uniform inputs", cold, False, budget.decisions, seed),
    ]


def run_reproduce(results: Results) -> None:
    results.reproduce = reproduce_time.measure(results.budget.reproduce, workers=2)


def run_sweep(results: Results) -> None:
    if results.budget is QUICK:
        results.sweep_line = "sweep scaling: not run by --quick (python -m benchmarks sweep)"
        return
    results.sweep, results.sweep_line = sweep_rows(quick=False)


def run_memory(results: Results) -> None:
    fleet = memory.measure("fleet", 1024, results.budget.memory_steps, results.seed)
    results.memory = {**fleet, **memory.measure("ql", results.seed)}


def run_dispatch(results: Results) -> None:
    budget = dispatch_speed.QUICK if results.budget is QUICK else dispatch_speed.FULL
    results.dispatch = dispatch_speed.measure(budget, results.seed)


def run_peers(results: Results) -> None:
    quick = results.budget is QUICK
    results.peers = run_in(results.peers_python, quick, results.seed)


RUNNERS: dict[str, Callable[[Results], None]] = {
    "fleet": run_fleet,
    "first": run_first,
    "floor": run_floor,
    "pairs": run_pairs,
    "numpy": run_numpy,
    "visit": run_visit,
    "decisions": run_decisions,
    "reproduce": run_reproduce,
    "sweep": run_sweep,
    "memory": run_memory,
    "dispatch": run_dispatch,
    "peers": run_peers,
}


def main(argv: list[str] | None = None) -> int:
    """Measure the chosen sections, print the table and the rest, write the JSON; 0."""
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument("--quick", action="store_true", help="a smoke run of a few seconds")
    parser.add_argument("--json", metavar="PATH", help="also write everything as JSON")
    parser.add_argument(
        "--only", action="append", choices=RUNNERS, help="run this section only (repeatable)"
    )
    parser.add_argument("--seed", type=int, default=0, help="scenarios, actions, envs (0)")
    parser.add_argument(
        "--peers",
        metavar="PYTHON",
        help="also measure POGEMA and rware, installed in this interpreter "
        "(python -m benchmarks.peers --setup FOLDER makes one)",
    )
    args = parser.parse_args(argv)
    if args.only and "peers" in args.only and not args.peers:
        parser.error("--only peers needs --peers PYTHON")
    sections = args.only or [*SECTIONS, *(["peers"] if args.peers else [])]
    given = sys.argv[1:] if argv is None else argv
    command = shlex.join(["python", "-m", "benchmarks", *given])
    results = Results(args.seed, QUICK if args.quick else FULL, peers_python=args.peers or "")
    load_before = load_average()
    timings: dict[str, float] = {}
    begin = time.perf_counter()
    for name in sections:
        start = time.perf_counter()
        RUNNERS[name](results)
        timings[name] = time.perf_counter() - start
        print(f"  {name}: {timings[name]:.1f} s", file=sys.stderr)
    total = time.perf_counter() - begin
    loads = [load_before, load_average()]
    rows = rows_of(results)
    info = machine()
    print(table(rows))
    if results.fleet or results.floor:
        print("\ndict-API cases (the fleet env and the floor, same driver):")
        print(details(results.fleet + results.floor))
    if results.ahead:
        print("the same driver with the actions drawn before the timed window:")
        print(details(results.ahead))
    if results.shaped:
        print("the floor at the target case's shape (its robots a step, replayed):")
        print(details(results.shaped))
    print()
    print(peer_block(ours_by_n(results), results.peers))
    if results.sweep_line:
        print(f"\n{results.sweep_line}")
    print(f"\ncommand: {command}")
    print("machine: " + ", ".join(f"{k} {v}" for k, v in info.items()))
    print(f"load average (1 min) before / after: {loads[0]:.2f} / {loads[1]:.2f}")
    print(f"suite: {total:.1f} s (" + ", ".join(f"{k} {v:.1f}" for k, v in timings.items()) + ")")
    if args.json:
        payload = {
            "command": command,
            "machine": info,
            "load_average": loads,
            "seed": args.seed,
            "quick": args.quick,
            "budget": asdict(results.budget),
            "seconds": total,
            "sections_seconds": timings,
            "rows": [asdict(r) for r in rows],
            "rates": [rate_json(r) for r in results.fleet + results.floor],
            "rates_drawn_ahead": [rate_json(r) for r in results.ahead],
            "rates_in_pairs": [[rate_json(r) for r in pair] for pair in results.pairs],
            "rates_floor_at_target_shape": [rate_json(r) for r in results.shaped],
            "first_episodes": [
                {**asdict(f), "us_per_robot_step": f.us_per_robot_step} for f in results.first
            ],
            "numpy": results.numpy,
            "station_visit": asdict(results.visit) if results.visit else None,
            "dispatch": results.dispatch,
            "decisions": [{**asdict(d), "per_second": d.per_second} for d in results.decisions],
            "reproduce": (
                {**asdict(results.reproduce), "seconds": results.reproduce.seconds}
                if results.reproduce
                else None
            ),
            "memory": results.memory,
            "sweep_line": results.sweep_line,
            "peers_quoted": {k: {str(n): v for n, v in f.items()} for k, f in PEERS.items()},
            "peers_measured": [{**asdict(p), "per_second": p.per_second} for p in results.peers],
            "peers_python": results.peers_python,
        }
        with open(args.json, "w", encoding="utf-8") as out:
            json.dump(payload, out, indent=2)
            out.write("\n")
        print(f"json: {args.json}")
    return 0


def rate_json(rate: Rate) -> dict[str, Any]:
    """A dict-API case as JSON, with its derived rates."""
    derived = {"per_second": rate.per_second, "us_per_robot_step": rate.us_per_robot_step}
    return {**asdict(rate), **derived}


def load_average() -> float:
    """The 1-minute load average (NaN where the OS has none): a busy machine slows figures."""
    return os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")


if __name__ == "__main__":
    sys.exit(main())
