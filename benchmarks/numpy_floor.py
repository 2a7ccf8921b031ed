"""The numpy floor: one vectorised step over all agents, no dicts, no PettingZoo.

The same moves and observations as :mod:`benchmarks.floor_env`, as whole arrays: an action
array in, observation, reward and truncation arrays out. It is the most any Python env with
one numpy call per step could reach; the gap from it to the dict floor is what the dict API
costs, and the gap from the dict floor to the fleet env is what its rules cost.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from benchmarks.floor_env import MOVES


class NumpyFloor:
    """``robots`` agents on a ``size`` x ``size`` torus, stepped all at once."""

    def __init__(self, robots: int, size: int, max_cycles: int = 100) -> None:
        if robots < 1 or size < 2 or size * size < robots or max_cycles < 1:
            raise ValueError(
                f"need robots >= 1 on size >= 2 cells and max_cycles >= 1, got robots {robots}, "
                f"size {size}, max_cycles {max_cycles}."
            )
        self.robots, self.size, self.max_cycles = robots, size, max_cycles
        self.positions = np.zeros((robots, 2), dtype=np.int64)
        self.cycles = 0
        self._scale = 100.0 / (size - 1)

    def reset(self, rng: np.random.Generator) -> np.ndarray:
        """Distinct start cells drawn from ``rng``; the observations, one row per agent."""
        cells = rng.choice(self.size * self.size, size=self.robots, replace=False)
        self.positions = np.stack([cells // self.size, cells % self.size], axis=1)
        self.cycles = 0
        return self.observe()

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
        """Move every agent by its action (0 or 1); observations, rewards, terminations and
        whether every agent is truncated."""
        self.positions = (self.positions + MOVES[actions]) % self.size
        self.cycles += 1
        rewards = np.zeros(self.robots)
        terminations = np.zeros(self.robots, dtype=bool)
        return self.observe(), rewards, terminations, self.cycles >= self.max_cycles

    def observe(self) -> np.ndarray:
        """x and y scaled to [0, 100], then 100, 0 and 1: the fleet env's observation bounds."""
        observations = np.empty((self.robots, 5), dtype=np.float32)
        observations[:, :2] = self.positions * self._scale
        observations[:, 2:] = (100.0, 0.0, 1.0)
        return observations


@dataclass(frozen=True)
class Measured:
    """Robot-steps timed and the seconds they took."""

    robot_steps: int
    env_steps: int
    seconds: float


def measure(robots: int, size: int, robot_steps: int, seconds: float, seed: int) -> Measured:
    """Random actions (from one seeded generator) for ``robot_steps`` robot-steps or
    ``seconds`` of wall time, whichever ends first, after a short warm-up; reset whenever
    every agent is truncated."""
    rng = np.random.default_rng(seed)
    env = NumpyFloor(robots, size)
    env.reset(rng)
    for _ in range(100):  # warm-up: first calls, caches
        env.step(rng.integers(0, 2, size=robots))
    done = steps = 0
    start = time.perf_counter()
    end = start + seconds
    while done < robot_steps and (steps % 64 or time.perf_counter() < end):
        if env.step(rng.integers(0, 2, size=robots))[3]:
            env.reset(rng)
        done += robots
        steps += 1
    return Measured(done, steps, time.perf_counter() - start)
