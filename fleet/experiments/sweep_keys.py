"""Field paths of a sweep file: how a key names a field of a scenario mapping, and how a value is
written there. Keys are field paths as ``--set`` writes them, plus list items:
``stations[0].chargers`` (or ``stations.0.chargers``), ``stations[*].chargers`` for every item,
and ``robots.count`` (or any ``LIST.count``) for the first N items of a list.
"""

from __future__ import annotations

import copy
import json
import re
from typing import Any

FieldPath = tuple[str | int, ...]
"""A key split into steps: names, list indices, and ``"*"`` for every item of a list."""

_KEY = re.compile(r"[^.\[\]]+(\[(\d+|\*)\])*(\.[^.\[\]]+(\[(\d+|\*)\])*)*")


def canonical_key(key: str) -> str | None:
    """``key`` as columns and seeds spell it (``stations[0].chargers``); None if no field path."""
    key = key.strip()
    return format_path(parse_key(key)) if _KEY.fullmatch(key) else None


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


def assign(mapping: dict[str, Any], path: FieldPath, value: Any) -> str | None:
    """Put ``value`` at ``path`` in ``mapping`` (in place), or say why it cannot be done. Missing
    mappings on the way are made; list items must exist. ``"*"`` is every item of a list;
    ``count`` at the end of a list keeps its first ``value`` items."""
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


def _kind(value: object) -> str:
    names = {dict: "a mapping", list: "a list", str: "a string", bool: "a bool"}
    return names.get(type(value), "a number" if isinstance(value, int | float) else "null")
