"""Score readings of the paper's open points by their distance to its Tables 2-5.

Each combination is a set of ``--set`` values (the knobs of ``arp_agent/config.py``), run as
``fleet reproduce`` runs it: FIS, QL and FQL on the 15 maps of ``scenarios/paper.yaml``, seeds
0..N-1. Stage 1 changes one knob at a time from the default, and reruns the default on other
maps and other seeds (how far our maps and seeds alone move the distances); stage 2 is the
full factorial over the ``--factorial`` single changes closest to the paper; stage 3 is greedy
forward selection from the closest combination so far: each round adds every single change on a
knob the combination leaves alone, in turn, and keeps the one that lowers ``overall`` most,
until none does (or ``--rounds`` rounds). A combination scored before is not run again.

    python scripts/search_readings.py --seeds 10 --workers 2 --out out/search

Distance: a cell's relative error is ``|ours - paper| / max(|paper|, 1)`` (so the paper's
zero a2 counts for FIS compare in counts), ours the mean over the seeds that reached their
5th success (epochs: the median over the converged seeds); a cell no seed filled scores 1.
A table's distance is the mean over its cells; the headline's, over the headline numbers
(:data:`HEADLINE`); ``overall`` is the mean of the four tables' and the headline's. Prints
every combination, closest first, with how far each is behind the closest and whether that is
within one sd of the default's ``overall`` over its map and seed sets (the search's own noise),
and the row the one-standard-error rule chooses (:func:`choose`), and writes them to
``OUT/search.csv`` (its ``chosen`` column). ``--from-csv FILE`` ranks and chooses again from a
table written before, running nothing:

    python scripts/search_readings.py --from-csv docs/readings_search.csv --out out/search
"""

from __future__ import annotations

import argparse
import csv
import itertools
import resource
import statistics
import sys
import time
from collections.abc import Callable, Sequence
from functools import partial
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from make_paper_scenarios import PAPER, PAPER_OBSTACLES, draw_obstacles, reachable

from arp_agent.records import RunResult
from fleet.experiments.executors import run_local
from fleet.experiments.reproduce import RunTask, run_robot, run_task
from fleet.reports.paper_values import TABLE_METRICS, PaperTables, load_paper_tables
from fleet.reports.tables import counted_values
from fleet.scenario.loader import load_scenarios
from fleet.scenario.model import Scenario

ROOT = Path(__file__).resolve().parents[1]
METHODS = ("fis", "ql", "fql")

SINGLES: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("T = steps of the episode", ("agent.learning.epsilon_clock=episode_steps",)),
    ("T = episodes", ("agent.learning.epsilon_clock=episodes",)),
    ("QL ties at random", ("agent.learning.ql_ties=random",)),
    ("QL starts U[0, 0.01)", ("agent.learning.ql_init=0.01",)),
    ("FQL explores globally", ("agent.learning.fql_explore=global",)),
    ("eq 5 argmax of fuzzy Q", ("agent.learning.fql_action=argmax",)),
    ("obstacles known", ("agent.sensing=full",)),
    ("eq 2 as printed", ("agent.apf.repulsion=printed",)),
    ("rho0 = 1.5", ("agent.apf.rho0=1.5",)),
    ("rho0 = 3", ("agent.apf.rho0=3",)),
    ("eq 12 before the move", ("agent.reward.state=before",)),
    ("eq 12 by memberships", ("agent.reward.sets=weighted",)),
    ("BCS ends, a failure", ("agent.charger_ends=failure",)),
    ("BCS ends, a success", ("agent.charger_ends=success",)),
    ("lambda = 0", ("agent.learning.lam=0",)),
    ("lambda = 0.5", ("agent.learning.lam=0.5",)),
    ("cap 50 steps", ("training.max_steps=50",)),
)
"""Stage 1: one reading changed from the default each."""

MAP_REDRAWS = 4
"""Stage 1 also runs the default on this many other draws of the 15 maps (seeds 2023...)."""


def _error(ours: float | None, paper: float) -> float:
    return 1.0 if ours is None else abs(ours - paper) / max(abs(paper), 1.0)


def _cell(runs: Sequence[RunResult], metric: str) -> float | None:
    """Our value of a table's cell, made of what the printed cell is (``counted_values``):
    the median epochs, else the mean; None where no run counts."""
    values = counted_values(runs, metric)
    if not values:
        return None
    return float(statistics.median(values) if metric == "epochs" else statistics.fmean(values))


def table_distances(by_map: list[dict[str, list[RunResult]]], paper: PaperTables) -> list[float]:
    """Tables 2-5's mean relative errors; ``by_map[k]`` the runs on the paper's map k + 1."""
    out = []
    for table, metrics in TABLE_METRICS.items():
        errors = [
            _error(_cell(runs[m], metric), value)
            for k, runs in enumerate(by_map)
            for m in METHODS
            for metric in metrics
            if (value := paper.value(table, k + 1, m, metric)) is not None
        ]
        out.append(statistics.fmean(errors))
    return out


def _pool(by_map: list[dict[str, list[RunResult]]], method: str, metric: str) -> list[float]:
    return counted_values([r for runs in by_map for r in runs[method]], metric)


def _paper_pool(paper: PaperTables, method: str, metric: str) -> list[float]:
    table = next(t for t, ms in TABLE_METRICS.items() if metric in ms)
    return [paper.value(table, k, method, metric) or 0.0 for k in range(1, 16)]


HEADLINE: tuple[tuple[str, str, str, Callable[[list[float]], float]], ...] = (
    ("FQL median epochs", "fql", "epochs", statistics.median),
    ("QL median epochs", "ql", "epochs", statistics.median),
    ("FIS min steps", "fis", "steps", min),
    ("FIS max steps", "fis", "steps", max),
    ("FQL mean steps", "fql", "steps", statistics.fmean),
    ("QL mean steps", "ql", "steps", statistics.fmean),
    ("FQL mean a2", "fql", "a2", statistics.fmean),
    ("QL mean a2", "ql", "a2", statistics.fmean),
    ("FIS mean BL", "fis", "final_bl", statistics.fmean),
    ("QL mean BL", "ql", "final_bl", statistics.fmean),
    ("FQL mean BL", "fql", "final_bl", statistics.fmean),
)
"""The headline numbers: each over every run that counts on every map (the paper's: over its
15 rows), and the maps FQL and QL converged on (the share of converged runs x 15; paper 15)."""


def headline(by_map: list[dict[str, list[RunResult]]], paper: PaperTables) -> dict[str, float]:
    """Our headline numbers and their distance (``distance``) to the paper's."""
    ours: dict[str, float] = {}
    errors = []
    for label, method, metric, how in HEADLINE:
        pooled = _pool(by_map, method, metric)
        ours[label] = how(pooled) if pooled else float("nan")
        errors.append(
            _error(ours[label] if pooled else None, how(_paper_pool(paper, method, metric)))
        )
    for method in ("fql", "ql"):
        runs = [r for runs in by_map for r in runs[method]]
        ours[f"{method.upper()} converged"] = 15 * sum(r.converged for r in runs) / len(runs)
        errors.append(_error(ours[f"{method.upper()} converged"], 15.0))
    return ours | {"distance": statistics.fmean(errors)}


def redrawn_maps(scenarios: list[Scenario], seed: int) -> list[Scenario]:
    """The paper's scenarios on 15 other maps, drawn as ``scripts/make_paper_scenarios.py``
    drew ours, from ``seed``."""
    rng = np.random.default_rng(seed)
    maps = [draw_obstacles(rng, PAPER, PAPER_OBSTACLES, reachable(PAPER)) for _ in scenarios]
    return [
        Scenario.model_validate(
            s.model_dump(exclude={"grid"}) | {"grid": {"size": 10, "obstacles": cells}}
        )
        for s, cells in zip(scenarios, maps, strict=True)
    ]


Combination = tuple[str, str, tuple[str, ...], list[Scenario], range]
"""(stage, label, overrides, the 15 scenarios, the seeds)."""


def run_all(combos: list[Combination], workers: int) -> list[list[dict[str, list[RunResult]]]]:
    """Every combination's runs, on one pool: ``[combination][map][method]``, in seed order."""
    flat = [(c, k) for c in range(len(combos)) for k in range(len(combos[c][3]))]
    tasks: list[RunTask] = [
        ((i, m, seed), combos[c][3][k], run_robot)
        for i, (c, k) in enumerate(flat)
        for m in METHODS
        for seed in combos[c][4]
    ]
    # (reproduce's own task: each run back with only the episodes the tables read)
    found: dict[tuple[int, str, int], RunResult] = dict(run_local(run_task, tasks, workers))
    out: list[list[dict[str, list[RunResult]]]] = [[] for _ in combos]
    for i, (c, _) in enumerate(flat):
        out[c].append({m: [found[(i, m, s)] for s in combos[c][4]] for m in METHODS})
    return out


def score(combos: list[Combination], workers: int, paper: PaperTables) -> list[dict[str, object]]:
    """One row per combination: its distances and headline numbers."""
    rows = []
    for (stage, label, sets, _, seeds), by_map in zip(
        combos, run_all(combos, workers), strict=True
    ):
        tables = table_distances(by_map, paper)
        head = headline(by_map, paper)
        row: dict[str, object] = {"stage": stage, "label": label, "set": " ".join(sets)}
        row |= dict(zip(("t2", "t3", "t4", "t5"), tables, strict=True))
        row |= {"headline": head.pop("distance")}
        row["overall"] = statistics.fmean([*tables, row["headline"]])  # type: ignore[list-item]
        row |= {"seeds": f"{seeds.start}-{seeds.stop - 1}"} | head
        rows.append(row)
    return rows


Reading = tuple[str, tuple[str, ...]]
"""(label, overrides): a combination of single changes."""


def _knobs(sets: Sequence[str]) -> set[str]:
    return {o.split("=", 1)[0] for o in sets}


def additions(current: Reading, singles: Sequence[Reading]) -> list[Reading]:
    """``current`` plus each single change on knobs it leaves alone (so never two values of
    one knob), in the order of ``singles``."""
    used = _knobs(current[1])
    return [
        (f"{current[0]} + {label}" if current[1] else label, current[1] + sets)
        for label, sets in singles
        if not used & _knobs(sets)
    ]


def forward_select(
    start: Reading,
    start_score: float,
    singles: Sequence[Reading],
    evaluate: Callable[[list[Reading]], list[float]],
    rounds: int,
) -> list[tuple[Reading, float]]:
    """Greedy forward selection: from ``start``, add the single change whose combination
    ``evaluate`` scores lowest, while that lowers the score, for at most ``rounds`` rounds
    (ties: the first in ``singles``). The readings kept, ``start`` first, with their scores."""
    path = [(start, start_score)]
    for _ in range(rounds):
        options = additions(path[-1][0], singles)
        if not options:
            break
        score, pick = min(zip(evaluate(options), options, strict=True), key=lambda x: x[0])
        if score >= path[-1][1]:
            break
        path.append((pick, score))
    return path


RERUNS = ("seeds", "maps")
"""The stages that rerun the default on other seeds and maps: with ``design``, their spread is
the search's noise."""
NOISE = ("design", *RERUNS)


def stage_one(paper_file: Path, seeds: range) -> list[Combination]:
    """The default, on other seeds and other maps, and each single change."""
    base = load_scenarios(paper_file)
    n = len(seeds)
    combos: list[Combination] = [("design", "default (design)", (), base, seeds)]
    combos.append(("seeds", f"default, seeds {n}-{2 * n - 1}", (), base, range(n, 2 * n)))
    for k in range(2023, 2023 + MAP_REDRAWS):
        label = f"default, maps redrawn (seed {k})"
        combos.append(("maps", label, (), redrawn_maps(base, k), seeds))
    return combos + [
        ("single", label, sets, load_scenarios(paper_file, sets), seeds) for label, sets in SINGLES
    ]


def stage_two(rows: list[dict[str, object]], factorial: int) -> list[Reading]:
    """Every combination of two or more of the ``factorial`` single changes closest to the
    paper (and closer than the default)."""
    singles = sorted((r for r in rows if r["stage"] == "single"), key=lambda r: r["overall"])
    default = next(r["overall"] for r in rows if r["stage"] == "design")
    better = [r for r in singles if r["overall"] < default][:factorial]  # type: ignore[operator]
    chosen = [(str(r["label"]), dict(SINGLES)[str(r["label"])]) for r in better]
    return [
        (" + ".join(label for label, _ in picks), tuple(o for _, sets in picks for o in sets))
        for n in range(2, len(chosen) + 1)
        for picks in itertools.combinations(chosen, n)
    ]


class Scorer:
    """Scores readings on the paper's maps, each set of overrides once, into ``rows``."""

    def __init__(self, paper_file: Path, seeds: range, workers: int) -> None:
        self.paper_file, self.seeds, self.workers = paper_file, seeds, workers
        self.paper = load_paper_tables()
        self.rows: list[dict[str, object]] = []

    def run(self, combos: list[Combination]) -> None:
        """Score ``combos`` and keep their rows."""
        if combos:
            self.rows += score(combos, self.workers, self.paper)

    def scored(self) -> dict[frozenset[str], dict[str, object]]:
        """The rows on the paper's maps and seeds, by their set of overrides."""
        return {frozenset(str(r["set"]).split()): r for r in self.rows if r["stage"] not in RERUNS}

    def overall(self, stage: str, readings: list[Reading]) -> list[float]:
        """Each reading's ``overall``, running (as ``stage``) those not scored yet."""
        known = self.scored()
        todo = {frozenset(sets): (label, sets) for label, sets in readings}
        self.run(
            [
                (stage, label, sets, load_scenarios(self.paper_file, sets), self.seeds)
                for key, (label, sets) in todo.items()
                if key not in known
            ]
        )
        known = self.scored()
        return [float(known[frozenset(sets)]["overall"]) for _, sets in readings]  # type: ignore[arg-type]


def mark_noise(rows: list[dict[str, object]]) -> tuple[float, float]:
    """Add each row's ``behind`` (its ``overall`` minus the closest reading's) and
    ``within_sd`` (whether that is at most the default's sd); the best and the sd."""
    same = [float(r["overall"]) for r in rows if r["stage"] in NOISE]  # type: ignore[arg-type]
    sd = statistics.stdev(same)
    best = min(float(r["overall"]) for r in rows if r["stage"] not in RERUNS)  # type: ignore[arg-type]
    for r in rows:
        r["behind"] = float(r["overall"]) - best  # type: ignore[arg-type]
        r["within_sd"] = "yes" if r["behind"] <= sd else "no"
    return best, sd


def choose(rows: list[dict[str, object]]) -> dict[str, object]:
    """The one-standard-error rule (Breiman et al.'s for model selection): of the rows on the
    paper's maps and seeds within one sd of the closest (``within_sd``, from :func:`mark_noise`),
    the one with the fewest changes, ties to the lower ``overall``; it is marked ``chosen``."""
    near = [r for r in rows if r["within_sd"] == "yes" and r["stage"] not in RERUNS]
    pick = min(near, key=lambda r: (len(str(r["set"]).split()), float(r["overall"])))  # type: ignore[arg-type]
    for r in rows:
        r["chosen"] = "yes" if r is pick else "no"
    return pick


TEXT = ("stage", "label", "set", "seeds", "within_sd", "chosen")
"""The columns of ``search.csv`` that are not numbers."""


def read_rows(path: Path) -> list[dict[str, object]]:
    """The rows of a ``search.csv`` written before, numbers as floats."""
    with open(path, newline="", encoding="utf-8") as file:
        return [
            {k: v if k in TEXT else float(v) for k, v in r.items()} for r in csv.DictReader(file)
        ]


def _line(row: dict[str, object]) -> str:
    keys = ("t2", "t3", "t4", "t5", "headline", "overall", "behind")
    numbers = " ".join(f"{row[k]:7.3f}" for k in keys) + ("*" if row["within_sd"] == "yes" else " ")
    heads = f"{row['FQL median epochs']:5.1f} {row['QL median epochs']:5.1f}"
    heads += f" {row['FQL converged']:5.1f} {row['QL converged']:5.1f}"
    heads += f" {row['FIS min steps']:3.0f}-{row['FIS max steps']:<3.0f}"
    return f"{row['stage']:<7} {numbers} {heads} {row['label']}"


def report(rows: list[dict[str, object]], out: Path) -> None:
    """Print every row, closest first, the noise and the rows within it; write the CSV."""
    best, sd = mark_noise(rows)
    print(
        f"{'stage':<7} {'T2':>7} {'T3':>7} {'T4':>7} {'T5':>7} {'head':>7} {'overall':>7} "
        f"{'behind':>7}  FQLep  QLep FQLcv  QLcv FISsteps combination"
    )
    for row in sorted(rows, key=lambda r: r["overall"]):
        print(_line(row))
    same = [r for r in rows if r["stage"] in NOISE]
    for key in ("t2", "t3", "t4", "t5", "headline", "overall"):
        values = [float(r[key]) for r in same]  # type: ignore[arg-type]
        print(
            f"default on {len(same)} map/seed sets: {key} {min(values):.3f}-{max(values):.3f} "
            f"(sd {statistics.stdev(values):.3f})"
        )
    near = sorted(
        (r for r in rows if r["within_sd"] == "yes" and r["stage"] not in RERUNS),
        key=lambda r: r["overall"],
    )
    lead = f"The closest, {near[0]['label']} ({best:.3f}), leads"
    if len(near) == 1:
        print(f"{lead} every other reading by more than one sd ({sd:.3f})")
    else:
        print(
            f"{lead} {len(near) - 1} readings (*) by one sd ({sd:.3f}) or less, within the "
            "noise: " + "; ".join(f"{r['label']} ({r['overall']:.3f})" for r in near[1:])
        )
    pick = choose(rows)
    print(
        f"Chosen by the one-standard-error rule (of the {len(near)} readings within one sd, "
        f"{sd:.3f}, of the closest, {best:.3f}, the fewest changes; ties: the closer): "
        f"{pick['label']} ({pick['overall']:.3f}, {len(str(pick['set']).split())} changes: "
        f"{pick['set']})"
    )
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "search.csv", "w", newline="", encoding="utf-8") as file:
        writer = csv.DictWriter(file, fieldnames=list(rows[0]), lineterminator="\n")
        writer.writeheader()
        writer.writerows(
            {k: f"{v:.4f}" if isinstance(v, float) else v for k, v in r.items()} for r in rows
        )
    print(f"Wrote {out / 'search.csv'}")


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--factorial", type=int, default=4, help="single changes to combine")
    parser.add_argument("--rounds", type=int, default=12, help="stage 3's rounds at most")
    parser.add_argument("--out", type=Path, default=Path("out/search"))
    parser.add_argument("--from-csv", type=Path, help="rank and choose from this table, no runs")
    args = parser.parse_args(argv)
    if args.from_csv:
        try:
            rows = read_rows(args.from_csv)
            report(rows, args.out)
        except (OSError, KeyError, ValueError, StopIteration) as err:
            print(f"--from-csv: {args.from_csv}: not a search table ({err})", file=sys.stderr)
            return 2
        return 0
    start = time.perf_counter()
    paper_file = ROOT / "scenarios" / "paper.yaml"
    scorer = Scorer(paper_file, range(args.seeds), args.workers)
    scorer.run(stage_one(paper_file, scorer.seeds))
    scorer.overall("factor", stage_two(scorer.rows, args.factorial))
    first = min((r for r in scorer.rows if r["stage"] not in RERUNS), key=lambda r: r["overall"])
    sets = tuple(str(first["set"]).split())
    path = forward_select(
        (str(first["label"]) if sets else "", sets),
        float(first["overall"]),  # type: ignore[arg-type]
        SINGLES,
        partial(scorer.overall, "greedy"),
        args.rounds,
    )
    stop = (
        f"the bound of {args.rounds} rounds" if len(path) > args.rounds else "no addition lowers it"
    )
    print(
        "stage 3 kept: "
        + " -> ".join(f"{label or 'default'} ({v:.3f})" for (label, _), v in path)
        + f"; stopped: {stop}"
    )
    seconds = time.perf_counter() - start
    cpu = sum(
        (u.ru_utime + u.ru_stime)
        for u in (
            resource.getrusage(resource.RUSAGE_SELF),
            resource.getrusage(resource.RUSAGE_CHILDREN),
        )
    )
    print(
        f"{len(scorer.rows)} combinations x 15 maps x {len(METHODS)} methods x {args.seeds} "
        f"seeds in {seconds:.0f} s on {args.workers} worker(s), {cpu:.0f} s of CPU"
    )
    report(scorer.rows, args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
