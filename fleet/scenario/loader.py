"""Read scenario files: YAML in, checked :class:`~fleet.scenario.model.Scenario` objects out; a
:class:`ScenarioError` lists every problem, ``<file>:<line>: <field path>: <what is wrong>`` (one
an override causes has no line and ends ``(from --set KEY=VALUE)``; one it causes alike in every
scenario of a suite is one line, the field path below a scenario's, ``(from --set KEY=VALUE, in
all N scenarios)``)."""

from __future__ import annotations

import copy
import types
import typing
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ValidationError
from pydantic_core import ErrorDetails
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from fleet.scenario import file_text, yaml_text
from fleet.scenario.base import PROBLEMS_ERROR_TYPE, Loc, MappingForm, Problem, format_loc
from fleet.scenario.model import Scenario, ScenarioSuite

_MERGE_TAG = "tag:yaml.org,2002:merge"


class ScenarioError(Exception):
    """A scenario file that cannot be used, with every problem found in it."""

    def __init__(self, problems: list[str]) -> None:
        super().__init__("\n".join(problems))
        self.problems: list[str] = problems


@dataclass(frozen=True)
class Override:
    """One ``--set KEY=VALUE``: a field path below each scenario and the value to put there."""

    text: str
    """As written, ``agent.apf.rho0=1.0``; the problems it causes quote it."""
    path: tuple[str, ...]
    """The dotted key split at the dots: ``("agent", "apf", "rho0")``."""
    value: Any
    """``VALUE`` read as YAML (:func:`~fleet.scenario.yaml_text.load`): ``1e-3``, ``[1, 2]``."""


_Written = dict[Loc, str]
"""Field paths (relative to one scenario) that overrides wrote, each with the override's text."""
_Caused = tuple[Loc, str, str]
"""A problem an override caused: the field path, the message and the override's text."""


def parse_overrides(texts: Sequence[str]) -> list[Override]:
    """Each ``KEY=VALUE`` of ``texts`` as an :class:`Override`, in order; a
    :class:`ScenarioError` with one line per malformed one, ``--set <text>: <what is wrong>``."""
    overrides: list[Override] = []
    problems: list[str] = []
    for text in texts:
        key, equals, raw = text.partition("=")
        path = tuple(part.strip() for part in key.split("."))
        if not equals or not all(path):
            problems.append(f"--set {text}: expected KEY=VALUE")
            continue
        if item := next((part for part in path if "[" in part or "]" in part), None):
            problems.append(
                f"--set {text}: KEY names fields, not list items ({item}): set the whole list "
                f"({item.partition('[')[0]}=[...]) or edit the file"
            )
            continue
        try:
            value = yaml_text.load(raw)
        except yaml_text.BoundError as exc:  # valid YAML, but past what is read
            where = format_loc(("VALUE", *exc.loc))
            problems.append(f"--set {_abridged(text)}: {where}: {exc.problem}")
            continue
        except yaml.YAMLError as exc:
            reason = getattr(exc, "problem", None) or "cannot parse"
            problems.append(" ".join(f"--set {text}: VALUE is not valid YAML: {reason}".split()))
            continue
        overrides.append(Override(text, path, value))
    if problems:
        raise ScenarioError(problems)
    return overrides


def _abridged(text: str, most: int = 60) -> str:
    """``text``, cut short if longer than ``most`` (a problem line quoting it stays readable)."""
    return text if len(text) <= most else f"{text[: most - 3]}..."


def load_scenarios(path: str | Path, overrides: Sequence[str] = ()) -> list[Scenario]:
    """Load the scenarios of a YAML file: one scenario at the top level, or ``scenarios: [...]``.

    Top-level ``x-`` keys are ignored (room for YAML anchors). Each of ``overrides``
    (``dotted.key=value``) sets that field of every scenario before validation, creating the
    mappings missing on its path. A :class:`ScenarioError` lists every problem, one a line."""
    changes = parse_overrides(overrides)
    name = str(path)
    text = file_text.read_text(path, name, ScenarioError)
    try:
        data, root = _parse(text, name)
        found: list[tuple[int | None, Loc, str]] = list(_duplicate_keys(root, ()))
    except RecursionError:
        raise ScenarioError([too_deep(name)]) from None
    model: type[Scenario | ScenarioSuite] = ScenarioSuite if "scenarios" in data else Scenario
    data, written, caused = _with_overrides(data, model is ScenarioSuite, changes)
    scenarios: list[Scenario] = []
    try:
        checked = model.model_validate(data)
        scenarios = list(checked.scenarios) if isinstance(checked, ScenarioSuite) else [checked]
    except ValidationError as exc:
        for loc, msg in validation_problems(exc, model):
            if (source := _override_of(loc, model is ScenarioSuite, written)) is None:
                found.append((line_of(root, loc), loc, msg))
            else:
                caused.append((loc, msg, source))
    except RecursionError:  # an alias that contains itself (&a [*a])
        found.append((None, (), "the document refers to itself (a cyclic alias)"))
    found += [(None, loc, msg) for loc, msg in _from_set(caused, len(written))]
    if found:  # in file order; the sort is stable, so pydantic's order stays within a line
        found.sort(key=lambda item: item[0] if item[0] is not None else 1 << 30)
        raise ScenarioError([_line(name, *problem) for problem in found])
    return scenarios


def too_deep(name: str) -> str:
    """The problem of a document nested deeper than the YAML reader's recursion allows."""
    return f"{name}: nested too deeply (lists or mappings inside each other hundreds deep)"


def duplicate_key_problems(root: Node | None, name: str) -> list[str]:
    """One line per key given twice in one mapping of the composed document ``root``."""
    return [_line(name, *problem) for problem in _duplicate_keys(root, ())]


def _line(file: str, line: int | None, loc: Loc, message: str) -> str:
    """One problem line; the line number and the field path are left out when unknown."""
    where = f"{file}:{line}" if line is not None else file
    message = " ".join(message.split())  # one line, whatever pydantic or YAML wrote
    return f"{where}: {format_loc(loc)}: {message}" if loc else f"{where}: {message}"


def _parse(text: str, name: str) -> tuple[dict[Any, Any], Node | None]:
    """The document as plain data, which must be a non-empty mapping, and its node tree."""
    try:
        data, root = yaml_text.read(text)
    except yaml.MarkedYAMLError as exc:
        raise ScenarioError([yaml_problem(exc, name)]) from None
    except yaml.YAMLError as exc:
        raise ScenarioError([_line(name, None, (), f"YAML error: {exc}")]) from None
    if data is None:
        raise ScenarioError([f"{name}: the file is empty: expected a scenario or 'scenarios:'"])
    if not isinstance(data, dict):
        message = (
            f"{name}:1: the top level must be a mapping (a scenario, or 'scenarios:' with "
            f"a list of them), got {_kind(data)}"
        )
        raise ScenarioError([message])
    return data, root


def yaml_problem(exc: yaml.MarkedYAMLError, name: str) -> str:
    """A YAML error as one line, at the line where the parser gave up (past a bound of
    :mod:`~fleet.scenario.yaml_text`: the line and field path of the value past it)."""
    mark = exc.problem_mark or exc.context_mark
    if isinstance(exc, yaml_text.BoundError):  # valid YAML, but past what is read
        return _line(name, mark.line + 1 if mark else None, exc.loc, exc.problem or "")
    syntax = isinstance(exc, yaml.scanner.ScannerError | yaml.parser.ParserError)
    message = f"YAML {'syntax ' if syntax else ''}error: {exc.problem or 'cannot parse'}"
    if exc.context:
        context = exc.context
        if exc.context_mark and exc.context_mark is not mark:
            context += f" started at line {exc.context_mark.line + 1}"
        message += f" ({context})"
    return _line(name, mark.line + 1 if mark else None, (), message)


def _kind(value: object) -> str:
    """A YAML reader's name for the type of ``value``."""
    if value is None:
        return "null"
    names = {list: "a list", str: "a string", int: "a number", float: "a number", bool: "a bool"}
    return names.get(type(value), type(value).__name__)


def _with_overrides(
    data: dict[Any, Any], suite: bool, overrides: Sequence[Override]
) -> tuple[dict[Any, Any], list[_Written], list[_Caused]]:
    """``data`` with ``overrides`` applied to a deep copy of each scenario (aliases share dicts),
    what they wrote per scenario (a suite's, one each), and the problem of each not applied."""
    items = data.get("scenarios") if suite else [data]
    if not overrides or not isinstance(items, list):
        return data, [], []  # a suite that is not a list: validation reports it
    copies = [copy.deepcopy(item) for item in items]
    written: list[_Written] = [{} for _ in copies]
    problems: list[_Caused] = []
    for i, (scenario, table) in enumerate(zip(copies, written, strict=True)):
        if not isinstance(scenario, dict):
            continue  # validation reports it
        prefix: Loc = ("scenarios", i) if suite else ()
        for override in overrides:
            problem = _apply(scenario, override, table)
            if problem is not None:
                loc, message = problem
                problems.append(((*prefix, *loc), message, override.text))
    return ({**data, "scenarios": copies} if suite else copies[0]), written, problems


def _from_set(caused: list[_Caused], scenarios: int) -> list[tuple[Loc, str]]:
    """The problems ``--set`` options caused, as ``(field path, message)`` in order: one that
    each of a suite's ``scenarios`` (more than one) has alike is one problem, at the field
    below a scenario, rather than one a scenario."""
    where: dict[_Caused, set[Any]] = {}
    for loc, message, text in caused:
        where.setdefault((loc[2:], message, text), set()).add(loc[1] if len(loc) > 1 else None)
    every = {alike for alike, found in where.items() if scenarios > 1 and len(found) == scenarios}
    problems: list[tuple[Loc, str]] = []
    for loc, message, text in caused:
        if (alike := (loc[2:], message, text)) not in every:
            problems.append((loc, f"{message} (from --set {text})"))
        elif alike not in where:
            continue  # (told already, at the first scenario)
        else:
            del where[alike]
            problems.append(
                (loc[2:], f"{message} (from --set {text}, in all {scenarios} scenarios)")
            )
    return problems


def _apply(
    scenario: dict[Any, Any], override: Override, written: _Written
) -> tuple[Loc, str] | None:
    """Set ``override`` in ``scenario`` and note what it wrote; or the problem, if it cannot."""
    node = scenario
    for depth, key in enumerate(override.path[:-1], start=1):
        if key not in node:
            node[key] = {}
            written[override.path[:depth]] = override.text
        elif not isinstance(node[key], dict):
            rest = ".".join(override.path[depth:])
            return override.path[:depth], f"cannot set {rest!r} in {_kind(node[key])}"
        node = node[key]
    # Whatever earlier overrides wrote below this field is replaced now.
    for loc in [loc for loc in written if loc[: len(override.path)] == override.path]:
        del written[loc]
    node[override.path[-1]] = copy.deepcopy(override.value)  # no value shared by two scenarios
    written[override.path] = override.text
    return None


def _override_of(loc: Loc, suite: bool, written: list[_Written]) -> str | None:
    """The override that wrote the field at ``loc`` (or a field above it), else ``None``."""
    if suite:
        if len(loc) < 2 or not isinstance(loc[1], int) or not 0 <= loc[1] < len(written):
            return None
        table, loc = written[loc[1]], loc[2:]
    elif written:
        table = written[0]
    else:
        return None
    for end in range(len(loc), 0, -1):  # the deepest write wins: it came last
        if loc[:end] in table:
            return table[loc[:end]]
    return None


def validation_problems(exc: ValidationError, model: type[BaseModel]) -> Iterator[tuple[Loc, str]]:
    """Each error of ``exc`` as ``(full field path, message)``, cross-field lists unpacked."""
    for error in exc.errors():
        loc = tuple(error["loc"])
        if _echo_of_item_errors(error):
            continue
        if error["type"] == PROBLEMS_ERROR_TYPE:
            problems: tuple[Problem, ...] = error.get("ctx", {}).get("problems", ())
            for problem in problems:
                where = loc + problem.loc
                if problem.error is None:
                    yield where, problem.message
                else:  # a pydantic error relayed from below (a merged per-robot agent)
                    yield where, _message(problem.error, model, where)
        else:
            yield loc, _message(error, model, loc)


def _echo_of_item_errors(error: ErrorDetails) -> bool:
    """Whether ``error`` only repeats its items' errors: pydantic checks ``min_length`` after
    dropping the failed items, so a long enough list with a bad item is also "too short"."""
    if error["type"] != "too_short":
        return False
    written = error.get("input")
    minimum = error.get("ctx", {}).get("min_length", 0)
    return isinstance(written, list | tuple) and len(written) >= minimum


def _message(error: ErrorDetails, model: type[BaseModel], loc: Loc) -> str:
    """Pydantic's message about the field at ``loc``, said for a file (unknown fields: allowed)."""
    kind, msg, value = error["type"], error["msg"], error.get("input")
    if kind == "missing":
        return "required field is missing"
    if kind == "extra_forbidden":
        allowed = _fields_at(model, loc[:-1])
        return f"unknown field (allowed: {', '.join(allowed)})" if allowed else "unknown field"
    if kind == "too_short":
        least = error.get("ctx", {}).get("min_length", 1)
        return f"needs at least {least} item{'s' if least != 1 else ''}, got {len(value or ())}"
    if kind == "value_error":
        msg = msg.removeprefix("Value error, ")
    elif kind == "tuple_type":  # the file has lists; tuples are how the models keep them
        msg = "Input should be a list"
    elif kind in ("model_type", "model_attributes_type", "dict_type"):
        msg = "Input should be a mapping"
    # Show a scalar the file gave; a long string or a mapping would drown the message.
    if isinstance(value, str | int | float | bool) and len(repr(value)) <= 40:
        msg += f", got {value!r}"
    return msg


_Place = tuple[Any, type[BaseModel] | None]
"""Where a field path has got to: the annotation there, and its :class:`MappingForm` model."""


def _fields_at(model: type[BaseModel], loc: Loc) -> list[str]:
    """The field names of the model found by following ``loc`` from ``model`` (or ``[]``)."""
    current: _Place | None = (model, None)
    for step in loc:
        if (current := _inner_model(current, step)) is None:
            return []
    found = _model_at(current)
    return list(found.model_fields) if found is not None else []


def _inner_model(place: _Place, step: str | int) -> _Place | None:
    """The annotation (and mapping form) one step of a field path below ``place``."""
    if isinstance(step, int):  # an item of tuple[X, ...] or list[X]
        args = [a for a in typing.get_args(place[0]) if a is not Ellipsis]
        return (_strip_optional(args[0]), None) if len(args) == 1 else None
    model = _model_at(place)
    if model is None or step not in model.model_fields:
        return None
    info = model.model_fields[step]
    forms = [m.model for m in info.metadata if isinstance(m, MappingForm)]
    return _strip_optional(info.annotation), (forms[0] if forms else None)


def _model_at(place: _Place) -> type[BaseModel] | None:
    """The model of the mapping at ``place``: its annotation's, else its mapping form's."""
    annotation, form = place
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    return form


def _strip_optional(annotation: Any) -> Any:
    """``X | None`` -> ``X``; anything else unchanged."""
    if isinstance(annotation, types.UnionType) or typing.get_origin(annotation) is typing.Union:
        args = [a for a in typing.get_args(annotation) if a is not type(None)]
        return args[0] if len(args) == 1 else annotation
    return annotation


def line_of(root: Node | None, loc: Loc) -> int | None:
    """The 1-based line of the deepest node of ``loc`` in the document: a key, or a list item."""
    if root is None:
        return None
    node, line = root, root.start_mark.line + 1
    for step in loc:
        found = _child(node, step)
        if found is None:
            break
        marker, node = found
        line = marker.start_mark.line + 1
    return line


def _child(node: Node, step: str | int) -> tuple[Node, Node] | None:
    """``(node to point at, value node)`` one step below ``node``, following merge keys."""
    if isinstance(node, SequenceNode):
        if isinstance(step, int) and 0 <= step < len(node.value):
            return node.value[step], node.value[step]
        return None
    if not isinstance(node, MappingNode):
        return None
    for key, value in reversed(node.value):  # the last of duplicate keys is the one loaded
        if isinstance(key, ScalarNode) and key.tag != _MERGE_TAG and key.value == str(step):
            return key, value
    for key, value in node.value:  # a key not written here may come from a merged anchor
        if key.tag == _MERGE_TAG:
            for source in value.value if isinstance(value, SequenceNode) else [value]:
                if (found := _child(source, step)) is not None:
                    return found
    return None


def _duplicate_keys(
    node: Node | None, loc: Loc, seen: set[int] | None = None
) -> Iterator[tuple[int, Loc, str]]:
    """``(line, field path, message)`` for each key written twice in one mapping (YAML would
    keep the last silently); an anchor's node is walked once."""
    seen = set() if seen is None else seen
    if node is None or id(node) in seen:
        return
    seen.add(id(node))
    if isinstance(node, SequenceNode):
        for i, item in enumerate(node.value):
            yield from _duplicate_keys(item, (*loc, i), seen)
    elif isinstance(node, MappingNode):
        first_line: dict[str, int] = {}
        for key, value in node.value:
            if isinstance(key, ScalarNode) and key.tag != _MERGE_TAG:
                line = key.start_mark.line + 1
                if key.value in first_line:
                    message = f"duplicate key (first at line {first_line[key.value]})"
                    yield line, (*loc, key.value), message
                else:
                    first_line[key.value] = line
                yield from _duplicate_keys(value, (*loc, key.value), seen)
            else:
                yield from _duplicate_keys(value, loc, seen)


def load_one_scenario(
    path: str | Path, name: str | None = None, overrides: Sequence[str] = ()
) -> Scenario:
    """The scenario of ``path`` named ``name`` (with ``overrides``), or its only scenario if
    ``name`` is None; a :class:`ScenarioError` if there is no such file or scenario, if the
    file has problems, or if it holds several scenarios and no name picks one."""
    if problems := file_text.missing_file(path):
        raise ScenarioError(problems)
    scenarios = load_scenarios(path, overrides)
    names = ", ".join(s.name for s in scenarios)
    if name is not None:
        if named := [scenario for scenario in scenarios if scenario.name == name]:
            return named[0]
        raise ScenarioError([f"{path}: no scenario named {name!r} (it has {names})"])
    if len(scenarios) != 1:
        raise ScenarioError(
            [f"{path}: holds {len(scenarios)} scenarios ({names}); pick one with --scenario NAME"]
        )
    return scenarios[0]


def load_scenario(scenario: Scenario | str | Path | dict[str, Any] | None) -> Scenario:
    """A scenario from an object, a mapping, a YAML file with one scenario, or the demo."""
    if isinstance(scenario, Scenario):
        return scenario
    if scenario is None:
        from fleet.scenario.demo import DEMO

        return Scenario.model_validate(DEMO)
    if isinstance(scenario, dict):
        return Scenario.model_validate(scenario)
    scenarios = load_scenarios(scenario)
    if len(scenarios) != 1:
        raise ValueError(f"{scenario}: holds {len(scenarios)} scenarios; pick one and pass it.")
    return scenarios[0]
