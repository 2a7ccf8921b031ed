"""The typed scenario schema: the one place where a scenario file becomes checked Python objects.

A scenario is a grid, the robots' tasks, the stations, the agent and training configs and how a
fleet runs (README's scenario section, docs/fleet.md); random parts are drawn at validation
(and by every reset, as ``episode.redraw`` asks: :mod:`fleet.scenario.episodes`)."""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from typing import Annotated, Any, Self

import networkx as nx
from pydantic import Field, StrictStr, TypeAdapter, field_validator, model_validator
from pydantic_core.core_schema import ValidatorFunctionWrapHandler

from arp_agent.config import AgentConfig, TrainingConfig
from arp_agent.world import Cell, World
from fleet import limits
from fleet.scenario import base
from fleet.scenario.base import PROBLEMS_ERROR_TYPE, Loc, Problem, format_loc
from fleet.scenario.episodes import redraw_problems
from fleet.scenario.grid import GridSpec
from fleet.scenario.robots import (
    EpisodeSpec,
    OutputsSpec,
    PolicyName,
    RobotGenerator,
    RobotSpec,
    StationChoice,
    agent_problems,
    limit_problem,
    merged_agent,
)
from fleet.scenario.stations import CcCvChargeSpec, InstantChargeSpec, LinearChargeSpec, StationSpec
from fleet.scenario.tasks import (
    ListedTask,
    TaskArrivals,
    TaskStream,
    horizon_problems,
    placement_problems,
    reach_problems,
    stream_cells,
    stream_tasks,
)
from fleet.scenario.world import generated_world, listed_world, task_cells
from fleet.scheduling.dispatchers import OWN, dispatcher_names
from fleet.scheduling.task import Task

TASK_LIST = TypeAdapter(Annotated[tuple[ListedTask, ...], Field(min_length=1)])
"""``tasks:`` written as a list (one task at least)."""

__all__ = [
    "PROBLEMS_ERROR_TYPE",
    "CcCvChargeSpec",
    "GridSpec",
    "InstantChargeSpec",
    "LinearChargeSpec",
    "Loc",
    "PolicyName",
    "Problem",
    "RobotSpec",
    "Scenario",
    "ScenarioSuite",
    "StationSpec",
    "format_loc",
]


class Scenario(base.Extensible):
    """One scenario: a world, its robots and stations, and how the agents learn and run in it."""

    name: base.FolderName
    """Identifier used in results, output folders and on the command line (``paper-01``)."""
    description: StrictStr | None = None
    grid: GridSpec
    robots: Annotated[tuple[RobotSpec, ...], base.MappingForm(RobotGenerator)] = Field(min_length=1)
    """The robots: a list in the file, or a :class:`RobotGenerator` mapping; after validation
    always the tuple of :class:`RobotSpec` (generated ones included)."""
    stations: tuple[StationSpec, ...] = Field(min_length=1)
    """The charging stations; the single-robot runner needs exactly one."""
    agent: AgentConfig = Field(default_factory=AgentConfig)
    """Every robot's agent (readings of ``docs/design.md``); a robot's own ``agent`` is merged
    onto it (:meth:`agent_for`)."""
    training: TrainingConfig = Field(default_factory=TrainingConfig, validate_default=True)
    """When episodes and trainings end; checked against :mod:`fleet.limits` (the defaults too:
    a limit may be set below them)."""
    policy: PolicyName = "fql"
    """Every robot's decision method, unless the robot names its own (:meth:`policy_for`)."""
    station_choice: StationChoice = "nearest"
    """How a robot picks its station when it decides a2 (see :data:`StationChoice`)."""
    episode: EpisodeSpec = Field(default_factory=EpisodeSpec)
    tasks: Annotated[TaskStream | None, base.MappingForm(TaskArrivals)] = None
    """A shared stream of tasks (lifelong mode), assigned by :attr:`dispatch`: a Poisson
    stream (a mapping, :class:`~fleet.scenario.tasks.TaskArrivals`) or a list of tasks."""
    dispatch: StrictStr = OWN
    """Who gives the stream's tasks to robots (``fleet.scheduling.dispatchers``); ``own``:
    no stream, every robot keeps its own destinations."""
    seeds: tuple[base.Seed, ...] = Field((0,), min_length=1)
    """The run seeds, distinct: one run of each method per seed."""
    outputs: OutputsSpec = Field(default_factory=OutputsSpec)

    @field_validator("robots", mode="wrap")
    @classmethod
    def _list_or_generator(cls, value: Any, handler: ValidatorFunctionWrapHandler) -> Any:
        """A mapping is a :class:`RobotGenerator`, replaced by its robots in :meth:`_check`."""
        if isinstance(value, RobotGenerator):
            return value
        if isinstance(value, Mapping):
            return RobotGenerator.model_validate(value)
        if isinstance(value, list | tuple):  # (refused before its robots are checked)
            limit_problem(limits.ROBOTS, len(value))
        return handler(value)

    @field_validator("training", mode="after")
    @classmethod
    def _training_within_limits(cls, training: TrainingConfig) -> TrainingConfig:
        """``max_steps`` at most :data:`fleet.limits.STEPS`, ``max_episodes`` at most
        :data:`fleet.limits.EPISODES`."""
        problems = [
            Problem((name,), problem)
            for name, limit in (("max_steps", limits.STEPS), ("max_episodes", limits.EPISODES))
            if (problem := limit.problem(getattr(training, name))) is not None
        ]
        base.raise_problems(problems)
        return training

    @field_validator("tasks", mode="wrap")
    @classmethod
    def _stream_or_list(cls, value: Any, handler: ValidatorFunctionWrapHandler) -> Any:
        """A mapping is a Poisson stream (:class:`TaskArrivals`), else a list of tasks."""
        if isinstance(value, Mapping):
            return TaskArrivals.model_validate(value)
        if value is None:
            return None
        return TASK_LIST.validate_python(value)

    @model_validator(mode="after")
    def _check(self) -> Self:
        # The memory estimate first: a scenario past it is not drawn (30,000 robots would be).
        if (too_much := limits.scenario_memory(self)) is not None:
            base.raise_problems([Problem(*too_much)])
        problems = list(self._own_problems())
        stations = [s.position for s in self.stations]
        placed = []
        if self.tasks is not None:
            placed = list(
                placement_problems(self.tasks, self.grid.size, self.grid.fixed_cells(), stations)
            )
        keep = [cell for _, cell in stream_cells(self.tasks)] if self.tasks and not placed else []
        robots: Any = self.robots
        if isinstance(robots, RobotGenerator):
            problems += agent_problems(self.agent, robots.agent, ("robots", "agent"))
            dispatched = self.dispatch != OWN
            grid, made, world = generated_world(self.grid, robots, self.stations, keep, dispatched)
            if made is not None:
                object.__setattr__(self, "robots", made)  # frozen: set once, here
        else:
            for i, robot in enumerate(self.robots):
                problems += agent_problems(self.agent, robot.agent, ("robots", i, "agent"))
            grid, world = listed_world(self.grid, self.robots, self.stations, keep)
        object.__setattr__(self, "grid", grid)
        if self.tasks is not None and not world and not placed:
            placed = list(reach_problems(self.tasks, grid.free_graph(), stations))
        problems += placed
        dispatched = self.tasks is not None
        if (
            not world
            and not dispatched
            and self.episode.mode == "lifelong"
            and (n := len(self.task_cells())) < 2
        ):
            between = "two task cells to go between (free, reachable, no station)"
            message = f"a lifelong robot needs {between}; this map has {n}"
            problems.append(Problem(("episode", "mode"), message))
        problems += redraw_problems(self, drawable=not (problems or world))
        base.raise_problems(problems + world)
        if problem := self._charger_ends_problem():
            base.raise_problems([problem])
        return self

    def _charger_ends_problem(self) -> Problem | None:
        """``charger_ends`` set (the scenario's or a robot's own) where the fleet env would
        run the scenario: its episodes never end at a station, so it would be ignored."""
        ending = [i for i in range(len(self.robots)) if self.agent_for(i).charger_ends != "no"]
        if not ending or self.runs_as_single_robot():
            return None
        i, own = ending[0], self.robots[ending[0]].agent or {}
        mine = ("robots", i, "agent", "charger_ends")
        value = self.agent_for(i).charger_ends
        message = f"{value!r} ends episodes at the station in the single robot's run only (one "
        message += "robot, one instant station, episodic, the same agent): this scenario runs "
        message += "in the fleet env, whose episodes never end there; set it to 'no'"
        return Problem(mine if "charger_ends" in own else ("agent", "charger_ends"), message)

    def _own_problems(self) -> Iterator[Problem]:
        """Seeds distinct; a task stream with a dispatcher, in lifelong mode; task lists only
        in lifelong mode."""
        first_at: dict[int, int] = {}
        for j, seed in enumerate(self.seeds):
            if (first := first_at.setdefault(seed, j)) != j:
                yield Problem(("seeds", j), f"{seed} is listed twice (also seeds[{first}])")
        yield from self._stream_problems()
        if self.episode.mode == "lifelong" or isinstance(self.robots, RobotGenerator):
            return
        for i, robot in enumerate(self.robots):
            if robot.tasks:
                message = (
                    "a task list needs episode.mode 'lifelong': "
                    "an episodic robot stops at its destination"
                )
                yield Problem(("robots", i, "tasks"), message)

    def _stream_problems(self) -> Iterator[Problem]:
        """A known dispatcher, with a task stream in lifelong mode (and ``own`` without one);
        robots with destinations exactly when there is no stream."""
        names = dispatcher_names()
        if self.dispatch not in names:
            message = f"unknown dispatcher {self.dispatch!r}; the known ones: {', '.join(names)}"
            yield Problem(("dispatch",), message)
        elif self.tasks is None and self.dispatch != OWN:
            yield Problem(
                ("dispatch",), f"{self.dispatch!r} dispatches a task stream: give 'tasks'"
            )
        elif self.tasks is not None and self.dispatch == OWN:
            message = (
                f"a task stream needs a dispatcher to assign it: one of {', '.join(names[1:])}"
            )
            yield Problem(("dispatch",), message)
        if self.tasks is not None:
            if self.episode.mode != "lifelong":
                message = "a task stream needs episode.mode 'lifelong': robots wait for tasks"
                yield Problem(("tasks",), message)
            else:
                yield from horizon_problems(self.tasks, self.episode_length())
        if isinstance(self.robots, RobotGenerator):
            return
        for i, robot in enumerate(self.robots):
            if self.tasks is None and robot.destination is None:
                yield Problem(("robots", i, "destination"), "required field is missing")
            elif self.tasks is not None and (robot.destination is not None or robot.tasks):
                field = "destination" if robot.destination is not None else "tasks"
                message = "robots wait at their starts for the stream's tasks: remove it"
                yield Problem(("robots", i, field), message)

    def task_stream(self) -> list[Task]:
        """Every task of :attr:`tasks` over an episode, in order of release (none: no stream)."""
        return [] if self.tasks is None else stream_tasks(self.tasks, self.episode_length())

    def obstacle_cells(self) -> frozenset[Cell]:
        """The obstacle cells of the true map (random ones as drawn at validation)."""
        return self.grid.cells()

    def free_graph(self) -> nx.Graph:
        """The 4-connected graph of the free cells, nodes ``(x, y)`` (the grid's)."""
        return self.grid.free_graph()

    def agent_for(self, i: int) -> AgentConfig:
        """Robot ``i``'s agent config: its ``agent`` merged onto the scenario's current
        ``agent`` (so a ``model_copy`` with another ``agent`` passes it on to every robot)."""
        return merged_agent(self.agent, self.robots[i].agent)

    def policy_for(self, i: int) -> PolicyName:
        """Robot ``i``'s decision method: its own ``policy``, else the scenario's."""
        return self.robots[i].policy or self.policy

    def episode_length(self) -> int:
        """Steps of an episode: lifelong ``horizon``, else ``max_cycles`` or ``max_steps``."""
        if self.episode.mode == "lifelong":
            assert self.episode.horizon is not None  # checked at validation
            return self.episode.horizon
        return self.episode.max_cycles or self.training.max_steps

    def task_cells(self) -> tuple[Cell, ...]:
        """Cells a lifelong task may be drawn from (free, reachable, no station), sorted."""
        return task_cells(self.grid, self.stations)

    def runs_as_single_robot(self) -> bool:
        """Whether the fleet env runs this exactly as :func:`arp_agent.runner.run_method` on
        :meth:`to_world`: one robot with the scenario's agent, one instant-charge station,
        episodes of ``training.max_steps``, each the same world."""
        return (
            len(self.robots) == 1
            and len(self.stations) == 1
            and isinstance(self.stations[0].charge_model, InstantChargeSpec)
            and self.episode.mode != "lifelong"
            and self.episode_length() == self.training.max_steps
            and self.agent_for(0) == self.agent
            and self.episode.redraw is None
        )

    def to_world(self) -> World:
        """The single-robot ``World``; ``ValueError`` unless one robot and one station."""
        if len(self.robots) != 1 or len(self.stations) != 1:
            raise ValueError(
                f"scenario {self.name!r} has {len(self.robots)} robots and "
                f"{len(self.stations)} stations: the single-robot runner needs exactly one of each"
            )
        robot, station = self.robots[0], self.stations[0].position
        obstacles = self.obstacle_cells()
        return World.build(self.grid.size, obstacles, robot.start, robot.destination, station)


class ScenarioSuite(base.Extensible):
    """A file of several scenarios: ``scenarios: [...]``, names distinct."""

    scenarios: tuple[Scenario, ...] = Field(min_length=1)

    @model_validator(mode="after")
    def _check(self) -> Self:
        names = [repr(scenario.name) for scenario in self.scenarios]
        base.raise_problems(list(base.duplicates("scenarios", "name", names)))
        return self
