"""Fig. 2 memberships, Table 1's rule order, rule strengths, and the reward of eq 12."""

import pytest
from arp_agent.fuzzy import FuzzyRuleBase, rule_labels, trapezoid
from arp_agent.navigation import Percept, StepResult
from arp_agent.reward import paper_reward, step_reward
from hypothesis import given, settings
from hypothesis import strategies as st
from pydantic import ValidationError

from arp_agent.config import FuzzyConfig, RewardConfig, _uncovered

RULES = FuzzyRuleBase(FuzzyConfig())
level = st.floats(min_value=0.0, max_value=100.0, allow_nan=False)


@pytest.mark.parametrize(
    ("x", "points", "expected"),
    [
        (25.0, (15, 35, 55, 75), 0.5),  # halfway up the rising edge
        (65.0, (15, 35, 55, 75), 0.5),  # halfway down
        (40.0, (15, 35, 55, 75), 1.0),  # on the plateau
        (10.0, (15, 35, 55, 75), 0.0),  # below a
        (0.0, (0, 0, 15, 35), 1.0),  # left shoulder includes 0
        (100.0, (55, 75, 100, 100), 1.0),  # right shoulder includes 100
        (74.457, (55, 75, 100, 100), 0.97285),  # (74.457 - 55) / 20
    ],
)
def test_trapezoid_by_hand(x, points, expected):
    assert trapezoid(x, points) == pytest.approx(expected)


def test_rules_follow_table_1():
    labels = rule_labels()
    assert len(labels) == 27
    assert labels[0] == ("VLB", "C", "C")  # rule 1
    assert labels[5] == ("VLB", "N", "F")  # rule 6
    assert labels[15] == ("LB", "F", "C")  # rule 16
    assert labels[26] == ("FB", "F", "F")  # rule 27


def test_strength_is_the_product_of_memberships():
    # BL 74.457: LB 0.02715, FB 0.97285. DRD 25: C 0.5, N 0.5. DRC 100: F 1.
    strengths = RULES.strengths(74.457, 25.0, 100.0)
    by_label = dict(zip(rule_labels(), strengths, strict=True))
    assert by_label[("FB", "C", "F")] == pytest.approx(0.97285 * 0.5)
    assert by_label[("FB", "N", "F")] == pytest.approx(0.97285 * 0.5)
    assert by_label[("LB", "C", "F")] == pytest.approx(0.02715 * 0.5)
    assert by_label[("LB", "N", "F")] == pytest.approx(0.02715 * 0.5)
    assert sum(s > 0 for s in strengths) == 4


@given(level, level, level)
def test_default_sets_partition_unity_so_strengths_sum_to_one(bl, drd, drc):
    # Adjacent default sets cross at 0.5 and sum to 1, so every input fires some rule.
    assert RULES.strengths(bl, drd, drc).sum() == pytest.approx(1.0)


@pytest.mark.parametrize(
    ("bl", "drd", "drc", "expected"),
    [
        (80.0, 10.0, 100.0, 1.0),  # DRD strongest C: +1, whatever else
        (5.0, 10.0, 100.0, 1.0),  # +1 comes first even on a very low battery
        (80.0, 50.0, 20.0, 0.1),  # near the station
        (5.0, 50.0, 90.0, -1.0),  # far from the station, very low battery
        (40.0, 50.0, 90.0, 0.0),  # far from the station, low (not very low) battery
        (80.0, 50.0, 50.0, 0.0),  # nothing special
        (80.0, 25.0, 100.0, 1.0),  # C and N tie at 0.5: ties go to C
    ],
)
def test_reward_eq_12(bl, drd, drc, expected):
    assert paper_reward(RULES, bl, drd, drc) == expected


def test_breakpoints_are_validated():
    with pytest.raises(ValueError, match="breakpoints"):
        FuzzyConfig(
            battery={"VLB": (0, 0, 15, 35), "LB": (40, 35, 55, 75), "FB": (55, 75, 100, 100)}
        )


def test_depletion_penalty_is_added_only_when_the_battery_runs_out():
    after = Percept(0.0, 50.0, 90.0, at_station=False, drain_per_step=1.8245)
    died = StepResult("move", 0, charged=False, reached=False, depleted=True)
    moved = died._replace(depleted=False)
    assert step_reward(RULES, RewardConfig(), after, died) == -1.0  # the paper: eq 12 alone
    assert step_reward(RULES, RewardConfig(depleted=-10.0), after, died) == -11.0
    assert step_reward(RULES, RewardConfig(depleted=-10.0), after, moved) == -1.0


def test_reaching_bonus_is_added_only_on_the_step_at_d():
    at_d = Percept(60.0, 0.0, 40.0, at_station=False, drain_per_step=1.8245)
    reached = StepResult("move", 0, charged=False, reached=True, depleted=False)
    near = reached._replace(reached=False)
    assert step_reward(RULES, RewardConfig(), at_d, reached) == 1.0  # eq 12's near-D reward
    assert step_reward(RULES, RewardConfig(reached=10.0), at_d, reached) == 11.0
    assert step_reward(RULES, RewardConfig(reached=10.0), at_d, near) == 1.0


_breakpoints = st.lists(
    st.sampled_from([0.0, 10.0, 20.0, 35.0, 50.0, 60.0, 95.0, 100.0]), min_size=4, max_size=4
)


@given(st.lists(_breakpoints.map(sorted).map(tuple), min_size=3, max_size=3))
@settings(max_examples=300, deadline=None)
def test_a_gap_in_the_sets_is_found_exactly(sets) -> None:
    gap = _uncovered(sets)
    fires = [any(trapezoid(x / 4, p) > 0 for p in sets) for x in range(401)]
    if gap is None:
        assert all(fires)
    else:
        assert all(trapezoid(gap, p) == 0 for p in sets)


def test_sets_with_a_gap_are_refused_when_loaded() -> None:
    gap = {"VLB": (0, 0, 10, 20), "LB": (10, 20, 50, 60), "FB": (50, 60, 90, 95)}
    with pytest.raises(ValidationError, match="no set covers 95"):
        FuzzyConfig(battery=gap)
    with pytest.raises(ValidationError, match="no set covers 100"):  # FB is 0 at its d
        FuzzyConfig(battery={**gap, "FB": (50, 60, 90, 100)})
    FuzzyConfig(battery={**gap, "FB": (50, 60, 100, 100)})  # a shoulder at 100: covered
