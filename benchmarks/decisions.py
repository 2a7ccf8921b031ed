"""Robot-decisions per second of FQL: ``act`` then ``learn`` for every robot of a step.

The percepts are real ones: transitions recorded from a fleet env run with random actions
(what each robot saw, the reward it got, what it saw next, whether it finished), replayed in
a loop. The timed loop holds only the policies' work: per robot, ``act(percept)``,
``learn(reward, next_percept, terminal)`` and ``begin_episode()`` after a terminal one; not
the env, not building percepts from infos, not the actions dict. Policies come from
:func:`arp_agent.policies.factory.make_policies`, one generator per robot from the seed, with
a table each or one shared table. The fuzzy rule base caches firing rules per exact input, and
a recorded run repeats inputs (robots on a grid see the same distances again), so a case on
uniform random inputs, which never repeat, is measured too: that is the cache-cold cost.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from arp_agent.config import AgentConfig
from arp_agent.policies.base import Percept, Policy
from arp_agent.policies.factory import make_policies
from arp_agent.runner import robot_generators
from benchmarks.fleet_step import Case, make_scenario
from fleet.env import FleetEnv

Transition = tuple[Percept, float, Percept, bool]
"""(percept acted on, reward, next percept, terminal)."""


@dataclass(frozen=True)
class Decisions:
    """What one case measured."""

    label: str
    robots: int
    decisions: int
    seconds: float

    @property
    def per_second(self) -> float:
        return self.decisions / self.seconds


def record(case: Case, env_steps: int, seed: int) -> list[list[Transition]]:
    """Each robot's transitions over ``env_steps`` steps of the fleet env under random actions
    (the env reset whenever every robot is done), in order."""
    rng = np.random.default_rng(seed)
    env = FleetEnv(make_scenario(case, rng))
    streams: dict[str, list[Transition]] = {a: [] for a in env.possible_agents}
    _, infos = env.reset(seed=seed)
    seen = {a: env.percept(infos[a]) for a in env.agents}
    for _ in range(env_steps):
        if not env.agents:
            _, infos = env.reset()
            seen = {a: env.percept(infos[a]) for a in env.agents}
        agents = env.agents
        actions = dict(zip(agents, rng.integers(0, 2, size=len(agents)).tolist(), strict=True))
        _, rewards, terminations, _, infos = env.step(actions)
        for agent in agents:
            after = env.percept(infos[agent])
            streams[agent].append((seen[agent], rewards[agent], after, terminations[agent]))
            seen[agent] = after
    return [streams[a] for a in env.possible_agents]


def uniform(robots: int, length: int, rng: np.random.Generator) -> list[list[Transition]]:
    """Transitions on BL, DRD, DRC drawn uniformly in [0, 100] (no input repeats), rewards in
    [-1, 1], one in a hundred terminal."""
    streams = []
    for _ in range(robots):
        inputs = rng.uniform(0.0, 100.0, size=(length + 1, 3)).tolist()
        percepts = [Percept(bl, drd, drc, False, 1.0) for bl, drd, drc in inputs]
        rewards = rng.uniform(-1.0, 1.0, size=length).tolist()
        ends = (rng.random(length) < 0.01).tolist()
        streams.append(list(zip(percepts[:-1], rewards, percepts[1:], ends, strict=True)))
    return streams


def steps_of(streams: list[list[Transition]], length: int) -> list[tuple[Transition, ...]]:
    """``length`` steps, each one transition per robot; a robot's stream replays from its
    start when it runs out."""
    return [tuple(s[t % len(s)] for s in streams) for t in range(length)]


def measure(
    label: str,
    steps: list[tuple[Transition, ...]],
    share: bool,
    limits: tuple[int, float],
    seed: int,
) -> Decisions:
    """FQL act + learn for every robot of each step in ``steps`` (cycled), up to ``limits`` =
    (decisions, seconds), after one pass of warm-up over the first hundred steps."""
    robots = len(steps[0])
    policies = make_policies("fql", AgentConfig(), robot_generators(seed, robots), share)
    for policy in policies:
        policy.begin_episode()
    decide(policies, steps[:100])
    most, seconds = limits
    done, start = 0, time.perf_counter()
    end = start + seconds
    while done < most and time.perf_counter() < end:
        # A few hundred steps per chunk: the clock is read often enough to stop in time.
        chunk = steps[: max(1, min(len(steps), 256, (most - done) // robots))]
        decide(policies, chunk)
        done += robots * len(chunk)
    return Decisions(label, robots, done, time.perf_counter() - start)


def decide(policies: list[Policy], steps: list[tuple[Transition, ...]]) -> None:
    """The timed work: every robot's act and learn, step after step."""
    for step in steps:
        for policy, (percept, reward, after, terminal) in zip(policies, step, strict=True):
            policy.act(percept)
            policy.learn(reward, after, terminal)
            if terminal:
                policy.begin_episode()
