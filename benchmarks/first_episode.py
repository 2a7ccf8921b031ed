"""Per-robot cost over the first episode of fresh fleets: the same phase of a run at every n.

The dict-API cases (:mod:`benchmarks.throughput`) time a window after a warm-up. At n = 16 on
64x64 that window spans dozens of episodes, and a robot asks its planner the questions of the
episodes before (the caches are warm); at n = 1,024 it is a part of the first episode, where
every robot is learning its map and most plans are new. Their ratio mixes the fleet size with
the phase of the run. Here every fleet is built fresh and run for one whole episode, until no
robot is left (at most ``max_cycles`` steps): one fleet of 1,024, and fleets of 16 on as many
generated maps as the robot-step budget takes. The ratio of their costs holds the fleet size
only.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from benchmarks.fleet_step import Case, Figure, make_scenario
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


def measure(case: Case, budget: FirstEpisodes, seed: int) -> Figure:
    """Fresh fleets of ``case`` (map k from ``seed + k``), one episode each under random
    actions, until ``budget.robot_steps``; only the steps are timed (not building or the
    first reset)."""
    robot_steps = env_steps = fleets = moves = 0
    seconds = 0.0
    while robot_steps < budget.robot_steps:
        rng = np.random.default_rng(seed + fleets)
        env = FleetEnv(make_scenario(case, rng), max_cycles=budget.max_cycles)
        env.reset(seed=seed + fleets)
        fleets += 1
        start = time.perf_counter()
        while env.agents:
            agents = env.agents
            actions = rng.integers(0, 2, size=len(agents)).tolist()
            infos = env.step(dict(zip(agents, actions, strict=True)))[4]
            robot_steps += len(agents)
            env_steps += 1
            moves += sum(info["step"] == "move" for info in infos.values())
        seconds += time.perf_counter() - start
    return Figure(case.grid, case.robots, robot_steps, env_steps, fleets, moves, seconds)
