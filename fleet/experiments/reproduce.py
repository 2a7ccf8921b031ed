"""Reproduce the paper's section 6: every scenario x method x seed, then results.csv and figures.

:func:`reproduce_scenarios` makes each run (:func:`run_robot`), writes ``results.csv``,
``headline.json`` (:mod:`fleet.reports.headline`) and the figures, and returns a
:class:`ReproductionReport` for :mod:`fleet.reports.tables` to print.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import itertools
import re
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

from arp_agent.config import AgentConfig, TrainingConfig
from arp_agent.records import RunResult
from arp_agent.runner import METHODS
from arp_agent.world import World
from fleet.experiments.profiles import DEFAULT_PROFILE
from fleet.outputs.parquet import Kind

if TYPE_CHECKING:
    from fleet.cli.progress import Progress
    from fleet.reports.headline import Headline

CSV_COLUMNS: tuple[str, ...] = tuple(
    "scenario method seed epochs final_bl steps a1 a2 converged outcome total_reward charges "
    "bumps episodes run_reward table_bytes".split()
)
"""Columns of ``results.csv``; the episode columns describe the reported (5th successful)
episode, ``episodes`` and ``run_reward`` the whole run."""

CSV_KINDS: dict[str, Kind] = {"scenario": "str", "method": "str", "outcome": "str"} | {
    "epochs": "int",
    "final_bl": "float",
    "total_reward": "float",
    "run_reward": "float",
}
"""The Parquet types of the columns whose values may not tell theirs (see ``write_parquet``)."""

_PAPER_NAME = re.compile(r"paper-0*(\d+)$")

_EPISODE_FIELDS = ("final_bl", "steps", "a1", "a2", "outcome", "total_reward", "charges", "bumps")
"""The columns taken from the reported episode."""


class ScenarioLike(Protocol):
    """What the reproduction needs of a scenario (``fleet.scenario.model.Scenario`` has it)."""

    @property
    def name(self) -> str: ...
    @property
    def agent(self) -> AgentConfig: ...
    @property
    def training(self) -> TrainingConfig: ...

    def to_world(self) -> World:
        """The single-robot world of the scenario."""

    def runs_as_single_robot(self) -> bool:
        """Whether the fleet env runs it exactly as the single robot does."""


@dataclass(frozen=True)
class ScenarioRuns:
    """One scenario and every run made on it."""

    name: str
    number: int | None
    """The paper's scenario number (1-15) when the file is the paper's, else ``None``."""
    world: World
    agent: AgentConfig
    training: TrainingConfig
    runs: dict[str, list[RunResult]]
    """Method -> one result per seed, in seed order."""

    @property
    def label(self) -> str:
        """How tables and figures name the scenario: the paper's number, else its name."""
        return str(self.number) if self.number is not None else self.name


@dataclass(frozen=True)
class ResultRow:
    """One line of ``results.csv``: one method on one scenario with one seed."""

    scenario: str
    method: str
    seed: int
    epochs: int | None
    """Episodes to the wanted successes; ``None`` for methods that do not learn."""
    final_bl: float
    steps: int
    a1: int
    a2: int
    converged: bool
    outcome: str
    total_reward: float
    charges: int
    bumps: int
    episodes: int
    """Episodes run, for every method (``random`` also runs until five successes)."""
    run_reward: float
    """Reward summed over every episode of the run (the paper's Fig. 6)."""
    table_bytes: int

    @classmethod
    def from_run(cls, scenario: str, run: RunResult) -> ResultRow:
        """The row of ``run``, its episode columns taken from the reported episode."""
        return cls(
            scenario=scenario,
            method=run.method,
            seed=run.seed,
            epochs=run.epochs if run.learns else None,
            converged=run.converged,
            episodes=run.epochs,
            run_reward=run.run_reward,
            table_bytes=run.table_bytes,
            **{name: getattr(run.reported, name) for name in _EPISODE_FIELDS},
        )

    def as_csv(self) -> dict[str, str | int | float]:
        """The row as CSV fields: empty epochs for non-learners, floats rounded against noise."""
        row = dataclasses.asdict(self)
        for name in ("final_bl", "total_reward", "run_reward"):
            row[name] = round(row[name], 4)
        return row | {"epochs": "" if self.epochs is None else self.epochs}


@dataclass
class ReproductionReport:
    """Everything a reproduction produced, for the tables and for callers."""

    source: str
    """The scenario file, as given, and any ``--set`` overrides."""
    methods: tuple[str, ...]
    seeds: int
    scenarios: list[ScenarioRuns]
    rows: list[ResultRow]
    seconds: float
    """Wall time of all the runs (not of writing files), by ``time.perf_counter``."""
    paper: bool
    """Whether the file is the paper's: its k-th scenario is the paper's scenario k."""
    csv_path: Path
    figures: list[Path] = field(default_factory=list)
    workers: int = 1
    parquet_path: Path | None = None
    """``results.parquet``, if written."""
    """Processes the runs were made on (``seconds`` is their wall time)."""
    headline: Headline | None = None
    """FQL against QL, tested (:mod:`fleet.reports.headline`), written beside ``csv_path``;
    ``None`` unless both were run."""
    profile: str = DEFAULT_PROFILE
    """The ``--profile`` whose ``--set`` values lead ``source``'s (written to profile.json)."""


def paper_numbers(names: Sequence[str]) -> list[int] | None:
    """The paper's scenario numbers if ``names`` are paper-01 .. paper-15 in order, else None."""
    matches = [_PAPER_NAME.match(name) for name in names]
    found = [int(match.group(1)) if match else None for match in matches]
    return list(range(1, 16)) if found == list(range(1, 16)) else None


def check_request(seeds: int, methods: Iterable[str]) -> tuple[str, ...]:
    """Validate the seed count and method names; return the methods as a tuple."""
    if seeds < 1:
        raise ValueError(f'"seeds" must be >= 1, got {seeds}.')
    chosen = tuple(methods)
    if not chosen:
        raise ValueError('"methods" must name at least one method.')
    if unknown := [m for m in chosen if m not in METHODS]:
        raise ValueError(f"unknown method(s) {unknown}; choose from {list(METHODS)}.")
    return chosen


def run_robot(scenario: ScenarioLike, method: str, seed: int) -> RunResult:
    """One robot's training run: on the single robot's loop (:func:`arp_agent.runner.run_method`)
    where the fleet env would run it exactly the same (``runs_as_single_robot``), else through
    the fleet env (:func:`run_robot_in_fleet`)."""
    if not scenario.runs_as_single_robot():
        return run_robot_in_fleet(scenario, method, seed)
    from arp_agent.runner import run_method

    return run_method(scenario.to_world(), method, seed, scenario.agent, scenario.training)


def run_robot_in_fleet(scenario: ScenarioLike, method: str, seed: int) -> RunResult:
    """One robot's training run through the fleet env and the PettingZoo API."""
    from fleet.experiments.fleet_runs import train  # (the env stack only when it runs)

    return train(scenario, method, seed).robots["robot_0"]  # type: ignore[arg-type]


RunKey = tuple[int, str, int]
"""A run of a reproduction: (scenario index, method, seed)."""

RunTask = tuple[RunKey, ScenarioLike, Callable[[ScenarioLike, str, int], RunResult]]
"""A run to make on a worker: its key, its scenario and the function that makes it
(:func:`run_robot` or :func:`run_robot_in_fleet`, which pickle by name)."""


def run_task(task: RunTask) -> tuple[RunKey, RunResult]:
    """One run on a worker process (a top-level function: tasks travel by pickle), with only
    the episodes the reports read (a reproduction holds every run until its results are out)."""
    key, scenario, run = task
    return key, run(scenario, key[1], key[2]).reported_only()


def write_results_csv(rows: Sequence[ResultRow], path: Path) -> Path:
    """Write ``rows`` to ``path`` with :data:`CSV_COLUMNS`, whole or not at all; return the path."""
    from fleet.outputs.atomic import write_text

    buffer = io.StringIO(newline="")
    writer = csv.DictWriter(buffer, fieldnames=CSV_COLUMNS, lineterminator="\n")
    writer.writeheader()
    writer.writerows(row.as_csv() for row in rows)
    return write_text(path, buffer.getvalue())


def reproduce_scenarios(
    scenarios: Sequence[ScenarioLike],
    out_dir: Path | str = "out",
    seeds: int = 1,
    methods: Iterable[str] = METHODS,
    *,
    source: str = "<memory>",
    figures: bool = True,
    progress: Progress | None = None,
    via_fleet: bool = False,
    workers: int = 1,
    parquet: bool = False,
) -> ReproductionReport:
    """Run every scenario x method x seed (seeds 0..seeds-1) and write the results into ``out_dir``
    (``results.csv``, and ``results.parquet`` too if ``parquet``).
    ``progress`` counts the runs as they finish; ``via_fleet`` runs every robot
    through the fleet env; ``workers`` above 1 runs on that many processes (the scenarios must
    pickle). ``ValueError`` before any run if a scenario has more than one robot or station."""
    from fleet.experiments.executors import run_local

    chosen = check_request(seeds, methods)
    if workers < 1:
        raise ValueError(f'"workers" must be >= 1, got {workers}.')
    workers = max(1, min(workers, len(scenarios) * len(chosen) * seeds))  # none idle
    worlds = [s.to_world() for s in scenarios]  # one robot and one station each, or raise now
    run = run_robot_in_fleet if via_fleet else run_robot
    numbers = paper_numbers([s.name for s in scenarios])
    start = time.perf_counter()
    keys = itertools.product(range(len(scenarios)), chosen, range(seeds))
    tasks: list[RunTask] = [(key, scenarios[key[0]], run) for key in keys]
    results: dict[RunKey, RunResult] = {}
    if progress is not None:
        progress.start(len(tasks))
    for key, result in run_local(run_task, tasks, workers):
        results[key] = result
        if progress is not None:
            progress.advance(1, scenarios[key[0]].name)
    seconds = time.perf_counter() - start
    done = [
        ScenarioRuns(
            scenario.name,
            numbers[k] if numbers else None,
            worlds[k],
            scenario.agent,
            scenario.training,
            {m: [results[(k, m, seed)] for seed in range(seeds)] for m in chosen},
        )
        for k, scenario in enumerate(scenarios)
    ]

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rows = [ResultRow.from_run(s.name, run) for s in done for m in chosen for run in s.runs[m]]
    report = ReproductionReport(
        source=source,
        methods=chosen,
        seeds=seeds,
        scenarios=done,
        rows=rows,
        seconds=seconds,
        workers=workers,
        paper=numbers is not None,
        csv_path=write_results_csv(rows, out / "results.csv"),
    )
    from fleet.reports.headline import HEADLINE_JSON, headline, write_headline

    report.headline = headline(done)
    if report.headline is not None:
        write_headline(report.headline, out / HEADLINE_JSON)
    else:  # not FQL and QL both: an earlier run's figures would no longer match results.csv
        (out / HEADLINE_JSON).unlink(missing_ok=True)
    if parquet:
        from fleet.outputs.parquet import write_parquet

        report.parquet_path = write_parquet(report.csv_path, CSV_KINDS)
    if figures and done:
        from fleet.reports.figures import write_figures  # (matplotlib only when needed)

        report.figures = write_figures(done, out)
    return report


def load_reproduction(
    path: Path | str,
    seeds: int,
    methods: Iterable[str],
    overrides: Sequence[str] = (),
    *,
    via_fleet: bool = False,
) -> list[ScenarioLike]:
    """The scenarios of the file at ``path`` (``overrides`` applied, as ``--set``), checked for
    one robot and one station each, for what the fleet env cannot run if ``via_fleet``, and
    against :func:`fleet.limits.reproduce_problems`: a ``fleet.scenario.loader.ScenarioError``
    before any work if not."""
    from fleet.limits import reproduce_problems
    from fleet.scenario.loader import ScenarioError, load_scenarios  # (not for in-memory ones)

    scenarios = load_scenarios(Path(path), overrides)
    if crowded := [s for s in scenarios if len(s.robots) != 1 or len(s.stations) != 1]:
        rule = "fleet reproduce runs one robot and one station per scenario, this one has"
        how = "(run a fleet with fleet run or fleet train)"
        problems = [f"{s.name!r}: {rule} {len(s.robots)} and {len(s.stations)}" for s in crowded]
        raise ScenarioError([f"{path}: scenario {problem} {how}" for problem in problems])
    if via_fleet and (ending := [s.name for s in scenarios if s.agent.charger_ends != "no"]):
        why = "agent.charger_ends is the single robot's rule: the fleet env does not end episodes"
        raise ScenarioError([f"{path}: --via-fleet: {why} at the station ({', '.join(ending)})"])
    if problems := reproduce_problems(scenarios, check_request(seeds, methods), seeds):
        raise ScenarioError(problems)
    return list(scenarios)


def reproduce(
    path: Path | str,
    out_dir: Path | str = "out",
    seeds: int = 1,
    methods: Iterable[str] = METHODS,
    *,
    overrides: Sequence[str] = (),
    scenarios: Sequence[ScenarioLike] | None = None,
    profile: str = DEFAULT_PROFILE,
    **options: Any,
) -> ReproductionReport:
    """Load the scenario file at ``path`` and reproduce it (:func:`reproduce_scenarios`, which
    takes ``options``: ``figures``, ``progress``, ``via_fleet``, ``workers``, ``parquet``);
    ``overrides`` (``agent.apf.rho0=1.0``, as ``--set``) change every scenario of the file;
    ``scenarios``: the file's, already loaded by :func:`load_reproduction`; ``profile``: the
    name of the profile whose values lead ``overrides`` (both go to ``profile.json`` beside
    results.csv). Raises ``fleet.scenario.loader.ScenarioError`` when the file or an override
    has problems."""
    methods = tuple(methods)
    if scenarios is None:
        via_fleet = bool(options.get("via_fleet"))
        scenarios = load_reproduction(path, seeds, methods, overrides, via_fleet=via_fleet)
    source = " ".join([str(path), *(f"--set {o}" for o in overrides)])
    report = reproduce_scenarios(scenarios, out_dir, seeds, methods, source=source, **options)
    report.profile = profile
    _write_profile(Path(out_dir), profile, overrides)
    return report


def _write_profile(out: Path, profile: str, overrides: Sequence[str]) -> None:
    """``profile.json``: the profile and every ``--set`` value the runs had, in order."""
    import json

    from fleet.outputs.atomic import write_text

    write_text(
        out / "profile.json", json.dumps({"profile": profile, "set": list(overrides)}) + "\n"
    )
