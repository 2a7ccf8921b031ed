"""The flatness figure: fresh fleets' first episodes, and the rows that judge the target."""

from __future__ import annotations

import math

import pytest

from benchmarks.first_episode import FirstEpisodes, cost_split, episodes, measure
from benchmarks.fleet_step import Case, Figure
from benchmarks.suite_rows import FLAT_TARGET, first_episode_rows

SMALL = Case(10, 4, obstacles=20)


def test_fleets_run_one_episode_each_until_the_budget() -> None:
    budget = FirstEpisodes(robot_steps=60, max_cycles=5)
    figure = measure(SMALL, budget, seed=3)
    fleets = figure.resets  # one fresh fleet per episode
    assert figure.robot_steps >= budget.robot_steps
    assert figure.robot_steps - SMALL.robots * budget.max_cycles < budget.robot_steps
    assert fleets <= figure.env_steps <= fleets * budget.max_cycles
    assert figure.robot_steps <= figure.env_steps * SMALL.robots
    assert 0 <= figure.moves <= figure.robot_steps
    assert figure.seconds > 0


def test_the_same_seed_runs_the_same_fleets() -> None:
    budget = FirstEpisodes(robot_steps=40, max_cycles=4)
    one, other = measure(SMALL, budget, seed=1), measure(SMALL, budget, seed=1)
    assert (one.robot_steps, one.env_steps, one.resets, one.moves) == (
        other.robot_steps,
        other.env_steps,
        other.resets,
        other.moves,
    )


def figure(n: int, us: float) -> Figure:
    """A hand-made measurement of ``us`` microseconds a robot-step over 1,000 robot-steps."""
    return Figure("64x64", n, 1_000, 100, 1, 900, us * 1e-3)


@pytest.mark.parametrize(("small", "large", "met"), [(100.0, 149.0, True), (100.0, 151.0, False)])
def test_the_target_is_judged_on_the_ratio_of_first_episodes(
    small: float, large: float, met: bool
) -> None:
    rows = first_episode_rows([figure(16, small), figure(1024, large)])
    [flat] = [r for r in rows if r.key == "flat_64x64_n1024_vs_n16"]
    assert flat.value == pytest.approx(large / small)
    assert flat.target == f"<= {FLAT_TARGET:g}"
    assert flat.met is met


def test_without_both_sizes_there_is_no_ratio() -> None:
    rows = first_episode_rows([figure(16, 100.0)])
    assert [r.key for r in rows] == ["first_episode_64x64_n16"]


def test_a_fleet_runs_episode_after_episode() -> None:
    first, second = episodes(SMALL, 2, seed=0)
    for figure in (first, second):
        assert 0 < figure.env_steps <= 100  # the fleet env's default episode
        assert SMALL.robots <= figure.robot_steps <= SMALL.robots * figure.env_steps
    assert [f.n for f in (first, second)] == [SMALL.robots] * 2


def test_the_cost_split_fits_moves_and_other_steps() -> None:
    move, other, moved = cost_split(SMALL, 2, seed=0)
    assert move > 0 and 0 < moved <= 1
    assert math.isfinite(other)  # a number even where few robot-steps are waits
