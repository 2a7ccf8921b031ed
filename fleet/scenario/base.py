"""The pieces every part of the scenario schema shares: field paths, problems (raised together,
:func:`raise_problems`, each pointed at its YAML line by the loader), frozen models."""

from __future__ import annotations

from collections.abc import Collection, Hashable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field, StrictInt, StrictStr
from pydantic.functional_validators import AfterValidator, model_validator
from pydantic_core import ErrorDetails, PydanticCustomError

from arp_agent.world import Cell

Loc = tuple[str | int, ...]
"""A field path as pydantic writes it: names of fields, indices of list items."""

GridCell = tuple[StrictInt, StrictInt]
"""A cell ``[x, y]`` as written in a file; strict, so ``true`` or ``"3"`` is not a coordinate."""

Seed = Annotated[StrictInt, Field(ge=0)]
"""A seed of ``np.random.default_rng``, which takes no negative number."""


def _folder_name(name: str) -> str:
    if "/" in name or "\\" in name or "\0" in name or name in (".", ".."):
        raise ValueError("names a folder: no '/', '\\' or NUL, and not '.' or '..'")
    return name


FolderName = Annotated[StrictStr, Field(min_length=1), AfterValidator(_folder_name)]
"""A name that output folders are named after (``out/train/NAME``): one folder, not a path."""

PROBLEMS_ERROR_TYPE = "scenario_problems"
"""The pydantic error type that carries a tuple of :class:`Problem` in ``ctx["problems"]``."""


@dataclass(frozen=True)
class Problem:
    """One cross-field problem, located relative to the model that found it."""

    loc: Loc
    """The field it is about, relative to the validated model (``()`` = the model itself)."""
    message: str
    error: ErrorDetails | None = field(default=None, compare=False)
    """The pydantic error this problem relays (from a merged per-robot agent), if any."""


@dataclass(frozen=True)
class MappingForm:
    """Field metadata: the field may be written as a mapping that :attr:`model` validates
    (the loader names that model's keys when a key is unknown)."""

    model: type[BaseModel]


def format_loc(loc: Loc) -> str:
    """Write a field path the way a reader of the file sees it: ``scenarios[2].grid.size``."""
    parts: list[str] = []
    for step in loc:
        if isinstance(step, int):
            parts.append(f"[{step}]")
        else:
            parts.append(f".{step}" if parts else str(step))
    return "".join(parts)


def raise_problems(problems: list[Problem]) -> None:
    """Raise all ``problems`` (if any) as one pydantic error that keeps each field path."""
    if not problems:
        return
    summary = "; ".join(
        f"{format_loc(p.loc)}: {p.message}" if p.loc else p.message for p in problems
    )
    raise PydanticCustomError(
        PROBLEMS_ERROR_TYPE, "{summary}", {"summary": summary, "problems": tuple(problems)}
    )


def outside(cell: Cell, size: int) -> str | None:
    """The complaint about ``cell`` if it is off a ``size`` x ``size`` grid, else ``None``."""
    x, y = cell
    if 0 <= x < size and 0 <= y < size:
        return None
    return f"{cell} is outside the {size}x{size} grid"


def position_problem(cell: Cell, size: int, blocked: Collection[Cell]) -> str | None:
    """The complaint about a position: off the grid or on a written obstacle; else ``None``."""
    if off := outside(cell, size):
        return off
    return f"{cell} is on an obstacle" if cell in blocked else None


def duplicates(items: str, field_name: str, values: Sequence[Hashable]) -> Iterator[Problem]:
    """A problem for every repeat of a value in ``values`` (``items[j].field_name``)."""
    first_at: dict[Hashable, int] = {}
    for j, value in enumerate(values):
        if value in first_at:
            message = f"{value} is also the {field_name} of {items}[{first_at[value]}]"
            yield Problem((items, j, field_name), message)
        else:
            first_at[value] = j


class Frozen(BaseModel):
    """A model that cannot change after validation and refuses unknown keys."""

    model_config = ConfigDict(frozen=True, extra="forbid")


class Extensible(Frozen):
    """A model that ignores keys starting with ``x-``: room for YAML anchors (``x-paper:``)."""

    @model_validator(mode="before")
    @classmethod
    def _drop_extension_keys(cls, data: Any) -> Any:
        if isinstance(data, dict):
            return {
                k: v for k, v in data.items() if not (isinstance(k, str) and k.startswith("x-"))
            }
        return data
