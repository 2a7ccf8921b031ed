"""The fleet parts of a scenario: generated robots, per-robot agents (merged field by field onto
the scenario's, then checked whole) and policies, episodes."""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from typing import Annotated, Any, Literal, Self

from pydantic import (
    Field,
    StrictBool,
    StrictFloat,
    StrictInt,
    StrictStr,
    ValidationError,
    field_validator,
    model_validator,
)

from arp_agent.config import AgentConfig
from arp_agent.world import Cell
from fleet import limits
from fleet.scenario.base import Frozen, GridCell, Loc, MappingForm, Problem, Seed, raise_problems

PolicyName = Literal["fql", "ql", "fis", "threshold", "reserve", "oracle", "random"]
"""A decision method (``arp_agent.policies.factory.METHODS``), the paper's three first."""

StationChoice = Literal["nearest", "least_queued"]
"""How a robot deciding a2 picks its station: ``nearest`` by route from where it decides;
``least_queued`` with the fewest robots charging or waiting there, the nearest on a tie."""

EpisodeMode = Literal["episodic", "lifelong"]
"""``episodic``: each robot's episode ends at its destination (or when it runs out);
``lifelong``: a robot reaching a destination gets the next one, until the horizon."""

AgentPatch = Annotated[dict[str, Any] | None, MappingForm(AgentConfig)]
"""Part of an :class:`~arp_agent.config.AgentConfig`, merged onto the scenario's ``agent``."""


class RobotSpec(Frozen):
    """One robot's task: where it starts and where it must go; optionally its own agent."""

    start: GridCell
    """Where the robot starts every episode, with a full battery (unless ``episode.redraw``)."""
    destination: GridCell | None = None
    """D, the goal of its task: required, but in a scenario with a task stream, where robots
    wait at their starts for the tasks a dispatcher gives them."""
    tasks: tuple[GridCell, ...] = ()
    """Lifelong mode: the destinations after :attr:`destination`, in order."""
    agent: AgentPatch = None
    """Part of an agent config, merged onto the scenario's ``agent`` (``Scenario.agent_for``)."""
    policy: PolicyName | None = None
    """This robot's decision method; the scenario's ``policy`` when not given."""

    def destinations(self) -> tuple[Cell, ...]:
        """Every destination in order: :attr:`destination`, then :attr:`tasks`."""
        return self.tasks if self.destination is None else (self.destination, *self.tasks)


class RobotGenerator(Frozen):
    """``robots: {count: 20, seed: 1}``: ``2 * count`` distinct cells drawn by
    ``np.random.default_rng(seed)`` after the obstacles, from the free cells connected to the
    stations, off them: the first ``count`` the starts, the rest the destinations in order."""

    count: StrictInt = Field(ge=1)
    """At most :data:`fleet.limits.ROBOTS` (checked before any is drawn)."""
    seed: Seed
    agent: AgentPatch = None  # these two as in RobotSpec, for every robot
    policy: PolicyName | None = None

    @field_validator("count", mode="after")
    @classmethod
    def _within_limit(cls, count: int) -> int:
        limit_problem(limits.ROBOTS, count)
        return count


def limit_problem(limit: limits.Limit, value: Any, loc: Loc = ()) -> None:
    """Raise the problem (at ``loc``, below the field being validated) of a number past
    ``limit``; anything else (another type: left to the field's own check) passes."""
    number = isinstance(value, int | float) and not isinstance(value, bool)
    if number and value == value and (problem := limit.problem(value)) is not None:  # (not NaN)
        raise_problems([Problem(loc, problem)])


Percent = Annotated[StrictFloat | StrictInt, Field(gt=0, le=100, allow_inf_nan=False)]


class RedrawSpec(Frozen):
    """``episode.redraw``: what every ``reset`` draws anew from the env's generator (seeded by
    ``reset(seed)``), each draw held to the checks the file's own positions pass at load time
    (``fleet.scenario.episodes``)."""

    starts: StrictBool = False
    destinations: StrictBool = False
    tasks: StrictBool = False
    """Lifelong: each robot's task list (as long as written), ``task_seed`` and a Poisson
    stream's ``seed``."""
    obstacles: StrictBool = False
    """A ``grid.random`` grid's obstacles, as many as its ``count``."""
    battery: tuple[Percent, Percent] | None = None
    """``[low, high]``: each robot starts with a level drawn uniformly in this percentage of its
    capacity (none: full)."""
    min_distance: Annotated[StrictInt, Field(ge=1)] | None = None
    """Redrawn starts or destinations: each robot's trip from its start to its (first)
    destination at least this many moves on the true map's shortest route (none: any)."""

    @model_validator(mode="after")
    def _check(self) -> Self:
        if self.battery is not None and self.battery[0] > self.battery[1]:
            message = f"[low, high] with low <= high, got {list(self.battery)}"
            raise_problems([Problem(("battery",), message)])
        if self.min_distance is not None and not (self.starts or self.destinations):
            message = "lengthens redrawn trips: set starts or destinations too"
            raise_problems([Problem(("min_distance",), message)])
        if not (self.battery or self.redraws_world()):
            message = "redraws nothing: set starts, destinations, tasks or obstacles, or battery"
            raise_problems([Problem((), message)])
        return self

    def redraws_world(self) -> bool:
        """Whether a reset draws other positions (not only battery levels)."""
        return self.starts or self.destinations or self.tasks or self.obstacles


class EpisodeSpec(Frozen):
    """How long an episode lasts and what robots do at their destinations."""

    max_cycles: StrictInt | None = Field(None, ge=1)
    """Steps before an episodic run is truncated; ``None``: ``training.max_steps``."""
    mode: EpisodeMode = "episodic"
    horizon: StrictInt | None = Field(None, ge=1)
    """Ticks of a lifelong episode: required when :attr:`mode` is lifelong, refused otherwise.
    Both at most :data:`fleet.limits.STEPS` (a number past it is refused as such, even one
    written ``1e12``, which is not a whole number to the schema)."""
    task_seed: Seed = 0
    """Lifelong: a robot with no task list, or at its end, gets new destinations drawn from
    the task cells by a generator seeded with this (``fleet.scenario.draw.next_task``)."""
    redraw: RedrawSpec | None = None
    """What each reset draws anew (none: every episode the same world and tasks)."""

    @field_validator("max_cycles", "horizon", mode="before")
    @classmethod
    def _within_limit(cls, value: Any) -> Any:
        limit_problem(limits.STEPS, value)
        return value

    @model_validator(mode="after")
    def _check(self) -> Self:
        raise_problems(list(self._problems()))
        return self

    def _problems(self) -> Iterator[Problem]:
        if self.mode == "lifelong":
            if self.horizon is None:
                message = "required when mode is 'lifelong': the ticks of a lifelong episode"
                yield Problem(("horizon",), message)
            if self.max_cycles is not None:
                message = "a lifelong episode lasts 'horizon' ticks: give horizon, not max_cycles"
                yield Problem(("max_cycles",), message)
        elif self.horizon is not None:
            message = "only a lifelong episode has a horizon (mode is 'episodic'): use max_cycles"
            yield Problem(("horizon",), message)


class OutputsSpec(Frozen):
    """Where a run writes its results."""

    dir: StrictStr = Field("out", min_length=1)
    """Directory of the results, relative to where the command runs."""
    animate: StrictBool = False


def merge(base: Mapping[str, Any], patch: Mapping[str, Any]) -> dict[str, Any]:
    """``base`` with ``patch`` laid over it: mappings merged key by key, anything else replaced."""
    merged = dict(base)
    for key, value in patch.items():
        below = merged.get(key)
        both = isinstance(below, Mapping) and isinstance(value, Mapping)
        merged[key] = merge(below, value) if both else value
    return merged


def merged_agent(agent: AgentConfig, patch: Mapping[str, Any] | None) -> AgentConfig:
    """``agent`` with ``patch`` merged on, validated (``ValidationError``); itself if no patch."""
    if not patch:
        return agent
    return AgentConfig.model_validate(merge(agent.model_dump(), patch))


def agent_problems(agent: AgentConfig, patch: Mapping[str, Any] | None, loc: Loc) -> list[Problem]:
    """The errors of merging ``patch`` onto ``agent``, each located below ``loc``."""
    try:
        merged_agent(agent, patch)
    except ValidationError as exc:
        return [Problem((*loc, *error["loc"]), error["msg"], error) for error in exc.errors()]
    return []
