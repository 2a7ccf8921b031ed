"""What a run reports: one record per episode, and a training run's summary."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

from arp_agent.world import Cell

Outcome = Literal["success", "depleted", "truncated"]
"""How an episode ended: D reached, battery at 0, or the step cap."""


@dataclass
class EpisodeRecord:
    """One episode of one robot, from the start with a full battery to its end."""

    episode: int
    """1-based index within its training run."""
    outcome: Outcome
    steps: int
    """Decisions taken; every step is one move or one standby at the station (bumps are not)."""
    final_bl: float
    """Battery level when the episode ended, in %."""
    a1: int
    """Steps whose action was a1 (go to D)."""
    a2: int
    """Steps whose action was a2 (go to the station)."""
    total_reward: float
    """Sum of eq 12 rewards over the episode."""
    bumps: int
    """Obstacles discovered by bumping into them."""
    charges: int
    """Arrivals at the station that recharged the battery."""
    trajectory: list[Cell] = field(default_factory=list)
    """Cells occupied, the start first, one per step after it."""
    battery: list[float] = field(default_factory=list)
    """Battery level at the start and after every step."""
    actions: list[int] = field(default_factory=list)
    """Action of every step: 0 = a1, 1 = a2."""

    @property
    def success(self) -> bool:
        """Whether the robot reached D."""
        return self.outcome == "success"


@dataclass
class RunResult:
    """A method run on one scenario with one seed: all episodes, and the paper's summary."""

    method: str
    seed: int
    episodes: list[EpisodeRecord]
    learns: bool
    """Whether the method trains (FQL, QL) or is run as it is."""
    converged: bool
    """Whether it reached the wanted number of successes before the episode cap."""
    table_bytes: int
    """Memory of the learned table (0 for methods without one)."""
    successes_wanted: int = 5

    @property
    def epochs(self) -> int:
        """Episodes run: the paper's "epochs" of Table 2 (meaningful for learners)."""
        return len(self.episodes)

    @property
    def reported(self) -> EpisodeRecord:
        """The episode Tables 3-5 report: the last success (the fifth), else the last episode."""
        wins = [e for e in self.episodes if e.success]
        return wins[-1] if wins else self.episodes[-1]
