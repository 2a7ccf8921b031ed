"""What a run reports: one record per episode, and a training run's summary."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Literal

from arp_agent.world import Cell

Outcome = Literal["success", "depleted", "truncated", "at_station"]
"""How an episode ended: D reached, battery at 0, the step cap, or at the station (when
arriving there ends an episode as a failure: ``AgentConfig.charger_ends``)."""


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
    tied: float = 0.0
    """Of the run's decisions, those taken on tied values: QL's in states whose two Q were
    equal, FQL's as the rule weight on rules whose two q were (0 for the other methods)."""
    dropped: int = 0
    """Episodes run but no longer in :attr:`episodes` (see :meth:`reported_only`)."""
    reward: float | None = None
    """Reward summed over every episode run, once :attr:`episodes` no longer holds them all."""
    steps_run: int | None = None
    """Steps summed over every episode run, once :attr:`episodes` no longer holds them all."""

    @property
    def decisions(self) -> int:
        """Steps (decisions) of every episode of the run."""
        return sum(e.steps for e in self.episodes) if self.steps_run is None else self.steps_run

    @property
    def tied_share(self) -> float:
        """:attr:`tied` over the run's :attr:`decisions`: 1.0, every one was tied."""
        return self.tied / self.decisions if self.decisions else 0.0

    @property
    def epochs(self) -> int:
        """Episodes run: the paper's "epochs" of Table 2 (meaningful for learners)."""
        return self.dropped + len(self.episodes)

    @property
    def run_reward(self) -> float:
        """Reward summed over every episode of the run (in episode order)."""
        return sum(e.total_reward for e in self.episodes) if self.reward is None else self.reward

    def reported_only(self) -> RunResult:
        """The run with only its reported and newest episodes, its other episodes counted in
        :attr:`epochs` and :attr:`run_reward`: what a reproduction's tables and figures read,
        in memory that does not grow with the episodes the run took."""
        reported, newest = self.reported, self.episodes[-1]
        kept = [reported] if newest is reported else [reported, newest]
        return dataclasses.replace(
            self,
            episodes=kept,
            dropped=self.epochs - len(kept),
            reward=self.run_reward,
            steps_run=self.decisions,
        )

    @property
    def reported(self) -> EpisodeRecord:
        """The episode Tables 3-5 report: the last success (the fifth), else the last episode."""
        wins = [e for e in self.episodes if e.success]
        return wins[-1] if wins else self.episodes[-1]


class ReportedLists:
    """Keeps a run's per-step lists (trajectory, battery, actions) in bounded memory: a robot's
    newest episode and its last success keep theirs (what :attr:`RunResult.reported` and a
    run's figures and tables read); every other record's lists are emptied as soon as it is
    neither, so a run holds at most two episodes' lists a robot besides the one running. The
    scalars of every record are kept."""

    def __init__(self) -> None:
        self.newest: EpisodeRecord | None = None
        self.success: EpisodeRecord | None = None

    def add(self, record: EpisodeRecord) -> None:
        """``record`` is the robot's newest episode: empty the lists of those now neither."""
        kept = (record, record if record.success else self.success)
        for old in (self.newest, self.success):
            if old is not None and all(old is not other for other in kept):
                old.trajectory, old.battery, old.actions = [], [], []
        self.newest, self.success = kept
