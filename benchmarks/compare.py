"""This checkout's fleet step beside a baseline checkout's, side by side in one run.

``python -m benchmarks compare --baseline PATH`` measures the cases below on both checkouts,
each in processes of its own (:mod:`benchmarks.compare_worker`, with the checkout first on
``PYTHONPATH``), alternating the two round after round so that both meet the same machine:
robot-steps per second with uniformly random actions through the dict API, after a warm-up.
A round's ratio is this checkout's median window over the baseline's; the figure is the
median of the rounds' ratios (and their range). The scenarios are the suite's own
(:func:`benchmarks.fleet_step.make_scenario`, seed 0), written to a file both read.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import statistics
import subprocess
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from benchmarks.fleet_step import Case, machine, make_scenario

HERE = Path(__file__).resolve().parents[1]
WORKER = Path(__file__).with_name("compare_worker.py")


@dataclass(frozen=True)
class Spec:
    """One compared case."""

    label: str
    case: Case
    state: bool
    """Whether ``env.state()`` is called after every step."""
    warmup: int
    window: int
    windows: int


SPECS = (
    Spec("10x10, n = 16", Case(10, 16, obstacles=20), False, 20_000, 15_000, 5),
    Spec("10x10, n = 16, state() every step", Case(10, 16, obstacles=20), True, 20_000, 15_000, 5),
    Spec(
        "64x64, n = 1,024, 4 stations",
        Case(64, 1024, obstacles=round(0.2 * 64 * 64), stations=4, chargers=4),
        False,
        100_000,
        100_000,
        3,
    ),
)
"""The cases of the one-core issue's speed targets."""


@dataclass
class Result:
    """What one case measured on both checkouts."""

    spec: Spec
    ours: list[float] = field(default_factory=list)
    """Every window's rate, this checkout."""
    base: list[float] = field(default_factory=list)
    ratios: list[float] = field(default_factory=list)
    """Each round's ratio of medians."""


def measure(checkout: Path, scenario: Path, spec: Spec) -> list[float]:
    """The window rates of ``spec`` on ``checkout``, in a fresh interpreter."""
    command = [sys.executable, str(WORKER), str(scenario), "--warmup", str(spec.warmup)]
    command += ["--window", str(spec.window), "--windows", str(spec.windows)]
    command += ["--state"] if spec.state else []
    env = {**os.environ, "PYTHONPATH": str(checkout)}
    done = subprocess.run(command, capture_output=True, text=True, env=env, cwd=checkout)
    if done.returncode != 0:
        raise RuntimeError(f"{checkout}: {shlex.join(command)} failed:\n{done.stderr}")
    return json.loads(done.stdout.splitlines()[-1])["rates"]


def compare(baseline: Path, rounds: int, specs: tuple[Spec, ...] = SPECS) -> list[Result]:
    """Every spec on both checkouts, ``rounds`` times, the order alternating."""
    results = [Result(spec) for spec in specs]
    with tempfile.TemporaryDirectory(prefix="bench-compare-") as folder:
        files = []
        for k, spec in enumerate(specs):
            path = Path(folder) / f"case{k}.json"
            path.write_text(json.dumps(make_scenario(spec.case, np.random.default_rng(0))))
            files.append(path)
        for r in range(rounds):
            for result, path in zip(results, files, strict=True):
                order = (HERE, baseline) if r % 2 == 0 else (baseline, HERE)
                rates = {checkout: measure(checkout, path, result.spec) for checkout in order}
                result.ours += rates[HERE]
                result.base += rates[baseline]
                ratio = statistics.median(rates[HERE]) / statistics.median(rates[baseline])
                result.ratios.append(ratio)
                print(f"  round {r + 1}: {result.spec.label}: {ratio:.3f}", file=sys.stderr)
    return results


def table(results: list[Result]) -> str:
    """The figures as a Markdown table."""
    lines = [
        "| case | baseline (robot-steps/s) | this checkout | ratio (rounds' median) | range |",
        "| --- | ---: | ---: | ---: | ---: |",
    ]
    for r in results:
        base, ours = statistics.median(r.base), statistics.median(r.ours)
        ratio = statistics.median(r.ratios)
        lines.append(
            f"| {r.spec.label} | {base:,.0f} | {ours:,.0f} | {ratio:.2f}x | "
            f"{min(r.ratios):.2f}-{max(r.ratios):.2f}x |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks compare", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument("--baseline", type=Path, required=True, help="a checkout to compare with")
    parser.add_argument("--rounds", type=int, default=5, help="rounds of both checkouts (5)")
    parser.add_argument("--json", metavar="PATH", help="also write the figures as JSON")
    args = parser.parse_args(argv)
    baseline = args.baseline.resolve()
    if not (baseline / "fleet").is_dir():
        parser.error(f"{baseline} is not a checkout of this project (no fleet/ in it)")
    given = sys.argv[1:] if argv is None else argv
    command = shlex.join(["python", "-m", "benchmarks", "compare", *given])
    results = compare(baseline, args.rounds)
    print(table(results))
    plain, state = (statistics.median(results[k].ours) for k in (0, 1))
    print(f"\nthis checkout with state() every step: {state / plain:.2f}x of its plain rate")
    print(f"command: {command}")
    print("machine: " + ", ".join(f"{k} {v}" for k, v in machine().items()))
    if args.json:
        payload = [
            {"case": r.spec.label, "baseline": r.base, "ours": r.ours, "ratios": r.ratios}
            for r in results
        ]
        Path(args.json).write_text(json.dumps(payload, indent=2) + "\n", encoding="utf-8")
    return 0
