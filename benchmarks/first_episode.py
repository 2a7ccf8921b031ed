"""Per-robot cost over the first episode of fresh fleets: the same phase of a run at every n.

The dict-API cases (:mod:`benchmarks.throughput`) time a window after a warm-up. At n = 16 on
64x64 that window spans dozens of episodes, and a robot asks its planner the questions of the
episodes before (the caches are warm); at n = 1,024 it is a part of the first episode, where
every robot is learning its map and most plans are new. Their ratio mixes the fleet size with
the phase of the run. Here every fleet is built fresh and run for one whole episode, until no
robot is left (at most ``max_cycles`` steps): one fleet of 1,024, and fleets of 16 on as many
generated maps as the robot-step budget takes. The ratio of their costs holds the fleet size
only.

``python -m benchmarks.first_episode --robots 1024 --episodes 4`` runs one fleet for several
episodes in a row and prints each one's cost: how much remembered plans save later episodes.
``--split N`` instead runs N fresh fleets for one episode each and splits the cost of a step
between its moves and its other robot-steps (waits, queues, charging) by least squares.
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass

import numpy as np

from benchmarks.fleet_step import Case, Figure, make_scenario, random_step, warm
from fleet.env import FleetEnv


@dataclass(frozen=True)
class FirstEpisodes:
    """How long fresh fleets' first episodes ran."""

    robot_steps: int
    """At least this many robot-steps (whole episodes: the last may overshoot)."""
    max_cycles: int
    """Steps an episode may run: the fleet env's default of 100, or fewer for a quick run."""


FULL = FirstEpisodes(robot_steps=60_000, max_cycles=100)
QUICK = FirstEpisodes(robot_steps=2_000, max_cycles=10)


def to_the_end(case: Case, env: FleetEnv, rng: np.random.Generator) -> Figure:
    """Random steps of ``env`` (a fleet of ``case``) until no robot is left; only the steps
    are timed."""
    robot_steps = env_steps = moves = 0
    start = time.perf_counter()
    while env.agents:
        live, moved = random_step(env, rng)
        robot_steps += live
        env_steps += 1
        moves += moved
    seconds = time.perf_counter() - start
    return Figure(case.grid, case.robots, robot_steps, env_steps, 1, moves, seconds)


def measure(case: Case, budget: FirstEpisodes, seed: int) -> Figure:
    """Fresh fleets of ``case`` (map k from ``seed + k``), one episode each under random
    actions, until ``budget.robot_steps``; only the steps are timed (not building or the
    first reset, nor numba's start, which a process pays once: see :func:`warm`)."""
    warm()
    runs: list[Figure] = []
    while sum(f.robot_steps for f in runs) < budget.robot_steps:
        rng = np.random.default_rng(seed + len(runs))
        env = FleetEnv(make_scenario(case, rng), max_cycles=budget.max_cycles)
        env.reset(seed=seed + len(runs))
        runs.append(to_the_end(case, env, rng))
    return Figure(
        case.grid,
        case.robots,
        sum(f.robot_steps for f in runs),
        sum(f.env_steps for f in runs),
        len(runs),
        sum(f.moves for f in runs),
        sum(f.seconds for f in runs),
    )


def episodes(case: Case, count: int, seed: int) -> list[Figure]:
    """One fleet of ``case`` run for ``count`` episodes in a row (reset between them, the
    planner's caches kept), one figure per episode."""
    warm()
    rng = np.random.default_rng(seed)
    env = FleetEnv(make_scenario(case, rng))
    env.reset(seed=seed)
    figures = []
    for _ in range(count):
        figures.append(to_the_end(case, env, rng))
        env.reset()
    return figures


def cost_split(case: Case, fleets: int, seed: int) -> tuple[float, float, float]:
    """Seconds a move and seconds any other robot-step cost, fitted over every step of
    ``fleets`` fresh fleets' first episodes (each step's time against its two counts, no
    intercept), and the share of robot-steps that moved."""
    warm()
    rows = []
    for k in range(fleets):
        rng = np.random.default_rng(seed + k)
        env = FleetEnv(make_scenario(case, rng))
        env.reset(seed=seed + k)
        while env.agents:
            start = time.perf_counter()
            live, moved = random_step(env, rng)  # the action draw too: a few us in a ms
            rows.append((time.perf_counter() - start, moved, live - moved))
    table = np.array(rows)
    (move, other), *_ = np.linalg.lstsq(table[:, 1:], table[:, 0], rcond=None)
    return float(move), float(other), float(table[:, 1].sum() / table[:, 1:].sum())


def main(argv: list[str] | None = None) -> int:
    """Print the cost of each of a fleet's episodes on 64x64; 0."""
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks.first_episode", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument("--robots", type=int, default=16)
    parser.add_argument("--episodes", type=int, default=4)
    parser.add_argument("--split", type=int, metavar="FLEETS", help="fit move and wait costs")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    case = Case(64, args.robots, obstacles=round(0.2 * 64 * 64), stations=4, chargers=4)
    if args.split:
        move, other, moved = cost_split(case, args.split, args.seed)
        print(
            f"64x64 n={args.robots}, {args.split} fresh fleet(s): {1e6 * move:.1f} us a move, "
            f"{1e6 * other:.1f} us another robot-step, {moved:.0%} moved"
        )
        return 0
    for k, f in enumerate(episodes(case, args.episodes, args.seed), start=1):
        print(
            f"64x64 n={f.n} episode {k}: {f.us_per_robot_step:.1f} us a robot-step "
            f"({f.robot_steps:,} robot-steps, {f.moves / f.robot_steps:.0%} moved)"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
