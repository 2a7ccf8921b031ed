"""Checkpoints of a training run: an ``.npz`` of plain arrays, read with ``allow_pickle=False``.

What carries between episodes of a ``Training`` (:mod:`fleet.experiments.fleet_runs`), the
curve, the scenario and a format version (docs/training.md lists them); restored into a fresh
``Training`` of the same scenario and seed, it continues exactly as the unbroken run would have.
"""

from __future__ import annotations

import json
import os
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from arp_agent.core.fuzzy import N_RULES
from arp_agent.policies.fql import FqlTable, FuzzyQLearning
from arp_agent.policies.ql import LEVELS, QTable, TabularQLearning
from fleet.experiments.fleet_runs import Training
from fleet.experiments.sparse_tables import to_dense, to_sparse
from fleet.scenario.loader import ScenarioError
from fleet.scenario.model import Scenario

FORMAT = "arp-fleet-checkpoint"
VERSION = 2
READS = (1, 2)
"""The versions this arp-fleet loads: 1 kept QL tables whole, 2 keeps their written states."""
SPARSE = "ql"
"""The kind of table kept as its written states (``ql_positions``, ``ql_values``)."""

TABLE_SHAPES: dict[str, tuple[int, ...]] = {"fql": (N_RULES, 2), "ql": (LEVELS,) * 3 + (2,)}
"""The shape of one table of each learner: 27 rules x 2 actions; 101^3 states x 2 actions."""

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
    """Write ``training`` (between episodes) and its ``curve`` to ``path``, atomically."""
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_name(path.name + ".partial")
    with partial.open("wb") as file:
        np.savez_compressed(file, **checkpoint_arrays(training, curve))
        file.flush()
        os.fsync(file.fileno())
    os.replace(partial, path)


def checkpoint_arrays(training: Training, curve: list[dict[str, float]]) -> dict[str, np.ndarray]:
    """The arrays a checkpoint of ``training`` holds; ``curve`` has one row per episode run."""
    if len(curve) != training.episodes:
        raise ValueError(f"a curve of {len(curve)} rows for {training.episodes} episodes.")
    agents = training.env.possible_agents
    policies = [training.policies[a] for a in agents]
    tables, index = _tables(training)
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
        "traces": np.stack([_traces(p) for p in policies]),
        "last_q": np.array([_last_q(p) for p in policies], dtype=float),
        "rngs": np.array(json.dumps([_rng_state(p) for p in policies])),
        "env_rng": np.array(json.dumps(training.env.rng.bit_generator.state)),
    }
    for kind, shape in TABLE_SHAPES.items():
        found = tables[kind]
        arrays[f"{kind}_steps"] = np.array([t.steps for t in found], dtype=np.int64)
        if kind == SPARSE:
            arrays[f"{kind}_positions"], arrays[f"{kind}_values"] = _sparse(found, shape)
        else:
            arrays[f"{kind}_q"] = np.array([_q_of(t) for t in found]).reshape(-1, *shape)
    for name in CURVE_COLUMNS:
        arrays[f"curve_{name}"] = np.array([row[name] for row in curve], dtype=float)
    return arrays


def _sparse(tables: list[Any], shape: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
    """The written states of ``tables``, table by table."""
    parts = [to_sparse(_q_of(t)[None]) for t in tables]
    for i, (positions, _) in enumerate(parts):
        positions[:, 0] = i
    positions = [p for p, _ in parts] or [np.zeros((0, len(shape)), dtype=np.int64)]
    values = [v for _, v in parts] or [np.zeros((0, shape[-1]))]
    return np.concatenate(positions), np.concatenate(values)


def _tables(training: Training) -> tuple[dict[str, list[Any]], list[int]]:
    """Each kind's distinct tables in robot order, and each robot's index into them (-1: none)."""
    tables: dict[str, list[Any]] = {kind: [] for kind in TABLE_SHAPES}
    index = []
    for agent in training.env.possible_agents:
        kind, table = _table_of(training.policies[agent])
        if kind is None:
            index.append(-1)
            continue
        if not any(t is table for t in tables[kind]):
            tables[kind].append(table)
        index.append(next(i for i, t in enumerate(tables[kind]) if t is table))
    return tables, index


def _table_of(policy: object) -> tuple[str | None, Any]:
    if isinstance(policy, FuzzyQLearning):
        return "fql", policy.table
    if isinstance(policy, TabularQLearning):
        return "ql", policy.table
    return None, None


def _q_of(table: FqlTable | QTable) -> np.ndarray:
    return table.as_array() if isinstance(table, FqlTable) else table.q


def _traces(policy: object) -> np.ndarray:
    return policy.traces if isinstance(policy, FuzzyQLearning) else np.zeros((N_RULES, 2))


def _last_q(policy: object) -> float:
    return policy.last_q if isinstance(policy, FuzzyQLearning) else 0.0


def _rng_state(policy: object) -> dict[str, Any] | None:
    rng = getattr(policy, "rng", None)
    return rng.bit_generator.state if isinstance(rng, np.random.Generator) else None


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


def load_checkpoint(path: Path) -> Checkpoint:
    """The checkpoint at ``path``, its structure checked; a :class:`CheckpointError` if it is
    missing, damaged, foreign, of another version or inconsistent."""
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {name: data[name] for name in data.files}
    except FileNotFoundError:
        raise _error(path, "no such file") from None
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, KeyError) as exc:
        reason = " ".join(str(exc).split()) or type(exc).__name__
        why = f"damaged or foreign: {reason}"
        raise _error(path, f"not a readable .npz checkpoint ({why})") from None
    if "format" not in arrays:
        found = _names(arrays)
        raise _error(path, f"not an arp-fleet checkpoint (no 'format' entry; it has {found})")
    if arrays["format"].dtype.kind != "U" or str(arrays["format"]) != FORMAT:
        raise _error(path, f"not an arp-fleet checkpoint (format {arrays['format']!s:.40})")
    _check_scalar(path, arrays, "version")
    version = int(arrays["version"])
    if version not in READS:
        reads = " and ".join(map(str, READS))
        raise _error(path, f"checkpoint format version {version}; this arp-fleet reads {reads}")
    for name in _SCALARS:
        _check_scalar(path, arrays, name)
    if version >= 2:
        arrays[f"{SPARSE}_q"] = _dense(path, arrays)
    _check_entries(path, arrays)
    return Checkpoint(path, arrays)


def _dense(path: Path, arrays: dict[str, np.ndarray]) -> np.ndarray:
    """The sparse kind's tables, whole again, from their written states."""
    names = [f"{SPARSE}_{part}" for part in ("steps", "positions", "values")]
    _require(path, arrays, names)
    steps, positions, values = (arrays[name] for name in names)
    if steps.ndim != 1 or steps.dtype.kind != "i":
        raise _error(path, f"entry '{names[0]}' is {_describe(steps)}; expected integers (m,)")
    methods = arrays.get("methods")
    robots = len(methods) if methods is not None and methods.ndim == 1 else 0
    if len(steps) > robots:
        raise _error(path, f"entry '{names[0]}' holds {len(steps)} QL tables for {robots} robots")
    try:
        return to_dense(positions, values, len(steps), TABLE_SHAPES[SPARSE])
    except ValueError as exc:
        raise _error(path, f"entries '{names[1]}' and '{names[2]}' do not fit: {exc}") from None


def _require(path: Path, arrays: dict[str, np.ndarray], names: list[str]) -> None:
    for name in names:
        if name not in arrays:
            raise _error(path, f"entry '{name}' is missing")


def _check_scalar(path: Path, arrays: dict[str, np.ndarray], name: str) -> None:
    _require(path, arrays, [name])
    value = arrays[name]
    if value.shape != () or value.dtype.kind != _SCALARS[name]:
        kind = _KINDS[_SCALARS[name]]
        raise _error(path, f"entry '{name}' is {_describe(value)}, not a single {kind}")


_KINDS = {"U": "text", "i": "integer", "b": "boolean"}
_PLURALS = {"U": "text", "i": "integers", "f": "floats", "b": "booleans"}


def _check_entries(path: Path, arrays: dict[str, np.ndarray]) -> None:
    """Every array entry present, of the kind and shape the fleet size and tables imply; each
    robot's table index points at a table of its method; the JSON entries parse."""
    kinds = {"methods": "U", "wins": "i", "table": "i", "traces": "f", "last_q": "f"}
    _require(path, arrays, list(kinds))
    n = len(arrays["methods"])
    expected = {name: ((n,), kind) for name, kind in kinds.items()}
    expected["traces"] = ((n, N_RULES, 2), "f")
    for kind, shape in TABLE_SHAPES.items():
        q, steps = f"{kind}_q", f"{kind}_steps"
        _require(path, arrays, [q, steps])
        m = arrays[q].shape[0] if arrays[q].ndim else -1
        expected[q] = ((m, *shape), "f")
        expected[steps] = ((m,), "i")
    episodes = int(arrays["episodes"])
    for name in CURVE_COLUMNS:
        expected[f"curve_{name}"] = ((episodes,), "f")
    for name, (shape, kind) in expected.items():
        _require(path, arrays, [name])
        value = arrays[name]
        if value.shape != shape or value.dtype.kind != kind:
            wanted = f"{_PLURALS[kind]} of shape {shape}{_WHY.get(name, '')}"
            raise _error(path, f"entry '{name}' is {_describe(value)}; expected {wanted}")
    for robot, (method, index) in enumerate(zip(arrays["methods"], arrays["table"], strict=True)):
        count = len(arrays[f"{method}_q"]) if method in TABLE_SHAPES else 0
        if method in TABLE_SHAPES and not 0 <= index < count:
            raise _error(path, f"robot {robot} ({method}) points at table {index} of {count}")
        if method not in TABLE_SHAPES and index != -1:
            raise _error(path, f"robot {robot} ({method}) has no table but points at table {index}")
    for name in ("scenario", "rngs", "env_rng"):
        try:
            json.loads(str(arrays[name]))
        except json.JSONDecodeError as exc:
            raise _error(path, f"entry '{name}' is not valid JSON ({exc})") from None
    states = json.loads(str(arrays["rngs"]))
    if not isinstance(states, list) or len(states) != len(arrays["methods"]):
        raise _error(path, "entry 'rngs' does not hold one generator state per robot")


_WHY = {
    "fql_q": f" (FQL has {N_RULES} rules x 2 actions)",
    "ql_q": f" (QL has {LEVELS}^3 states x 2 actions)",
    "traces": f" (one {N_RULES} x 2 trace per robot)",
}
"""What the expected shape of an entry means, where it is not plain."""


def training_from(checkpoint: Checkpoint, scenario: Scenario, *, same_scenario: bool) -> Training:
    """A :class:`Training` of ``scenario`` in the state ``checkpoint`` left it. ``same_scenario``
    (resuming): the scenario must be the one trained on, field for field; otherwise only the
    fleet must fit (as many robots, same methods)."""
    path = checkpoint.path
    if len(scenario.robots) != checkpoint.robots:
        has = f"scenario '{scenario.name}' has {len(scenario.robots)}"
        raise _error(path, f"trained for {checkpoint.robots} robots; {has}")
    as_json = json.loads(scenario.model_dump_json())
    if same_scenario and (where := _first_difference(checkpoint.scenario, as_json)):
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
    if _tables(training)[1] != arrays["table"].tolist():
        raise _error(path, "its robots share tables differently from this run's (--share?)")
    states = json.loads(str(arrays["rngs"]))
    restored: set[int] = set()
    for robot, agent in enumerate(training.env.possible_agents):
        policy = training.policies[agent]
        kind, table = _table_of(policy)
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
                raise _error(path, f"robot {robot} has no generator state")
            _set_state(path, rng, states[robot])
        training.wins[agent] = int(arrays["wins"][robot])
    _set_state(path, training.env.rng, json.loads(str(arrays["env_rng"])))
    training.episodes = checkpoint.episodes


def _set_state(path: Path, rng: np.random.Generator, state: Any) -> None:
    try:
        rng.bit_generator.state = state
    except (TypeError, ValueError, KeyError) as exc:
        raise _error(path, f"a generator state does not fit: {exc}") from None


def _error(path: Path, message: str) -> CheckpointError:
    return CheckpointError([f"{path}: {message}"])


def _first_difference(old: Any, new: Any, where: str = "") -> str | None:
    """The first field path where two JSON values differ, or None if they are equal."""
    if isinstance(old, dict) and isinstance(new, dict):
        for key in sorted(set(old) | set(new)):
            path = f"{where}.{key}" if where else str(key)
            if key not in old or key not in new:
                return path
            if found := _first_difference(old[key], new[key], path):
                return found
        return None
    if isinstance(old, list) and isinstance(new, list):
        if len(old) != len(new):
            return f"{where or 'the top'} (length {len(old)} vs {len(new)})"
        for i, (a, b) in enumerate(zip(old, new, strict=True)):
            if found := _first_difference(a, b, f"{where}[{i}]"):
                return found
        return None
    return None if old == new else (where or "the top")


def _names(arrays: dict[str, np.ndarray]) -> str:
    names = sorted(arrays)
    return ", ".join(names[:5]) + (", ..." if len(names) > 5 else "") if names else "no entries"


def _describe(value: np.ndarray) -> str:
    return f"{value.dtype.name} of shape {value.shape}"
