"""The reward of eq 12, read on the state after the move."""

from __future__ import annotations

from arp_agent.config import RewardConfig
from arp_agent.fuzzy import FuzzyRuleBase
from arp_agent.navigation import Percept, StepResult


def paper_reward(rules: FuzzyRuleBase, bl: float, drd: float, drc: float) -> float:
    """+1 near D, else +0.1 near the station, else -1 far from it on a very low battery, else 0.

    "Near" is DRD's (or DRC's) strongest fuzzy set being C (very near); "far" is F; "very low"
    is BL's strongest set being VLB. The cases are tried in the paper's order.
    """
    battery, destination, station = rules.strongest(bl, drd, drc)
    if destination == "C":
        return 1.0
    if station == "C":
        return 0.1
    if station == "F" and battery == "VLB":
        return -1.0
    return 0.0


def step_reward(
    rules: FuzzyRuleBase, config: RewardConfig, after: Percept, result: StepResult
) -> float:
    """The reward of one step: eq 12 on the state after it, plus the depletion penalty or
    the bonus for reaching D."""
    return with_outcome(paper_reward(rules, after.bl, after.drd, after.drc), config, result)


def with_outcome(reward: float, config: RewardConfig, result: StepResult) -> float:
    """Eq 12's ``reward`` plus the depletion penalty if the step ran out, or the bonus for
    reaching D if it reached it."""
    if result.depleted:
        return reward + config.depleted
    return reward + config.reached if result.reached else reward


class PaperRewards(dict[tuple[float, float, float], float]):
    """Eq 12 (:func:`paper_reward`) of one rule base by ``(BL, DRD, DRC)``, worked out the
    first time an input vector is asked for: a fleet asks once per robot every tick, and its
    robots meet the same inputs again and again. Read it as ``rewards[inputs]``."""

    LIMIT = 1 << 16
    """Input vectors remembered; a full memo starts afresh (the answers stay the same)."""

    def __init__(self, rules: FuzzyRuleBase) -> None:
        super().__init__()
        self.rules = rules

    def __missing__(self, inputs: tuple[float, float, float]) -> float:
        if len(self) >= self.LIMIT:
            self.clear()
        reward = self[inputs] = paper_reward(self.rules, *inputs)
        return reward
