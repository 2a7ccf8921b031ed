"""Run or train a method on a fleet through the PettingZoo API only.

One policy object per robot (each with its own generator, drawn from the run's seed as the
single robot's is); learners may share one table (parameter sharing). Every step: each live
robot's policy reads its percept and acts, the env steps, and each policy learns from its own
transition. With one robot and an instant charger this is exactly
:func:`arp_agent.runner.run_method`, record for record.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from arp_agent.policies.base import Policy
from arp_agent.policies.factory import agent_for, make_policy, new_table
from arp_agent.records import EpisodeRecord, Outcome, RunResult
from arp_agent.runner import robot_generators
from fleet.env import FleetEnv
from fleet.scenario import Scenario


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
    """Each robot's record of the last episode."""
    methods: dict[str, str] = field(default_factory=dict)
    """Each robot's method."""

    @property
    def episodes(self) -> int:
        """Episodes the fleet ran."""
        return next(iter(self.robots.values())).epochs

    @property
    def converged(self) -> bool:
        """Whether every robot reached its wanted number of successes."""
        return all(run.converged for run in self.robots.values())


class _Trace:
    """One robot's episode as it happens, becoming an :class:`EpisodeRecord`."""

    def __init__(self, info: dict) -> None:
        self.trajectory = [info["position"]]
        self.battery = [info["battery"]]
        self.actions: list[int] = []
        self.reward = 0.0
        self.bumps = 0
        self.outcome: Outcome = "truncated"
        self.info = info

    def add(self, action: int, reward: float, info: dict, terminated: bool) -> None:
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
            steps=len(self.actions),
            final_bl=self.info["battery"],
            a1=self.actions.count(0),
            a2=self.actions.count(1),
            total_reward=self.reward,
            bumps=self.bumps,
            charges=self.info["arrivals"],
            trajectory=self.trajectory,
            battery=self.battery,
            actions=self.actions,
        )


def run_episode(env: FleetEnv, policies: dict[str, Policy], index: int, seed: int | None) -> dict:
    """One episode of the whole fleet; each robot's :class:`EpisodeRecord`."""
    _, infos = env.reset(seed=seed)
    for policy in policies.values():
        policy.begin_episode()
    traces = {agent: _Trace(infos[agent]) for agent in env.agents}
    percepts = {agent: env.percept(infos[agent]) for agent in env.agents}
    while env.agents:
        actions = {a: policies[a].act(percepts[a]) for a in env.agents}
        _, rewards, terminations, _, infos = env.step(actions)
        for agent, action in actions.items():
            # The percept a robot learns from is the one it acts on next.
            percepts[agent] = env.percept(infos[agent])
            policies[agent].learn(rewards[agent], percepts[agent], terminations[agent])
            traces[agent].add(action, rewards[agent], infos[agent], terminations[agent])
    return {agent: trace.record(index, env.lifelong) for agent, trace in traces.items()}


def make_fleet_policies(
    scenario: Scenario, methods: list[str], seed: int, share: bool
) -> tuple[list[Policy], list]:
    """One policy per robot, with its own generator (the i-th child of the seed); learners of
    one method share a table when ``share``. Also each robot's agent config for its method."""
    agents = [agent_for(m, scenario.agent_for(i)) for i, m in enumerate(methods)]
    tables = {m: new_table(m) for m in set(methods)} if share else {}
    rngs = robot_generators(seed, len(methods))
    policies = [
        make_policy(m, agents[i], rngs[i], shared=tables.get(m)) for i, m in enumerate(methods)
    ]
    return policies, agents


def train(
    scenario: Scenario,
    method: str | None,
    seed: int,
    *,
    share: bool = False,
    max_cycles: int | None = None,
    on_episode: Callable[[int, int, dict[str, EpisodeRecord]], None] | None = None,
) -> FleetRun:
    """Run ``method`` on every robot of ``scenario`` (``None``: each robot's own ``policy``).

    Learners (and ``random``) run episodes until every one of them has ``training.successes``
    successes or ``training.max_episodes`` episodes ran; a fleet of deterministic baselines
    runs one episode. ``share`` gives the learners of one method one table. In lifelong mode a
    robot's episode succeeds when it lasts to the horizon. ``on_episode(index, budget,
    records)`` is called after every episode (progress lines, say).
    """
    n = len(scenario.robots)
    methods = [method] * n if method else [scenario.policy_for(i) for i in range(n)]
    policies_list, agents = make_fleet_policies(scenario, methods, seed, share)
    env = FleetEnv(
        scenario,
        max_cycles=max_cycles,
        route_info=any(p.needs_routes for p in policies_list),
        agents=agents,
    )
    policies = dict(zip(env.possible_agents, policies_list, strict=True))
    learners = [a for a, p in policies.items() if p.stochastic]
    wanted = {a: scenario.training.successes if a in learners else 1 for a in policies}
    budget = scenario.training.max_episodes if learners else 1
    history: dict[str, list[EpisodeRecord]] = {a: [] for a in env.possible_agents}
    wins = dict.fromkeys(env.possible_agents, 0)
    episodes = 0
    records: dict[str, EpisodeRecord] = {}
    while episodes < budget and (episodes == 0 or any(wins[a] < wanted[a] for a in learners)):
        episodes += 1
        records = run_episode(env, policies, episodes, seed if episodes == 1 else None)
        for agent, record in records.items():
            history[agent].append(record)
            wins[agent] += record.success
        if on_episode is not None:
            on_episode(episodes, budget, records)
    robots = {
        agent: RunResult(
            method=methods[i],
            seed=seed,
            episodes=history[agent],
            learns=policies[agent].learns,
            converged=wins[agent] >= wanted[agent],
            table_bytes=policies[agent].table_bytes,
            successes_wanted=wanted[agent],
        )
        for i, agent in enumerate(env.possible_agents)
    }
    by_robot = dict(zip(env.possible_agents, methods, strict=True))
    return FleetRun(method or "mixed", seed, robots, policies, env, records, by_robot)
