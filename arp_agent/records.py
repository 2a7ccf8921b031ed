"""What a run reports: one record per episode, and a training run's summary."""

from __future__ import annotations

import weakref
from collections import deque
from dataclasses import dataclass, field
from typing import Literal

from arp_agent.world import Cell

Outcome = Literal["success", "depleted", "truncated"]
"""How an episode ended: D reached, battery at 0, or the step cap."""

TRACE_STEPS_KEPT = 1_000_000
"""Steps of per-step lists (trajectory, battery, actions) of earlier episodes that the runs of
this process keep in all (about 70 bytes a step): past them, :class:`TraceBudget` empties the
lists of those released first, so that neither a long training nor many runs hold every step
they took. Read each time a run adds an episode."""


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

    @property
    def decisions(self) -> int:
        """Decisions of the run: one a step."""
        return sum(e.steps for e in self.episodes)

    @property
    def tied_share(self) -> float:
        """:attr:`tied` over the :attr:`decisions` of the run: 1.0, every one was tied."""
        return self.tied / self.decisions if self.decisions else 0.0

    @property
    def epochs(self) -> int:
        """Episodes run: the paper's "epochs" of Table 2 (meaningful for learners)."""
        return len(self.episodes)

    @property
    def reported(self) -> EpisodeRecord:
        """The episode Tables 3-5 report: the last success (the fifth), else the last episode."""
        wins = [e for e in self.episodes if e.success]
        return wins[-1] if wins else self.episodes[-1]


class TraceBudget:
    """Keeps a run's per-step lists in bounded memory: each robot's newest episode and its last
    success (what :attr:`RunResult.reported` and a run's figures read) always keep theirs; the
    others, once released from that, keep theirs while the released lists of every run of the
    process hold no more than :data:`TRACE_STEPS_KEPT` steps, and past that the earliest
    released are emptied first. So runs shorter than that keep every list, as they always did;
    the scalars of every record are always kept."""

    def __init__(self) -> None:
        self._newest: dict[object, EpisodeRecord] = {}
        self._success: dict[object, EpisodeRecord] = {}

    def add(self, robot: object, record: EpisodeRecord) -> None:
        """``record``, robot ``robot``'s newest episode; lists emptied past the budget."""
        newest, success = self._newest.get(robot), self._success.get(robot)
        self._newest[robot] = record
        if record.success:
            self._success[robot] = record
        kept = (record, self._success.get(robot))
        for old in (newest, success if success is not newest else None):
            if old is not None and all(old is not other for other in kept):
                _RELEASED.add(old)
        _RELEASED.trim(TRACE_STEPS_KEPT)


class _Released:
    """The records whose lists may be emptied, over every run of the process, in the order
    released; held weakly (a run dropped frees its records), with the steps they held."""

    def __init__(self) -> None:
        self.records: deque[tuple[weakref.ref[EpisodeRecord], int]] = deque()
        self.held = 0

    def add(self, record: EpisodeRecord) -> None:
        steps = len(record.actions)
        if steps:
            self.records.append((weakref.ref(record), steps))
            self.held += steps

    def trim(self, steps: int) -> None:
        while self.held > steps and self.records:
            ref, held = self.records.popleft()
            self.held -= held
            if (old := ref()) is not None:
                old.trajectory, old.battery, old.actions = [], [], []


_RELEASED = _Released()
