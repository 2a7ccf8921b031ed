"""JSON read from text a file gave: its nesting bounded before it is parsed (the parser
recurses), its top level of the kind wanted; and where two JSON values differ."""

from __future__ import annotations

import json
import re
from typing import Any

import numpy as np

_JSON_TYPES = {dict: "an object", list: "an array", str: "a string", type(None): "null"}

_JSON_STRING = re.compile(r'"[^"\\]*(?:\\.[^"\\]*)*"', re.DOTALL)
_NOT_BRACKETS = re.compile(r"[^\[\]{}]+")


def read_json(text: str, kind: type, depth: int) -> Any:
    """The JSON value of ``text``, a ``kind``, nested at most ``depth`` levels; a
    :class:`ValueError` saying why not, as the end of a sentence about it ("is JSON that nests
    200000 levels deep; at most 100")."""
    if (found := json_depth(text)) > depth:
        raise ValueError(f"is JSON that nests {found} levels deep; at most {depth}")
    try:
        value = json.loads(text)
    except (ValueError, RecursionError) as exc:  # (ValueError: also a number of 5,000 digits)
        reason = " ".join(str(exc).split())[:80]
        raise ValueError(f"is not valid JSON ({reason})") from None
    if not isinstance(value, kind):
        found_kind = _JSON_TYPES.get(type(value), "a number or boolean")
        raise ValueError(f"holds JSON that is {found_kind}, not {_JSON_TYPES[kind]}")
    return value


def json_depth(text: str) -> int:
    """How deep the arrays and objects of JSON ``text`` nest, counted without recursion: its
    brackets outside strings, each opening one a level up and each closing one down."""
    brackets = _NOT_BRACKETS.sub("", _JSON_STRING.sub("", text)).encode()
    if not brackets:
        return 0
    opening = np.isin(np.frombuffer(brackets, np.uint8), np.frombuffer(b"[{", np.uint8))
    return int(np.cumsum(np.where(opening, np.int32(1), np.int32(-1))).max())


def first_difference(old: Any, new: Any, where: str = "") -> str | None:
    """The first field path where two JSON values differ, or None if they are equal."""
    if isinstance(old, dict) and isinstance(new, dict):
        for key in sorted(set(old) | set(new)):
            path = f"{where}.{key}" if where else str(key)
            if key not in old or key not in new:
                return path
            if found := first_difference(old[key], new[key], path):
                return found
        return None
    if isinstance(old, list) and isinstance(new, list):
        if len(old) != len(new):
            return f"{where or 'the top'} (length {len(old)} vs {len(new)})"
        for i, (a, b) in enumerate(zip(old, new, strict=True)):
            if found := first_difference(a, b, f"{where}[{i}]"):
                return found
        return None
    return None if old == new else (where or "the top")
