"""Sweeps: one scenario, a grid of values, one run per combination, one CSV row per run.

A sweep file (YAML)::

    name: contention            # optional; default: the file's stem
    base: ../fleet.yaml         # a scenario file holding one scenario, relative to this file
    # scenario: {...}           # or the scenario itself, inline
    seed: 0                     # the sweep's seed (default 0)
    set:                        # fields fixed for every run (optional)
      training.max_steps: 60
    grid:                       # the axes: every combination is one run
      robots.count: [1, 2, 4]
      stations[0].chargers: [1, 2]
      policy: [fis, threshold]
      seed: [0, 1, 2]

Keys are field paths as ``--set`` writes them, plus list items: ``stations[0].chargers`` (or
``stations.0.chargers``), ``stations[*].chargers`` for every item, and ``robots.count`` (or any
``LIST.count``) for the first N items of a list. ``policy`` (the method; required), ``seed``
(a replicate number) and ``share`` (learners share one table) are the run's own axes.

Each run's seed comes from the sweep's seed and the run's values (a hash of their canonical
JSON), never from its position, so every executor and worker count gives the same rows.
Results go to ``DIR/results.csv``, a row appended and flushed as each run finishes, and
``DIR/manifest.json``; a resumed sweep skips the runs already in the CSV, so a stop loses at
most the runs in flight.
"""

from __future__ import annotations

import copy
import csv
import dataclasses
import hashlib
import io
import itertools
import json
import os
import platform
import re
import time
import traceback
from collections.abc import Callable, Iterator, Mapping
from contextlib import closing, contextmanager
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, Self

import numpy as np
import yaml
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    StrictInt,
    StrictStr,
    ValidationError,
    model_validator,
)
from pydantic_core import PydanticCustomError

try:
    import fcntl  # POSIX: the lock that keeps two sweeps out of one folder
except ImportError:  # pragma: no cover - Windows runs without it
    fcntl = None  # type: ignore[assignment]

from arp_agent.policies.factory import METHODS
from fleet.executors import ExecutorError, ExecutorName, run_tasks
from fleet.loader import ScenarioError, _line_of, _problems, _yaml_problem, load_scenarios
from fleet.metrics import METRICS, fleet_episode, summarise
from fleet.scenario import PROBLEMS_ERROR_TYPE, Loc, Problem, Scenario, format_loc

RUN_AXES = ("policy", "seed", "share")
"""Axes that set how a scenario is run rather than a field of it."""

MAX_RUNS = 1_000_000
"""Most runs a sweep may make: a grid past this is a typo, and fails before anything runs."""

RESULTS = "results.csv"
MANIFEST = "manifest.json"
LOCK = ".lock"

FieldPath = tuple[str | int, ...]
"""A key split into steps: names, list indices, and ``"*"`` for every item of a list."""

_KEY = re.compile(r"[^.\[\]]+(\[(\d+|\*)\])*(\.[^.\[\]]+(\[(\d+|\*)\])*)*")


class SweepError(ScenarioError):
    """A sweep file (or its output folder) that cannot be used, one line per problem."""


# --- the file ----------------------------------------------------------------------------


class SweepSpec(BaseModel):
    """A sweep file as written, checked. Keys starting with ``x-`` are ignored (anchors)."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    name: StrictStr | None = Field(None, min_length=1)
    """Shown in the manifest; default: the file's stem."""
    description: StrictStr | None = None
    base: StrictStr | None = Field(None, min_length=1)
    """The scenario file, relative to the sweep file."""
    scenario: dict[str, Any] | None = None
    """The scenario inline, instead of :attr:`base`."""
    seed: StrictInt = Field(0, ge=0)
    """The sweep's seed, from which every run's seed is drawn."""
    set: dict[str, Any] = Field(default_factory=dict)
    """Fields fixed for every run, keyed as the grid."""
    grid: dict[str, list[Any]] = Field(min_length=1)
    """Each axis and its values; the runs are their cartesian product."""

    @model_validator(mode="before")
    @classmethod
    def _drop_extension_keys(cls, data: Any) -> Any:
        if isinstance(data, dict):
            return {k: v for k, v in data.items() if not str(k).startswith("x-")}
        return data

    @model_validator(mode="after")
    def _check(self) -> Self:
        problems = list(self._problems())
        if problems:
            summary = "; ".join(f"{format_loc(p.loc)}: {p.message}" for p in problems)
            raise PydanticCustomError(
                PROBLEMS_ERROR_TYPE, "{summary}", {"summary": summary, "problems": problems}
            )
        return self

    def _problems(self) -> Iterator[Problem]:
        if (self.base is None) == (self.scenario is None):
            yield Problem((), "give the scenario: either 'base: FILE' or 'scenario:', not both")
        first: dict[str, str] = {}
        for section, keys in (("set", list(self.set)), ("grid", list(self.grid))):
            for key in keys:
                canonical = canonical_key(key)
                if canonical is None:
                    yield Problem((section, key), "not a field path (e.g. stations[0].chargers)")
                elif canonical in first:
                    yield Problem((section, key), f"the same field as {first[canonical]}")
                elif section == "set" and canonical in RUN_AXES:
                    yield Problem((section, key), "a run axis: give it in grid")
                else:
                    first[canonical] = f"{section}.{key}"
        if "policy" not in self.grid:
            yield Problem(("grid",), "needs a 'policy' axis, the methods to run: [fis, ...]")
        for key, values in self.grid.items():
            yield from _value_problems(key, values)
        runs = int(np.prod([len(v) for v in self.grid.values()], dtype=float))
        if runs > MAX_RUNS:
            yield Problem(("grid",), f"makes {runs} runs, more than {MAX_RUNS}")


def _value_problems(key: str, values: list[Any]) -> Iterator[Problem]:
    """Empty axes, repeated or unusable values, unknown methods, non-integer seeds."""
    if not values:
        yield Problem(("grid", key), "needs at least 1 value")
    seen: dict[str, int] = {}
    for i, value in enumerate(values):
        loc = ("grid", key, i)
        try:
            text = canonical_json(value)
        except (TypeError, ValueError):
            yield Problem(loc, f"{value!r} is not a number, string, bool, list or mapping")
            continue
        if text in seen:
            yield Problem(loc, f"{value!r} is also grid.{key}[{seen[text]}]")
        seen.setdefault(text, i)
        if key == "policy" and value not in METHODS:
            yield Problem(loc, f"unknown method {value!r} (known: {', '.join(METHODS)})")
        elif key == "seed" and not (type(value) is int and value >= 0):
            yield Problem(loc, f"a seed is a whole number >= 0, got {value!r}")
        elif key == "share" and not isinstance(value, bool):
            yield Problem(loc, f"share is true or false, got {value!r}")


def canonical_key(key: str) -> str | None:
    """``key`` in the one spelling used for columns and seeds (``stations[0].chargers``), or
    ``None`` if it is no field path."""
    key = key.strip()
    if not _KEY.fullmatch(key):
        return None
    return format_path(parse_key(key))


def parse_key(key: str) -> FieldPath:
    """``stations[0].chargers`` or ``stations.0.chargers`` -> ``("stations", 0, "chargers")``."""
    steps = key.replace("[", ".").replace("]", "").split(".")
    return tuple(int(s) if s.isdigit() else s for s in (step.strip() for step in steps))


def format_path(path: FieldPath) -> str:
    """The inverse of :func:`parse_key`: list steps in brackets."""
    return "".join(
        f"[{step}]" if isinstance(step, int) or step == "*" else (f".{step}" if i else step)
        for i, step in enumerate(path)
    )


def canonical_json(value: Any) -> str:
    """``value`` as JSON with sorted keys and no spaces: equal values, equal text."""
    return json.dumps(value, sort_keys=True, separators=(",", ":"))


# --- runs and seeds ----------------------------------------------------------------------


@dataclass(frozen=True)
class Run:
    """One run of a sweep: the values of its cell and everything needed to run it."""

    cell: dict[str, Any]
    """Each axis's value, by canonical key, in the file's axis order."""
    run_id: str
    """A short hash of the cell: the run's key in the results."""
    seed: int
    """The seed the run is made with, from the sweep's seed and the cell."""
    scenario: Scenario

    @property
    def method(self) -> str:
        """The decision method (the ``policy`` axis)."""
        return str(self.cell["policy"])

    @property
    def share(self) -> bool:
        """Whether learners share one table (the ``share`` axis, else no)."""
        return bool(self.cell.get("share", False))


@dataclass(frozen=True)
class Sweep:
    """A checked sweep: its axes and every run, each with its scenario built and checked."""

    name: str
    source: str
    """The sweep file, as given."""
    seed: int
    axes: dict[str, tuple[Any, ...]]
    """Each axis's values, by canonical key, in file order."""
    runs: tuple[Run, ...]
    """The cartesian product of the axes, the first axis varying slowest."""
    fingerprint: str
    """A hash of the scenario with ``set`` applied and of the seed: what a resumed sweep's
    results must have been made with."""


def cell_digest(cell: Mapping[str, Any]) -> bytes:
    """SHA-256 of the cell's canonical JSON: keys sorted, so the axes' order does not count."""
    return hashlib.sha256(canonical_json(dict(cell)).encode()).digest()


def run_seed(sweep_seed: int, cell: Mapping[str, Any]) -> int:
    """The seed of the run ``cell`` (63 bits), from the cell's hash and the sweep's seed."""
    words = [int(w) for w in np.frombuffer(cell_digest(cell)[:16], dtype="<u4")]
    state = np.random.SeedSequence([sweep_seed, *words]).generate_state(1, np.uint64)
    return int(state[0]) >> 1


def run_id(cell: Mapping[str, Any]) -> str:
    """The cell's key in the results: 12 hex digits of its hash."""
    return cell_digest(cell).hex()[:12]


def load_sweep(path: str | Path) -> Sweep:
    """Read and check a sweep file, and build and check the scenario of every run.

    Raises:
        ScenarioError: listing every problem, one line each (``<file>:<line>: <where>: <what>``):
            a :class:`SweepError` for the sweep file, the loader's own for a ``base`` file.
    """
    name = str(path)
    text = _read(Path(path))
    try:
        data = yaml.safe_load(text)
        root = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.MarkedYAMLError as exc:
        raise SweepError([_yaml_problem(exc, name)]) from None
    except yaml.YAMLError as exc:
        raise SweepError([_one_line(f"{name}: YAML error: {exc}")]) from None
    if not isinstance(data, dict):
        raise SweepError([f"{name}:1: the top level must be a mapping with 'grid:' and 'base:'"])
    try:
        spec = SweepSpec.model_validate(data)
    except ValidationError as exc:
        lines = [(_line_of(root, loc), loc, msg) for loc, msg in _problems(exc, SweepSpec)]
        lines.sort(key=lambda item: item[0] or 0)
        problems = [_problem(name, line, format_loc(loc), m) for line, loc, m in lines]
        raise SweepError(problems) from None
    return _build(spec, name, root, Path(path).parent)


def _build(spec: SweepSpec, name: str, root: Any, folder: Path) -> Sweep:
    base = _base_mapping(spec, name, root, folder)
    fixed = _Writer(name, root)
    for key, value in spec.set.items():
        fixed.write(base, ("set", key), key, value)
    fixed.check(base, None)
    if fixed.problems:
        raise SweepError(fixed.problems)
    keys = {canonical_key(k) or k: k for k in spec.grid}
    axes = {key: tuple(spec.grid[written]) for key, written in keys.items()}
    scenario_keys = [k for k in axes if k not in RUN_AXES]
    built: dict[str, Scenario | None] = {}
    runs: list[Run] = []
    problems: list[str] = []
    for values in itertools.product(*axes.values()):
        cell = dict(zip(axes, values, strict=True))
        cell.setdefault("seed", 0)
        part = canonical_json({k: cell[k] for k in scenario_keys})
        if part not in built:
            writer = _Writer(name, root)
            mapping = copy.deepcopy(base)
            for key in scenario_keys:
                index = axes[key].index(cell[key])
                writer.write(mapping, ("grid", keys[key], index), keys[key], cell[key])
            built[part] = writer.check(mapping, {k: cell[k] for k in scenario_keys})
            problems += [p for p in writer.problems if p not in problems]
        scenario = built[part]
        if scenario is not None:
            runs.append(Run(cell, run_id(cell), run_seed(spec.seed, cell), scenario))
    if problems:
        raise SweepError(problems)
    made_of = json.dumps([base, spec.seed], sort_keys=True, default=str)
    fingerprint = hashlib.sha256(made_of.encode()).hexdigest()[:16]
    title = spec.name or Path(name).stem
    return Sweep(title, name, spec.seed, axes, tuple(runs), fingerprint)


def _base_mapping(spec: SweepSpec, name: str, root: Any, folder: Path) -> dict[str, Any]:
    """The scenario as a mapping; a ``base`` file is checked on its own, so that its problems
    name its lines."""
    if spec.scenario is not None:  # checked with `set` applied (its lines are this file's)
        return copy.deepcopy(spec.scenario)
    path = folder / str(spec.base)
    line = _line_of(root, ("base",))
    if not path.is_file():
        raise SweepError([_problem(name, line, "base", f"{path}: no such file")])
    scenarios = load_scenarios(path)  # its problems name that file's lines
    if len(scenarios) != 1:
        message = f"{path} holds {len(scenarios)} scenarios; a sweep's base holds one"
        raise SweepError([_problem(name, line, "base", message)])
    data = yaml.safe_load(path.read_text(encoding="utf-8"))
    return copy.deepcopy(data["scenarios"][0] if "scenarios" in data else data)


class _Writer:
    """Writes keys into one scenario mapping, then validates it and names each problem by the
    key that caused it (the line of that key's value in the sweep file)."""

    def __init__(self, name: str, root: Any) -> None:
        self.name, self.root = name, root
        self.root_keys = {key.value for key, _ in getattr(root, "value", ())}
        self.written: list[tuple[FieldPath, Loc, str]] = []
        """(field path, where in the sweep file, ``key=value``), in writing order."""
        self.problems: list[str] = []

    def write(self, mapping: dict[str, Any], loc: Loc, key: str, value: Any) -> None:
        path = parse_key(key)
        label = f"{loc[0]}.{format_path(path)}={canonical_json(value)}"
        problem = assign(mapping, path, value)
        if problem is not None:
            self.problems.append(_problem(self.name, _line_of(self.root, loc), label, problem))
        self.written.append((path[:-1] if path[-1] == "count" else path, loc, label))

    def check(self, mapping: dict[str, Any], cell: dict[str, Any] | None) -> Scenario | None:
        """The scenario, or ``None`` with the problems noted."""
        if self.problems:
            return None
        try:
            return Scenario.model_validate(mapping)
        except ValidationError as exc:
            for loc, message in _problems(exc, Scenario):
                self.problems.append(self._blame(tuple(loc), message, cell))
        return None

    def _blame(self, loc: Loc, message: str, cell: dict[str, Any] | None) -> str:
        for path, where, label in reversed(self.written):  # the last write wins
            pairs = zip(path, loc, strict=False)  # a path above the problem, or below it
            if loc and all(p == q or (p == "*" and isinstance(q, int)) for p, q in pairs):
                line = _line_of(self.root, where)
                return _problem(self.name, line, label, f"{format_loc(loc)}: {message}")
        if cell is None:  # the scenario (with `set` applied) where no key wrote
            inline = ("scenario", *loc) if "scenario" in self.root_keys else ("base",)
            line = _line_of(self.root, inline)
            return _problem(self.name, line, format_loc(inline), message)
        where = f"grid (the run {canonical_json(cell)})"
        line = _line_of(self.root, ("grid",))
        return _problem(self.name, line, where, f"{format_loc(loc)}: {message}")


def assign(mapping: dict[str, Any], path: FieldPath, value: Any) -> str | None:
    """Put ``value`` at ``path`` in ``mapping`` (in place), or say why it cannot be done.

    Missing mappings on the way are made; list items must exist. ``"*"`` is every item of a
    list; ``count`` at the end of a list keeps its first ``value`` items.
    """
    nodes: list[Any] = [mapping]
    for depth, step in enumerate(path[:-1]):
        here = format_path(path[:depth]) or "the scenario"
        found: list[Any] = []
        for node in nodes:
            if isinstance(step, str) and step != "*" and isinstance(node, dict):
                found.append(node.setdefault(step, {}))
            elif not isinstance(node, list) or (isinstance(step, str) and step != "*"):
                return f"{here} is {_kind(node)}, so {format_path(path[depth:])!r} is no field"
            elif step == "*":
                found += node
            elif not 0 <= int(step) < len(node):
                return f"{here} has {len(node)} items, no [{step}]"
            else:
                found.append(node[int(step)])
        nodes = found
    last = path[-1]
    for node in nodes:
        if isinstance(node, dict) and isinstance(last, str) and last != "*":
            node[last] = copy.deepcopy(value)
        elif isinstance(node, list) and last == "count":
            if not (type(value) is int and 1 <= value <= len(node)):
                here, n = format_path(path[:-1]), len(node)
                return f"count keeps the first N of the {n} items of {here}: 1 to {n}"
            del node[value:]
        elif isinstance(node, list) and (last == "*" or isinstance(last, int)):
            indices = range(len(node)) if last == "*" else [int(last)]
            if any(not 0 <= i < len(node) for i in indices):
                return f"{format_path(path[:-1])} has {len(node)} items, no [{last}]"
            for i in indices:
                node[i] = copy.deepcopy(value)
        else:
            here = format_path(path[:-1]) or "the scenario"
            return f"{here} is {_kind(node)}, so {format_path(path[-1:])!r} is no field"
    return None


# --- one run -----------------------------------------------------------------------------


@dataclass(frozen=True)
class Outcome:
    """What a run sends back: its metrics, or the error that stopped it."""

    run_id: str
    metrics: dict[str, float] | None
    wall_time: float
    """Seconds the run took in its worker."""
    error: str | None = None


def run_task(run: Run) -> Outcome:
    """Run one sweep run (top level, so every executor can pickle it); errors come back as
    one line, so one bad run does not stop a sweep."""
    start = time.perf_counter()
    try:
        metrics = summarise(fleet_episode(run.scenario, run.method, run.seed, share=run.share))
    except Exception as exc:  # reported, not raised: the other runs go on
        frame = traceback.extract_tb(exc.__traceback__)[-1]
        where = f"{Path(frame.filename).name}:{frame.lineno}"
        error = _one_line(f"{type(exc).__name__}: {exc} (at {where})")
        return Outcome(run.run_id, None, time.perf_counter() - start, error)
    return Outcome(run.run_id, metrics, time.perf_counter() - start)


# --- the results -------------------------------------------------------------------------


def columns(sweep: Sweep) -> list[str]:
    """The CSV header: run id, the axes (and ``seed``), the run's seed, metrics, wall time."""
    params = [*sweep.axes, *(["seed"] if "seed" not in sweep.axes else [])]
    return ["run_id", *params, "run_seed", *METRICS, "wall_time"]


def result_row(sweep: Sweep, run: Run, outcome: Outcome) -> list[str]:
    """One CSV row: the cell's values, the metrics, the wall time; no field has a newline."""
    assert outcome.metrics is not None
    params = [_cell_text(run.cell[key]) for key in columns(sweep)[1 : -len(METRICS) - 2]]
    metrics = [_number_text(outcome.metrics[key]) for key in METRICS]
    return [run.run_id, *params, str(run.seed), *metrics, f"{outcome.wall_time:.4f}"]


def read_results(path: Path, header: list[str]) -> dict[str, list[str]]:
    """The rows already in ``path``, by run id, after dropping a partly written last line.

    A line without its newline was cut short by a stop in the middle of a write: it is cut
    off the file here, so appending goes on from a whole line.

    Raises:
        SweepError: the header is not this sweep's, or a whole line has the wrong fields.
    """
    data = path.read_bytes()
    end = data.rfind(b"\n") + 1
    if end < len(data):
        with path.open("r+b") as file:
            file.truncate(end)
        data = data[:end]
    lines = data.decode("utf-8").splitlines()
    if not lines:
        return {}
    found = next(csv.reader(lines[:1]))
    if found != header:
        raise SweepError(
            [f"{path}:1: the columns are not this sweep's; choose another --out or remove it"]
        )
    rows: dict[str, list[str]] = {}
    for number, row in enumerate(csv.reader(lines[1:]), start=2):
        if len(row) != len(header):
            message = f"{path}:{number}: {len(row)} fields, expected {len(header)}"
            raise SweepError([message])
        rows.setdefault(row[0], row)
    return rows


@dataclass
class SweepReport:
    """What :func:`run_sweep` did."""

    planned: int
    skipped: int = 0
    """Runs found in the results already (``resume``)."""
    done: int = 0
    """Runs made now."""
    failed: list[tuple[Run, str]] = dataclasses.field(default_factory=list)
    """Runs that raised, with the error; not written, so a resume tries them again."""
    status: str = "running"
    """``complete``, ``incomplete`` (some failed), ``interrupted`` or ``failed``."""


def run_sweep(
    sweep: Sweep,
    out: Path,
    *,
    executor: ExecutorName = "local",
    workers: int = 1,
    address: str | None = None,
    resume: bool = False,
    progress: Callable[[str], None] | None = None,
) -> SweepReport:
    """Make every run of ``sweep`` not yet in ``out/results.csv``, appending one row each.

    Rows are written by this process only, as the results arrive; when every run is in, the
    file is rewritten in the sweep's run order (only the wall times then differ between two
    sweeps). ``progress`` gets one line per finished run.

    Raises:
        SweepError: the results exist and ``resume`` is off, or they are another sweep's, or
            another sweep is writing to ``out`` now.
        ExecutorError: the executor cannot start, or broke down (the rows written stand).
        KeyboardInterrupt: passed on, after the manifest says ``interrupted``.
    """
    out.mkdir(parents=True, exist_ok=True)
    with _lock(out):
        return _run_locked(sweep, out, executor, workers, address, resume, progress)


def _run_locked(
    sweep: Sweep,
    out: Path,
    executor: ExecutorName,
    workers: int,
    address: str | None,
    resume: bool,
    progress: Callable[[str], None] | None,
) -> SweepReport:
    results, header = out / RESULTS, columns(sweep)
    done = _existing(sweep, out, header, resume)
    report = SweepReport(planned=len(sweep.runs), skipped=len(done))
    todo = [run for run in sweep.runs if run.run_id not in done]
    by_id = {run.run_id: run for run in todo}
    started = _now()
    _write_manifest(out, sweep, header, report, executor, workers, started)
    try:
        outcomes = run_tasks(executor, run_task, todo, workers, address)
        with results.open("a", encoding="utf-8", newline="") as file, closing(outcomes):
            if file.tell() == 0:
                file.write(_csv_line(header))
            for outcome in outcomes:
                run = by_id[outcome.run_id]
                if outcome.error is not None:
                    report.failed.append((run, outcome.error))
                else:
                    file.write(_csv_line(result_row(sweep, run, outcome)))
                    file.flush()
                    report.done += 1
                if progress is not None:
                    progress(_progress_line(report, run, outcome))
        report.status = "incomplete" if report.failed else "complete"
    except KeyboardInterrupt:
        report.status = "interrupted"
        raise
    except ExecutorError:
        report.status = "failed"
        raise
    finally:
        _write_manifest(out, sweep, header, report, executor, workers, started)
    if report.status == "complete":
        _sort_results(results, header, [run.run_id for run in sweep.runs])
    return report


@contextmanager
def _lock(out: Path) -> Iterator[None]:
    """Hold ``out/.lock`` for the sweep: a second sweep into the same folder would write the
    same runs again. The system drops the lock when its process ends, however it ends."""
    with (out / LOCK).open("a") as file:
        if fcntl is not None:
            try:
                fcntl.flock(file, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                raise SweepError([f"{out}: another fleet sweep is writing here"]) from None
        yield


def _existing(sweep: Sweep, out: Path, header: list[str], resume: bool) -> dict[str, list[str]]:
    results, manifest = out / RESULTS, out / MANIFEST
    if not results.is_file() or results.stat().st_size == 0:
        return {}
    if not resume:
        raise SweepError(
            [f"{results}: exists: pass --resume to go on with it, or choose another --out"]
        )
    if manifest.is_file():
        try:
            made_with = json.loads(manifest.read_text(encoding="utf-8")).get("fingerprint")
        except (ValueError, AttributeError):
            message = f"{manifest}: not a sweep's manifest; choose another --out"
            raise SweepError([message]) from None
        if made_with != sweep.fingerprint:
            raise SweepError(
                [
                    f"{manifest}: made from another scenario, 'set' or seed than {sweep.source}; "
                    "choose another --out"
                ]
            )
    return read_results(results, header)


def _sort_results(results: Path, header: list[str], order: list[str]) -> None:
    """Rewrite the results in run order (rows of runs no longer in the sweep last)."""
    rows = read_results(results, header)
    rank = {rid: i for i, rid in enumerate(order)}
    ordered = sorted(rows.values(), key=lambda row: rank.get(row[0], len(rank)))
    temporary = results.with_suffix(".csv.tmp")
    temporary.write_text("".join(map(_csv_line, [header, *ordered])), encoding="utf-8")
    os.replace(temporary, results)


def _write_manifest(
    out: Path,
    sweep: Sweep,
    header: list[str],
    report: SweepReport,
    executor: str,
    workers: int,
    started: str,
) -> None:
    manifest = {
        "sweep": sweep.name,
        "file": sweep.source,
        "seed": sweep.seed,
        "fingerprint": sweep.fingerprint,
        "axes": {key: list(values) for key, values in sweep.axes.items()},
        "columns": header,
        "status": report.status,
        "runs": report.planned,
        "written": report.skipped + report.done,
        "failed": [{"run_id": run.run_id, "error": error} for run, error in report.failed],
        "executor": executor,
        "workers": workers,
        "started": started,
        "updated": _now(),
        "python": platform.python_version(),
    }
    temporary = out / f"{MANIFEST}.tmp"
    temporary.write_text(json.dumps(manifest, indent=2) + "\n", encoding="utf-8")
    os.replace(temporary, out / MANIFEST)


def _progress_line(report: SweepReport, run: Run, outcome: Outcome) -> str:
    count = f"[{report.skipped + report.done + len(report.failed)}/{report.planned}]"
    cell = " ".join(f"{key}={_cell_text(value)}" for key, value in run.cell.items())
    if outcome.error is not None or outcome.metrics is None:
        return f"{count} {cell}: FAILED: {outcome.error}"
    m = outcome.metrics
    return (
        f"{count} {cell}: completion {m['completion_rate']:.2f}, wait {m['wait_mean']:.1f}, "
        f"depleted {m['depleted']:g}, {outcome.wall_time:.2f} s"
    )


# --- figures -----------------------------------------------------------------------------


def plot_contention(results: Path, out: Path) -> Path | None:
    """Mean queue wait and depletions against fleet size, a line per charger count and a
    column per policy, averaged over the other axes: ``out/contention.png``.

    ``None`` (and no file) unless the results have a ``robots.count`` column; without a
    ``...chargers`` column there is one line per panel.
    """
    with results.open(encoding="utf-8", newline="") as file:
        rows = list(csv.DictReader(file))
    if not rows or "robots.count" not in rows[0]:
        return None
    from matplotlib.figure import Figure

    chargers = next((key for key in rows[0] if key.endswith("chargers")), None)
    policies = list(dict.fromkeys(row["policy"] for row in rows))
    figure = Figure(figsize=(4 * len(policies), 6), layout="constrained")
    panels = figure.subplots(2, len(policies), squeeze=False, sharex=True)
    for column, policy in enumerate(policies):
        mine = [row for row in rows if row["policy"] == policy]
        for metric, axes in zip(("wait_mean", "depleted"), panels[:, column], strict=True):
            for label, x, y in _lines(mine, chargers, metric):
                axes.plot(x, y, marker="o", label=label)
                axes.set_xticks(x)
            axes.set_title(f"{policy}: {metric.replace('_', ' ')}", fontsize=10)
            axes.set_xlabel("robots")
            axes.set_ylim(bottom=0)
            axes.grid(alpha=0.3)
            if chargers is not None:
                axes.legend(title="chargers", fontsize=8)
    path = out / "contention.png"
    figure.savefig(path, dpi=100)
    return path


def _lines(
    rows: list[dict[str, str]], group: str | None, metric: str
) -> Iterator[tuple[str, list[float], list[float]]]:
    """``(label, fleet sizes, mean of metric)`` for each value of the ``group`` column."""
    groups = dict.fromkeys(row[group] for row in rows) if group else {"": None}
    for label in groups:
        mine = [row for row in rows if group is None or row[group] == label]
        sizes = sorted({float(row["robots.count"]) for row in mine})
        means = []
        for size in sizes:
            values = [float(r[metric]) for r in mine if float(r["robots.count"]) == size]
            means.append(float(np.nanmean(values)) if not np.isnan(values).all() else np.nan)
        yield label, sizes, means


# --- small helpers -----------------------------------------------------------------------


def _read(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SweepError([f"{path}: no such file"]) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise SweepError([_one_line(f"{path}: cannot read the file: {exc}")]) from None


def _problem(file: str, line: int | None, where: str, message: str) -> str:
    place = f"{file}:{line}" if line is not None else file
    return _one_line(f"{place}: {where}: {message}" if where else f"{place}: {message}")


def _one_line(text: str) -> str:
    return " ".join(text.split())


def _kind(value: object) -> str:
    names = {dict: "a mapping", list: "a list", str: "a string", bool: "a bool"}
    return names.get(type(value), "a number" if isinstance(value, int | float) else "null")


def _cell_text(value: Any) -> str:
    """A cell value in the CSV: strings as they are, anything else (or a string with a line
    break) as JSON, so no field holds a newline."""
    if isinstance(value, str) and "\n" not in value and "\r" not in value:
        return value
    return canonical_json(value)


def _number_text(value: float) -> str:
    return str(int(value)) if float(value).is_integer() else repr(float(value))


def _csv_line(row: list[str]) -> str:
    buffer = io.StringIO()
    csv.writer(buffer, lineterminator="\n").writerow(row)
    return buffer.getvalue()


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")
