"""Robot-steps per second of :class:`~fleet.env.FleetEnv` through the PettingZoo dict API.

Uniformly random actions (one seeded ``np.random.Generator`` per case) drive fleets of 1 to
256 robots on generated grids: distinct free starts and destinations on one connected
component (networkx), stations with a linear charge model and fewer chargers than robots, so
queues form. A robot-step is one live robot in one ``step``; the env is reset whenever every
robot is done. The per-robot cost of a step must not grow with n: the last column divides each
case's microseconds per robot-step by those of n = 16 on the same grid.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shlex
import sys
import time
from dataclasses import asdict, dataclass
from typing import Any

import networkx as nx
import numpy as np
from pettingzoo import ParallelEnv

from fleet.env import FleetEnv

REFERENCE_N = 16
"""The fleet size every other case on the same grid is compared with."""


@dataclass(frozen=True)
class Case:
    """One benchmarked fleet: a generated grid, its robots and its stations."""

    size: int
    """Side of the square grid."""
    robots: int
    obstacles: int
    """Obstacle cells drawn uniformly (the free cells used are the largest component)."""
    stations: int = 1
    chargers: int = 2
    """Chargers per station."""
    rate: float = 10.0
    """Linear charge rate, % per tick."""
    horizon: int | None = None
    """Lifelong mode with this horizon (a robot at D goes on to a drawn destination); None:
    episodic, the default episode."""

    @property
    def grid(self) -> str:
        return f"{self.size}x{self.size}"


CASES: tuple[Case, ...] = (
    *(Case(10, n, obstacles=20) for n in (1, 4, 16, 64)),
    # The reference n = 16 on the big grid too, so 256 robots compare with a fleet on the same
    # map (routes and fields cost more on a larger grid, whatever the fleet size).
    *(Case(64, n, obstacles=round(0.2 * 64 * 64), stations=4, chargers=4) for n in (16, 256)),
)


@dataclass(frozen=True)
class Budget:
    """How long each case runs, in robot-steps."""

    warmup: int
    """Robot-steps run and thrown away first (imports, first plans, caches)."""
    measured: int
    """Robot-steps timed (at least: the last step may overshoot)."""


FULL = Budget(warmup=5_000, measured=60_000)
QUICK = Budget(warmup=500, measured=3_000)


@dataclass(frozen=True)
class Figure:
    """What one case measured."""

    grid: str
    n: int
    robot_steps: int
    env_steps: int
    resets: int
    moves: int
    """Robot-steps that moved (the others were blocked, queued, charging or stuck)."""
    seconds: float

    @property
    def per_second(self) -> float:
        return self.robot_steps / self.seconds

    @property
    def us_per_robot_step(self) -> float:
        return 1e6 * self.seconds / self.robot_steps


def make_scenario(case: Case, rng: np.random.Generator) -> dict[str, Any]:
    """A valid scenario mapping for ``case``: every start, destination and station distinct
    among its kind, free, and on one connected component of the free cells."""
    obstacles, cells = draw_grid(case, rng)
    if len(cells) < case.stations + case.robots + 1:
        raise ValueError(f"{case}: only {len(cells)} connected free cells.")
    order = rng.permutation(len(cells))
    stations = [cells[i] for i in order[: case.stations]]
    starts = [cells[i] for i in order[case.stations : case.stations + case.robots]]
    others = [c for c in cells if c not in set(stations)]
    while True:  # destinations: distinct, none on its own robot's start
        picks = rng.choice(len(others), size=case.robots, replace=False)
        destinations = [others[i] for i in picks]
        if all(d != s for d, s in zip(destinations, starts, strict=True)):
            break
    charge = {"model": "linear", "rate": float(case.rate)}
    lifelong = {"episode": {"mode": "lifelong", "horizon": case.horizon}} if case.horizon else {}
    return {
        **lifelong,
        "name": f"bench-{case.grid}-n{case.robots}",
        "grid": {"size": case.size, "obstacles": [list(c) for c in obstacles]},
        "robots": [
            {"start": list(s), "destination": list(d)}
            for s, d in zip(starts, destinations, strict=True)
        ],
        "stations": [
            {"position": list(p), "chargers": case.chargers, "charge_model": charge}
            for p in stations
        ],
    }


def draw_grid(
    case: Case, rng: np.random.Generator
) -> tuple[list[tuple[int, int]], list[tuple[int, int]]]:
    """``case.obstacles`` obstacle cells drawn uniformly, and the largest free component
    (both sorted, as plain ``int`` pairs: the schema takes no numpy integers)."""
    flat = rng.choice(case.size * case.size, size=case.obstacles, replace=False)
    obstacles = sorted((int(i) // case.size, int(i) % case.size) for i in flat)
    graph = nx.grid_2d_graph(case.size, case.size)
    graph.remove_nodes_from(obstacles)
    largest = max(nx.connected_components(graph), key=lambda c: (len(c), min(c)))
    return obstacles, sorted(largest)


def warm_up() -> None:
    """Load (or, the first time, compile) the machine code of the single robot's episodes:
    about 0.3 s from numba's cache, once a process."""
    from arp_agent.runner import run_method
    from arp_agent.world import World

    for method in ("fql", "ql", "fis", "reserve", "random"):
        run_method(World(2, frozenset(), (0, 0), (1, 1), (0, 1)), method, 0)


def warm() -> None:
    """Load the core's machine code before any timing: the single robot's episodes, and a
    few steps of the demo fleet."""
    warm_up()
    env = FleetEnv(route_info=True)
    env.reset(seed=0)
    for _ in range(3):
        env.step(dict.fromkeys(env.agents, 1))


def warmed_fleet(
    case: Case, budget: Budget, seed: int, **options: Any
) -> tuple[FleetEnv, np.random.Generator]:
    """``case``'s fleet env (``options``: :class:`FleetEnv`'s keywords), reset with ``seed``
    and stepped for ``budget.warmup`` robot-steps after :func:`warm`, and the generator of
    its scenario and actions, which the timed window goes on drawing from."""
    warm()
    rng = np.random.default_rng(seed)
    env = FleetEnv(make_scenario(case, rng), **options)
    env.reset(seed=seed)
    run(env, rng, budget.warmup)
    return env, rng


def measure(case: Case, budget: Budget, seed: int) -> Figure:
    """Step a fleet with random actions; time ``budget.measured`` robot-steps after a warm-up
    (and :func:`warm`)."""
    env, rng = warmed_fleet(case, budget, seed)
    start = time.perf_counter()
    robot_steps, env_steps, resets, moves = run(env, rng, budget.measured)
    seconds = time.perf_counter() - start
    return Figure(case.grid, case.robots, robot_steps, env_steps, resets, moves, seconds)


class DrawnAhead:
    """Uniformly random actions drawn before the timed window, a slice a step: a lighter
    driver than :func:`random_step`'s call to ``rng.integers`` every step (about 13 us here),
    for figures that should hold less of the driver."""

    SIZE = 1 << 20
    """Actions drawn at once; the slices start again at the front when they run out."""

    def __init__(self, rng: np.random.Generator) -> None:
        self.actions: list[int] = rng.integers(0, 2, size=self.SIZE).tolist()
        self.at = 0

    def take(self, n: int) -> list[int]:
        """The next ``n`` actions."""
        at = self.at if self.at + n <= len(self.actions) else 0
        self.at = at + n
        return self.actions[at : at + n]


def run(
    env: FleetEnv,
    rng: np.random.Generator,
    robot_steps: int,
    ahead: DrawnAhead | None = None,
) -> tuple[int, int, int, int]:
    """Step ``env`` until at least ``robot_steps`` robot-steps ran, resetting it whenever every
    robot is done; (robot-steps, env steps, resets, moves). The actions are drawn every step
    from ``rng``, or taken from ``ahead``."""
    done = steps = resets = moves = 0
    while done < robot_steps:
        if not env.agents:
            env.reset()
            resets += 1
        live, moved = random_step(env, rng) if ahead is None else ahead_step(env, ahead)
        done += live
        steps += 1
        moves += moved
    return done, steps, resets, moves


def random_step(env: ParallelEnv, rng: np.random.Generator) -> tuple[int, int]:
    """One ``env.step`` with a uniformly random action for each live robot (drawn with one
    ``rng.integers``); (robots stepped, robots that moved, from the infos)."""
    return _step(env, rng.integers(0, 2, size=len(env.agents)).tolist())


def ahead_step(env: ParallelEnv, ahead: DrawnAhead) -> tuple[int, int]:
    """:func:`random_step` with the actions taken from ``ahead``."""
    return _step(env, ahead.take(len(env.agents)))


def _step(env: ParallelEnv, actions: list[int]) -> tuple[int, int]:
    agents = env.agents
    infos = env.step(dict(zip(agents, actions, strict=True)))[4]
    return len(agents), sum(info["step"] == "move" for info in infos.values())


def table(figures: list[Figure]) -> str:
    """The figures as a fixed-width table, each case against n = 16 on its grid."""
    reference = {f.grid: f.us_per_robot_step for f in figures if f.n == REFERENCE_N}
    lines = [
        f"{'grid':>6} {'n':>4} {'robot-steps/s':>14} {'us/robot-step':>14} "
        f"{'vs n=16':>8} {'moved':>6} {'env steps':>10} {'resets':>7}"
    ]
    for f in figures:
        ratio = f.us_per_robot_step / reference[f.grid] if f.grid in reference else float("nan")
        lines.append(
            f"{f.grid:>6} {f.n:>4} {f.per_second:>14,.0f} {f.us_per_robot_step:>14.1f} "
            f"{ratio:>8.2f} {f.moves / f.robot_steps:>6.0%} {f.env_steps:>10} {f.resets:>7}"
        )
    return "\n".join(lines)


def machine() -> dict[str, Any]:
    """Where the figures were measured."""
    return {
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "python": f"{platform.python_implementation()} {platform.python_version()}",
        "cpus": os.cpu_count(),
    }


def main(argv: list[str] | None = None) -> int:
    """Measure every case, print the table, the command and the machine; 0 on success."""
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks fleet-step", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument("--quick", action="store_true", help="a short smoke run")
    parser.add_argument("--json", metavar="PATH", help="also write the figures as JSON")
    parser.add_argument("--seed", type=int, default=0, help="scenarios, actions, env (0)")
    args = parser.parse_args(argv)
    budget = QUICK if args.quick else FULL
    given = sys.argv[1:] if argv is None else argv
    command = shlex.join(["python", "-m", "benchmarks", "fleet-step", *given])
    figures = []
    for case in CASES:
        figures.append(measure(case, budget, args.seed))
        print(f"  {case.grid} n={case.robots}: {figures[-1].seconds:.1f} s", file=sys.stderr)
    info = machine()
    print(table(figures))
    print(f"\ncommand: {command}")
    print(f"budget: {budget.measured:,} robot-steps timed after {budget.warmup:,} of warm-up")
    print("machine: " + ", ".join(f"{k} {v}" for k, v in info.items()))
    if args.json:
        payload = {
            "command": command,
            "machine": info,
            "budget": asdict(budget),
            "seed": args.seed,
            "figures": [
                {**asdict(f), "per_second": f.per_second, "us_per_robot_step": f.us_per_robot_step}
                for f in figures
            ],
        }
        with open(args.json, "w", encoding="utf-8") as out:
            json.dump(payload, out, indent=2)
            out.write("\n")
    return 0
