"""The fleet env's compiled step (:mod:`fleet.fleet_core`) against its Python step, the
reference: robot-steps/s of each on the same scenarios, driven the same way, episodic and
lifelong, and with the route lengths in the infos (``route_info``, for the ``reserve`` and
``oracle`` policies).

``python -m benchmarks compiled-step``: both steps give the same results bit for bit
(``tests/test_fleet_core.py``); this says what the compiled one buys. Each case is the
table's generated scenario (:func:`benchmarks.fleet_step.make_scenario`), run by
:func:`benchmarks.fleet_step.run` with uniformly random actions after a warm-up.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
import time
from dataclasses import asdict, dataclass

from benchmarks.fleet_step import Budget, Case, machine, run, warmed_fleet
from benchmarks.suite import BIG

LIFELONG_HORIZON = 500
"""Ticks of a lifelong case's episode."""

CASES: tuple[tuple[Case, Budget, bool], ...] = tuple(
    (case, budget, route_info)
    for horizon, route_info in ((None, False), (LIFELONG_HORIZON, False), (None, True))
    for case, budget in (
        (Case(10, 16, obstacles=20, horizon=horizon), Budget(5_000, 60_000)),
        (
            Case(64, 1024, obstacles=BIG, stations=4, chargers=4, horizon=horizon),
            Budget(5_000, 150_000),
        ),
    )
)
"""Each case with its budget and whether the infos hold route lengths: the target's fleet
and the largest, episodic, lifelong, and episodic with route lengths."""
QUICK = Budget(warmup=200, measured=2_000)


@dataclass(frozen=True)
class Pair:
    """One case's robot-steps/s through each step."""

    grid: str
    n: int
    mode: str
    route_info: bool
    python: float
    compiled: float

    @property
    def speedup(self) -> float:
        return self.compiled / self.python


def rate(case: Case, budget: Budget, seed: int, compiled: bool, route_info: bool = False) -> float:
    """Robot-steps/s of the fleet env on ``case`` with the compiled step or the Python one
    (the same scenario, actions and env seed either way)."""
    env, rng = warmed_fleet(case, budget, seed, compiled=compiled, route_info=route_info)
    if (env._core is not None) != compiled:
        raise RuntimeError(f"{case}: the env did not take the step asked for ({compiled=})")
    start = time.perf_counter()
    done = run(env, rng, budget.measured)[0]
    return done / (time.perf_counter() - start)


def measure(case: Case, budget: Budget, seed: int, route_info: bool = False) -> Pair:
    """Both steps on ``case``."""
    mode = "lifelong" if case.horizon else "episodic"
    python, compiled = (rate(case, budget, seed, flag, route_info) for flag in (False, True))
    return Pair(case.grid, case.robots, mode, route_info, python, compiled)


def table(pairs: list[Pair]) -> str:
    """The pairs as a fixed-width table."""
    lines = [
        f"{'grid':>6} {'n':>5} {'mode':>9} {'routes':>6} {'Python step':>12} {'compiled':>10} "
        f"{'x':>6}"
    ]
    lines += [
        f"{p.grid:>6} {p.n:>5} {p.mode:>9} {'yes' if p.route_info else 'no':>6} "
        f"{p.python:>12,.0f} {p.compiled:>10,.0f} {p.speedup:>5.2f}x"
        for p in pairs
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Measure every case, print the table, the command and the machine; 0 on success."""
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks compiled-step", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument("--quick", action="store_true", help="a short smoke run")
    parser.add_argument("--json", metavar="PATH", help="also write the figures as JSON")
    parser.add_argument("--seed", type=int, default=0, help="scenarios, actions, env (0)")
    args = parser.parse_args(argv)
    given = sys.argv[1:] if argv is None else argv
    command = shlex.join(["python", "-m", "benchmarks", "compiled-step", *given])
    pairs = [
        measure(case, QUICK if args.quick else budget, args.seed, route_info)
        for case, budget, route_info in CASES
    ]
    info = machine()
    print(table(pairs))
    print(f"\ncommand: {command}")
    print(
        f"robot-steps/s, uniformly random actions; lifelong horizon {LIFELONG_HORIZON}; "
        "routes: the route lengths in the infos"
    )
    print("machine: " + ", ".join(f"{k} {v}" for k, v in info.items()))
    if args.json:
        payload = {
            "command": command,
            "machine": info,
            "seed": args.seed,
            "pairs": [{**asdict(p), "speedup": p.speedup} for p in pairs],
        }
        with open(args.json, "w", encoding="utf-8") as out:
            json.dump(payload, out, indent=2)
            out.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
