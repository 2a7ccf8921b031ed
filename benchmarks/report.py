"""The suite's printed form: one row per figure, a details table, and the peers' quoted figures.

A :class:`Row` is one figure against its target: what we measured, the unit, the target as
text, whether it was met (``None`` where there is no target, or where this run cannot tell),
and the ratio to the bare-API floor measured in the same run where that means something
(our microseconds per robot-step over the floor's at the same fleet size and grid).
"""

from __future__ import annotations

from dataclasses import dataclass

from benchmarks.peers import LABELS, PeerRate
from benchmarks.throughput import Rate

PEERS: dict[str, dict[int, float]] = {
    "rware 2.0.0": {1: 9_000, 16: 13_000},
    "POGEMA 1.4.0": {1: 31_000, 16: 160_000},
    "bare-API floor": {1: 430_000, 16: 1_100_000},
    "numpy step": {1: 150_000, 16: 2_300_000, 1024: 54_000_000},
}
"""Robot-steps per second by fleet size, as the issue quotes them (another machine);
:mod:`benchmarks.peers` measures the peers themselves, here."""

PEER_SIZES = (1, 16, 1024)


@dataclass(frozen=True)
class Row:
    """One figure of the suite."""

    key: str
    """Stable name in the JSON (``fleet_10x10_n16``)."""
    figure: str
    value: float | None
    unit: str
    target: str = ""
    met: bool | None = None
    floor: float | None = None
    """Our cost over the floor's (x slower), where meaningful."""
    note: str = ""


def number(value: float | None) -> str:
    """``value`` with thousands separators when large, three significant digits when small."""
    if value is None:
        return "-"
    if abs(value) >= 1000:
        return f"{value:,.0f}"
    if abs(value) >= 10:
        return f"{value:.1f}"
    return f"{value:.3g}"


def verdict(met: bool | None) -> str:
    return "-" if met is None else ("met" if met else "MISSED")


def table(rows: list[Row]) -> str:
    """The rows as a fixed-width table; notes follow their row, indented."""
    width = max([len("figure"), *(len(r.figure) for r in rows)])
    head = f"{'figure':<{width}} {'ours':>13} {'unit':<15} {'target':<11} {'met':<6} {'x floor':>8}"
    lines = [head, "-" * len(head)]
    for r in rows:
        ratio = "-" if r.floor is None else f"{r.floor:.2f}"
        lines.append(
            f"{r.figure:<{width}} {number(r.value):>13} {r.unit:<15} {r.target or '-':<11} "
            f"{verdict(r.met):<6} {ratio:>8}"
        )
        if r.note:
            lines.append(f"{'':<{width}}   ({r.note})")
    return "\n".join(lines)


def details(rates: list[Rate]) -> str:
    """How each dict-API case ran: budget used, resets, moves, build time."""
    w = max([6, *(len(r.env) for r in rates)])
    lines = [
        f"{'env':<{w}} {'grid':>6} {'n':>5} {'robot-steps':>12} {'env steps':>10} {'resets':>7} "
        f"{'moved':>6} {'timed s':>8} {'build s':>8} {'us/robot-step':>14}"
    ]
    for r in rates:
        lines.append(
            f"{r.env:<{w}} {r.grid:>6} {r.n:>5} {r.robot_steps:>12,} {r.env_steps:>10,} "
            f"{r.resets:>7} {r.moves / r.robot_steps:>6.0%} {r.seconds:>8.2f} "
            f"{r.build_seconds:>8.2f} {r.us_per_robot_step:>14.2f}"
        )
    return "\n".join(lines)


def peer_block(ours: dict[str, dict[int, float]], measured: list[PeerRate]) -> str:
    """The issue's quoted figures beside ours (robot-steps/s by n), clearly apart, and the
    peers measured in this run where they were (``--peers``)."""
    lines = [
        "peers (quoted in the issue, from another machine; NOT measured here), robot-steps/s:",
        f"  {'':<48}" + "".join(f"{'n=' + str(n):>13}" for n in PEER_SIZES),
    ]
    for name, figures in PEERS.items():
        lines.append(f"  {name + ' (quoted)':<48}" + _cells(figures))
    if measured:
        lines.append("peers measured in this run, same driver, robot-steps/s:")
        for peer, label in LABELS.items():
            rates = [p for p in measured if p.peer == peer]
            lines.append(f"  {label:<48}" + _cells({p.n: p.per_second or None for p in rates}))
        lines.extend(f"    ({LABELS[p.peer]} n={p.n}: {p.error})" for p in measured if p.error)
    lines.append("ours, measured in this run, robot-steps/s:")
    for name, figures in ours.items():
        lines.append(f"  {name:<48}" + _cells(figures))
    return "\n".join(lines)


def _cells(figures: dict[int, float | None]) -> str:
    return "".join(f"{number(figures.get(n)):>13}" for n in PEER_SIZES)
