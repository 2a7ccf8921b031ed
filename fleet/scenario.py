"""The typed scenario schema: the one place where a scenario file becomes checked Python objects.

A scenario is a static world (a square grid and its obstacles), the robots' tasks (start and
destination), the charging stations, and the single-robot :class:`~arp_agent.config.AgentConfig`
and :class:`~arp_agent.config.TrainingConfig`, embedded unchanged. Pydantic checks each field;
the checks that span fields (on the grid, off the obstacles, reachable) are collected as
:class:`Problem` records that name the field they are about, so :mod:`fleet.loader` can point
at the YAML line of every one of them.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Annotated, Any, Literal, Self

import networkx as nx
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    StrictFloat,
    StrictInt,
    StrictStr,
    ValidatorFunctionWrapHandler,
    field_validator,
    model_validator,
)
from pydantic_core import PydanticCustomError

from arp_agent.config import AgentConfig, TrainingConfig
from arp_agent.world import Cell, World
from stations import CcCvCharge, DisciplineName, InstantCharge, LinearCharge

Loc = tuple[str | int, ...]
"""A field path as pydantic writes it: names of fields, indices of list items."""

GridCell = tuple[StrictInt, StrictInt]
"""A cell ``[x, y]`` as written in a file; strict, so ``true`` or ``"3"`` is not a coordinate."""

MAX_SIZE = 256
"""Largest grid side accepted: the reachability check builds a networkx graph of every cell,
and a typo such as ``size: 100000`` should fail at once rather than exhaust memory."""

FREE = "."
"""An ASCII-map cell a robot can enter."""
OBSTACLE = "#"
"""An ASCII-map cell no robot can enter."""

PROBLEMS_ERROR_TYPE = "scenario_problems"
"""The pydantic error type that carries a tuple of :class:`Problem` in ``ctx["problems"]``."""


@dataclass(frozen=True)
class Problem:
    """One cross-field problem, located relative to the model that found it."""

    loc: Loc
    """The field it is about, relative to the validated model (``()`` = the model itself)."""
    message: str
    """What is wrong, in one line."""


def format_loc(loc: Loc) -> str:
    """Write a field path the way a reader of the file sees it: ``scenarios[2].grid.size``."""
    parts: list[str] = []
    for step in loc:
        if isinstance(step, int):
            parts.append(f"[{step}]")
        else:
            parts.append(f".{step}" if parts else str(step))
    return "".join(parts)


def _raise_problems(problems: list[Problem]) -> None:
    """Raise all ``problems`` at once as one pydantic error that still holds each field path.

    Pydantic keeps one error per validator; packing the list into ``ctx`` lets the loader
    report every problem on its own line, while a plain ``ValidationError`` still reads well.
    """
    if not problems:
        return
    summary = "; ".join(
        f"{format_loc(p.loc)}: {p.message}" if p.loc else p.message for p in problems
    )
    raise PydanticCustomError(
        PROBLEMS_ERROR_TYPE, "{summary}", {"summary": summary, "problems": tuple(problems)}
    )


def _outside(cell: Cell, size: int) -> str | None:
    """The complaint about ``cell`` if it is off a ``size`` x ``size`` grid, else ``None``."""
    x, y = cell
    if 0 <= x < size and 0 <= y < size:
        return None
    return f"{cell} is outside the {size}x{size} grid"


class _Frozen(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")


class _Extensible(_Frozen):
    """A model that ignores keys starting with ``x-``: room for YAML anchors (``x-paper:``)."""

    @model_validator(mode="before")
    @classmethod
    def _drop_extension_keys(cls, data: Any) -> Any:
        if isinstance(data, dict):
            return {k: v for k, v in data.items() if not _is_extension(k)}
        return data


def _is_extension(key: object) -> bool:
    return isinstance(key, str) and key.startswith("x-")


class GridSpec(_Frozen):
    """A square grid and its static obstacles, given as coordinates or as an ASCII map."""

    size: StrictInt = Field(gt=0, le=MAX_SIZE)
    """Side of the square grid, in cells."""
    obstacles: tuple[GridCell, ...] | None = None
    """Obstacle cells ``[x, y]``; give this or :attr:`ascii`, not both."""
    ascii: StrictStr | None = None
    """A map of ``size`` lines of ``size`` characters, ``.`` free and ``#`` obstacle; line 1 is
    y = 0 and the column is x. Blank lines and surrounding spaces are ignored."""

    @model_validator(mode="after")
    def _check(self) -> Self:
        _raise_problems(list(self._problems()))
        return self

    def _problems(self) -> Iterator[Problem]:
        if self.obstacles is not None and self.ascii is not None:
            yield Problem(("ascii",), "give either 'obstacles' or 'ascii', not both")
        elif self.obstacles is None and self.ascii is None:
            yield Problem((), "give the obstacles, as 'obstacles: [[x, y], ...]' or as 'ascii:'")
        elif self.ascii is not None:
            yield from self._ascii_problems(self.ascii)
        else:
            yield from self._obstacle_problems(self.obstacles or ())

    def _ascii_problems(self, text: str) -> Iterator[Problem]:
        rows = _ascii_rows(text)
        if len(rows) != self.size:
            yield Problem(("ascii",), f"the map has {len(rows)} rows, expected {self.size}")
        for y, row in enumerate(rows):
            if len(row) != self.size:
                yield Problem(
                    ("ascii",), f"row {y} has {len(row)} columns, expected {self.size}"
                )
            bad = sorted({ch for ch in row if ch not in (FREE, OBSTACLE)})
            if bad:
                yield Problem(
                    ("ascii",),
                    f"row {y} has {', '.join(repr(ch) for ch in bad)}: "
                    f"use {FREE!r} for free and {OBSTACLE!r} for obstacle",
                )

    def _obstacle_problems(self, obstacles: tuple[Cell, ...]) -> Iterator[Problem]:
        first_at: dict[Cell, int] = {}
        for i, cell in enumerate(obstacles):
            outside = _outside(cell, self.size)
            if outside:
                yield Problem(("obstacles", i), outside)
            elif cell in first_at:
                yield Problem(
                    ("obstacles", i), f"{cell} is listed twice (also obstacles[{first_at[cell]}])"
                )
            else:
                first_at[cell] = i

    def cells(self) -> frozenset[Cell]:
        """The obstacle cells, from whichever form the file used."""
        if self.obstacles is not None:
            return frozenset(self.obstacles)
        rows = _ascii_rows(self.ascii or "")
        return frozenset(
            (x, y) for y, row in enumerate(rows) for x, ch in enumerate(row) if ch == OBSTACLE
        )

    def free_graph(self) -> nx.Graph:
        """The 4-connected graph of the free cells, nodes ``(x, y)``."""
        graph = nx.grid_2d_graph(self.size, self.size)
        graph.remove_nodes_from(self.cells())
        return graph


def _ascii_rows(text: str) -> list[str]:
    """The non-blank lines of an ASCII map, stripped: YAML block scalars add a final newline."""
    return [line.strip() for line in text.splitlines() if line.strip()]


class RobotSpec(_Frozen):
    """One robot's task: where it starts and where it must go."""

    start: GridCell
    """Where the robot starts every episode, with a full battery."""
    destination: GridCell
    """D, the goal of its task."""


class InstantChargeSpec(_Frozen):
    """``{model: instant}``: the paper's recharge, full the moment a robot gets a charger."""

    model: Literal["instant"] = "instant"

    def build(self) -> InstantCharge:
        """The :class:`~stations.InstantCharge` model."""
        return InstantCharge()


class LinearChargeSpec(_Frozen):
    """``{model: linear, rate: 10}``: a constant rate, in % per tick (``.inf`` is instant)."""

    model: Literal["linear"] = "linear"
    rate: StrictFloat = Field(gt=0)
    """Charge added per tick, in %."""

    def build(self) -> LinearCharge:
        """The :class:`~stations.LinearCharge` model."""
        return LinearCharge(self.rate)


class CcCvChargeSpec(_Frozen):
    """``{model: cccv, fast_rate: 10, slow_rate: 2, knee: 80}``: fast up to the knee, then slow."""

    model: Literal["cccv"] = "cccv"
    fast_rate: StrictFloat = Field(gt=0)
    """Charge per tick below the knee, in %."""
    slow_rate: StrictFloat = Field(gt=0)
    """Charge per tick from the knee to full, in %; at most :attr:`fast_rate`."""
    knee: StrictFloat = Field(80.0, gt=0, lt=100)
    """Battery level (%) where the slow phase starts."""

    @model_validator(mode="after")
    def _check(self) -> Self:
        problems = []
        if self.slow_rate > self.fast_rate:
            message = (
                f"Input should be less than or equal to fast_rate ({self.fast_rate:g}), "
                f"got {self.slow_rate:g}"
            )
            problems.append(Problem(("slow_rate",), message))
        _raise_problems(problems)
        return self

    def build(self) -> CcCvCharge:
        """The :class:`~stations.CcCvCharge` model."""
        return CcCvCharge(self.fast_rate, self.slow_rate, self.knee)


ChargeModelSpec = Annotated[
    InstantChargeSpec | LinearChargeSpec | CcCvChargeSpec, Field(discriminator="model")
]
"""A station's charge model, chosen by its ``model`` key."""

_CHARGE_SPECS: dict[str, type[InstantChargeSpec | LinearChargeSpec | CcCvChargeSpec]] = {
    "instant": InstantChargeSpec,
    "linear": LinearChargeSpec,
    "cccv": CcCvChargeSpec,
}
"""Each charge model's spec, by the name its ``model`` key gives."""


class StationSpec(_Frozen):
    """A battery charging station (BCS)."""

    position: GridCell
    """The station's cell."""
    chargers: StrictInt = Field(1, ge=1)
    """How many robots can charge there at once."""
    charge_model: ChargeModelSpec = Field(default_factory=InstantChargeSpec)
    """How fast a battery fills on a charger; the paper's instant recharge by default."""
    discipline: DisciplineName = "fifo"
    """Which waiting robot gets the next free charger (see :mod:`stations.disciplines`)."""
    critical: StrictFloat = Field(10.0, ge=0, le=100)
    """Battery level (%) under which a robot is critical: the ``preemptive`` discipline lets it
    displace a non-critical robot from a charger. The other disciplines ignore it."""

    @field_validator("charge_model", mode="wrap")
    @classmethod
    def _charge_model_by_name(cls, value: Any, handler: ValidatorFunctionWrapHandler) -> Any:
        """Validate a mapping as the spec its ``model`` names.

        Pydantic's discriminated union would put the tag in each error's path
        (``charge_model.linear.rate``), which is no path in the file; validating the chosen
        spec here keeps the paths as written (``charge_model.rate``). Anything but a mapping
        (a spec object, a number) is left to the union.
        """
        if not isinstance(value, dict):
            return handler(value)
        known = ", ".join(_CHARGE_SPECS)
        if "model" not in value:
            _raise_problems([Problem(("model",), f"required field is missing (known: {known})")])
        name = value["model"]
        if not isinstance(name, str) or name not in _CHARGE_SPECS:
            message = f"unknown charge model {name!r} (known: {known})"
            _raise_problems([Problem(("model",), message)])
        return _CHARGE_SPECS[name].model_validate(value)


class Scenario(_Extensible):
    """One scenario: a world, its robots and stations, and how the agents learn in it."""

    name: StrictStr = Field(min_length=1)
    """Identifier used in results and on the command line (``paper-01``)."""
    description: StrictStr | None = None
    """Free text for people."""
    grid: GridSpec
    """The grid and its obstacles."""
    robots: tuple[RobotSpec, ...] = Field(min_length=1)
    """The robots; the single-robot runner needs exactly one."""
    stations: tuple[StationSpec, ...] = Field(min_length=1)
    """The charging stations; the single-robot runner needs exactly one."""
    agent: AgentConfig = Field(default_factory=AgentConfig)
    """Parameters of every robot's agent (the defaults of ``DESIGN.md`` section 1)."""
    training: TrainingConfig = Field(default_factory=TrainingConfig)
    """Episode and training-run limits."""

    @model_validator(mode="after")
    def _check(self) -> Self:
        _raise_problems(list(self._problems()))
        return self

    def _problems(self) -> Iterator[Problem]:
        placed = list(self._placement_problems())
        yield from placed
        bad_locs = {p.loc for p in placed}
        yield from self._reachability_problems(bad_locs)

    def _positions(self) -> Iterator[tuple[Loc, Cell]]:
        for i, robot in enumerate(self.robots):
            yield ("robots", i, "start"), robot.start
            yield ("robots", i, "destination"), robot.destination
        for k, station in enumerate(self.stations):
            yield ("stations", k, "position"), station.position

    def _placement_problems(self) -> Iterator[Problem]:
        """Every position on the grid, off the obstacles; starts and stations distinct."""
        blocked = self.grid.cells()
        for loc, cell in self._positions():
            outside = _outside(cell, self.grid.size)
            if outside:
                yield Problem(loc, outside)
            elif cell in blocked:
                yield Problem(loc, f"{cell} is on an obstacle")
        yield from _duplicates("robots", "start", [r.start for r in self.robots])
        yield from _duplicates("stations", "position", [s.position for s in self.stations])
        for i, robot in enumerate(self.robots):
            if robot.start == robot.destination:
                loc = ("robots", i, "destination")
                yield Problem(loc, f"{robot.destination} is the start: there is nothing to do")

    def _reachability_problems(self, bad_locs: set[Loc]) -> Iterator[Problem]:
        """Each robot reaches its destination and every station on the true map.

        Positions already reported (off the grid, on an obstacle) are skipped: one problem
        per mistake.
        """
        graph = self.grid.free_graph()
        # One pass over the components, not one search per robot.
        area = {cell: k for k, part in enumerate(nx.connected_components(graph)) for cell in part}
        for i, robot in enumerate(self.robots):
            if ("robots", i, "start") in bad_locs:
                continue
            home = area[robot.start]
            whose = f"start {robot.start}" + (f" of robots[{i}]" if len(self.robots) > 1 else "")
            if ("robots", i, "destination") not in bad_locs and area.get(robot.destination) != home:
                yield Problem(
                    ("robots", i, "destination"),
                    f"destination {robot.destination} is not reachable from {whose}",
                )
            for k, station in enumerate(self.stations):
                loc = ("stations", k, "position")
                if loc not in bad_locs and area.get(station.position) != home:
                    yield Problem(loc, f"station {station.position} is not reachable from {whose}")

    def obstacle_cells(self) -> frozenset[Cell]:
        """The obstacle cells of the true map."""
        return self.grid.cells()

    def to_world(self) -> World:
        """The single-robot :class:`~arp_agent.world.World` of this scenario.

        Raises:
            ValueError: unless the scenario has exactly one robot and one station.
        """
        if len(self.robots) != 1 or len(self.stations) != 1:
            raise ValueError(
                f"scenario {self.name!r} has {len(self.robots)} robots and "
                f"{len(self.stations)} stations: the single-robot runner needs exactly one of each"
            )
        robot = self.robots[0]
        return World.build(
            size=self.grid.size,
            obstacles=self.obstacle_cells(),
            start=robot.start,
            destination=robot.destination,
            station=self.stations[0].position,
        )


def _duplicates(items: str, field: str, cells: list[Cell]) -> Iterator[Problem]:
    """A problem for every repeat of a cell in ``cells`` (``items[j].field``)."""
    first_at: dict[Cell, int] = {}
    for j, cell in enumerate(cells):
        if cell in first_at:
            yield Problem(
                (items, j, field), f"{cell} is also the {field} of {items}[{first_at[cell]}]"
            )
        else:
            first_at[cell] = j


class ScenarioSuite(_Extensible):
    """A file of several scenarios: ``scenarios: [...]``, names distinct."""

    scenarios: tuple[Scenario, ...] = Field(min_length=1)
    """The scenarios, in file order."""

    @model_validator(mode="after")
    def _check(self) -> Self:
        first_at: dict[str, int] = {}
        problems = []
        for i, scenario in enumerate(self.scenarios):
            first = first_at.setdefault(scenario.name, i)
            if first != i:
                message = f"{scenario.name!r} is also the name of scenarios[{first}]"
                problems.append(Problem(("scenarios", i, "name"), message))
        _raise_problems(problems)
        return self
