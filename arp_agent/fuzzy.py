"""Fuzzy sets of Fig. 2 and the 27-rule base of Table 1.

Rule ``i`` (0-based) is ``9 * b + 3 * d + c`` for the BL set ``b`` (VLB, LB, FB), the DRD set
``d`` and the DRC set ``c`` (C, N, F): the row order of Table 1. A rule's strength alpha_i is
the product of its three memberships.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from arp_agent.config import FuzzyConfig, Trapezoid

BATTERY_SETS: tuple[str, ...] = ("VLB", "LB", "FB")
DISTANCE_SETS: tuple[str, ...] = ("C", "N", "F")
N_RULES = 27


def trapezoid(x: float, points: Trapezoid) -> float:
    """Membership of ``x`` in the trapezoid ``(a, b, c, d)``; a == b or c == d make shoulders."""
    a, b, c, d = points
    if b <= x <= c:
        return 1.0
    if a < x < b:
        return (x - a) / (b - a)
    if c < x < d:
        return (d - x) / (d - c)
    return 0.0


def rule_labels() -> list[tuple[str, str, str]]:
    """``(BL, CDD, CDC)`` labels of the 27 rules, in Table 1's order."""
    return [(b, d, c) for b in BATTERY_SETS for d in DISTANCE_SETS for c in DISTANCE_SETS]


@dataclass(frozen=True)
class FiringRules:
    """The rules with a non-zero strength, and their strengths normalised to sum to 1.

    At most 8 of the 27 rules fire at once (two sets per input), so learners work on these.
    """

    index: np.ndarray
    """Rule numbers, ascending (read-only integer array)."""
    weight: np.ndarray
    """alpha_i / sum_j alpha_j for each rule in ``index`` (read-only)."""
    rules: tuple[int, ...]
    """``index`` as Python ints and ``weight`` as Python floats, for loops over the few
    firing rules."""
    weights: tuple[float, ...]
    slots: tuple[tuple[int, float], ...]
    """``(2 i, weight)`` for each firing rule i: where q(i, a1) sits in a flat table of two
    actions per rule (q(i, a2) follows), so a learner's loop does no index arithmetic."""


@dataclass(frozen=True)
class Memberships:
    """Memberships of one input vector in the three sets of each variable."""

    battery: tuple[float, float, float]
    drd: tuple[float, float, float]
    drc: tuple[float, float, float]


def _strongest(memberships: tuple[float, float, float]) -> int:
    # max() keeps the first of equal values: ties go to the earlier set (C before N, VLB before LB).
    return max(range(3), key=memberships.__getitem__)


class FuzzyRuleBase:
    """Fuzzifies (BL, DRD, DRC) and gives the strength of each of the 27 rules."""

    CACHE_SIZE = 1 << 16
    """Input vectors remembered: a robot meets the same (BL, DRD, DRC) again and again."""

    def __init__(self, config: FuzzyConfig) -> None:
        self.battery_sets = tuple(config.battery[name] for name in BATTERY_SETS)
        self.distance_sets = tuple(config.distance[name] for name in DISTANCE_SETS)
        self._strengths: dict[tuple[float, float, float], np.ndarray] = {}
        self._battery_labels: dict[float, str] = {}
        self._distance_labels: dict[float, str] = {}
        self._firing: dict[tuple[float, float, float], FiringRules] = {}

    def memberships(self, bl: float, drd: float, drc: float) -> Memberships:
        """Membership of each input in each of its three sets."""
        dist = self.distance_sets
        return Memberships(
            battery=tuple(trapezoid(bl, p) for p in self.battery_sets),  # type: ignore[arg-type]
            drd=(trapezoid(drd, dist[0]), trapezoid(drd, dist[1]), trapezoid(drd, dist[2])),
            drc=(trapezoid(drc, dist[0]), trapezoid(drc, dist[1]), trapezoid(drc, dist[2])),
        )

    def strengths(self, bl: float, drd: float, drc: float) -> np.ndarray:
        """alpha_i for the 27 rules: the product of the rule's three memberships.

        The array is shared through a cache and read-only.
        """
        key = (bl, drd, drc)
        found = self._strengths.get(key)
        if found is None:
            m = self.memberships(bl, drd, drc)
            # The outer product's C order is exactly rule 9 b + 3 d + c.
            found = np.multiply.outer(np.multiply.outer(m.battery, m.drd), m.drc).ravel()
            found.flags.writeable = False
            _remember(self._strengths, key, found, self.CACHE_SIZE)
        return found

    def firing(self, bl: float, drd: float, drc: float) -> FiringRules:
        """The rules that fire for this input and their normalised strengths."""
        key = (bl, drd, drc)
        found = self._firing.get(key)
        if found is None:
            strengths = self.strengths(bl, drd, drc)
            index = np.flatnonzero(strengths)
            if index.size == 0:
                raise ValueError(
                    f"no rule fires for BL={bl}, DRD={drd}, DRC={drc}: the fuzzy sets leave a gap"
                )
            weight = strengths[index] / strengths.sum()
            index.flags.writeable = weight.flags.writeable = False
            rules, weights = tuple(index.tolist()), tuple(weight.tolist())
            slots = tuple((2 * rule, w) for rule, w in zip(rules, weights, strict=True))
            found = FiringRules(index, weight, rules, weights, slots)
            _remember(self._firing, key, found, self.CACHE_SIZE)
        return found

    def strongest(self, bl: float, drd: float, drc: float) -> tuple[str, str, str]:
        """The strongest set of each input (ties to the earlier set), as used by eq 12.

        Each input's set depends on that input alone, so each is remembered by its value:
        a robot meets far fewer distinct values than distinct (BL, DRD, DRC) triples.
        """
        distances = self._distance_labels
        battery = self._battery_labels.get(bl) or self._label(
            self._battery_labels, bl, self.battery_sets, BATTERY_SETS
        )
        to_d = distances.get(drd) or self._label(distances, drd, self.distance_sets, DISTANCE_SETS)
        to_c = distances.get(drc) or self._label(distances, drc, self.distance_sets, DISTANCE_SETS)
        return battery, to_d, to_c

    def _label(
        self,
        cache: dict[float, str],
        x: float,
        sets: tuple[Trapezoid, ...],
        labels: tuple[str, ...],
    ) -> str:
        """The name of ``x``'s strongest set among ``sets``, remembered in ``cache``."""
        memberships = (trapezoid(x, sets[0]), trapezoid(x, sets[1]), trapezoid(x, sets[2]))
        found = labels[_strongest(memberships)]
        _remember(cache, x, found, self.CACHE_SIZE)
        return found


def _remember(cache: dict, key: tuple, value: object, limit: int) -> None:
    # Bounded without bookkeeping: start afresh when full (a long lifelong run never grows it).
    if len(cache) >= limit:
        cache.clear()
    cache[key] = value
