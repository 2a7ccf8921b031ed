"""Plain-text versions of the paper's Tables 2-5, the published columns beside ours.

A cell of ours is one seed's value, or ``mean ± sd`` over the seeds that count, ``(k/N)`` when
only k of N do: a learner's once it reached its five successes (else ``n.c.``), a one-episode
baseline's once it reached D (else ``fail``). The paper's scenario k is the k-th scenario of the
paper's file; for other files only our columns are printed.
"""

from __future__ import annotations

import itertools
import statistics
import textwrap
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from arp_agent.config import AgentConfig
from arp_agent.records import RunResult
from fleet.reports.paper_values import PAPER_METHODS, PaperTables, load_paper_tables

if TYPE_CHECKING:
    from fleet.experiments.reproduce import ReproductionReport, ScenarioRuns

_PAPER_ORDER = tuple(m.lower() for m in PAPER_METHODS)
_TABLE_SHAPES = {"fql": "27 rules x 2 actions", "ql": "101^3 states x 2 actions"}
"""What the learned tables hold, as the paper counts them (Discussion)."""

_WIDTH = 100
"""Closing lines and notes are wrapped to this width; tables are as wide as their columns."""

_DIGITS = {"epochs": 0, "final_bl": 1, "steps": 0, "a1": 0, "a2": 0}


@dataclass(frozen=True)
class Column:
    """One column of a text table: a group ("paper", "ours" or "" for labels) and its cells."""

    group: str
    header: str
    cells: list[str]
    left: bool = False
    """Left-align (labels); numbers are right-aligned."""


def render(title: str, columns: Sequence[Column], notes: Sequence[str] = ()) -> str:
    """Lay ``columns`` out under ``title``: a group line, a header line, a rule, the rows."""
    widths = [max([len(c.header), *(len(x) for x in c.cells)]) for c in columns]
    groups = itertools.groupby(range(len(columns)), key=lambda i: columns[i].group)
    blocks = [list(block) for _, block in groups]
    align = [str.ljust if c.left else str.rjust for c in columns]

    def line(texts: Sequence[str]) -> str:
        parts = ["  ".join(align[i](texts[i], widths[i]) for i in block) for block in blocks]
        return " | ".join(parts).rstrip()

    spans = [sum(widths[i] for i in b) + 2 * (len(b) - 1) for b in blocks]
    centred = [columns[b[0]].group.center(w) for b, w in zip(blocks, spans, strict=True)]
    group_line = " | ".join(centred).rstrip()
    header = line([c.header for c in columns])
    rows = [line([c.cells[r] for c in columns]) for r in range(len(columns[0].cells))]
    out = [title, group_line, header, "-" * len(header), *rows]
    wrapped = [
        textwrap.fill(n, _WIDTH, initial_indent="  ", subsequent_indent="    ") for n in notes
    ]
    return "\n".join([*out, *wrapped])


def counts(run: RunResult) -> bool:
    """Whether ``run`` has the episode the paper reports (its successes, or one episode at D)."""
    return run.reported.success and (run.converged or run.epochs == 1)


def stat_cell(values: Sequence[float], total: int, digits: int, missing: str = "n.c.") -> str:
    """One value (``total`` = 1), else ``mean ± sd`` and ``(k/total)`` when values are short."""
    if not values:
        return missing
    if total == 1:
        return f"{values[0]:.{digits}f}"
    shown = max(digits, 1)
    text = f"{statistics.fmean(values):.{shown}f}"
    if len(values) > 1:
        text += f" ± {statistics.stdev(values):.{shown}f}"
    if len(values) < total:
        text += f" ({len(values)}/{total})"
    return text


def counted_values(runs: Sequence[RunResult], metric: str) -> list[float]:
    """``metric`` of the runs that count for it (epochs: those that converged): what a cell of
    Tables 2-5 is made of."""
    if metric == "epochs":
        return [float(r.epochs) for r in runs if r.converged]
    return [float(getattr(r.reported, metric)) for r in runs if counts(r)]


def our_cell(runs: Sequence[RunResult], metric: str) -> str:
    """Our cell for ``metric`` over the seeds of one scenario and method."""
    missing = "fail" if runs and all(r.epochs == 1 for r in runs) else "n.c."
    return stat_cell(counted_values(runs, metric), len(runs), _DIGITS[metric], missing)


def paper_cell(paper: PaperTables, table: int, number: int, method: str, metric: str) -> str:
    """The published cell, ``NA`` where the paper prints NA."""
    value = paper.value(table, number, method, metric)
    return "NA" if value is None else f"{value:.{_DIGITS[metric]}f}"


def ordered_methods(methods: Sequence[str]) -> list[str]:
    """The paper's methods first in its order (FIS, QL, FQL), then the others as given."""
    return [m for m in _PAPER_ORDER if m in methods] + [m for m in methods if m not in _PAPER_ORDER]


def learners(report: ReproductionReport) -> list[str]:
    """Our methods that learn (they have epochs), in table order."""
    return [
        m
        for m in ordered_methods(report.methods)
        if any(r.learns for s in report.scenarios for r in s.runs[m])
    ]


def _columns(
    report: ReproductionReport,
    table: int,
    metrics: Sequence[str],
    ours: Sequence[str],
    paper: PaperTables | None,
) -> list[Column]:
    """A row per scenario and metric: labels, the paper's columns (for its file), then ours."""
    paper = paper or load_paper_tables()
    keys = [(s, k) for s in report.scenarios for k in metrics]
    labels = [s.label if k == metrics[0] else "" for s, k in keys]
    cols = [Column("", "Scenario", labels, left=True)]
    if len(metrics) > 1:
        cols.append(Column("", "Action", [k for _s, k in keys], left=True))
    if report.paper:
        cols += [
            Column("paper", m, [paper_cell(paper, table, s.number or 0, m, k) for s, k in keys])
            for m in PAPER_METHODS
        ]
    cols += [Column("ours", m.upper(), [our_cell(s.runs[m], k) for s, k in keys]) for m in ours]
    return cols


def _legend(report: ReproductionReport) -> str:
    text = "n.c. = not converged (no 5th success); fail = the one baseline episode missed D"
    if report.seeds > 1:
        text += f"; mean ± sd over {report.seeds} seeds, (k/N) = seeds that count"
    return text


def table2(report: ReproductionReport, paper: PaperTables | None = None) -> str:
    """Table 2: epochs to five successful episodes (FIS does not learn: NA)."""
    cols = _columns(report, 2, ["epochs"], learners(report), paper)
    return render("Table 2. Epochs until the 5th successful episode", cols, [_legend(report)])


def table3(report: ReproductionReport, paper: PaperTables | None = None) -> str:
    """Table 3: battery level (%) at the end of the 5th successful episode."""
    cols = _columns(report, 3, ["final_bl"], ordered_methods(report.methods), paper)
    notes = [_legend(report)]
    if report.paper:
        notes.append(
            "paper: its QL levels are whole numbers off its own 100 - 1.83 (steps - 2), and "
            "FIS scenario 11 reads 70.1 where 18 steps give 70.7"
        )
    return render("Table 3. Battery level (%) at the end of the 5th success", cols, notes)


def table4(report: ReproductionReport, paper: PaperTables | None = None) -> str:
    """Table 4: steps of the 5th successful episode."""
    cols = _columns(report, 4, ["steps"], ordered_methods(report.methods), paper)
    return render("Table 4. Steps of the 5th successful episode", cols, [_legend(report)])


def table5(report: ReproductionReport, paper: PaperTables | None = None) -> str:
    """Table 5: how often a1 (go to D) and a2 (go to the station) were chosen, two rows each."""
    cols = _columns(report, 5, ["a1", "a2"], ordered_methods(report.methods), paper)
    title = "Table 5. Times a1 (go to D) and a2 (go to the BCS) were chosen in the 5th success"
    return render(title, cols, [_legend(report)])


def _pooled(report: ReproductionReport, method: str, metric: str) -> list[float]:
    return counted_values([r for s in report.scenarios for r in s.runs.get(method, [])], metric)


def _paper_pooled(paper: PaperTables, table: int, method: str, metric: str) -> list[float]:
    values = [paper.value(table, k, method, metric) for k in paper.scenarios(table)]
    return [v for v in values if v is not None]


def _versus(label: str, fql: list[float], ql: list[float], how: Callable[..., float]) -> str:
    if not fql or not ql:
        return f"{label} n/a"
    return f"{label} {how(fql):.1f} vs {how(ql):.1f}"


def summary(report: ReproductionReport, paper: PaperTables | None = None) -> str:
    """FQL vs QL in one line (median epochs, mean final BL, mean steps), the paper's beside."""
    if not {"fql", "ql"} <= set(report.methods):
        return "FQL vs QL: needs both methods"
    paper = paper or load_paper_tables()
    stats = (
        ("median epochs", 2, "epochs", statistics.median),
        ("mean final BL", 3, "final_bl", statistics.fmean),
        ("mean steps", 4, "steps", statistics.fmean),
    )
    parts = []
    for label, table, metric, how in stats:
        text = _versus(label, *(_pooled(report, m, metric) for m in ("fql", "ql")), how)
        if report.paper:
            pub = (_paper_pooled(paper, table, m, metric) for m in ("FQL", "QL"))
            text += " (paper " + _versus("", *pub, how).strip() + ")"
        parts.append(text)
    # Epochs count converged runs only, so say how many that is.
    done = {m: [r.converged for s in report.scenarios for r in s.runs[m]] for m in ("fql", "ql")}
    parts.append("converged " + " vs ".join(f"{sum(v)}/{len(v)}" for v in done.values()))
    return "FQL vs QL: " + "; ".join(parts)


def oracle_gaps(report: ReproductionReport) -> str:
    """Every method's mean step gap to the oracle, per scenario and seed where both count."""
    if "oracle" not in report.methods:
        return "Step gap to the oracle: the oracle was not run"
    parts = []
    for method in [m for m in ordered_methods(report.methods) if m != "oracle"]:
        gaps = [
            mine.reported.steps - best.reported.steps
            for s in report.scenarios
            for mine, best in zip(s.runs[method], s.runs["oracle"], strict=True)
            if counts(mine) and counts(best)
        ]
        parts.append(f"{method} {statistics.fmean(gaps):+.1f}" if gaps else f"{method} n/a")
    head = "Mean step gap to the oracle (shortest feasible route, a lower bound): "
    return head + ", ".join(parts)


def plural(n: int, word: str) -> str:
    """ "1 seed", "2 seeds"."""
    return f"{n} {word}" if n == 1 else f"{n} {word}s"


def run_time(report: ReproductionReport) -> str:
    """ "15 scenarios x 7 methods x 1 seed in 3.2 s"."""
    return (
        f"{plural(len(report.scenarios), 'scenario')} x {plural(len(report.methods), 'method')}"
        f" x {plural(report.seeds, 'seed')} in {report.seconds:.1f} s"
        + (f" on {report.workers} workers" if report.workers > 1 else "")
    )


def _size(n: int) -> str:
    for unit, scale in (("MB", 1e6), ("kB", 1e3)):
        if n >= scale:
            return f"{n / scale:.1f} {unit} ({n:,} B)"
    return f"{n} B"


def memory(report: ReproductionReport) -> str:
    """The memory of each learner's table (RunResult.table_bytes), and the QL/FQL ratio."""
    sizes = {
        m: max(r.table_bytes for s in report.scenarios for r in s.runs[m]) for m in learners(report)
    }
    if not sizes:
        return "Learned tables: no learner was run"
    parts = [
        f"{m} {_size(b)}" + (f" [{_TABLE_SHAPES[m]}]" if m in _TABLE_SHAPES else "")
        for m, b in sizes.items()
    ]
    text = "Learned tables: " + ", ".join(parts)
    if sizes.get("fql") and "ql" in sizes:
        text += f"; QL needs {sizes['ql'] / sizes['fql']:,.0f}x the memory of FQL"
    return text


def _charged(s: ScenarioRuns, method: str, counted_only: bool = True) -> bool:
    """Whether a reported episode of ``method`` charged (of a run that counts, if
    ``counted_only``: the tables show the others as n.c. or fail)."""
    return any((counts(r) or not counted_only) and r.reported.charges > 0 for r in s.runs[method])


def charging(report: ReproductionReport) -> str:
    """How many scenarios needed a charge at all, and how often each method charged."""
    n = len(report.scenarios)
    which = "reported episode" + (" of any seed" if report.seeds > 1 else "")
    counted = {
        m: sum(_charged(s, m) for s in report.scenarios) for m in ordered_methods(report.methods)
    }
    parts = ", ".join(f"{m} {c}" for m, c in counted.items())
    text = f"Scenarios (of {n}) whose {which} charged (n.c. and fail left out): {parts}"
    if "oracle" in counted:
        # A map needs a charge if the oracle charged, even on the way to failing.
        need = sum(_charged(s, "oracle", counted_only=False) for s in report.scenarios)
        text += f". The oracle charged in {need}: a full battery suffices in {n - need} of {n}"
    return text


def accounting(report: ReproductionReport) -> str:
    """Our battery accounting, and (for the paper's file) the paper's, which is not fitted."""
    battery = report.scenarios[0].agent.battery if report.scenarios else None
    ours = f"BL = {battery.capacity:g} - {battery.drain_per_step:g} x moves" if battery else "n/a"
    text = f"Battery: ours {ours} (standby steps and bumps drain nothing)"
    if report.paper:
        text += (
            "; the paper's steps exceed its draining moves by two (its BL = 100 - 1.83 (steps - 2),"
            " docs/design.md): shown beside ours, not fitted"
        )
    return text


def settings(report: ReproductionReport) -> str:
    """The knobs the paper leaves open, as the first scenario set them (docs/design.md)."""
    if not report.scenarios:
        return "Settings: no scenarios"
    first = report.scenarios[0]
    agent, training = first.agent, first.training
    text = (
        f"Settings: profile={report.profile}, sensing={agent.sensing}, planner={agent.planner}, "
        f"lambda={agent.learning.lam:g}, eps={agent.learning.epsilon_scale:g}/"
        f"({agent.learning.epsilon_scale:g}+T), rho0={agent.apf.rho0:g}, "
        f"max_steps={training.max_steps}, successes={training.successes}, "
        f"max_episodes={training.max_episodes}"
    )
    if changed := _other_readings(agent):
        text += f"; other readings: {', '.join(changed)}"
    same = all(s.agent == agent and s.training == training for s in report.scenarios)
    return text + ("" if same else " (first scenario; others differ)")


_IN_SETTINGS = {"sensing", "planner", "learning.lam", "learning.epsilon_scale", "apf.rho0"}
"""The agent's fields :func:`settings` names whatever their value."""


def _other_readings(agent: AgentConfig) -> list[str]:
    """``field=value`` for every other field of ``agent`` off its default (``docs/design.md``'s
    knobs, e.g. ``learning.ql_ties=random``): what the settings line would otherwise hide."""

    def flat(data: dict, prefix: str = "") -> dict[str, object]:
        out: dict[str, object] = {}
        for key, value in data.items():
            name = f"{prefix}{key}"
            out |= flat(value, f"{name}.") if isinstance(value, dict) else {name: value}
        return out

    ours, default = flat(agent.model_dump()), flat(AgentConfig().model_dump())
    return [f"{k}={v}" for k, v in ours.items() if k not in _IN_SETTINGS and v != default.get(k)]


def _written(report: ReproductionReport) -> str:
    from fleet.reports.headline import HEADLINE_JSON

    headline = f", {report.csv_path.with_name(HEADLINE_JSON)}" if report.headline else ""
    written = report.csv_path.with_name("profile.json")  # (reproduce_file's, not in-memory runs')
    profile = f", {written}" if written.exists() else ""
    figures = f", {len(report.figures)} figures" if report.figures else ""
    parquet = f", {report.parquet_path}" if report.parquet_path else ""
    return f"Wrote {report.csv_path}{parquet}{headline}{profile}{figures}"


def format_report(report: ReproductionReport, paper: PaperTables | None = None) -> str:
    """Everything ``fleet reproduce`` prints: the four tables, then the closing lines."""
    paper = paper or load_paper_tables()
    head = f"Reproduction of {report.source}: {run_time(report)}"
    if not report.paper:
        head += " (not the paper's scenarios: our columns only)"
    tables = [table(report, paper) for table in (table2, table3, table4, table5)]
    others = (oracle_gaps, memory, charging, accounting, settings, _written)
    tested = report.headline.lines() if report.headline else []
    closing = [summary(report, paper), *tested, *(line(report) for line in others)]
    wrapped = [textwrap.fill(line, _WIDTH, subsequent_indent="  ") for line in closing]
    return "\n\n".join([head, *tables, "\n".join(wrapped)])
