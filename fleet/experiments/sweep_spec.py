"""What a sweep is: a YAML file naming a scenario (``base: FILE`` or ``scenario:``) and a
``grid`` of values to vary (e.g. ``scenarios/contention.yaml``), checked, and every run of it.

Keys are field paths (:mod:`fleet.experiments.sweep_keys`); ``policy`` (required), ``seed`` (a
replicate) and ``share`` are the run's own axes. A run's seed is drawn from the sweep's seed and a
hash of its values without ``policy`` and ``share``, so runs that differ only in them are paired.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Self

import numpy as np
import yaml
from pydantic import Field, StrictInt, StrictStr, ValidationError, model_validator

from arp_agent.policies.factory import has_table
from fleet.experiments import sweep_keys
from fleet.experiments.fleet_runs import FLEET_METHODS
from fleet.scenario import file_text, loader, yaml_text
from fleet.scenario.base import Extensible, FolderName, raise_problems
from fleet.scenario.model import Loc, Problem, Scenario, format_loc

RUN_AXES = ("policy", "seed", "share")
"""Axes that set how a scenario is run rather than a field of it."""

PAIRED_AXES = ("policy", "share", "dispatch")
"""Run axes left out of a run's seed (the methods): runs differing only in them are paired
(:func:`run_seed`)."""

SEEDING = "paired"
"""How run seeds are drawn, in :attr:`Sweep.fingerprint`: results seeded otherwise are refused."""

MAX_RUNS = 1_000_000
"""Most runs a sweep may make: a grid past this is a typo, and fails before anything runs."""


class SweepError(loader.ScenarioError):
    """A sweep file (or its output folder) that cannot be used, one line per problem."""


class SweepSpec(Extensible):
    """A sweep file as written, checked. Keys starting with ``x-`` are ignored (anchors)."""

    name: FolderName | None = None
    """Shown in the manifest, and names the default output folder; default: the file's stem."""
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

    @model_validator(mode="after")
    def _check(self) -> Self:
        raise_problems(list(self._problems()))
        return self

    def _problems(self) -> Iterator[Problem]:
        if (self.base is None) == (self.scenario is None):
            yield Problem((), "give the scenario: either 'base: FILE' or 'scenario:', not both")
        first: dict[str, str] = {}
        for section, keys in (("set", list(self.set)), ("grid", list(self.grid))):
            for key in keys:
                canonical = sweep_keys.canonical_key(key)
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
            text = sweep_keys.canonical_json(value)
        except (TypeError, ValueError):
            yield Problem(loc, f"{value!r} is not a number, string, bool, list or mapping")
            continue
        if text in seen:
            yield Problem(loc, f"{value!r} is also grid.{key}[{seen[text]}]")
        seen.setdefault(text, i)
        if key == "policy" and value not in FLEET_METHODS:
            yield Problem(loc, f"unknown method {value!r} (known: {', '.join(FLEET_METHODS)})")
        elif key == "seed" and not (type(value) is int and value >= 0):
            yield Problem(loc, f"a seed is a whole number >= 0, got {value!r}")
        elif key == "share" and not isinstance(value, bool):
            yield Problem(loc, f"share is true or false, got {value!r}")


@dataclass(frozen=True)
class Run:
    """One run of a sweep: the values of its cell and everything needed to run it."""

    cell: dict[str, Any]
    """Each axis's value, by canonical key, in the file's axis order."""
    run_id: str
    """A short hash of the cell: the run's key in the results."""
    seed: int
    """The seed the run is made with (:func:`run_seed`)."""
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
    seed: int
    axes: dict[str, tuple[Any, ...]]
    """Each axis's values, by canonical key, in file order."""
    runs: tuple[Run, ...]
    """The cartesian product of the axes, the first axis varying slowest."""
    fingerprint: str
    """A hash of the scenario with ``set`` applied, of the seed and of :data:`SEEDING`: what a
    resumed sweep's results must have been made with."""

    @property
    def share_changes_nothing_for(self) -> tuple[str, ...]:
        """Policies of a ``share: true`` grid with no table to share: sharing changes nothing."""
        if True not in self.axes.get("share", ()):
            return ()
        return tuple(p for p in self.axes.get("policy", ()) if not has_table(p))


def cell_digest(cell: Mapping[str, Any]) -> bytes:
    """SHA-256 of the cell's canonical JSON: keys sorted, so the axes' order does not count."""
    return hashlib.sha256(sweep_keys.canonical_json(dict(cell)).encode()).digest()


def run_seed(sweep_seed: int, cell: Mapping[str, Any]) -> int:
    """The run's seed (63 bits), from the sweep's seed and the hash of ``cell`` less PAIRED_AXES."""
    environment = {key: value for key, value in cell.items() if key not in PAIRED_AXES}
    words = [int(w) for w in np.frombuffer(cell_digest(environment)[:16], dtype="<u4")]
    state = np.random.SeedSequence([sweep_seed, *words]).generate_state(1, np.uint64)
    return int(state[0]) >> 1


def run_id(cell: Mapping[str, Any]) -> str:
    """The cell's key in the results: 12 hex digits of its hash."""
    return cell_digest(cell).hex()[:12]


def is_sweep_file(path: str | Path) -> bool:
    """Whether ``path`` reads as a sweep file (a top-level ``grid`` of lists beside ``base`` or
    ``scenario``) rather than a scenario file; False for anything that does not parse."""
    try:
        data = yaml_text.load(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, yaml.YAMLError, RecursionError):
        return False
    names_scenario = isinstance(data, dict) and ("base" in data or "scenario" in data)
    return names_scenario and isinstance(data.get("grid"), dict)


def load_sweep(path: str | Path) -> Sweep:
    """Read and check a sweep file, and build and check the scenario of every run. Raises a
    ``ScenarioError`` listing every problem (``<file>:<line>: <where>: <what>``): a
    :class:`SweepError` for the sweep file, the loader's own for a ``base`` file."""
    name = str(path)
    text = file_text.read_text(path, name, SweepError)
    try:
        data, root = yaml_text.read(text)
        if duplicates := loader.duplicate_key_problems(root, name):
            raise SweepError(duplicates)
    except yaml.MarkedYAMLError as exc:
        raise SweepError([loader.yaml_problem(exc, name)]) from None
    except yaml.YAMLError as exc:
        raise SweepError([_problem(name, None, "", f"YAML error: {exc}")]) from None
    except RecursionError:
        raise SweepError([loader.too_deep(name)]) from None
    if not isinstance(data, dict):
        raise SweepError([f"{name}:1: the top level must be a mapping with 'grid:' and 'base:'"])
    try:
        spec = SweepSpec.model_validate(data)
    except ValidationError as exc:
        errors = loader.validation_problems(exc, SweepSpec)
        found = [(loader.line_of(root, loc), loc, m) for loc, m in errors]
        lines = sorted(found, key=lambda item: item[0] or 0)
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
    keys = {sweep_keys.canonical_key(k) or k: k for k in spec.grid}
    axes = {key: tuple(spec.grid[written]) for key, written in keys.items()}
    scenario_keys = [k for k in axes if k not in RUN_AXES]
    built: dict[str, Scenario | None] = {}
    runs: list[Run] = []
    problems: list[str] = []
    for values in itertools.product(*axes.values()):
        cell = dict(zip(axes, values, strict=True))
        cell.setdefault("seed", 0)
        part = sweep_keys.canonical_json({k: cell[k] for k in scenario_keys})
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
    made_of = json.dumps([base, spec.seed, SEEDING], sort_keys=True, default=str)
    fingerprint = hashlib.sha256(made_of.encode()).hexdigest()[:16]
    return Sweep(spec.name or Path(name).stem, name, spec.seed, axes, tuple(runs), fingerprint)


def _base_mapping(spec: SweepSpec, name: str, root: Any, folder: Path) -> dict[str, Any]:
    """The scenario as a mapping; a ``base`` file is checked on its own, so its problems name it."""
    if spec.scenario is not None:
        return copy.deepcopy(spec.scenario)
    path = folder / str(spec.base)
    line = loader.line_of(root, ("base",))
    if problems := file_text.missing_file(path):
        raise SweepError([_problem(name, line, "base", problems[0])])
    scenarios = loader.load_scenarios(path)  # its problems name that file's lines
    if len(scenarios) != 1:
        message = f"{path} holds {len(scenarios)} scenarios; a sweep's base holds one"
        raise SweepError([_problem(name, line, "base", message)])
    data = yaml_text.load(path.read_text(encoding="utf-8"))
    return copy.deepcopy(data["scenarios"][0] if "scenarios" in data else data)


class _Writer:
    """Writes keys into one scenario mapping, then validates it and names each problem by the
    key that caused it (the line of that key's value in the sweep file)."""

    def __init__(self, name: str, root: Any) -> None:
        self.name, self.root = name, root
        self.root_keys = {key.value for key, _ in getattr(root, "value", ())}
        self.written: list[tuple[sweep_keys.FieldPath, Loc, str]] = []
        """(field path, where in the sweep file, ``key=value``), in writing order."""
        self.problems: list[str] = []

    def write(self, mapping: dict[str, Any], loc: Loc, key: str, value: Any) -> None:
        path = sweep_keys.parse_key(key)
        label = f"{loc[0]}.{sweep_keys.format_path(path)}={sweep_keys.canonical_json(value)}"
        problem = sweep_keys.assign(mapping, path, value)
        if problem is not None:
            line = loader.line_of(self.root, loc)
            self.problems.append(_problem(self.name, line, label, problem))
        self.written.append((path[:-1] if path[-1] == "count" else path, loc, label))

    def check(self, mapping: dict[str, Any], cell: dict[str, Any] | None) -> Scenario | None:
        """The scenario, or ``None`` with the problems noted."""
        if self.problems:
            return None
        try:
            return Scenario.model_validate(mapping)
        except ValidationError as exc:
            for loc, message in loader.validation_problems(exc, Scenario):
                self.problems.append(self._blame(tuple(loc), message, cell))
        return None

    def _blame(self, loc: Loc, message: str, cell: dict[str, Any] | None) -> str:
        for path, where, label in reversed(self.written):  # the last write wins
            pairs = zip(path, loc, strict=False)  # a path above the problem, or below it
            if loc and all(p == q or (p == "*" and isinstance(q, int)) for p, q in pairs):
                line = loader.line_of(self.root, where)
                return _problem(self.name, line, label, f"{format_loc(loc)}: {message}")
        if cell is None:  # the scenario (with `set` applied) where no key wrote
            inline = ("scenario", *loc) if "scenario" in self.root_keys else ("base",)
            line = loader.line_of(self.root, inline)
            return _problem(self.name, line, format_loc(inline), message)
        where = f"grid (the run {sweep_keys.canonical_json(cell)})"
        line = loader.line_of(self.root, ("grid",))
        return _problem(self.name, line, where, f"{format_loc(loc)}: {message}")


def _problem(file: str, line: int | None, where: str, message: str) -> str:
    place = f"{file}:{line}" if line is not None else file
    text = f"{place}: {where}: {message}" if where else f"{place}: {message}"
    return " ".join(text.split())
