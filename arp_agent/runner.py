"""Train or run one method on one single-robot world: the experiment of the paper's section 6."""

from __future__ import annotations

from arp_agent.config import AgentConfig, TrainingConfig
from arp_agent.records import RunResult
from arp_agent.world import World

METHODS: tuple[str, ...] = ("fql", "ql", "fis", "threshold", "reserve", "oracle", "random")
"""Every decision method, the paper's three first."""


def run_method(
    world: World,
    method: str,
    seed: int,
    agent: AgentConfig | None = None,
    training: TrainingConfig | None = None,
) -> RunResult:
    """Run ``method`` on ``world``: learners and ``random`` until ``training.successes``
    successful episodes (or ``training.max_episodes``), deterministic baselines for one episode.
    """
    raise NotImplementedError("being written")
