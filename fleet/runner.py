"""Run or train a method on a fleet through the PettingZoo API only.

One policy object per robot (each with its own generator, drawn from the run's seed as the
single robot's is); learners may share one table (parameter sharing). Every step: each live
robot's policy reads its percept and acts, the env steps, and each policy learns from its own
transition. With one robot and an instant charger this is exactly
:func:`arp_agent.runner.run_method`, record for record.
"""

from __future__ import annotations

from dataclasses import dataclass

from arp_agent.policies.base import Policy
from arp_agent.policies.factory import agent_for, make_policies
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

    def record(self, index: int) -> EpisodeRecord:
        return EpisodeRecord(
            episode=index,
            outcome=self.outcome,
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
    return {agent: trace.record(index) for agent, trace in traces.items()}


def train(
    scenario: Scenario,
    method: str,
    seed: int,
    *,
    share: bool = False,
    max_cycles: int | None = None,
) -> FleetRun:
    """Run ``method`` on every robot of ``scenario``: learners (and ``random``) until every
    robot has ``training.successes`` successes or ``training.max_episodes`` episodes ran,
    deterministic baselines for one episode. ``share`` gives the learners one table.
    """
    agent = agent_for(method, scenario.agent)
    scenario = scenario.model_copy(update={"agent": agent})
    n = len(scenario.robots)
    policies_list = make_policies(method, agent, robot_generators(seed, n), share)
    env = FleetEnv(
        scenario,
        max_cycles=max_cycles or scenario.training.max_steps,
        route_info=any(p.needs_routes for p in policies_list),
    )
    policies = dict(zip(env.possible_agents, policies_list, strict=True))
    stochastic = policies_list[0].stochastic
    wanted = scenario.training.successes if stochastic else 1
    budget = scenario.training.max_episodes if stochastic else 1
    history: dict[str, list[EpisodeRecord]] = {a: [] for a in env.possible_agents}
    wins = dict.fromkeys(env.possible_agents, 0)
    while min(wins.values()) < wanted and len(history[env.possible_agents[0]]) < budget:
        index = len(history[env.possible_agents[0]]) + 1
        records = run_episode(env, policies, index, seed if index == 1 else None)
        for agent, record in records.items():
            history[agent].append(record)
            wins[agent] += record.success
    robots = {
        agent: RunResult(
            method=method,
            seed=seed,
            episodes=history[agent],
            learns=policies[agent].learns,
            converged=wins[agent] >= wanted,
            table_bytes=policies[agent].table_bytes,
            successes_wanted=wanted,
        )
        for agent in env.possible_agents
    }
    return FleetRun(method, seed, robots)
