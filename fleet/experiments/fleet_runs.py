"""Run or train a method on a fleet through the PettingZoo API only.

One policy per robot, each with its own generator; learners may share one table. With one robot
and an instant charger this is exactly :func:`arp_agent.runner.run_method`, record for record.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from arp_agent.policies.base import Policy
from arp_agent.policies.factory import METHODS, agent_for, fleet_policies
from arp_agent.records import EpisodeRecord, Outcome, ReportedLists, RunResult
from arp_agent.runner import robot_generators
from fleet.env import FleetEnv, load_scenario
from fleet.scenario.model import Scenario
from fleet.scheduling.reservation import ReservationPlanner

Actor = Callable[[dict[str, np.ndarray], dict[str, dict]], dict[str, int]]
"""Any controller of the fleet: the live robots' observations and infos in, their actions out."""

JOINT_METHODS: dict[str, Callable[[FleetEnv], Actor]] = {"reservation": ReservationPlanner}
"""Methods that control the whole fleet at once (an :data:`Actor` built for the env)."""
FLEET_METHODS: tuple[str, ...] = (*METHODS, *JOINT_METHODS)
"""Every method a fleet runs: one policy a robot (``METHODS``), or a joint one."""


@dataclass
class FleetRun:
    """One method on one fleet scenario with one seed."""

    method: str
    seed: int
    robots: dict[str, RunResult]
    """Each robot's episodes, in the single robot's terms."""
    policies: dict[str, Policy]
    """Each robot's policy as training left it (tables, counters, generators)."""
    env: FleetEnv | None = field(default=None, repr=False)
    """The env as the last episode left it: its stations hold that episode's statistics."""
    last: dict[str, EpisodeRecord] = field(default_factory=dict)
    methods: dict[str, str] = field(default_factory=dict)

    @property
    def episodes(self) -> int:
        return next(iter(self.robots.values())).epochs

    @property
    def converged(self) -> bool:
        """Whether every robot reached its wanted number of successes."""
        return all(run.converged for run in self.robots.values())


class EpisodeTrace:
    """One robot's episode as it happens, becoming an :class:`EpisodeRecord`; its per-step
    lists (trajectory, battery, actions) only if ``lists``, else counts alone (memory that does
    not grow with the episode)."""

    def __init__(self, info: dict, lists: bool = True) -> None:
        self.lists = lists
        self.trajectory = [info["position"]] if lists else []
        self.battery = [info["battery"]] if lists else []
        self.actions: list[int] = []
        self.steps = self.a1 = self.a2 = 0
        self.reward, self.bumps = 0.0, 0
        self.outcome: Outcome = "truncated"
        self.info = info

    def add(self, action: int, reward: float, info: dict, terminated: bool) -> None:
        self.steps += 1
        self.a1 += action == 0
        self.a2 += action == 1
        if self.lists:
            self.actions.append(action)
            self.trajectory.append(info["position"])
            self.battery.append(info["battery"])
        self.reward += reward
        self.bumps += info["bumps"]
        self.info = info
        if terminated:
            self.outcome = "success" if info["status"] == "done" else "depleted"

    def record(self, index: int, lifelong: bool) -> EpisodeRecord:
        # A lifelong episode has no end at D: lasting to the horizon is its success.
        survived = lifelong and self.outcome == "truncated"
        return EpisodeRecord(
            episode=index,
            outcome="success" if survived else self.outcome,
            steps=self.steps,
            final_bl=self.info["battery"],
            a1=int(self.a1),
            a2=int(self.a2),
            total_reward=self.reward,
            bumps=self.bumps,
            charges=self.info["arrivals"],
            trajectory=self.trajectory,
            battery=self.battery,
            actions=self.actions,
        )


def _traces(infos: dict, agents: list[str], traces: bool) -> dict[str, EpisodeTrace]:
    return {agent: EpisodeTrace(infos[agent], lists=traces) for agent in agents}


PROGRESS_TICKS = 10_000
"""An episode's ``on_tick`` is called every this many ticks (a long one shows it is going)."""

Ticker = Callable[[int], None]
"""Called with the ticks of the episode under way, every :data:`PROGRESS_TICKS`."""


def policy_episode(
    env: FleetEnv,
    policies: dict[str, Policy],
    index: int,
    seed: int | None,
    *,
    traces: bool = True,
    on_tick: Ticker | None = None,
) -> dict:
    """One episode of the whole fleet; each robot's :class:`EpisodeRecord` (with its
    trajectory, battery and actions if ``traces``, and the stations with every visit's record:
    else memory does not grow with the steps); ``on_tick`` as :data:`Ticker` says."""
    env.visit_records = traces
    _, infos = env.reset(seed=seed)
    for policy in policies.values():
        policy.begin_episode()
    kept = _traces(infos, env.agents, traces)
    percepts = {agent: env.percept(infos[agent]) for agent in env.agents}
    ticks = 0
    while env.agents:
        actions = {a: policies[a].act(percepts[a]) for a in env.agents}
        _, rewards, terminations, _, infos = env.step(actions)
        ticks += 1
        if on_tick is not None and ticks % PROGRESS_TICKS == 0:
            on_tick(ticks)
        for agent, action in actions.items():
            # The percept a robot learns from is the one it acts on next.
            percepts[agent] = env.percept(infos[agent])
            policies[agent].learn(rewards[agent], percepts[agent], terminations[agent])
            kept[agent].add(action, rewards[agent], infos[agent], terminations[agent])
    return {agent: trace.record(index, env.lifelong) for agent, trace in kept.items()}


def play_episode(
    env: FleetEnv,
    actor: Actor,
    index: int,
    seed: int | None,
    *,
    traces: bool = True,
    on_tick: Ticker | None = None,
) -> dict:
    """One episode of the fleet under ``actor``; each robot's :class:`EpisodeRecord` (its
    per-step lists and the stations' visit records only if ``traces``); ``on_tick`` as
    :data:`Ticker` says."""
    env.visit_records = traces
    observations, infos = env.reset(seed=seed)
    kept = _traces(infos, env.agents, traces)
    ticks = 0
    while env.agents:
        live = env.agents  # the step's dicts also hold the robots that finished on it
        actions = actor({a: observations[a] for a in live}, {a: infos[a] for a in live})
        observations, rewards, terminations, _, infos = env.step(actions)
        ticks += 1
        if on_tick is not None and ticks % PROGRESS_TICKS == 0:
            on_tick(ticks)
        for agent, action in actions.items():
            kept[agent].add(int(action), rewards[agent], infos[agent], terminations[agent])
    return {agent: trace.record(index, env.lifelong) for agent, trace in kept.items()}


def make_fleet_policies(
    scenario: Scenario, methods: list[str], seed: int, share: bool
) -> tuple[list[Policy], list]:
    """One policy per robot, with its own generator (the i-th child of the seed); learners of
    one method share a table when ``share``. Also each robot's agent config for its method."""
    agents = [agent_for(m, scenario.agent_for(i)) for i, m in enumerate(methods)]
    return fleet_policies(methods, agents, robot_generators(seed, len(methods)), share), agents


class Training:
    """``method`` on every robot of ``scenario``, one episode at a time: :func:`train`'s loop as
    an object, to stop between episodes, save (:mod:`fleet.experiments.checkpoint`), carry on."""

    def __init__(
        self,
        scenario: Scenario | str | Path | dict[str, Any],
        method: str | None,
        seed: int,
        *,
        share: bool = False,
        max_cycles: int | None = None,
        traces: bool = True,
    ) -> None:
        scenario = load_scenario(scenario)
        n = len(scenario.robots)
        self.scenario, self.method, self.seed, self.share = scenario, method, seed, share
        self.max_cycles = max_cycles
        """The ``max_cycles`` asked for (None: the scenario's)."""
        self.traces = traces
        """Whether records keep their per-step lists (trajectory, battery, actions): each
        robot's newest episode and last success (:class:`~arp_agent.records.ReportedLists`; earlier
        ones lose theirs). False (what ``fleet train``, which
        reads none, may set at any time): no lists, and memory that does not grow with the
        episodes' steps."""
        self.on_tick: Ticker | None = None
        """Told the ticks of a long episode under way (:data:`Ticker`), for progress."""
        self.methods = [method] * n if method else [scenario.policy_for(i) for i in range(n)]
        self.planner: Actor | None = None
        """The joint controller of a method of :data:`JOINT_METHODS` (None: one policy a robot)."""
        if method in JOINT_METHODS:
            self.env = FleetEnv(scenario, max_cycles=max_cycles, route_info=True)
            self.planner, self.policies = JOINT_METHODS[method](self.env), {}
        else:
            policies, agents = make_fleet_policies(scenario, self.methods, seed, share)
            routes = any(p.needs_routes for p in policies)
            self.env = FleetEnv(scenario, max_cycles=max_cycles, route_info=routes, agents=agents)
            self.policies = dict(zip(self.env.possible_agents, policies, strict=True))
        self.learners = [a for a, p in self.policies.items() if p.stochastic]
        """Robots whose episodes can differ: they run until their successes."""
        wanted = scenario.training.successes
        self.wanted = {a: wanted if a in self.learners else 1 for a in self.env.possible_agents}
        self.budget = scenario.training.max_episodes if self.learners else 1
        """Episodes :func:`train` runs at most."""
        self.history: dict[str, list[EpisodeRecord]] = {a: [] for a in self.env.possible_agents}
        self._lists = {a: ReportedLists() for a in self.env.possible_agents}
        self.wins = dict.fromkeys(self.env.possible_agents, 0)
        """Successful episodes of each robot so far."""
        self.episodes = 0
        self.last: dict[str, EpisodeRecord] = {}

    @property
    def finished(self) -> bool:
        """Whether :func:`train` stops here: budget spent, or every learner has its successes."""
        done = self.episodes > 0 and all(self.wins[a] >= self.wanted[a] for a in self.learners)
        return self.episodes >= self.budget or done

    def run_episode(self) -> dict[str, EpisodeRecord]:
        """One more episode, each robot's record; the env is seeded at the first one only."""
        self.episodes += 1
        seed = self.seed if self.episodes == 1 else None
        options = {"traces": self.traces, "on_tick": self.on_tick}
        if self.planner is not None:
            self.last = play_episode(self.env, self.planner, self.episodes, seed, **options)
        else:
            self.last = policy_episode(self.env, self.policies, self.episodes, seed, **options)
        for agent, record in self.last.items():
            self.history[agent].append(record)
            self._lists[agent].add(record)
            self.wins[agent] += record.success
        return self.last

    def result(self) -> FleetRun:
        robots = {
            agent: RunResult(
                method=self.methods[i],
                seed=self.seed,
                episodes=self.history[agent],
                learns=agent in self.policies and self.policies[agent].learns,
                converged=self.wins[agent] >= self.wanted[agent],
                table_bytes=self.policies[agent].table_bytes if agent in self.policies else 0,
                successes_wanted=self.wanted[agent],
                tied=getattr(self.policies.get(agent), "tied", 0.0),
            )
            for i, agent in enumerate(self.env.possible_agents)
        }
        by_robot = dict(zip(self.env.possible_agents, self.methods, strict=True))
        return FleetRun(
            self.method or "mixed", self.seed, robots, self.policies, self.env, self.last, by_robot
        )


def train(
    scenario: Scenario | str | Path | dict[str, Any],
    method: str | None,
    seed: int,
    *,
    share: bool = False,
    max_cycles: int | None = None,
    traces: bool = True,
) -> FleetRun:
    """Run ``method`` on every robot of ``scenario`` (``None``: each robot's own ``policy``):
    learners (and ``random``) until each has ``training.successes`` successes or
    ``training.max_episodes`` ran, deterministic baselines one episode. ``share`` gives the
    learners of one method one table; ``traces``: as :attr:`Training.traces`."""
    training = Training(scenario, method, seed, share=share, max_cycles=max_cycles, traces=traces)
    while not training.finished:
        training.run_episode()
    return training.result()
