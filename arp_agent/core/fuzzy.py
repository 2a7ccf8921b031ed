"""Fig. 2's fuzzy sets, Table 1's 27 rules, and eq 12's reward.

Rule ``i`` (0-based) is ``9 * b + 3 * d + c`` for the BL set ``b`` (VLB, LB, FB), the DRD set
``d`` and the DRC set ``c`` (C, N, F): the row order of Table 1. A rule's strength alpha_i is
the product of its three memberships, ``(m_b * m_d) * m_c``. A rule base is the two rows of
its sets (``sets[0]``: BL's three trapezoids, ``sets[1]``: the distances'), each trapezoid
``(a, b, c, d)``: 0 below a, rising to 1 at b, 1 up to c, falling to 0 at d.
"""

from __future__ import annotations

import numpy as np

from arp_agent.core.jit import jit

BATTERY_SETS: tuple[str, ...] = ("VLB", "LB", "FB")
DISTANCE_SETS: tuple[str, ...] = ("C", "N", "F")
N_RULES = 27


def rule_labels() -> list[tuple[str, str, str]]:
    """``(BL, CDD, CDC)`` labels of the 27 rules, in Table 1's order."""
    return [(b, d, c) for b in BATTERY_SETS for d in DISTANCE_SETS for c in DISTANCE_SETS]


@jit
def trapezoid(x: float, points: np.ndarray) -> float:
    """Membership of ``x`` in the trapezoid ``(a, b, c, d)``; a == b or c == d make shoulders."""
    a, b, c, d = points[0], points[1], points[2], points[3]
    if b <= x <= c:
        return 1.0
    if a < x < b:
        return (x - a) / (b - a)
    if c < x < d:
        return (d - x) / (d - c)
    return 0.0


@jit
def strongest(x: float, sets: np.ndarray) -> int:
    """The set of three with the highest membership of ``x``, ties to the earlier."""
    best, top = 0, trapezoid(x, sets[0])
    for i in range(1, 3):
        membership = trapezoid(x, sets[i])
        if membership > top:
            best, top = i, membership
    return best


@jit
def pairwise_sum(values: np.ndarray, n: int) -> float:
    """The sum of ``values[:n]`` (n at most 128) as numpy adds them: in turn below 8 values,
    else eight running sums added in pairs, then the rest in turn."""
    if n < 8:
        total = -0.0
        for i in range(n):
            total += values[i]
        return total
    r = values[:8].copy()
    i = 8
    while i < n - n % 8:
        for j in range(8):
            r[j] += values[i + j]
        i += 8
    total = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
    while i < n:
        total += values[i]
        i += 1
    return total


@jit
def strengths(bl: float, drd: float, drc: float, sets: np.ndarray) -> np.ndarray:
    """alpha_i of the 27 rules for the inputs ``(BL, DRD, DRC)``."""
    out = np.empty(N_RULES)
    for b in range(3):
        m_b = trapezoid(bl, sets[0, b])
        for d in range(3):
            m_bd = m_b * trapezoid(drd, sets[1, d])
            for c in range(3):
                out[9 * b + 3 * d + c] = m_bd * trapezoid(drc, sets[1, c])
    return out


@jit
def firing(bl: float, drd: float, drc: float, sets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The rules that fire (non-zero strength), ascending, and their strengths over the sum
    of all 27 (eq 4-6's alpha_i / sum alpha). None firing is a gap between the sets, which
    :class:`~arp_agent.config.FuzzyConfig` refuses (and this raises, for sets that got past
    it)."""
    alpha = strengths(bl, drd, drc, sets)
    total = pairwise_sum(alpha, N_RULES)
    n = 0
    for i in range(N_RULES):
        if alpha[i] != 0.0:
            n += 1
    if n == 0:
        raise ValueError("no rule fires: the fuzzy sets leave a gap at these inputs")
    rules = np.empty(n, np.int64)
    weights = np.empty(n)
    k = 0
    for i in range(N_RULES):
        if alpha[i] != 0.0:
            rules[k], weights[k] = i, alpha[i] / total
            k += 1
    return rules, weights


@jit
def paper_reward(bl: float, drd: float, drc: float, sets: np.ndarray) -> float:
    """Eq 12: +1 if DRD's strongest set is C (near D), else +0.1 if DRC's is C (near the
    station), else -1 if DRC's is F and BL's is VLB (far from it on a very low battery),
    else 0; the cases in the paper's order."""
    if strongest(drd, sets[1]) == 0:
        return 1.0
    to_station = strongest(drc, sets[1])
    if to_station == 0:
        return 0.1
    if to_station == 2 and strongest(bl, sets[0]) == 0:
        return -1.0
    return 0.0


@jit
def weighted_reward(bl: float, drd: float, drc: float, sets: np.ndarray) -> float:
    """Eq 12 by memberships: each case's value times how far it holds, summed,
    ``m_C(DRD) + 0.1 m_C(DRC) - m_F(DRC) m_VLB(BL)``."""
    near_d, near_s = trapezoid(drd, sets[1, 0]), trapezoid(drc, sets[1, 0])
    return near_d + 0.1 * near_s - trapezoid(drc, sets[1, 2]) * trapezoid(bl, sets[0, 0])
