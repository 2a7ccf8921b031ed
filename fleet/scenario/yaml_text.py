"""YAML as our files are read: PyYAML's safe loader, with ``1e-3`` read as a number, and every
document bounded before anything walks it.

PyYAML follows YAML 1.1, which reads ``1e-3`` as text; like YAML 1.2, this reads it as a float.

Aliases share one node, so a short file of aliases of aliases ("billion laughs") composes
cheaply but expands to billions of values in whatever walks its data (a deep copy, pydantic,
``json.dumps``). A document is refused, at its line, past :data:`MAX_NODES` values or
:data:`MAX_CHARS` characters expanded, for an alias inside its own anchor, and for an integer of
more than :data:`MAX_INT_DIGITS` digits (past 4300, Python's ``int()`` refuses the text)."""

from __future__ import annotations

import re
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import yaml
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

MAX_NODES = 1_000_000
"""Most values a document may expand to, each alias counted in full (a key, a value, a list
item, a list and a mapping count one each): our largest file has under 1,500."""

MAX_CHARS = 10_000_000
"""Most characters of text (keys and values) a document may expand to, each alias counted in
full, so that one long string aliased a million times is refused too: our largest file has
under 2,000."""

MAX_INT_DIGITS = 30
"""Most digits an integer may have: far past what any field uses (ours have at most 3)."""

_INT_TAG = "tag:yaml.org,2002:int"
_MERGE_TAG = "tag:yaml.org,2002:merge"

Loc = tuple[str | int, ...]
"""A field path into a document: mapping keys and list indices."""


class NumbersLoader(yaml.SafeLoader):
    """:class:`yaml.SafeLoader` that also reads ``1e-3``, ``-2E5`` and ``1.5e3`` as floats."""


NumbersLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9][0-9_]*)[eE][-+]?[0-9]+$"),
    list("-+.0123456789"),
)


class BoundError(yaml.MarkedYAMLError):
    """A document past a bound: ``problem`` says which, at the node's line (``problem_mark``)
    and field path (``loc``, empty for the document itself)."""

    def __init__(self, node: Node, loc: Loc, problem: str) -> None:
        super().__init__(problem=problem, problem_mark=node.start_mark)
        self.loc: Loc = loc


class Size(NamedTuple):
    """How large a document's data is with every alias expanded."""

    values: int
    """Each key, value, list item, list and mapping counts one."""
    chars: int
    """The characters of its keys and values, as written."""


class Document(NamedTuple):
    """A document read once: its data, and its node tree with merge keys as written."""

    data: Any
    root: Node | None
    """For lines and duplicate keys; ``None`` for an empty document."""


def read(text: str) -> Document:
    """The single document of ``text``, composed once, checked against the bounds (a
    :class:`BoundError` past one), then loaded as ``yaml.safe_load`` would, ``1e-3`` a number."""
    loader = NumbersLoader(text)
    try:
        root = loader.get_single_node()
        if root is None:
            return Document(None, None)
        _, merging = _check(root)
        # Loading flattens merge keys into their mappings in place; the tree keeps them as
        # written, for the lines and duplicate keys of the mapping that merges.
        written = [(node, list(node.value)) for node in merging]
        try:
            data = loader.construct_document(root)
        finally:
            for node, value in written:
                node.value = value
        return Document(data, root)
    finally:
        loader.dispose()


def load(text: str) -> Any:
    """``yaml.safe_load(text)``, reading ``1e-3`` as a number, within the bounds (:func:`read`)."""
    return read(text).data


def expanded_size(root: Node) -> Size:
    """The size of the data ``root`` loads to, each alias counted in full; a
    :class:`BoundError` past a bound. Cheap: a node that aliases share is walked once."""
    return _check(root)[0]


@dataclass(eq=False)
class _Visit:
    """A node being walked: where it is, and its expanded size so far."""

    node: Node
    parent: _Visit | None
    step: str | int | None
    """Its key or index in ``parent``; ``None`` for a key or a merged mapping."""
    children: Iterator[tuple[Node, str | int | None]] = field(init=False)
    values: int = 1
    chars: int = 0

    def __post_init__(self) -> None:
        self.children = _children(self.node)

    def loc(self) -> Loc:
        """The field path of the node, from the top of the document."""
        steps: list[str | int] = []
        visit: _Visit | None = self
        while visit is not None:
            if visit.step is not None:
                steps.append(visit.step)
            visit = visit.parent
        return tuple(reversed(steps))


def _children(node: Node) -> Iterator[tuple[Node, str | int | None]]:
    """Each node right below ``node``, with its step in the field path."""
    if isinstance(node, SequenceNode):
        yield from ((item, i) for i, item in enumerate(node.value))
    elif isinstance(node, MappingNode):
        for key, value in node.value:
            yield key, None
            if key.tag == _MERGE_TAG:
                yield value, None  # its keys are this mapping's
            else:
                yield value, key.value if isinstance(key, ScalarNode) else "?"


def _check(root: Node) -> tuple[Size, list[MappingNode]]:
    """Raise a :class:`BoundError` for the first node past a bound, walking the tree once (an
    explicit stack: documents may be deep; a node that aliases share is walked once, its size
    remembered); else the document's size and the mappings that have merge keys."""
    sizes: dict[int, Size] = {}  # by node identity: aliases share nodes
    walking: dict[int, _Visit] = {}  # the nodes on the stack: an alias to one is a cycle
    merging: list[MappingNode] = []
    stack = [_enter(root, None, None, merging)]
    walking[id(root)] = stack[0]
    while stack:
        visit = stack[-1]
        child = next(visit.children, None)
        if child is None:
            stack.pop()
            del walking[id(visit.node)]
            sizes[id(visit.node)] = size = Size(visit.values, visit.chars)
            if stack:
                _grow(stack[-1], size)
            continue
        node, step = child
        if (anchored := walking.get(id(node))) is not None:
            raise BoundError(node, anchored.loc(), "an alias inside its own anchor (a cycle)")
        if (known := sizes.get(id(node))) is not None:
            _grow(visit, known)
        else:
            stack.append(_enter(node, visit, step, merging))
            walking[id(node)] = stack[-1]
    return sizes[id(root)], merging


def _enter(
    node: Node, parent: _Visit | None, step: str | int | None, merging: list[MappingNode]
) -> _Visit:
    """A visit of ``node``, first checked on its own: a scalar's length and an integer's
    digits; a mapping with merge keys is noted in ``merging``."""
    visit = _Visit(node, parent, step)
    if isinstance(node, ScalarNode):
        visit.chars = len(node.value)
        if visit.chars > MAX_CHARS:
            raise BoundError(node, visit.loc(), f"too long: more than {MAX_CHARS} characters")
        if node.tag == _INT_TAG and (digits := _digits(node.value)) > MAX_INT_DIGITS:
            message = f"an integer of {digits} digits (at most {MAX_INT_DIGITS} are read)"
            raise BoundError(node, visit.loc(), message)
    elif isinstance(node, MappingNode) and any(key.tag == _MERGE_TAG for key, _ in node.value):
        merging.append(node)
    return visit


def _grow(visit: _Visit, size: Size) -> None:
    """Add a walked child's expanded ``size`` to ``visit``'s, refusing it past a budget."""
    visit.values += size.values
    visit.chars += size.chars
    if visit.values > MAX_NODES:
        message = f"too large: more than {MAX_NODES} values with every alias expanded"
        raise BoundError(visit.node, visit.loc(), message)
    if visit.chars > MAX_CHARS:
        message = f"too large: more than {MAX_CHARS} characters with every alias expanded"
        raise BoundError(visit.node, visit.loc(), message)


def _digits(text: str) -> int:
    """The digits of an integer as YAML 1.1 writes it: ``-1_000``, ``0x1F``, ``0b101``, ``1:30``."""
    text = text.lstrip("+-")
    if text[:2] in ("0x", "0b"):
        text = text[2:]
    return sum(char.isalnum() for char in text)
