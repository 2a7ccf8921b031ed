"""Typed, validated parameters of the single robot, with the readings of ``docs/design.md``;
every knob the paper leaves open lives here once, and the scenario schema embeds them."""

from __future__ import annotations

import itertools
from typing import Annotated, Literal

import numpy as np
from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, field_validator, model_validator


def _not_a_bool(value: object) -> object:
    # pydantic would take true for 1 (YAML's yes and on too, and numpy's bools)
    if isinstance(value, bool | np.bool_):
        raise ValueError("should be a number")
    return value


Real = Annotated[float, BeforeValidator(_not_a_bool)]
"""A float field: a number, or a text that reads as one, but not ``true``."""
Whole = Annotated[int, BeforeValidator(_not_a_bool)]
"""An int field: a whole number, or a text that reads as one, but not ``true``."""

Trapezoid = tuple[Real, Real, Real, Real]
"""Breakpoints ``(a, b, c, d)``: 0 below a, rising to 1 at b, 1 up to c, falling to 0 at d."""


class _Frozen(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")


_DEFAULT_SETS = ((0.0, 0.0, 15.0, 35.0), (15.0, 35.0, 55.0, 75.0), (55.0, 75.0, 100.0, 100.0))
"""The default low, middle and high sets of both inputs."""


class FuzzyConfig(_Frozen):
    """The membership functions of Fig. 2 (not published as numbers: these are our defaults):
    three sets per input on [0, 100], adjacent ones crossing at 0.5, so a rule always fires."""

    battery: dict[Literal["VLB", "LB", "FB"], Trapezoid] = Field(
        default_factory=lambda: dict(zip(("VLB", "LB", "FB"), _DEFAULT_SETS, strict=True))
    )
    """BL sets: very low, low, full battery."""
    distance: dict[Literal["C", "N", "F"], Trapezoid] = Field(
        default_factory=lambda: dict(zip(("C", "N", "F"), _DEFAULT_SETS, strict=True))
    )
    """DRD and DRC sets: very near (C), near (N), far (F)."""

    @field_validator("battery", "distance")
    @classmethod
    def _three_valid_sets(cls, sets: dict[str, Trapezoid]) -> dict[str, Trapezoid]:
        if len(sets) != 3:
            raise ValueError(f"needs all three sets, got {sorted(sets)}")
        for name, (a, b, c, d) in sets.items():
            if not (0.0 <= a <= b <= c <= d <= 100.0):
                raise ValueError(
                    f"{name} breakpoints {[a, b, c, d]} must satisfy 0 <= a <= b <= c <= d <= 100"
                )
        if (gap := _uncovered(list(sets.values()))) is not None:
            raise ValueError(
                f"no set covers {gap:g}: every value in [0, 100] needs one, or no rule fires there"
            )
        return sets


def _uncovered(sets: list[Trapezoid]) -> float | None:
    """A value in [0, 100] where every set's membership is 0, if any: memberships are positive
    on ``(a, d)`` and ``[b, c]``, so the breakpoints and the midpoints between them decide."""
    points = sorted({0.0, 100.0, *(p for points in sets for p in points)})
    candidates = [*points, *((x + y) / 2 for x, y in itertools.pairwise(points))]
    for x in sorted(candidates):
        if not any(a < x < d or b <= x <= c for a, b, c, d in sets):
            return x
    return None


class LearningConfig(_Frozen):
    """FQL and QL hyperparameters (eq 7-9 and the exploration schedule)."""

    alpha: Real = Field(0.01, gt=0.0, le=1.0)
    """Learning rate of eq 8 (the paper writes epsilon there; its text says alpha = 0.01)."""
    gamma: Real = Field(0.9, ge=0.0, le=1.0)
    """Discount factor."""
    lam: Real = Field(0.9, ge=0.0, lt=1.0)
    """Eligibility-trace decay lambda of eq 7 (not given by the paper)."""
    epsilon_scale: Real = Field(10.0, gt=0.0)
    """Exploration eps = c / (c + T); the paper's c is 10."""
    epsilon_clock: Literal["decisions", "episode_steps", "episodes"] = "decisions"
    """T of eps: the decisions taken on the table since training began, the steps of the
    current episode, or the episodes this robot has finished (the paper: "the step number")."""
    ql_ties: Literal["a1", "random"] = "a1"
    """QL's argmax between equal Q values: to a1, or a1 or a2 with equal odds (the decision's
    second uniform, unused when it does not explore)."""
    ql_init: Real = Field(0.0, ge=0.0, le=1.0)
    """QL's initial Q values: 0 (zeros), or uniform on [0, ql_init) from the run's generator
    before its first decision (the paper gives FQL's table zeros, and says nothing of QL's)."""
    fql_explore: Literal["per_rule", "global"] = "per_rule"
    """FQL's eps-greedy: each firing rule draws (explore?, which action) for itself, or one
    pair of draws decides for every rule (all explore with the same action, or none)."""
    fql_action: Literal["vote", "argmax"] = "vote"
    """Eq 5: the firing rules' strength vote over their local actions, or the argmax over
    the actions of the fuzzy Q (eq 6 with every rule on one action), eps-greedy with one
    pair of draws; then every rule's local action is the action taken (``fql_explore`` does
    not matter)."""


class ApfConfig(_Frozen):
    """The potential field of eq 1-3."""

    xi: Real = Field(2.3, ge=0.0)
    """Attractive factor."""
    eta: Real = Field(61.5, ge=0.0)
    """Repulsive factor."""
    rho0: Real = Field(2.0, gt=0.0, le=256.0)
    """Obstacle influence radius, in cells (at most 256, the largest grid's side: a field's
    memory grows with its square)."""
    repulsion: Literal["khatib", "printed"] = "khatib"
    """Eq 2, which the paper prints garbled: Khatib's ``eta (1/d - 1/rho0)`` for ``d < rho0``,
    or as printed, ``eta (1/d - 1/rho0) d`` for ``d < rho0`` and ``-eta / rho0`` at ``d =
    rho0`` (a cell on the radius is pulled, not pushed)."""


class BatteryConfig(_Frozen):
    """The paper's linear battery, BL(t) = capacity - drain * t, full again at the station."""

    model: Literal["linear"] = "linear"
    capacity: Real = Field(100.0, gt=0.0, le=100.0)
    """Full charge, in % (at most 100: BL, the rules' input and the observation's first
    value, is a percentage; a worn battery holds less)."""
    drain_per_step: Real = Field(1.8245, gt=0.0)
    """Charge lost per move, in %."""


class RewardConfig(_Frozen):
    """Eq 12, plus what the paper leaves out: signals when the battery runs out and at D."""

    depleted: Real = Field(0.0, le=0.0)
    """Added to eq 12's reward on the step the battery runs out; 0 (none) in the paper."""
    reached: Real = Field(0.0, ge=0.0)
    """Added to eq 12's reward on the step the robot reaches D; 0 (none) in the paper, where
    standing by at the station (+0.1 a step) can be worth more to a learner than finishing."""
    state: Literal["after", "before"] = "after"
    """Eq 12 on the state after the move, or on the state the decision was taken in."""
    sets: Literal["dominant", "weighted"] = "dominant"
    """Eq 12's cases by each input's strongest set, in the paper's order; or each case's
    value times its membership (the product of both for the third), summed."""


class PolicyConfig(_Frozen):
    """Parameters of the rule-based baselines."""

    threshold: Real = Field(30.0, ge=0.0, le=100.0)
    """Threshold policy: go to the station when BL < threshold."""
    charge_to: Real = Field(100.0, ge=0.0, le=100.0)
    """Threshold policy: once at the station, stay until BL >= this (Open-RMF's ``recharge_soc``):
    with a slow charger, the robot does not leave at ``threshold`` and come straight back."""
    reserve_threshold: Real = Field(10.0, ge=0.0, le=100.0)
    """Reserve policy: the battery that must be left after D and then the nearest charger..."""
    reserve_safety: Real = Field(1.2, ge=1.0)
    """...times this safety factor (Open-RMF's fleet adapter uses 1.2)."""

    @property
    def reserve(self) -> float:
        """The battery Open-RMF's rule keeps: ``reserve_safety * reserve_threshold``."""
        return self.reserve_safety * self.reserve_threshold

    @model_validator(mode="after")
    def _charge_past_threshold(self) -> PolicyConfig:
        if self.charge_to < self.threshold:
            raise ValueError(
                f"charge_to ({self.charge_to}) is below threshold ({self.threshold}): "
                "a robot would leave the charger still wanting to charge"
            )
        return self


class AgentConfig(_Frozen):
    """Everything one robot needs besides the world it is in."""

    fuzzy: FuzzyConfig = Field(default_factory=FuzzyConfig)
    learning: LearningConfig = Field(default_factory=LearningConfig)
    apf: ApfConfig = Field(default_factory=ApfConfig)
    battery: BatteryConfig = Field(default_factory=BatteryConfig)
    reward: RewardConfig = Field(default_factory=RewardConfig)
    policy: PolicyConfig = Field(default_factory=PolicyConfig)
    sensing: Literal["bump", "full"] = "bump"
    """``bump``: obstacles are learnt by bumping into them (Algorithm 1); ``full``: known."""
    planner: Literal["apf", "shortest"] = "apf"
    """``apf``: the paper's field (with a shortest-path fallback); ``shortest``: BFS routes."""
    charger_ends: Literal["no", "failure", "success"] = "no"
    """Arriving at the station: the robot charges and goes on (``no``); or Algorithm 1's loop
    read literally (``while r_pos != destiny``, destiny the station after a2) ends the episode
    there, charged, as a failure or as a success. The single robot's rule (``fleet
    reproduce``): a scenario the fleet env would run refuses it."""


class TrainingConfig(_Frozen):
    """When an episode and a training run end."""

    max_steps: Whole = Field(100, gt=0)
    successes: Whole = Field(5, gt=0)
    """Training stops at this many successful episodes (the paper trains until five)."""
    max_episodes: Whole = Field(500, gt=0)
    """Give up ("not converged") after this many episodes."""
