"""Train or run one method on one single-robot world: the experiment of the paper's section 6.

The robot is a fleet of one on the core's arrays (:mod:`arp_agent.core`), stepped by the
same rules as a fleet's robots, its episodes run compiled (:func:`~arp_agent.core.episode.
run_steps`) a thousand steps a call.
"""

from __future__ import annotations

import numpy as np

from arp_agent.config import AgentConfig, TrainingConfig
from arp_agent.core.episode import EPISODE, LOG, OUTCOMES, RUNNING, begin, run_steps
from arp_agent.core.robots import ROBOT, configure
from arp_agent.core.routes import new_cache
from arp_agent.core.world_arrays import world_arrays
from arp_agent.policies.base import Method
from arp_agent.policies.factory import METHODS, agent_for, make_policy
from arp_agent.records import EpisodeRecord, RunResult
from arp_agent.world import World

__all__ = ["METHODS", "SingleRobot", "robot_generators", "run_method"]

LOG_STEPS = 1024
"""Steps an episode's log starts with room for (it doubles when full)."""


def robot_generators(seed: int, n: int) -> list[np.random.Generator]:
    """One independent generator per robot, all from one seed.

    The single robot takes the first of them, so a fleet of one draws exactly the same numbers.
    """
    return [np.random.default_rng(child) for child in np.random.SeedSequence(seed).spawn(n)]


class SingleRobot:
    """One robot in a :class:`World`, with the paper's instant recharge at its station."""

    def __init__(self, world: World, agent: AgentConfig) -> None:
        size = world.size
        self.world = world
        self.arrays = world_arrays(size, world.obstacles, [(agent.apf, agent.planner)], [agent.fuzzy])
        self.robots = np.zeros(1, ROBOT)
        robot = self.robots[0]
        number = self.number
        configure(robot, agent, (number(world.start), number(world.destination), number(world.station)))
        robot["instant_charge"] = True
        self.known = np.zeros((1, size * size), np.bool_)
        self.cache = new_cache(size * size)
        self._log = np.zeros(1 + LOG_STEPS, LOG)
        self._episode = np.zeros(1, EPISODE)
        self._cells = [(x, y) for x in range(size) for y in range(size)]

    def number(self, cell: tuple[int, int]) -> int:
        """A cell's number."""
        return cell[0] * self.world.size + cell[1]

    def run_episode(self, policy: Method, max_steps: int, index: int) -> EpisodeRecord:
        """Episode ``index`` of ``policy``: from the start with a full battery, until D,
        depletion or ``max_steps``."""
        learner, table, _ = policy.arrays
        episode = self._episode
        episode[0]["max_steps"] = max_steps
        begin(self.robots, self.known, self.arrays, learner, self._log, episode)
        log = self._log
        while episode[0]["outcome"] == RUNNING:
            if episode[0]["steps"] == len(log) - 1:
                log = self._log = np.concatenate((log, np.zeros(len(log), LOG)))
            each = policy.draws_each
            if each:
                policy.draws.ensure(each)  # type: ignore[attr-defined]
                policy.draws.taken_elsewhere()  # type: ignore[attr-defined]
            draws = policy.arrays[2]
            run_steps(
                self.robots, self.known, self.arrays, self.cache, (learner, table, draws, each),
                log, episode,
            )  # fmt: skip
        return self._record(episode[0], index)

    def _record(self, episode: np.void, index: int) -> EpisodeRecord:
        steps = int(episode["steps"])
        rows = self._log[: steps + 1]
        actions = rows["action"][1:].tolist()
        return EpisodeRecord(
            episode=index,
            outcome=OUTCOMES[int(episode["outcome"])],  # type: ignore[arg-type]
            steps=steps,
            final_bl=float(rows["level"][-1]),
            a1=actions.count(0),
            a2=actions.count(1),
            total_reward=float(episode["reward"]),
            bumps=int(episode["bumps"]),
            charges=int(episode["charges"]),
            trajectory=[self._cells[c] for c in rows["cell"].tolist()],
            battery=rows["level"].tolist(),
            actions=actions,
        )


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
    wins = 0
    wanted = training.successes if policy.stochastic else 1
    budget = training.max_episodes if policy.stochastic else 1
    while wins < wanted and len(episodes) < budget:
        record = robot.run_episode(policy, training.max_steps, len(episodes) + 1)  # type: ignore[arg-type]
        episodes.append(record)
        wins += record.success
    return RunResult(
        method=method,
        seed=seed,
        episodes=episodes,
        learns=policy.learns,
        converged=wins >= wanted,
        table_bytes=policy.table_bytes,
        successes_wanted=wanted,
    )
