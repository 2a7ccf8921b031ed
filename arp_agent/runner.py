"""Train or run one method on one single-robot world: the experiment of the paper's section 6.

The robot is a :class:`~arp_agent.single_robot.SingleRobot`: a fleet of one on the core's
arrays, stepped by the same rules as a fleet's robots, its episodes run compiled.
"""

from __future__ import annotations

import numpy as np

from arp_agent.config import AgentConfig, TrainingConfig
from arp_agent.policies.factory import METHODS, agent_for, make_policy
from arp_agent.records import EpisodeRecord, ReportedLists, RunResult
from arp_agent.single_robot import SingleRobot
from arp_agent.world import World

__all__ = ["METHODS", "SingleRobot", "robot_generators", "run_method"]


def robot_generators(seed: int, n: int) -> list[np.random.Generator]:
    """One independent generator per robot, all from one seed.

    The single robot takes the first of them, so a fleet of one draws exactly the same numbers.
    """
    return [np.random.default_rng(child) for child in np.random.SeedSequence(seed).spawn(n)]


def run_method(
    world: World,
    method: str,
    seed: int,
    agent: AgentConfig | None = None,
    training: TrainingConfig | None = None,
) -> RunResult:
    """Run ``method`` on ``world`` with one seed.

    Learners and the random policy run episodes until ``training.successes`` successes (or
    ``training.max_episodes``: "not converged"); deterministic baselines run one episode, since
    every further one would be the same.
    """
    agent = agent or AgentConfig()
    training = training or TrainingConfig()
    policy = make_policy(method, agent, robot_generators(seed, 1)[0])
    robot = SingleRobot(world, agent_for(method, agent))
    episodes: list[EpisodeRecord] = []
    kept = ReportedLists()  # (the fleet's runs keep the same lists: records stay comparable)
    wins = 0
    wanted = training.successes if policy.stochastic else 1
    budget = training.max_episodes if policy.stochastic else 1
    while wins < wanted and len(episodes) < budget:
        record = robot.run_episode(policy, training.max_steps, len(episodes) + 1)  # type: ignore[arg-type]
        episodes.append(record)
        kept.add(record)
        wins += record.success
    return RunResult(
        method=method,
        seed=seed,
        episodes=episodes,
        learns=policy.learns,
        converged=wins >= wanted,
        table_bytes=policy.table_bytes,
        successes_wanted=wanted,
        tied=policy.tied,
    )
