"""The headline's statistics (fleet/reports/headline.py) against values worked out by hand or
given by scipy's documentation, on hand-made pairs and runs."""

from __future__ import annotations

import json
import tracemalloc
from pathlib import Path

import numpy as np
import pytest

from arp_agent.config import AgentConfig, TrainingConfig
from arp_agent.records import EpisodeRecord, RunResult
from arp_agent.world import World
from fleet.experiments.reproduce import ScenarioRuns
from fleet.reports.headline import Pair, headline, median_estimate, summarise, write_headline

TINY = World.build(4, [(1, 1)], start=(0, 0), destination=(3, 3), station=(3, 0))


def pairs_differing_by(differences: list[int]) -> list[Pair]:
    """Pairs whose FQL minus QL epochs are ``differences`` (QL always 10)."""
    return [Pair("s", seed, 10 + d, 10) for seed, d in enumerate(differences)]


def test_wilcoxon_and_sign_test_by_hand() -> None:
    # Non-zero differences 1, 2, -3, 4, 5 (zeros dropped): ranks 1..5, W- = 3, W+ = 12.
    # Exact two-sided p = 2 P(W <= 3) for n = 5: rank sums {} {1} {2} {3} {1,2}, 5 of 32 -> 10/32.
    # Sign test: FQL faster in 1 of 5: p = 2 (1 + 5) / 32 = 12/32.
    found = summarise(pairs_differing_by([0, 0, 1, 2, -3, 4, 5]), [500])
    assert found.wilcoxon == (3.0, pytest.approx(10 / 32))
    assert found.sign_p == pytest.approx(12 / 32)
    assert (found.faster, found.tied, found.slower) == (1, 2, 4)
    assert found.difference.median == 1.0  # of -3 0 0 1 2 4 5


def test_wilcoxon_as_scipys_documentation_gives_it() -> None:
    # scipy.stats.wilcoxon's example: 15 differences, two of them negative (ranks 10 and 14).
    d = [6, 8, 14, 16, 23, 24, 28, 29, 41, -48, 49, 56, 60, -67, 75]
    found = summarise(pairs_differing_by(d), [500])
    assert found.wilcoxon == (24.0, pytest.approx(0.041259765625))
    assert (found.faster, found.slower) == (2, 13)


def test_no_pair_differs_means_no_test() -> None:
    found = summarise(pairs_differing_by([0, 0, 0]), [500])
    assert found.wilcoxon is None and found.sign_p is None
    assert "no pair differs" in found.lines()[1]


def test_bootstrap_interval_holds_the_median_and_is_deterministic() -> None:
    values = [5, 5, 6, 9, 5, 12, 500, 5, 7, 30, 5, 8]
    first = median_estimate(values)
    assert first == median_estimate(values)  # one generator, one fixed seed
    assert first.median == 6.5
    assert first.low is not None and first.high is not None
    assert first.low <= first.median <= first.high
    assert min(values) <= first.low < first.high < 500
    assert median_estimate([5, 5, 5]) == median_estimate([5.0, 5.0, 5.0])
    assert str(median_estimate([5, 5, 5])) == "5 [5, 5]"
    assert str(median_estimate([7])) == "7"  # one value: no interval


def learner_run(method: str, seed: int, outcomes: str, tied: float) -> RunResult:
    """Episodes of 10 steps, ``outcomes`` one letter each (s: success, d: depleted)."""
    episodes = [
        EpisodeRecord(k + 1, "success" if o == "s" else "depleted", 10, 50.0, 10, 0, 1.0, 0, 0)
        for k, o in enumerate(outcomes)
    ]
    wins = outcomes.count("s")
    return RunResult(method, seed, episodes, True, wins >= 2, 432, successes_wanted=2, tied=tied)


def test_a_run_that_never_converged_counts_as_the_cap(tmp_path: Path) -> None:
    runs = {
        "fql": [learner_run("fql", 0, "ddd", tied=3.0), learner_run("fql", 1, "ss", tied=5.0)],
        "ql": [learner_run("ql", 0, "dss", tied=30.0), learner_run("ql", 1, "dss", tied=15.0)],
    }
    training = TrainingConfig(max_episodes=40)
    scenario = ScenarioRuns("a", None, TINY, AgentConfig(), training, runs)
    found = headline([scenario])
    assert found is not None
    assert [(p.fql, p.ql) for p in found.pairs] == [(40, 3), (2, 3)]  # n.c.: the cap, 40
    assert (found.faster, found.tied, found.slower) == (1, 0, 1)
    assert found.caps == [40]
    # Tie shares: FQL 3/30 and 5/20, QL 30/30 and 15/30; pooled over 50 and 60 decisions.
    assert found.tie_shares["fql"] == (pytest.approx(0.175), pytest.approx(8 / 50))
    assert found.tie_shares["ql"] == (pytest.approx(0.75), pytest.approx(45 / 60))
    assert "(2 pairs: 1 scenario x 2 seeds; n.c. counted as the cap, 40 episodes)" in " ".join(
        found.lines()
    )
    written = json.loads(write_headline(found, tmp_path / "headline.json").read_text())
    assert written["pairs"][0]["fql"] == 40 and written["faster"] == 1
    assert written["bootstrap"] == {"seed": 2022, "resamples": 10_000, "level": 0.95}
    assert headline([ScenarioRuns("a", None, TINY, AgentConfig(), training, {"fql": []})]) is None


def test_a_run_counts_its_decisions_on_tied_values() -> None:
    from arp_agent.runner import run_method

    training = TrainingConfig(max_steps=50, max_episodes=50)
    runs = {m: run_method(TINY, m, 0, training=training) for m in ("fql", "ql", "fis")}
    # Both learners start on all-zero tables: their first decision is tied, later ones less.
    assert 0 < runs["fql"].tied_share < 1 and 0 < runs["ql"].tied_share <= 1
    assert runs["fis"].tied == 0.0
    # A reproduction keeps only the reported and newest episodes of a run: the share stays
    # the whole run's (every decision counted), not the kept episodes'.
    for run in runs.values():
        kept = run.reported_only()
        assert kept.decisions == run.decisions == sum(e.steps for e in run.episodes)
        assert kept.tied_share == run.tied_share
    assert len(runs["ql"].reported_only().episodes) < len(runs["ql"].episodes)


def test_one_pair_is_tested_and_named_in_the_singular() -> None:
    # One difference, +1: W- = 0, and P(W- <= 0) = 1/2 for n = 1, so two-sided p = 1; the sign
    # test likewise (FQL faster in 0 of 1: p = 2 x 1/2).
    found = summarise([Pair("s", 0, 6, 5)], [500])
    assert found.wilcoxon == (0.0, 1.0) and found.sign_p == 1.0
    assert str(found.difference) == "1"  # (one value: no interval)
    assert "(1 pair: 1 scenario x 1 seed;" in found.lines()[0]


def test_the_bootstrap_holds_a_batch_of_resamples_at_a_time() -> None:
    from scipy.stats import bootstrap

    values = [float(v % 37) for v in range(2000)]
    tracemalloc.start()
    try:
        found = median_estimate(values)
    finally:
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    assert peak < 40e6  # (all 10,000 resamples at once: 10,000 x 2,000 x 8 B = 160 MB, twice)
    # The same interval as one batch of all the resamples: the same draws in the same order.
    for data in (values, [5, 5, 6, 9, 5, 12, 500, 5, 7, 30, 5, 8, 6]):
        whole = bootstrap(
            (data,), np.median, n_resamples=10_000, method="percentile",
            rng=np.random.default_rng(2022),
        ).confidence_interval  # fmt: skip
        assert (whole.low, whole.high) == (median_estimate(data).low, median_estimate(data).high)
    assert found == median_estimate(values)


def test_tied_differences_get_the_exact_permutation_p() -> None:
    # Twelve differences of size 1, two of them negative: every |d| has rank 6.5, W- = 13. With
    # ties the table of untied ranks does not apply; under the null each sign is a fair coin,
    # so P(W- <= 13) = P(at most 2 negative) = (1 + 12 + 66) / 4096, two-sided 158 / 4096
    # (the normal approximation would give 0.021).
    found = summarise(pairs_differing_by([1] * 10 + [-1] * 2), [500])
    assert found.wilcoxon == (13.0, pytest.approx(158 / 4096))
    assert found.sign_p == pytest.approx(158 / 4096)  # (here the same count of signs)
