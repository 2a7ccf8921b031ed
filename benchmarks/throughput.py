"""Robot-steps per second through the PettingZoo dict API, bounded in time as well as steps.

The fleet env and the dict floor are driven by the same loop, :func:`benchmarks.fleet_step.run`
(random actions from one seeded generator, the actions dict built, moves counted from the
infos), so the driver's own cost is in both figures. At n = 16 on 10x10 it is about half of
the floor's, which makes their ratio smaller than the envs' own: with ``ahead`` the actions
are drawn before the timed window, which takes the draw, the driver's largest part, out of
both. Each case stops at its robot-step budget or its time limit, whichever comes first, so
that a slow env bounds the suite's run time instead of stretching it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np
from pettingzoo import ParallelEnv

from benchmarks.fleet_step import Case, DrawnAhead, Figure, make_scenario, random_step, run, warm
from benchmarks.floor_env import FloorEnv, InfoKind
from fleet.env import FleetEnv


@dataclass(frozen=True)
class Limits:
    """How long one case runs."""

    warmup: int
    """Robot-steps run and thrown away first (imports, first plans, caches)."""
    measured: int
    """Robot-steps timed at most."""
    seconds: float
    """Wall time timed at most (checked between chunks of at least one env step)."""


@dataclass(frozen=True)
class Rate(Figure):
    """What one case measured: :class:`benchmarks.fleet_step.Figure`'s figures, and which
    env and how long building it took."""

    env: str
    """``fleet``, ``floor``, or the floor replaying a fleet's robots leaving (``floor,
    replayed``), with the fleet env's infos too (``floor, replayed, fleet infos``)."""
    build_seconds: float
    """Building the env and the first reset (not in ``seconds``)."""


def drive(
    env: ParallelEnv, rng: np.random.Generator, limits: Limits, ahead: bool = False
) -> tuple[int, ...]:
    """Warm ``env`` up, then step it in chunks until either limit; the totals of
    :func:`~benchmarks.fleet_step.run` and the seconds timed. ``ahead``: the actions are
    drawn before the timed window (:class:`~benchmarks.fleet_step.DrawnAhead`)."""
    pool = DrawnAhead(rng) if ahead else None
    run(env, rng, limits.warmup, pool)
    # Chunks of about a thousand robot-steps: the clock is read rarely at small n, and at
    # least once per env step at large n.
    chunk = max(len(env.possible_agents), 1_000)
    totals = [0, 0, 0, 0]
    start = time.perf_counter()
    end = start + limits.seconds
    while totals[0] < limits.measured and time.perf_counter() < end:
        part = run(env, rng, min(chunk, limits.measured - totals[0]), pool)
        totals = [t + p for t, p in zip(totals, part, strict=True)]
    return (*totals, time.perf_counter() - start)


def measure_fleet(case: Case, limits: Limits, seed: int, ahead: bool = False) -> Rate:
    """The fleet env on ``case``'s generated scenario, as :func:`benchmarks.fleet_step.measure`
    builds it (same scenario and generator for the same seed), within ``limits``; ``ahead``:
    the actions drawn before the timed window. After :func:`~benchmarks.fleet_step.warm`."""
    env, rng, built = built_fleet(case, seed)
    return timed("fleet", case, env, rng, limits, built, ahead)


def measure_floor(
    case: Case,
    limits: Limits,
    seed: int,
    max_cycles: int = 100,
    ahead: bool = False,
    infos: InfoKind = "step",
    episodes: list[list[int]] | None = None,
) -> Rate:
    """The dict floor with ``case``'s fleet size and grid side (it ignores the rest), truncated
    after ``max_cycles`` as the fleet env's default episode is, within ``limits``; ``ahead``:
    the actions drawn before the timed window; ``infos`` and ``episodes`` (agents leaving as
    a recorded fleet's: :func:`live_robots`): :class:`FloorEnv`'s. After
    :func:`~benchmarks.fleet_step.warm`."""
    env, rng, built = built_floor(case, seed, max_cycles, infos, episodes)
    name = ", ".join(
        [
            "floor",
            *(["replayed"] if episodes else []),
            *([f"{infos} infos"] if infos != "step" else []),
        ]
    )
    return timed(name, case, env, rng, limits, built, ahead)


def live_robots(case: Case, limits: Limits, seed: int) -> list[list[int]]:
    """The live robots of each step of the fleet env of :func:`measure_fleet`, by episode,
    over whole episodes after its warm-up until ``limits.measured`` robot-steps (the same
    robots and actions as its timed window, give or take the episodes cut at its ends)."""
    env, rng, _ = built_fleet(case, seed)
    run(env, rng, limits.warmup)
    while env.agents:  # to the end of the episode the warm-up stopped in
        random_step(env, rng)
    episodes: list[list[int]] = []
    done = 0
    while done < limits.measured or env.agents:
        if not env.agents:
            env.reset()
            episodes.append([])
        episodes[-1].append(len(env.agents))
        done += len(env.agents)
        random_step(env, rng)
    return episodes


def measure_pairs(
    case: Case, fleet: Limits, floor: Limits, seed: int, pairs: int
) -> list[tuple[Rate, Rate]]:
    """``pairs`` windows of the fleet env, each followed at once by one of the floor, both
    envs built once as :func:`measure_fleet` and :func:`measure_floor` build them and warmed
    up before the first pair only: the ratio of each pair is measured under the same load,
    and their spread shows how much of a single ratio is the machine's noise."""
    fleet_env, fleet_rng, fleet_built = built_fleet(case, seed)
    floor_env, floor_rng, floor_built = built_floor(case, seed)
    measured = []
    for k in range(pairs):
        if k:
            fleet, floor = (replace(limits, warmup=0) for limits in (fleet, floor))
        measured.append(
            (
                timed("fleet", case, fleet_env, fleet_rng, fleet, fleet_built),
                timed("floor", case, floor_env, floor_rng, floor, floor_built),
            )
        )
    return measured


def built_fleet(case: Case, seed: int) -> tuple[FleetEnv, np.random.Generator, float]:
    """The fleet env of :func:`measure_fleet`, reset, its generator and its build time."""
    warm()
    rng = np.random.default_rng(seed)
    start = time.perf_counter()
    env = FleetEnv(make_scenario(case, rng))
    env.reset(seed=seed)
    return env, rng, time.perf_counter() - start


def built_floor(
    case: Case,
    seed: int,
    max_cycles: int = 100,
    infos: InfoKind = "step",
    episodes: list[list[int]] | None = None,
) -> tuple[FloorEnv, np.random.Generator, float]:
    """The floor env of :func:`measure_floor`, reset, its generator and its build time."""
    warm()
    rng = np.random.default_rng(seed)
    start = time.perf_counter()
    env = FloorEnv(case.robots, case.size, max_cycles, infos=infos, episodes=episodes)
    env.reset(seed=seed)
    return env, rng, time.perf_counter() - start


def timed(
    name: str,
    case: Case,
    env: ParallelEnv,
    rng: np.random.Generator,
    limits: Limits,
    built: float,
    ahead: bool = False,
) -> Rate:
    """:func:`drive` ``env`` within ``limits``, as the rate of env ``name`` on ``case``."""
    steps, env_steps, resets, moves, seconds = drive(env, rng, limits, ahead)
    return Rate(case.grid, case.robots, steps, env_steps, resets, moves, seconds, name, built)
