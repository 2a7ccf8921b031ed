"""The issue's peers (POGEMA 1.4.0, rware 2.0.0), measured on this machine with our driver.

The peers pin libraries our env cannot share an interpreter with (POGEMA 1.4.0 wants
pydantic 1 and gymnasium 0.28), so they live in their own virtual environment and this file
runs there as a script: it imports only the standard library and numpy at the top, and each
peer inside the function that drives it. ``python -m benchmarks --peers PYTHON`` runs it in
that interpreter, in the same run as our figures, and reads its JSON.

    python -m benchmarks.peers --setup .peers       # once: a venv with the pinned peers
    python -m benchmarks --peers .peers/bin/python  # the suite, the peers measured beside it

Each peer steps under a driver written after :func:`benchmarks.fleet_step.run`, with our
fleet env's budget: one ``rng.integers`` a step for the actions of the agents it steps, the
env reset when its episode is over (at the end of that step; ours resets at the start of the
next: the same work in the timed window), the warm-up thrown away, then whole steps until the
robot-step budget or the time limit. A robot-step is one agent in one step's lists (what the
API steps: POGEMA's native lists keep the agents that reached their targets, so its
``active`` count is given too, the robot-steps of agents still on their way, which is how
ours are counted).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, replace
from importlib import metadata
from typing import Any

import numpy as np

PINNED = ("pogema==1.4.0", "rware==2.0.0")
"""What ``--setup`` installs: the issue's versions (POGEMA's PettingZoo class needs no
PettingZoo installed)."""

SEEDS = 1 << 31
"""POGEMA's map seeds are drawn below this, one an episode, from the driver's generator."""

SIZES = (1, 16)
"""The fleet sizes the issue quotes the peers at."""


@dataclass(frozen=True)
class PeerCase:
    """One peer at one fleet size."""

    peer: str
    """``pogema``, ``pogema_pettingzoo`` or ``rware``."""
    n: int


LABELS = {
    "pogema": "POGEMA 1.4.0 (native API, 10x10, density 0.2)",
    "pogema_core": "POGEMA 1.4.0 (the same, no metric wrappers)",
    "pogema_pettingzoo": "POGEMA 1.4.0 (PettingZoo API, same grids)",
    "rware": "rware 2.0.0 (tiny layout)",
}

CASES: tuple[PeerCase, ...] = tuple(PeerCase(peer, n) for peer in LABELS for n in SIZES)


@dataclass(frozen=True)
class PeerRate:
    """What one peer case measured (``error`` set, and nothing else, if it could not run)."""

    peer: str
    n: int
    version: str = ""
    robot_steps: int = 0
    active_robot_steps: int = 0
    """Robot-steps of agents still on their way (POGEMA's native API; else robot_steps)."""
    env_steps: int = 0
    resets: int = 0
    seconds: float = 0.0
    error: str = ""

    @property
    def per_second(self) -> float:
        return self.robot_steps / self.seconds if self.seconds else 0.0


@dataclass(frozen=True)
class Limits:
    """How long one case runs (as :class:`benchmarks.throughput.Limits`)."""

    warmup: int
    measured: int
    seconds: float


FULL = Limits(warmup=5_000, measured=60_000, seconds=10.0)
"""The suite's budget of our fleet env's cases (``benchmarks.suite.FULL.fleet``)."""
QUICK = Limits(warmup=100, measured=2_000, seconds=0.5)


class Stepper:
    """One step of a peer under the driver: ``step(rng)`` returns (robot-steps, active
    robot-steps) and resets the env itself when the episode is over."""

    def step(self, rng: np.random.Generator) -> tuple[int, int]:
        raise NotImplementedError

    resets = 0


def pogema_config(n: int, seed: int, integration: str | None = None) -> Any:
    """The issue's POGEMA grid: 10x10, density 0.2, ``n`` agents, POGEMA's default 64-step
    episodes and metric wrappers (what a user of ``pogema_v0`` gets)."""
    from pogema import GridConfig

    return GridConfig(
        size=10,
        density=0.2,
        num_agents=n,
        max_episode_steps=64,
        seed=seed,
        integration=integration,
    )


class PogemaNative(Stepper):
    """POGEMA's own API: a list of actions in, lists out, every agent every step. Each
    episode is on a new map: POGEMA rebuilds its config's seed's map on every reset, and on
    one map the episodes' lengths, and so the share of resets in a step, are that map's."""

    def __init__(self, n: int, seed: int) -> None:
        self.env = self.made(pogema_config(n, seed))
        self.base = self.env.unwrapped  # (its grid, rebuilt by each reset)
        self.env.reset()
        self.n = n

    @staticmethod
    def made(config: Any) -> Any:
        """The env on ``config``, as ``pogema_v0`` makes it."""
        from pogema import pogema_v0

        return pogema_v0(config)

    def step(self, rng: np.random.Generator) -> tuple[int, int]:
        active = sum(self.base.grid.is_active.values())
        _, _, terminated, truncated, _ = self.env.step(rng.integers(0, 5, size=self.n).tolist())
        if all(terminated) or all(truncated):
            self.base.grid_config.seed = int(rng.integers(SEEDS))
            self.env.reset()
            self.resets += 1
        return self.n, active


class PogemaCore(PogemaNative):
    """:class:`PogemaNative` without the three metric wrappers ``pogema_v0`` adds (ISR, CSR,
    episode length): POGEMA's env and its time limit only, what its own rules cost."""

    @staticmethod
    def made(config: Any) -> Any:
        """POGEMA's env on ``config`` in its time limit, nothing else."""
        from pogema.envs import Pogema
        from pogema.wrappers.multi_time_limit import MultiTimeLimit

        return MultiTimeLimit(Pogema(grid_config=config), config.max_episode_steps)


class PogemaParallel(Stepper):
    """POGEMA's PettingZoo integration: our env's API, dicts by agent name; a new map each
    episode, as :class:`PogemaNative`."""

    def __init__(self, n: int, seed: int) -> None:
        from pogema import pogema_v0

        self.env = pogema_v0(pogema_config(n, seed, "PettingZoo"))
        self.base = self.env.pogema.unwrapped
        self.env.reset()

    def step(self, rng: np.random.Generator) -> tuple[int, int]:
        if not self.env.agents:
            self.base.grid_config.seed = int(rng.integers(SEEDS))
            self.env.reset()
            self.resets += 1
        agents = self.env.agents
        actions = rng.integers(0, 5, size=len(agents)).tolist()
        self.env.step(dict(zip(agents, actions, strict=True)))
        return len(agents), len(agents)


class Rware(Stepper):
    """rware's registered tiny layout for ``n`` agents through gymnasium (its env checker
    off, as one trains with it; on, it costs under 2 %): a tuple of actions in, every agent
    every step."""

    def __init__(self, n: int, seed: int) -> None:
        import gymnasium
        import rware  # noqa: F401  (registers the rware envs)

        self.env = gymnasium.make(f"rware-tiny-{n}ag-v2", disable_env_checker=True)
        self.env.reset(seed=seed)
        self.n = n

    def step(self, rng: np.random.Generator) -> tuple[int, int]:
        _, _, terminated, truncated, _ = self.env.step(
            tuple(rng.integers(0, 5, size=self.n).tolist())
        )
        if terminated or truncated:
            self.env.reset()
            self.resets += 1
        return self.n, self.n


STEPPERS: dict[str, tuple[Callable[[int, int], Stepper], str]] = {
    "pogema": (PogemaNative, "pogema"),
    "pogema_core": (PogemaCore, "pogema"),
    "pogema_pettingzoo": (PogemaParallel, "pogema"),
    "rware": (Rware, "rware"),
}
"""Each peer's stepper and the distribution whose version it reports."""


def drive(stepper: Stepper, rng: np.random.Generator, limits: Limits) -> tuple[int, ...]:
    """Warm ``stepper`` up (for at most ``limits.seconds`` too), then step it until either
    limit; (robot-steps, active robot-steps, env steps, resets, seconds timed)."""
    done = 0
    end = time.perf_counter() + limits.seconds
    while done < limits.warmup and time.perf_counter() < end:
        done += stepper.step(rng)[0]
    resets_before = stepper.resets
    done = active = steps = 0
    start = time.perf_counter()
    end = start + limits.seconds
    while done < limits.measured:
        stepped, on_their_way = stepper.step(rng)
        done += stepped
        active += on_their_way
        steps += 1
        if steps % 64 == 0 and time.perf_counter() > end:
            break
    return done, active, steps, stepper.resets - resets_before, time.perf_counter() - start


def measure(case: PeerCase, limits: Limits, seed: int) -> PeerRate:
    """``case`` measured, or why it could not be (the peer not installed, or failing)."""
    make, distribution = STEPPERS[case.peer]
    try:
        installed = metadata.version(distribution)
    except metadata.PackageNotFoundError:
        return PeerRate(
            case.peer, case.n, error=f"{distribution} is not installed in {sys.executable}"
        )
    try:
        stepper = make(case.n, seed)
        totals = drive(stepper, np.random.default_rng(seed), limits)
    except Exception as error:  # a peer's failure is reported, not raised: the rest still run
        return PeerRate(case.peer, case.n, error=f"{type(error).__name__}: {error}")
    return PeerRate(case.peer, case.n, installed, *totals)


def run_in(python: str, quick: bool, seed: int, timeout: float = 600.0) -> list[PeerRate]:
    """The peers measured by this file run as a script in ``python``; one rate of each case,
    with the error (the interpreter missing, or failing) in each where it could not run."""
    command = [python, os.path.abspath(__file__), "--seed", str(seed)]
    if quick:
        command.append("--quick")
    try:
        done = subprocess.run(command, capture_output=True, text=True, timeout=timeout)
    except (OSError, subprocess.TimeoutExpired) as error:
        return [PeerRate(c.peer, c.n, error=f"{python}: {error}") for c in CASES]
    if done.returncode != 0:
        last = (done.stderr.strip().splitlines() or ["no output"])[-1]
        return [PeerRate(c.peer, c.n, error=f"{python}: {last}") for c in CASES]
    try:  # the last line: a peer may print on its own before it
        rates = [PeerRate(**row) for row in json.loads(done.stdout.strip().splitlines()[-1])]
    except (IndexError, ValueError, TypeError) as error:
        return [
            PeerRate(c.peer, c.n, error=f"{python}: no rates in its output ({error})")
            for c in CASES
        ]
    return [checked(rate) for rate in rates]


def checked(rate: PeerRate) -> PeerRate:
    """``rate``, or, if it measured nothing without saying why, that as its error."""
    if rate.error or (rate.robot_steps > 0 and rate.seconds > 0):
        return rate
    return replace(rate, error=f"measured nothing ({rate.robot_steps} robot-steps)")


def setup(folder: str) -> int:
    """A virtual environment in ``folder`` with the :data:`PINNED` peers; pip's status."""
    import venv

    venv.EnvBuilder(with_pip=True).create(folder)
    python = os.path.join(folder, "Scripts" if os.name == "nt" else "bin", "python")
    status = subprocess.call([python, "-m", "pip", "install", "-q", *PINNED])
    if status == 0:
        print(f"peers installed; measure them with: python -m benchmarks --peers {python}")
    return status


def main(argv: Sequence[str] | None = None) -> int:
    """Measure every case and print them as JSON (or make the peers' venv); 0."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="a smoke run")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--setup", metavar="FOLDER", help=f"make a venv with {', '.join(PINNED)}")
    args = parser.parse_args(argv)
    if args.setup:
        return setup(args.setup)
    limits = QUICK if args.quick else FULL
    rates = [measure(case, limits, args.seed) for case in CASES]
    print()  # (the rates on a line of their own, whatever a peer printed before them)
    print(json.dumps([asdict(r) for r in rates]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
