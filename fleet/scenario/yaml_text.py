"""YAML as our files are read: PyYAML's safe loader, with ``1e-3`` read as a number.

PyYAML follows YAML 1.1, which reads ``1e-3`` as text; like YAML 1.2, this reads it as a float."""

from __future__ import annotations

import re
from typing import Any

import yaml
from yaml.nodes import Node


class NumbersLoader(yaml.SafeLoader):
    """:class:`yaml.SafeLoader` that also reads ``1e-3``, ``-2E5`` and ``1.5e3`` as floats."""


NumbersLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9][0-9_]*)[eE][-+]?[0-9]+$"),
    list("-+.0123456789"),
)


def load(text: str) -> Any:
    """``yaml.safe_load(text)``, reading ``1e-3`` as a number."""
    return yaml.load(text, Loader=NumbersLoader)  # a SafeLoader


def compose(text: str) -> Node | None:
    """The node tree of ``text`` (for lines and duplicate keys), as :func:`load` reads it."""
    return yaml.compose(text, Loader=NumbersLoader)
