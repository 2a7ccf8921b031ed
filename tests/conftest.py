"""What the tests share: scenario makers (random but valid fleets, the paper's maps, a
one-row corridor, the schema tests' YAML), exact comparison, and fixtures.

:func:`fleet_scenario` draws a grid, obstacles, starts, destinations and stations from one
``np.random.default_rng(seed)``, keeping every drawn cell in one connected component of the
free grid, so the result always passes :meth:`fleet.scenario.Scenario.model_validate`. Its
default charge model takes several ticks, so queues form at the stations.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import networkx as nx
import numpy as np
import pytest

from fleet.scenario.loader import load_scenarios
from fleet.scenario.model import Scenario

PAPER_FILE = Path(__file__).resolve().parents[1] / "scenarios" / "paper.yaml"
"""The paper's 15 single-robot scenarios."""

CHARGE_MODELS: dict[str, dict[str, Any]] = {
    "instant": {"model": "instant"},
    "linear": {"model": "linear", "rate": 20.0},
    "cccv": {"model": "cccv", "fast_rate": 25.0, "slow_rate": 5.0, "knee": 80.0},
}
"""One spec per charge model, each (but the instant one) taking several ticks to fill up."""

DISCIPLINES = ("fifo", "lowest_battery_first", "preemptive")
"""The stations' queue disciplines."""

OBSTACLE_DENSITY = 0.15
"""Share of the cells drawn as obstacles when ``obstacles`` is not given."""


def charge_model_spec(charge_model: str | Mapping[str, Any] | None) -> dict[str, Any]:
    """A charge model spec from a name of :data:`CHARGE_MODELS`, a spec, or None (linear)."""
    if charge_model is None:
        return dict(CHARGE_MODELS["linear"])
    if isinstance(charge_model, str):
        return dict(CHARGE_MODELS[charge_model])
    return dict(charge_model)


def _free_component(size: int, obstacles: set[tuple[int, int]]) -> list[tuple[int, int]]:
    """The cells of the largest connected component of the free grid, sorted."""
    graph = nx.grid_2d_graph(size, size)
    graph.remove_nodes_from(obstacles)
    return sorted(max(nx.connected_components(graph), key=len))


def fleet_scenario(
    n_robots: int,
    chargers: int = 1,
    discipline: str = "fifo",
    charge_model: str | Mapping[str, Any] | None = None,
    size: int = 10,
    obstacles: Sequence[tuple[int, int]] | None = None,
    seed: int = 0,
    drain: float = 4.0,
    max_steps: int = 60,
    *,
    n_stations: int = 1,
    stations: Sequence[Mapping[str, Any]] | None = None,
) -> dict[str, Any]:
    """A valid scenario mapping with ``n_robots`` robots, drawn from ``seed``.

    Starts, destinations and stations are distinct cells of one connected free component (so
    each robot can reach its destination and every station). ``obstacles`` None draws
    :data:`OBSTACLE_DENSITY` of the cells; give a sequence (even empty) to fix them.
    ``n_stations`` stations are drawn, each with ``chargers``, ``discipline`` and
    ``charge_model`` (a name of :data:`CHARGE_MODELS` or a spec); or pass ``stations``, the
    station specs themselves (their positions must be free and reachable).
    """
    rng = np.random.default_rng(seed)
    if obstacles is None:
        count = int(OBSTACLE_DENSITY * size * size)
        picks = rng.choice(size * size, size=count, replace=False)
        blocked = {(int(i) % size, int(i) // size) for i in picks}
    else:
        blocked = {(int(x), int(y)) for x, y in obstacles}
    reserved = {tuple(s["position"]) for s in stations} if stations is not None else set()
    component = [c for c in _free_component(size, blocked) if c not in reserved]
    wanted = 2 * n_robots + (0 if stations is not None else n_stations)
    if wanted > len(component):
        raise ValueError(f"{wanted} cells wanted, the free component has {len(component)}.")
    cells = [component[int(i)] for i in rng.permutation(len(component))[:wanted]]
    starts, destinations = cells[:n_robots], cells[n_robots : 2 * n_robots]
    if stations is None:
        model = charge_model_spec(charge_model)
        stations = [
            {
                "position": list(cell),
                "chargers": chargers,
                "discipline": discipline,
                "charge_model": model,
            }
            for cell in cells[2 * n_robots :]
        ]
    return {
        "name": f"test-{n_robots}-robots-seed-{seed}",
        "grid": {"size": size, "obstacles": [list(c) for c in sorted(blocked)]},
        "robots": [
            {"start": list(s), "destination": list(d)}
            for s, d in zip(starts, destinations, strict=True)
        ],
        "stations": [dict(s) for s in stations],
        "agent": {"battery": {"drain_per_step": drain}},
        "training": {"max_steps": max_steps},
    }


@pytest.fixture(scope="session")
def paper() -> list[Scenario]:
    """The paper's 15 scenarios, in file order."""
    return load_scenarios(PAPER_FILE)


def paper_scenario(name: str = "paper-01") -> Scenario:
    """One of the paper's single-robot scenarios, from ``scenarios/paper.yaml``."""
    found = [s for s in load_scenarios(PAPER_FILE) if s.name == name]
    if not found:
        raise ValueError(f"{name!r} is not a scenario of {PAPER_FILE}.")
    return found[0]


# The schema tests' YAML. Line numbers matter: the tests' expected problems name them (``name``
# is line 1, the station's ``chargers`` line 10, keys added after it start at line 11).
BASE = """\
name: t
grid:
  size: 5
  obstacles: [[2, 0], [2, 1]]
robots:
  - start: [0, 0]
    destination: [4, 4]
stations:
  - position: [4, 0]
    chargers: 1
"""


def assert_same(a: Any, b: Any, where: str = "") -> None:
    """``a`` and ``b`` equal exactly, through dicts, tuples, lists, dataclasses and arrays."""
    assert type(a) is type(b), f"{where}: {type(a).__name__} != {type(b).__name__}"
    if isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and a.shape == b.shape, f"{where}: {a!r} != {b!r}"
        assert np.array_equal(a, b, equal_nan=a.dtype.kind == "f"), f"{where}: {a} != {b}"
    elif isinstance(a, dict):
        assert list(a) == list(b), f"{where}: keys {list(a)} != {list(b)}"
        for key in a:
            assert_same(a[key], b[key], f"{where}[{key!r}]")
    elif isinstance(a, tuple | list):
        assert len(a) == len(b), f"{where}: length {len(a)} != {len(b)}"
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            assert_same(x, y, f"{where}[{i}]")
    elif dataclasses.is_dataclass(a):
        assert_same(dataclasses.asdict(a), dataclasses.asdict(b), where)
    elif isinstance(a, float) and math.isnan(a):
        assert math.isnan(b), f"{where}: nan != {b!r}"
    else:
        assert a == b, f"{where}: {a!r} != {b!r}"


CORRIDOR_SIZE = 6
"""The side of :func:`corridor`'s grid."""


def corridor(
    starts: tuple[int, ...] = (0, 1, 2),
    *,
    station: int = 4,
    destination: int = 5,
    rate: float | None = 10.0,
    drain: float = 10.0,
    threshold: float = 100.0,
    max_steps: int = 100,
    chargers: int = 1,
) -> dict[str, Any]:
    """A one-row corridor scenario (every other row is obstacles), as a mapping."""
    charge = {"model": "instant"} if rate is None else {"model": "linear", "rate": rate}
    rows = ["." * CORRIDOR_SIZE] + ["#" * CORRIDOR_SIZE] * (CORRIDOR_SIZE - 1)
    return {
        "name": "corridor",
        "grid": {"size": CORRIDOR_SIZE, "ascii": "\n".join(rows)},
        "robots": [{"start": [x, 0], "destination": [destination, 0]} for x in starts],
        "stations": [{"position": [station, 0], "chargers": chargers, "charge_model": charge}],
        "agent": {
            "battery": {"drain_per_step": drain},
            "policy": {"threshold": threshold},
            "sensing": "full",
            "planner": "shortest",
        },
        "training": {"max_steps": max_steps},
    }
