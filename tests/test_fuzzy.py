"""Fig. 2 memberships, Table 1's rule order, rule strengths, and the reward of eq 12."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pydantic import ValidationError

from arp_agent.config import AgentConfig, BatteryConfig, FuzzyConfig, RewardConfig, _uncovered
from arp_agent.core.fuzzy import (
    N_RULES,
    firing,
    pairwise_sum,
    paper_reward,
    rule_labels,
    strengths,
    strongest,
    trapezoid,
)
from arp_agent.core.world_arrays import rule_sets
from arp_agent.policies.rules import Threshold
from arp_agent.single_robot import SingleRobot
from arp_agent.world import World

SETS = rule_sets(FuzzyConfig())
level = st.floats(min_value=0.0, max_value=100.0, allow_nan=False)


def membership(x: float, points) -> float:
    return trapezoid(x, np.asarray(points, dtype=np.float64))


@pytest.mark.parametrize(
    ("x", "points", "expected"),
    [
        (25.0, (15, 35, 55, 75), 0.5),  # halfway up the rising edge
        (65.0, (15, 35, 55, 75), 0.5),  # halfway down
        (40.0, (15, 35, 55, 75), 1.0),  # on the plateau
        (10.0, (15, 35, 55, 75), 0.0),  # below a
        (75.0, (15, 35, 55, 75), 0.0),  # at d
        (0.0, (0, 0, 15, 35), 1.0),  # left shoulder includes 0
        (100.0, (55, 75, 100, 100), 1.0),  # right shoulder includes 100
        (74.457, (55, 75, 100, 100), 0.97285),  # (74.457 - 55) / 20
    ],
)
def test_trapezoid_by_hand(x, points, expected):
    assert membership(x, points) == pytest.approx(expected)


def test_the_sets_are_fig_2_s_in_order():
    assert SETS.shape == (2, 3, 4)
    assert SETS[0].tolist() == [[0, 0, 15, 35], [15, 35, 55, 75], [55, 75, 100, 100]]
    assert SETS[1].tolist() == SETS[0].tolist()  # C, N, F: the default distances' sets
    assert strongest(10.0, SETS[0]) == 0 and strongest(45.0, SETS[0]) == 1
    assert strongest(25.0, SETS[1]) == 0  # C and N tie at 0.5: the earlier
    assert strongest(90.0, SETS[1]) == 2


def test_rules_follow_table_1():
    labels = rule_labels()
    assert len(labels) == N_RULES == 27
    assert labels[0] == ("VLB", "C", "C")  # rule 1
    assert labels[5] == ("VLB", "N", "F")  # rule 6
    assert labels[15] == ("LB", "F", "C")  # rule 16
    assert labels[26] == ("FB", "F", "F")  # rule 27


def test_strength_is_the_product_of_memberships():
    # BL 74.457: LB 0.02715, FB 0.97285. DRD 25: C 0.5, N 0.5. DRC 100: F 1.
    alpha = strengths(74.457, 25.0, 100.0, SETS)
    by_label = dict(zip(rule_labels(), alpha, strict=True))
    assert by_label[("FB", "C", "F")] == pytest.approx(0.97285 * 0.5)
    assert by_label[("FB", "N", "F")] == pytest.approx(0.97285 * 0.5)
    assert by_label[("LB", "C", "F")] == pytest.approx(0.02715 * 0.5)
    assert by_label[("LB", "N", "F")] == pytest.approx(0.02715 * 0.5)
    assert sum(s > 0 for s in alpha) == 4
    rules, weights = firing(74.457, 25.0, 100.0, SETS)
    assert rules.tolist() == [11, 14, 20, 23]  # 9 b + 3 d + c, ascending
    assert weights == pytest.approx([0.013575, 0.013575, 0.486425, 0.486425])


@given(level, level, level)
def test_default_sets_partition_unity_so_strengths_sum_to_one(bl, drd, drc):
    # Adjacent default sets cross at 0.5 and sum to 1, so every input fires some rule.
    alpha = strengths(bl, drd, drc, SETS)
    assert alpha.sum() == pytest.approx(1.0)
    rules, weights = firing(bl, drd, drc, SETS)
    assert rules.tolist() == np.flatnonzero(alpha).tolist()
    assert weights.tolist() == (alpha[rules] / alpha.sum()).tolist()  # numpy's sum, exactly


@settings(max_examples=300, deadline=None)
@given(st.integers(0, 2**32), st.integers(0, 128), st.booleans())
def test_pairwise_sum_is_numpy_s_sum(seed, n, spread):
    """Magnitudes 1e-8 to 1e8 (each order of additions rounds differently), or rule
    strengths in [0, 1) with zeros, as the fuzzy vote sums them."""
    rng = np.random.default_rng(seed)
    if spread:
        values = rng.standard_normal(128) * 10.0 ** rng.integers(-8, 9, 128)
    else:
        values = np.where(rng.random(128) < 0.5, 0.0, rng.random(128))
    assert pairwise_sum(values, n) == values[:n].sum()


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
    assert paper_reward(bl, drd, drc, SETS) == expected


def test_breakpoints_are_validated():
    with pytest.raises(ValueError, match="breakpoints"):
        FuzzyConfig(
            battery={"VLB": (0, 0, 15, 35), "LB": (40, 35, 55, 75), "FB": (55, 75, 100, 100)}
        )


def straight_run(destination, drain: float, reward: RewardConfig):
    """One episode always taking a1 from (0, 0) on an empty 5 x 5 grid, station at (0, 4)."""
    agent = AgentConfig(battery=BatteryConfig(drain_per_step=drain), reward=reward)
    robot = SingleRobot(World.build(5, [], (0, 0), destination, (0, 4)), agent)
    return robot.run_episode(Threshold(0.0, 0.0), 100, 1)  # a1 at every step


def test_depletion_penalty_is_added_only_when_the_battery_runs_out():
    # Step 1 to (1, 0): BL 50 (LB), DRD 75 (F), DRC 100 (F): eq 12 gives 0. Step 2 to (2, 0):
    # the battery runs out; BL 0 (VLB), DRD 50 (N), DRC 100 (F): -1, and the penalty.
    paper = straight_run((4, 0), 50.0, RewardConfig())
    assert paper.outcome == "depleted" and paper.steps == 2
    assert paper.total_reward == -1.0  # the paper: eq 12 alone
    assert straight_run((4, 0), 50.0, RewardConfig(depleted=-10.0)).total_reward == -11.0
    # 20 a move: D with 20 left, no penalty: 0 at (1, 0) (FB, F, F) and (2, 0) (LB, N, F),
    # then +1 at (3, 0) (DRD 25: C) and at D.
    alive = straight_run((4, 0), 20.0, RewardConfig(depleted=-10.0))
    assert alive.outcome == "success" and alive.battery == [100.0, 80.0, 60.0, 40.0, 20.0]
    assert alive.total_reward == 2.0


def test_reaching_bonus_is_added_only_on_the_step_at_d():
    # Step 1 to (1, 0): BL 98 (FB), DRD 50 (N), DRC 100 (F): 0. Step 2 at D: DRD 0 (C): +1.
    paper = straight_run((2, 0), 1.8245, RewardConfig())
    assert paper.outcome == "success" and paper.steps == 2
    assert paper.total_reward == 1.0  # eq 12's near-D reward
    assert straight_run((2, 0), 1.8245, RewardConfig(reached=10.0)).total_reward == 11.0
    # D four moves away: +1 at (3, 0) (DRD 25: C), and +1 + 10 at D.
    assert straight_run((4, 0), 1.8245, RewardConfig(reached=10.0)).total_reward == 12.0


_breakpoints = st.lists(
    st.sampled_from([0.0, 10.0, 20.0, 35.0, 50.0, 60.0, 95.0, 100.0]), min_size=4, max_size=4
)


@given(st.lists(_breakpoints.map(sorted).map(tuple), min_size=3, max_size=3))
@settings(max_examples=300, deadline=None)
def test_a_gap_in_the_sets_is_found_exactly(sets) -> None:
    gap = _uncovered(sets)
    fires = [any(membership(x / 4, p) > 0 for p in sets) for x in range(401)]
    if gap is None:
        assert all(fires)
    else:
        assert all(membership(gap, p) == 0 for p in sets)


def test_sets_with_a_gap_are_refused_when_loaded() -> None:
    gap = {"VLB": (0, 0, 10, 20), "LB": (10, 20, 50, 60), "FB": (50, 60, 90, 95)}
    with pytest.raises(ValidationError, match="no set covers 95"):
        FuzzyConfig(battery=gap)
    with pytest.raises(ValidationError, match="no set covers 100"):  # FB is 0 at its d
        FuzzyConfig(battery={**gap, "FB": (50, 60, 90, 100)})
    FuzzyConfig(battery={**gap, "FB": (50, 60, 100, 100)})  # a shoulder at 100: covered
