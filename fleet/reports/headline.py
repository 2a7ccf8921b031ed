"""The paper's headline, FQL converges faster than QL, tested: both methods' episodes to their
wanted successes, paired by scenario and seed, as medians with percentile-bootstrap intervals,
a Wilcoxon signed-rank test and a sign test on the pairs, the effect (median of the paired
differences, shares faster / tied / slower), and how much of each learner's deciding was done
on still-tied values (:attr:`arp_agent.records.RunResult.tied_share`)."""

from __future__ import annotations

import dataclasses
import json
import statistics
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from arp_agent.records import RunResult

if TYPE_CHECKING:
    from fleet.experiments.reproduce import ScenarioRuns

HEADLINE_JSON = "headline.json"
"""The file beside ``results.csv`` that holds :class:`Headline` (:meth:`Headline.as_dict`)."""
BOOTSTRAP_SEED = 2022
"""Seed of the generator every bootstrap interval resamples with: the output is deterministic."""
RESAMPLES = 10_000
CONFIDENCE = 0.95
BATCH = 500
"""Resamples drawn and taken the median of at once: memory of ``BATCH`` x the values, not
:data:`RESAMPLES` x (the same draws, in the same order, as one batch)."""


def epochs_to_converge(run: RunResult, cap: int) -> int:
    """Episodes ``run`` took to its wanted successes; ``cap`` (the episode cap) if it never did."""
    return run.epochs if run.converged else cap


@dataclass(frozen=True)
class Pair:
    """FQL and QL on one scenario with one seed: episodes to converge, and tie shares."""

    scenario: str
    seed: int
    fql: int
    ql: int
    fql_tied: float = 0.0
    """The share of deciding done on tied values (:attr:`RunResult.tied_share`)."""
    ql_tied: float = 0.0
    fql_decisions: int = 0
    """Decisions of the run (its steps), which weigh its share in the pooled one."""
    ql_decisions: int = 0


@dataclass(frozen=True)
class Estimate:
    """A median and its percentile-bootstrap interval (``None`` from fewer than 2 values)."""

    median: float
    low: float | None
    high: float | None

    def __str__(self) -> str:
        interval = "" if self.low is None else f" [{self.low:g}, {self.high:g}]"
        return f"{self.median:g}{interval}"


def median_estimate(values: Sequence[float]) -> Estimate:
    """The median of ``values`` with its :data:`CONFIDENCE` percentile-bootstrap interval from
    :data:`RESAMPLES` resamples drawn by a generator seeded with :data:`BOOTSTRAP_SEED`."""
    from scipy.stats import bootstrap

    data = np.asarray(values, dtype=float)
    median = float(np.median(data))
    if data.size < 2:
        return Estimate(median, None, None)
    rng = np.random.default_rng(BOOTSTRAP_SEED)
    found = bootstrap(
        (data,), np.median, n_resamples=RESAMPLES, confidence_level=CONFIDENCE,
        method="percentile", rng=rng, batch=BATCH,
    ).confidence_interval  # fmt: skip
    return Estimate(median, float(found.low), float(found.high))


@dataclass(frozen=True)
class Headline:
    """The paired comparison of FQL and QL over every scenario and seed of a reproduction."""

    pairs: list[Pair]
    caps: list[int]
    """The episode caps a non-converged run counts as (one per scenario, repeated ones once)."""
    fql: Estimate
    ql: Estimate
    difference: Estimate
    """FQL minus QL, pair by pair (negative: FQL converged in fewer episodes)."""
    faster: int
    tied: int
    slower: int
    wilcoxon: tuple[float, float] | None
    """Signed-rank statistic (the smaller rank sum) and two-sided p over the non-zero
    differences (``None``: no pair differs): scipy's exact p up to 50 of them, or with tied
    ranks over all sign flips up to 13, else its normal approximation (tie-corrected)."""
    sign_p: float | None
    """Two-sided sign test: FQL faster in ``faster`` of ``faster + slower`` pairs, p = 1/2."""
    tie_shares: dict[str, tuple[float, float]]
    """Each learner's share of deciding on tied values: mean over runs, and pooled over every
    decision of every run."""

    def as_dict(self) -> dict:
        """Everything as JSON-ready values (:data:`HEADLINE_JSON`)."""
        found = dataclasses.asdict(self)
        found["wilcoxon"] = self.wilcoxon and dict(zip(("W", "p"), self.wilcoxon, strict=True))
        found["tie_shares"] = {
            m: {"mean": mean, "pooled": pooled} for m, (mean, pooled) in self.tie_shares.items()
        }
        found["bootstrap"] = {"seed": BOOTSTRAP_SEED, "resamples": RESAMPLES, "level": CONFIDENCE}
        return found

    def lines(self) -> list[str]:
        """What ``fleet reproduce`` prints of it, one line each (wrapped by the caller)."""
        from fleet.reports.tables import plural

        n = len(self.pairs)
        scenarios, seeds = (len({getattr(p, k) for p in self.pairs}) for k in ("scenario", "seed"))
        caps = "/".join(str(c) for c in self.caps)
        if self.wilcoxon is None:
            tests = "Wilcoxon signed-rank and sign test: no pair differs"
        else:
            differ = self.faster + self.slower
            tests = (
                f"Wilcoxon signed-rank (two-sided, {differ} non-zero differences): "
                f"W = {self.wilcoxon[0]:g}, p = {self.wilcoxon[1]:.3g}; sign test: FQL faster "
                f"in {self.faster} of {differ}, p = {self.sign_p:.3g}"
            )
        ties = ", ".join(
            f"{m.upper()} {100 * mean:.1f} % (pooled {100 * pooled:.1f} %)"
            for m, (mean, pooled) in self.tie_shares.items()
        )
        return [
            f"Headline, FQL vs QL paired by scenario and seed ({plural(n, 'pair')}: "
            f"{plural(scenarios, 'scenario')} x {plural(seeds, 'seed')}; n.c. counted as the "
            f"cap, {caps} episodes): "
            f"median epochs [95 % bootstrap CI] FQL {self.fql} vs QL {self.ql}; FQL - QL "
            f"median {self.difference}; FQL faster in {_of(self.faster, n)}, tied in "
            f"{_of(self.tied, n)}, slower in {_of(self.slower, n)}",
            f"  {tests}",
            "  Deciding on tied values until convergence (QL: decisions in states whose two Q "
            f"are equal; FQL: rule weight on rules whose two q are), mean over runs: {ties}",
        ]


def _of(k: int, n: int) -> str:
    return f"{k} ({100 * k / n:.0f} %)"


def paired(scenarios: Sequence[ScenarioRuns]) -> list[Pair]:
    """FQL's and QL's runs of every scenario, paired seed by seed."""
    pairs = []
    for s in scenarios:
        cap = s.training.max_episodes
        for fql, ql in zip(s.runs["fql"], s.runs["ql"], strict=True):
            to_converge = (epochs_to_converge(fql, cap), epochs_to_converge(ql, cap))
            ties = (fql.tied_share, ql.tied_share, fql.decisions, ql.decisions)
            pairs.append(Pair(s.name, fql.seed, *to_converge, *ties))
    return pairs


def _tie_shares(pairs: Sequence[Pair], method: str) -> tuple[float, float]:
    shares = [getattr(p, f"{method}_tied") for p in pairs]
    decisions = [getattr(p, f"{method}_decisions") for p in pairs]
    pooled = sum(s * d for s, d in zip(shares, decisions, strict=True))
    return statistics.fmean(shares), (pooled / sum(decisions) if sum(decisions) else 0.0)


def summarise(pairs: Sequence[Pair], caps: Sequence[int]) -> Headline:
    """The statistics of ``pairs`` (at least one), non-converged runs counted as in ``caps``."""
    from scipy.stats import binomtest, wilcoxon

    fql, ql = (np.array([getattr(p, m) for p in pairs], dtype=float) for m in ("fql", "ql"))
    differences = fql - ql
    faster, slower = int(np.sum(differences < 0)), int(np.sum(differences > 0))
    nonzero = differences[differences != 0]  # zeros dropped first: Wilcoxon's own treatment
    tests, sign_p = None, None
    if nonzero.size:
        found = wilcoxon(nonzero)
        tests = (float(found.statistic), float(found.pvalue))
        sign_p = float(binomtest(faster, faster + slower, 0.5).pvalue)
    return Headline(
        pairs=list(pairs),
        caps=sorted(set(caps)),
        fql=median_estimate(fql),
        ql=median_estimate(ql),
        difference=median_estimate(differences),
        faster=faster,
        tied=len(pairs) - faster - slower,
        slower=slower,
        wilcoxon=tests,
        sign_p=sign_p,
        tie_shares={m: _tie_shares(pairs, m) for m in ("fql", "ql")},
    )


def headline(scenarios: Sequence[ScenarioRuns]) -> Headline | None:
    """The headline of a reproduction's runs; ``None`` unless it ran both FQL and QL."""
    if not scenarios or not all({"fql", "ql"} <= set(s.runs) for s in scenarios):
        return None
    return summarise(paired(scenarios), [s.training.max_episodes for s in scenarios])


def write_headline(found: Headline, path: Path) -> Path:
    """Write ``found`` to ``path`` as JSON, whole or not at all; return the path."""
    from fleet.outputs.atomic import write_text

    return write_text(path, json.dumps(found.as_dict(), indent=1) + "\n")
