"""Robot-steps per second of a lifelong fleet fed by a task stream and a dispatcher, beside the
same fleet with its own tasks, measured side by side in one process (rounds in turn, so that
a noisy machine slows every variant alike).

The case is the issue's: 64x64 with 20 % obstacles, 256 robots, 4 stations of 4 chargers, a
lifelong episode longer than the measurement. ``own``: every robot goes from destination to
drawn destination (today's lifelong mode). The streams: Poisson tasks, a pickup then a
drop-off among the same cells, at 2 tasks a tick, given out by ``nearest_idle`` or
``battery_aware``. Actions are uniformly random, drawn from one seeded generator per variant;
batteries last long enough that every robot lives through the measurement.
"""

from __future__ import annotations

import argparse
import copy
import shlex
import statistics
import sys
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from benchmarks.fleet_step import Case, machine, make_scenario, run, warm
from fleet.env import FleetEnv

CASE = Case(64, 256, obstacles=round(0.2 * 64 * 64), stations=4, chargers=4, horizon=50_000)
VARIANTS = ("own", "nearest_idle", "battery_aware")
RATE = 2.0
"""Tasks released a tick, on average."""
DRAIN = 0.02
"""% a move: no robot runs out (and leaves) while measured, so every variant steps 256."""
TARGET = 0.7
"""A dispatcher's robot-steps/s over ``own``'s, at least."""


@dataclass(frozen=True)
class Budget:
    warmup: int
    """Robot-steps run first, untimed, in each variant's env."""
    measured: int
    """Robot-steps timed a round."""
    rounds: int


FULL = Budget(warmup=5_000, measured=40_000, rounds=5)
QUICK = Budget(warmup=500, measured=3_000, rounds=1)


def scenario(variant: str, seed: int) -> dict[str, Any]:
    """The case's scenario with its own tasks (``own``), or with a stream and ``variant``."""
    base = make_scenario(CASE, np.random.default_rng(seed))
    base["agent"] = {"battery": {"drain_per_step": DRAIN}}
    if variant == "own":
        return base
    stream = copy.deepcopy(base)
    cells = [robot.pop("destination") for robot in stream["robots"]]
    half = len(cells) // 2
    stream["tasks"] = {
        "rate": RATE,
        "seed": seed,
        "pickups": cells[:half],
        "dropoffs": cells[half:],
    }
    stream["dispatch"] = variant
    return stream


def measure(budget: Budget, seed: int) -> dict[str, list[float]]:
    """Each variant's robot-steps/s in every round."""
    warm()
    envs, rngs = {}, {}
    for variant in VARIANTS:
        envs[variant] = FleetEnv(scenario(variant, seed))
        envs[variant].reset(seed=seed)
        rngs[variant] = np.random.default_rng(seed)
        run(envs[variant], rngs[variant], budget.warmup)
    rates: dict[str, list[float]] = {variant: [] for variant in VARIANTS}
    for _ in range(budget.rounds):
        for variant in VARIANTS:
            start = time.perf_counter()
            done = run(envs[variant], rngs[variant], budget.measured)[0]
            rates[variant].append(done / (time.perf_counter() - start))
    return rates


def ratios(rates: dict[str, list[float]]) -> dict[str, float]:
    """Each dispatcher's median rate over ``own``'s."""
    own = statistics.median(rates["own"])
    return {v: statistics.median(rates[v]) / own for v in VARIANTS if v != "own"}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks dispatch", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument("--quick", action="store_true", help="a short smoke run")
    parser.add_argument("--seed", type=int, default=0, help="scenario, stream, actions (0)")
    args = parser.parse_args(argv)
    given = sys.argv[1:] if argv is None else argv
    rates = measure(QUICK if args.quick else FULL, args.seed)
    print(f"{CASE.grid}, {CASE.robots} robots, lifelong; robot-steps/s, median of the rounds:")
    for variant, ratio in {"own": 1.0, **ratios(rates)}.items():
        mark = (
            "" if variant == "own" else f"  {'met' if ratio >= TARGET else 'missed'} (>= {TARGET})"
        )
        print(
            f"  {variant:>14}: {statistics.median(rates[variant]):>9,.0f}  {ratio:.2f}x own{mark}"
        )
    print(f"\ncommand: {shlex.join(['python', '-m', 'benchmarks', 'dispatch', *given])}")
    print("machine: " + ", ".join(f"{k} {v}" for k, v in machine().items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
