"""Checkpoints of a training run: an ``.npz`` of plain arrays, never unpickled.

What carries between episodes of a ``Training`` (:mod:`fleet.experiments.fleet_runs`), the
curve, the scenario and a format version (docs/training.md lists them); restored into a fresh
``Training`` of the same scenario and seed, it continues exactly as the unbroken run would have.

Reading one trusts nothing in the file: only the entries its version has are read, each only
once its ``.npy`` header fits what the entries before it imply (within :data:`MAX_ROBOTS`,
:data:`MAX_EPISODES` and the text limits; :mod:`fleet.experiments.npz_entries` reads them);
whatever is wrong is one line, ``{path}: not a valid checkpoint: {reason}``. A checkpoint has
no checksum entry of its own because the zip already keeps a CRC-32 of every entry, checked as
each is read to its end (a mismatch is reported as damage), after the sizes it declares.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from arp_agent.core.fuzzy import N_RULES
from arp_agent.policies.fql import FqlTable, FuzzyQLearning
from arp_agent.policies.ql import LEVELS
from fleet.experiments.fleet_runs import Training
from fleet.experiments.json_text import first_difference, read_json
from fleet.experiments.learner_state import (
    COUNTERS,
    TABLE_SHAPES,
    counters_of,
    distinct_tables,
    last_q_of,
    q_of,
    restore_counters,
    rng_state_of,
    table_of,
    traces_of,
    written_states,
)
from fleet.experiments.npz_entries import Entry, NpzArchive, NpzError, quoted
from fleet.experiments.sparse_tables import to_dense
from fleet.limits import EPISODES, ROBOTS
from fleet.outputs.atomic import replaced
from fleet.scenario.loader import ScenarioError
from fleet.scenario.model import Scenario

FORMAT = "arp-fleet-checkpoint"
VERSION = 3
READS = (1, 2, 3)
"""The versions this arp-fleet loads: 1 kept QL tables whole, 2 keeps their written states,
3 also each robot's :data:`~fleet.experiments.learner_state.COUNTERS`."""
SPARSE = "ql"
"""The kind of table kept as its written states (``ql_positions``, ``ql_values``)."""


CURVE_COLUMNS = tuple("episode success_rate depleted return_mean steps_mean epsilon".split())
"""The learning curve, one row per episode: the share of robots at D, the robots that ran out,
the mean return and steps over robots, the learners' mean eps after it."""


class CheckpointError(ScenarioError):
    """A checkpoint that cannot be used: one line naming the file and what is wrong."""


@dataclass(frozen=True)
class Checkpoint:
    """A checkpoint as read and checked: its arrays, and the run it belongs to."""

    path: Path
    arrays: dict[str, np.ndarray]

    @property
    def method(self) -> str | None:
        """The ``method`` the run was given (None: each robot's own policy)."""
        return str(self.arrays["method"]) or None

    @property
    def methods(self) -> list[str]:
        return [str(m) for m in self.arrays["methods"]]

    @property
    def seed(self) -> int:
        return int(self.arrays["seed"])

    @property
    def share(self) -> bool:
        return bool(self.arrays["share"])

    @property
    def max_cycles(self) -> int | None:
        value = int(self.arrays["max_cycles"])
        return value if value > 0 else None

    @property
    def episodes(self) -> int:
        return int(self.arrays["episodes"])

    @property
    def robots(self) -> int:
        return len(self.arrays["methods"])

    @property
    def scenario(self) -> dict[str, Any]:
        """The scenario trained on, as JSON data."""
        return json.loads(str(self.arrays["scenario"]))

    @property
    def curve(self) -> list[dict[str, float]]:
        """The learning curve up to :attr:`episodes`, one mapping per episode."""
        columns = [self.arrays[f"curve_{name}"].tolist() for name in CURVE_COLUMNS]
        return [dict(zip(CURVE_COLUMNS, row, strict=True)) for row in zip(*columns, strict=True)]


def save_checkpoint(training: Training, path: Path, curve: list[dict[str, float]]) -> None:
    """Write ``training`` (between episodes) and its ``curve`` to ``path``, whole or not at all
    (:func:`~fleet.outputs.atomic.replaced`: a failed write keeps the checkpoint before)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    arrays = checkpoint_arrays(training, curve)
    with replaced(path) as partial, partial.open("wb") as file:
        np.savez_compressed(file, **arrays)


def checkpoint_arrays(training: Training, curve: list[dict[str, float]]) -> dict[str, np.ndarray]:
    """The arrays a checkpoint of ``training`` holds; ``curve`` has one row per episode run."""
    if len(curve) != training.episodes:
        raise ValueError(f"a curve of {len(curve)} rows for {training.episodes} episodes.")
    agents = training.env.possible_agents
    policies = [training.policies[a] for a in agents]
    tables, index = distinct_tables(training)
    arrays: dict[str, np.ndarray] = {
        "format": np.array(FORMAT),
        "version": np.array(VERSION),
        "scenario": np.array(training.scenario.model_dump_json()),
        "method": np.array(training.method or ""),
        "methods": np.array(training.methods),
        "seed": np.array(training.seed),
        "share": np.array(training.share),
        "max_cycles": np.array(training.max_cycles or 0),
        "episodes": np.array(training.episodes),
        "wins": np.array([training.wins[a] for a in agents], dtype=np.int64),
        "table": np.array(index, dtype=np.int64),
        "traces": np.stack([traces_of(p) for p in policies]),
        "last_q": np.array([last_q_of(p) for p in policies], dtype=float),
        "rngs": np.array(json.dumps([rng_state_of(p) for p in policies])),
        "env_rng": np.array(json.dumps(training.env.rng.bit_generator.state)),
    } | counters_of(policies)
    for kind, shape in TABLE_SHAPES.items():
        found = tables[kind]
        arrays[f"{kind}_steps"] = np.array([t.steps for t in found], dtype=np.int64)
        if kind == SPARSE:
            arrays[f"{kind}_positions"], arrays[f"{kind}_values"] = written_states(found, shape)
        else:
            arrays[f"{kind}_q"] = np.array([q_of(t) for t in found]).reshape(-1, *shape)
    for name in CURVE_COLUMNS:
        arrays[f"curve_{name}"] = np.array([row[name] for row in curve], dtype=float)
    return arrays


_SCALARS: dict[str, str] = {
    "format": "U",
    "version": "i",
    "scenario": "U",
    "method": "U",
    "seed": "i",
    "share": "b",
    "max_cycles": "i",
    "episodes": "i",
    "rngs": "U",
    "env_rng": "U",
}
"""Scalar entries and their numpy kind (``U`` text, ``i`` integer, ``b`` boolean)."""

_PER_ROBOT: dict[str, str] = {"methods": "U", "wins": "i", "table": "i", "last_q": "f"}
"""Entries of one item per robot (and ``traces``, one rule base's per robot)."""

_JSON: dict[str, type] = {"scenario": dict, "rngs": list, "env_rng": dict}
"""The text entries that hold JSON, and the type of their top level."""

MAX_ROBOTS = 100_000
"""The most robots a checkpoint holds: it bounds every entry of one item (or table) per robot."""

MAX_EPISODES = 10_000_000
"""The most episodes a checkpoint has run: it bounds the curve's entries (80 MB each)."""

MAX_NAME_BYTES = 1024
"""The longest ``format``, ``method`` and name in ``methods``, as numpy keeps text (4 bytes a
character)."""

MAX_TEXT_BYTES = 16 * 2**20
"""The longest a JSON text entry ('scenario', 'rngs', 'env_rng') is, as numpy keeps text, but
for :data:`ROBOT_TEXT_BYTES` more a robot."""

ROBOT_TEXT_BYTES = 4096
"""What a JSON text entry may hold more for each robot: a robot's spec in 'scenario' and its
generator state in 'rngs' take about 300 and 700 bytes."""

MAX_JSON_DEPTH = 100
"""The deepest nesting of arrays and objects in a JSON entry (a scenario's is about 5)."""


def load_checkpoint(path: Path, robots: int | None = None) -> Checkpoint:
    """The checkpoint at ``path``, its structure checked; a :class:`CheckpointError` if it is
    missing, damaged, foreign, of another version or inconsistent, or (``robots`` given: the
    scenario's fleet) made for another number of robots. Each entry's data are read only once
    its header fits what the entries before it imply (:func:`_check_entries`), so a file can
    make the reader allocate no more than a real checkpoint of that fleet would."""
    try:
        archive = NpzArchive(path)
    except FileNotFoundError:
        raise _error(path, "no such file") from None
    except OSError as exc:
        raise _error(path, f"cannot be read ({exc.strerror or type(exc).__name__})") from None
    except NpzError as exc:
        raise _invalid(path, exc.reason) from None
    with archive:
        try:
            arrays = _read_entries(path, archive, robots)
        except NpzError as exc:
            raise _invalid(path, exc.reason) from None
    if int(arrays["version"]) >= 2:
        arrays[f"{SPARSE}_q"] = _dense(path, arrays)
    _check_contents(path, arrays)
    return Checkpoint(path, arrays)


def _read_entries(path: Path, archive: NpzArchive, fleet: int | None) -> dict[str, np.ndarray]:
    """The entries of ``archive``: its format and version first, then (no other entry in it)
    every entry's header checked, then their data read."""
    present = set(archive.names)
    if "format" not in present:
        found = _names(archive.names)
        raise _invalid(path, f"not an arp-fleet file (no 'format' entry; it has {found})")
    _require(path, present, ["version"])
    entries = {name: archive.entry(name) for name in ("format", "version")}
    _check_scalar(path, entries["format"], "U")
    _check_size(path, entries["format"], MAX_NAME_BYTES)
    if (format_ := str(archive.read(entries["format"]))) != FORMAT:
        raise _invalid(path, f"not an arp-fleet file (format {quoted(format_)})")
    _check_scalar(path, entries["version"], "i")
    version = int(archive.read(entries["version"]))
    if version not in READS:
        reads = ", ".join(map(str, READS[:-1])) + f" and {READS[-1]}"
        raise _invalid(path, f"format version {version}; this arp-fleet reads {reads}")
    names = _entry_names(version)
    if unknown := [name for name in archive.names if name not in names]:
        more = f" (and {len(unknown) - 1} more)" if len(unknown) > 1 else ""
        raise _invalid(path, f"unknown entry {quoted(unknown[0])}{more}")
    _require(path, present, names)
    entries |= {name: archive.entry(name) for name in names if name not in entries}
    _check_entries(path, archive, entries, fleet)
    return {name: archive.read(entries[name]) for name in archive.names}


def _require(path: Path, present: set[str], names: list[str]) -> None:
    for name in names:
        if name not in present:
            raise _invalid(path, f"entry '{name}' is missing")


def _entry_names(version: int) -> list[str]:
    """The entries a checkpoint of ``version`` has, in the order they are checked."""
    names = [*_SCALARS, *_PER_ROBOT, *(COUNTERS if version >= 3 else ()), "traces"]
    for kind in TABLE_SHAPES:
        parts = ("positions", "values") if kind == SPARSE and version >= 2 else ("q",)
        names += [f"{kind}_{part}" for part in ("steps", *parts)]
    return names + [f"curve_{name}" for name in CURVE_COLUMNS]


def _check_entries(
    path: Path, archive: NpzArchive, entries: dict[str, Entry], fleet: int | None
) -> None:
    """Every entry of the kind and shape the robots, episodes and tables imply, so that reading
    it allocates no more than that: the scalars first, then the robots (``methods``, bounded),
    the per-robot entries, the tables (at most one per robot) and the curve."""
    for name, kind in _SCALARS.items():
        _check_scalar(path, entries[name], kind)
    (robots,) = _check(path, entries["methods"], "U", ("n",))
    if fleet is not None and robots != fleet:  # (before any table of theirs is read)
        raise _error(path, f"trained for {robots} robots; the scenario has {fleet}")
    most = max(MAX_ROBOTS, ROBOTS.value())
    if robots > most:
        raise _invalid(path, f"entry 'methods' names {robots} robots; at most {most}")
    texts = MAX_TEXT_BYTES + robots * ROBOT_TEXT_BYTES
    limits = {"methods": MAX_NAME_BYTES, "method": MAX_NAME_BYTES} | dict.fromkeys(_JSON, texts)
    for name, most in limits.items():
        _check_size(path, entries[name], most)
    for name, kind in (_PER_ROBOT | COUNTERS).items():
        if name in entries:  # (the counters from version 3 on)
            _check(path, entries[name], kind, (robots,))
    _check(path, entries["traces"], "f", (robots, N_RULES, 2))
    for kind, shape in TABLE_SHAPES.items():
        steps, whole = entries[f"{kind}_steps"], entries.get(f"{kind}_q")
        # Counted by the whole tables (FQL's; QL's in version 1), or else by their steps.
        if whole is not None:
            tables = _check(path, whole, "f", ("m", *shape))[0]
        else:
            tables = _check(path, steps, "i", ("m",))[0]
        if tables > robots:
            counted = f"entry '{(whole or steps).name}' holds {tables} {kind.upper()} tables"
            raise _invalid(path, f"{counted} for {robots} robots")
        _check(path, steps, "i", (tables,))
        if whole is None:
            *states, actions = shape
            positions = entries[f"{kind}_positions"]
            written = _check(path, positions, "i", ("k", 1 + len(states)))[0]
            if written > tables * math.prod(states):
                why = f"{tables} table(s) of {math.prod(states)} states"
                raise _invalid(path, f"entry '{positions.name}' holds {written} states; {why}")
            _check(path, entries[f"{kind}_values"], "f", (written, actions))
    episodes = int(archive.read(entries["episodes"]))
    most = max(MAX_EPISODES, EPISODES.value())
    if not 0 <= episodes <= most:
        raise _invalid(path, f"entry 'episodes' is {episodes}; at most {most}")
    for name in CURVE_COLUMNS:
        _check(path, entries[f"curve_{name}"], "f", (episodes,))


def _check_scalar(path: Path, entry: Entry, kind: str) -> None:
    if entry.shape != () or entry.dtype.kind != kind:
        wanted = _KINDS[kind]
        raise _invalid(path, f"entry '{entry.name}' is {_describe(entry)}, not a single {wanted}")


def _check_size(path: Path, entry: Entry, most: int) -> None:
    """Text entry ``entry`` (or each of its items) no longer than ``most`` bytes."""
    if (size := entry.dtype.itemsize) > most:
        each = " a name" if entry.shape else ""
        raise _invalid(
            path, f"entry '{entry.name}' holds text of {size} bytes{each}; at most {most}"
        )


def _check(path: Path, entry: Entry, kind: str, shape: tuple[int | str, ...]) -> tuple[int, ...]:
    """``entry``'s shape, if it is of ``kind`` and ``shape`` (where a text stands for any
    length); otherwise a :class:`CheckpointError`."""
    fits = len(entry.shape) == len(shape) and all(
        isinstance(wanted, str) or found == wanted
        for found, wanted in zip(entry.shape, shape, strict=True)
    )
    if not fits or entry.dtype.kind != kind:
        shown = "(" + ", ".join(map(str, shape)) + ("," if len(shape) == 1 else "") + ")"
        wanted = f"{_PLURALS[kind]} of shape {shown}{_WHY.get(entry.name, '')}"
        raise _invalid(path, f"entry '{entry.name}' is {_describe(entry)}; expected {wanted}")
    return entry.shape


_KINDS = {"U": "text", "i": "integer", "b": "boolean"}
_PLURALS = {"U": "text", "i": "integers", "f": "floats", "b": "booleans"}

_WHY = {
    "fql_q": f" (FQL has {N_RULES} rules x 2 actions)",
    "ql_q": f" (QL has {LEVELS}^3 states x 2 actions)",
    "ql_positions": " (a table and 3 levels for each written state)",
    "ql_values": " (2 actions for each written state)",
    "traces": f" (one {N_RULES} x 2 trace per robot)",
}
"""What the expected shape of an entry means, where it is not plain."""


def _dense(path: Path, arrays: dict[str, np.ndarray]) -> np.ndarray:
    """The sparse kind's tables, whole again, from their written states."""
    names = [f"{SPARSE}_{part}" for part in ("steps", "positions", "values")]
    steps, positions, values = (arrays[name] for name in names)
    try:
        return to_dense(positions, values, len(steps), TABLE_SHAPES[SPARSE])
    except ValueError as exc:
        raise _invalid(path, f"entries '{names[1]}' and '{names[2]}' do not fit: {exc}") from None
    except MemoryError:  # (as many tables as robots, each 16 MB)
        raise _error(path, f"its {len(steps)} QL tables need more memory than there is") from None


def _check_contents(path: Path, arrays: dict[str, np.ndarray]) -> None:
    """Each robot's table index points at a table of its method, and each table is some
    robot's; the JSON entries parse, to the type they must be, and 'rngs' has one generator
    state (or none) per robot."""
    robots = list(zip(arrays["methods"].tolist(), arrays["table"].tolist(), strict=True))
    for robot, (method, index) in enumerate(robots):
        count = len(arrays[f"{method}_q"]) if method in TABLE_SHAPES else 0
        if method in TABLE_SHAPES and not 0 <= index < count:
            raise _invalid(path, f"robot {robot} ({method}) points at table {index} of {count}")
        if method not in TABLE_SHAPES and index != -1:
            why = f"has no table but points at table {index}"
            raise _invalid(path, f"robot {robot} ({method}) {why}")
    for kind in TABLE_SHAPES:
        count, used = len(arrays[f"{kind}_q"]), {i for m, i in robots if m == kind}
        if unused := sorted(set(range(count)) - used):
            raise _invalid(path, f"{kind.upper()} table {unused[0]} of {count} is no robot's")
    parsed = {name: _json(path, name, str(arrays[name]), kind) for name, kind in _JSON.items()}
    states = parsed["rngs"]
    if len(states) != len(arrays["methods"]) or any(not isinstance(s, dict | None) for s in states):
        raise _invalid(path, "entry 'rngs' does not hold one generator state per robot")


def _json(path: Path, name: str, text: str, kind: type) -> Any:
    """Entry ``name``'s JSON, bounded (:func:`~fleet.experiments.json_text.read_json`)."""
    try:
        return read_json(text, kind, MAX_JSON_DEPTH)
    except ValueError as exc:
        raise _invalid(path, f"entry '{name}' {exc}") from None


def training_from(checkpoint: Checkpoint, scenario: Scenario, *, same_scenario: bool) -> Training:
    """A :class:`Training` of ``scenario`` in the state ``checkpoint`` left it. ``same_scenario``
    (resuming): the scenario must be the one trained on, field for field; otherwise only the
    fleet must fit (as many robots, same methods)."""
    path = checkpoint.path
    if len(scenario.robots) != checkpoint.robots:
        has = f"scenario '{scenario.name}' has {len(scenario.robots)}"
        raise _error(path, f"trained for {checkpoint.robots} robots; {has}")
    as_json = json.loads(scenario.model_dump_json())
    if same_scenario and (where := first_difference(checkpoint.scenario, as_json)):
        why = f"trained on another scenario than '{scenario.name}' (they differ at {where})"
        raise _error(path, f"{why}: resume with the scenario it was trained on")
    try:
        options = {"share": checkpoint.share, "max_cycles": checkpoint.max_cycles}
        training = Training(scenario, checkpoint.method, checkpoint.seed, **options)
    except ValueError as exc:
        raise _error(path, f"cannot rebuild its policies: {exc}") from None
    if training.methods != checkpoint.methods:
        given = f"scenario '{scenario.name}' gives them {', '.join(training.methods)}"
        raise _error(path, f"its robots run {', '.join(checkpoint.methods)}; {given}")
    restore(training, checkpoint)
    return training


def restore(training: Training, checkpoint: Checkpoint) -> None:
    """Put ``checkpoint``'s state into ``training`` (built from the same scenario and seed)."""
    arrays, path = checkpoint.arrays, checkpoint.path
    if distinct_tables(training)[1] != arrays["table"].tolist():
        raise _error(path, "its robots share tables differently from this run's (--share?)")
    states = json.loads(str(arrays["rngs"]))
    restored: set[int] = set()
    for robot, agent in enumerate(training.env.possible_agents):
        policy = training.policies[agent]
        kind, table = table_of(policy)
        if kind is not None and id(table) not in restored:
            index = int(arrays["table"][robot])
            q = arrays[f"{kind}_q"][index]
            if isinstance(table, FqlTable):
                table.load(q)
            else:
                table.q[...] = q
            table.steps = int(arrays[f"{kind}_steps"][index])
            restored.add(id(table))
        if isinstance(policy, FuzzyQLearning):
            policy.traces = arrays["traces"][robot]
            policy.last_q = float(arrays["last_q"][robot])
        rng = getattr(policy, "rng", None)
        if isinstance(rng, np.random.Generator):
            if states[robot] is None:
                raise _invalid(path, f"robot {robot} has no generator state")
            _set_state(path, rng, states[robot])
        restore_counters(policy, arrays, robot)
        training.wins[agent] = int(arrays["wins"][robot])
    _set_state(path, training.env.rng, json.loads(str(arrays["env_rng"])))
    training.episodes = checkpoint.episodes


def _set_state(path: Path, rng: np.random.Generator, state: Any) -> None:
    try:
        rng.bit_generator.state = state
    except (TypeError, ValueError, KeyError, OverflowError) as exc:
        raise _invalid(path, f"a generator state does not fit: {exc}") from None


def _error(path: Path, message: str) -> CheckpointError:
    # One short line, whatever the file held: the names and keys it shows may hold line breaks.
    shown = message if len(message) <= 300 else message[:297] + "..."
    shown = "".join(c if c.isprintable() else repr(c)[1:-1] for c in shown)
    return CheckpointError([f"{path}: {shown}"])


def _invalid(path: Path, reason: str) -> CheckpointError:
    """The error of a file whose content is not a checkpoint this arp-fleet can use."""
    return _error(path, f"not a valid checkpoint: {reason}")


def _names(names: list[str]) -> str:
    shown = ", ".join(map(quoted, sorted(names)[:5])) + (", ..." if len(names) > 5 else "")
    return shown or "no entries"


def _describe(value: np.ndarray | Entry) -> str:
    return f"{value.dtype.name} of shape {value.shape}"
