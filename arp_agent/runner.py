"""Train or run one method on one single-robot world: the experiment of the paper's section 6."""

from __future__ import annotations

import numpy as np

from arp_agent.compiled_episodes import compiled_episodes
from arp_agent.config import AgentConfig, TrainingConfig
from arp_agent.fuzzy import FuzzyRuleBase
from arp_agent.navigation import Navigator
from arp_agent.planner import Planner
from arp_agent.policies.base import Policy
from arp_agent.policies.factory import METHODS, agent_for, make_policy
from arp_agent.records import EpisodeRecord, Outcome, RunResult
from arp_agent.reward import PaperRewards, with_outcome
from arp_agent.world import World

__all__ = ["METHODS", "planner_for", "robot_generators", "run_episode", "run_method"]


def robot_generators(seed: int, n: int) -> list[np.random.Generator]:
    """One independent generator per robot, all from one seed.

    The single robot takes the first of them, so a fleet of one draws exactly the same numbers.
    """
    return [np.random.default_rng(child) for child in np.random.SeedSequence(seed).spawn(n)]


def planner_for(size: int, method: str, agent: AgentConfig, compiled: bool = True) -> Planner:
    """The planner a run of ``method`` with ``agent`` on a ``size`` grid uses (``compiled``:
    see :class:`~arp_agent.planner.Planner`)."""
    config = agent_for(method, agent)
    return Planner(size, config.apf, config.planner, compiled)


def run_episode(
    navigator: Navigator,
    policy: Policy,
    rules: FuzzyRuleBase | PaperRewards,
    max_steps: int,
    index: int,
) -> EpisodeRecord:
    """One episode from the start with a full battery, until D, depletion or ``max_steps``.

    ``rules`` gives eq 12; as :class:`~arp_agent.reward.PaperRewards`, kept from one episode
    to the next, it remembers the rewards it worked out (the same ones, sooner).
    """
    rewards = rules if isinstance(rules, PaperRewards) else PaperRewards(rules)
    config = navigator.config.reward
    navigator.reset()
    policy.begin_episode()
    routes = policy.needs_routes
    percept = navigator.percept(routes)
    trajectory = [navigator.position]
    battery = [navigator.battery.level]
    actions: list[int] = []
    total_reward = 0.0
    bumps = charges = 0
    outcome: Outcome = "truncated"
    # The loop runs a hundred thousand times in a reproduction: its calls are looked up once.
    act, learn, step, perceive = policy.act, policy.learn, navigator.step, navigator.percept
    for _ in range(max_steps):
        action = act(percept)
        result = step(action)
        percept = perceive(routes)
        reward = rewards[percept[:3]]  # eq 12 on (BL, DRD, DRC) after the step
        ended = result.reached or result.depleted
        if ended:
            reward = with_outcome(reward, config, result)
        learn(reward, percept, terminal=ended)
        actions.append(action)
        trajectory.append(navigator.position)
        battery.append(navigator.battery.level)
        total_reward += reward
        bumps += result.bumps
        charges += result.charged
        if ended:
            outcome = "success" if result.reached else "depleted"
            break
    return EpisodeRecord(
        episode=index,
        outcome=outcome,
        steps=len(actions),
        final_bl=navigator.battery.level,
        a1=actions.count(0),
        a2=actions.count(1),
        total_reward=total_reward,
        bumps=bumps,
        charges=charges,
        trajectory=trajectory,
        battery=battery,
        actions=actions,
    )


def run_method(
    world: World,
    method: str,
    seed: int,
    agent: AgentConfig | None = None,
    training: TrainingConfig | None = None,
    planner: Planner | None = None,
    compiled: bool = True,
) -> RunResult:
    """Run ``method`` on ``world`` with one seed.

    Learners and the random policy run episodes until ``training.successes`` successes (or
    ``training.max_episodes``: "not converged"); deterministic baselines run one episode, since
    every further one would be the same. ``planner``: one to share with other runs on the same
    grid (plans are pure, so sharing only saves time); it must be the one the method's agent
    config would build (see :func:`planner_for`). ``compiled``: run FQL, QL and the random
    policy through the compiled loop where it gives the same results
    (:func:`~arp_agent.compiled_episodes.compiled_episodes`), and plan with the compiled
    planner; ``False`` runs the Python loop and, unless ``planner`` is given, the Python
    planner: the reference.
    """
    agent = agent or AgentConfig()
    training = training or TrainingConfig()
    policy = make_policy(method, agent, robot_generators(seed, 1)[0])
    if planner is None and not compiled:  # the reference: no compiled planner either
        planner = planner_for(world.size, method, agent, compiled=False)
    navigator = Navigator(world, agent_for(method, agent), planner)
    rewards = PaperRewards(FuzzyRuleBase(agent.fuzzy))
    episodes: list[EpisodeRecord] = []
    wins = 0
    wanted = training.successes if policy.stochastic else 1
    budget = training.max_episodes if policy.stochastic else 1
    fast = compiled_episodes(navigator, policy, rewards, training.max_steps) if compiled else None
    while wins < wanted and len(episodes) < budget:
        index = len(episodes) + 1
        if fast is not None:
            record = fast.run_episode(index)
        else:
            record = run_episode(navigator, policy, rewards, training.max_steps, index)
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
