"""Bounds on what input may ask of this machine: every count and length a scenario file, a
``--set`` or a command's option gives, and the memory a scenario's runs would take.

Each limit has a default sized to a machine with a few GiB of memory, and an environment
variable that raises it (read whenever a check runs, never frozen at import). Past a limit,
the input is refused with one line that names the limit and the variable:
``training.max_steps: 1000000000000 steps is past the limit of 10,000,000 (ARP_FLEET_MAX_STEPS
raises it)``. The scenario schema checks the counts, the lengths and :func:`scenario_memory`
at validation (``fleet validate`` refuses them too); :func:`run_problems`,
:func:`train_problems` and :func:`eval_problems` add what a command holds besides.

The memory estimate (:class:`Demand`, :func:`memory_terms`) counts, from measurements of
``fleet run``, ``fleet train`` and ``fleet eval`` (peak RSS, docs in the module's constants):
a robot's known-obstacle row (a byte a cell) and its records, a learner's table, the grid's
arrays and route cache, each training episode's records and learning-curve row, a task
stream's tasks; for ``fleet run`` also the reported episode's trajectories, its stations'
records of every visit and its figures, which grow with the episode. It leaves out the program
itself (about 200 MB: Python, numpy, the compiled core).
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

KB = 1024
MB = 1024 * 1024


class LimitError(ValueError):
    """A limit whose environment variable does not hold a whole number: its one line."""


@dataclass(frozen=True)
class Limit:
    """A bound on one kind of quantity: ``default`` unless :attr:`env` gives another."""

    env: str
    """The environment variable that raises (or lowers) it."""
    default: int
    unit: str
    """What it counts, as a message says it: ``steps``, ``robots``, ``MB``."""

    def value(self) -> int:
        """The limit now: :attr:`env` if set (a whole number, 1 or more), else the default;
        :class:`LimitError` (one line) for a value that is not one."""
        text = os.environ.get(self.env)
        if text is None or not text.strip():
            return self.default
        try:
            value = int(text)  # (whitespace and 10_000_000 are fine)
        except ValueError:
            value = 0
        if value < 1:
            raise LimitError(
                f"{self.env}={text.strip()!r} is not a whole number of {self.unit} of 1 or "
                f"more: set it like {self.env}={self.default} (the default), or unset it"
            )
        return value

    def problem(self, value: float) -> str | None:
        """The one line refusing ``value`` past the limit (that of a malformed :attr:`env`
        too); None within it."""
        try:
            limit = self.value()
        except LimitError as exc:
            return str(exc)
        if value <= limit:
            return None
        return f"{_count(value)} {self.unit} is past the limit of {limit:,} ({self.env} raises it)"


ROBOTS = Limit("ARP_FLEET_MAX_ROBOTS", 10_000, "robots")
"""Robots in a scenario, listed or generated (``robots.count``)."""
STEPS = Limit("ARP_FLEET_MAX_STEPS", 10_000_000, "steps")
"""Steps of an episode: ``training.max_steps``, ``episode.max_cycles``, ``episode.horizon``.
Training, evaluation and sweeps hold no per-step lists or visit records they do not write out, so
their memory grows with steps only by :data:`STEP_BYTES`; ``fleet run``'s figures do grow
(:data:`FIGURE_STEP_BYTES`), and :func:`run_problems` bounds them by memory."""
EPISODES = Limit("ARP_FLEET_MAX_EPISODES", 1_000_000, "episodes")
"""Episodes of a run: ``training.max_episodes``, ``fleet train --episodes``, ``fleet eval
--episodes``."""
RUNS = Limit("ARP_FLEET_MAX_RUNS", 1_000_000, "runs")
"""Runs of one command: ``fleet reproduce``'s scenarios x methods x ``--seeds`` (a sweep's
grid has its own bound, ``fleet.experiments.sweep_spec.MAX_RUNS``, of the same size)."""
WORKERS = Limit("ARP_FLEET_MAX_WORKERS", 256, "workers")
"""Local worker processes of ``fleet sweep`` and ``fleet reproduce --workers`` (each is a
process of the program's ~200 MB; more than the runs are never started)."""
MEMORY_MB = Limit("ARP_FLEET_MAX_MEMORY_MB", 2048, "MB")
"""The estimate of :func:`memory_terms`, in MiB (beyond the program's own ~200 MB)."""

LIMITS: tuple[Limit, ...] = (ROBOTS, STEPS, EPISODES, RUNS, WORKERS, MEMORY_MB)

# --- what things cost, measured (peak RSS, 64-bit Linux, numpy 2, Python 3.11) ------------

CELL_BYTES = 1536
"""A grid cell: the world's cell records and distance table, the route cache (16 slots a
cell, at most 2**18) and its ring, the validation's graph (measured: 1.4 KB a cell on a 64x64
grid, 0.9 KB on 256x256, where the cache has 4 slots a cell)."""
STATION_CELL_BYTES = 8
"""A station's route length to every cell."""
FIELD_CELL_BYTES = 8
"""A distance field a task stream's dispatcher keeps, a float a cell, per cell measured from
(at most :data:`FIELDS_KEPT`)."""
FIELDS_KEPT = 1024
"""``fleet.scheduling.routes.FIELDS_KEPT``: distance fields kept at once."""
ROBOT_BYTES = 8 * KB
"""A robot's records, view, policy object and step dicts, besides its known-obstacle row of a
byte a cell (measured: 6 KB + a byte a cell)."""
DRAWING_ROBOT_BYTES = 12 * KB
"""More for a robot whose policy draws (fql, ql, random): its block of uniforms and its
learner (measured: 11 KB)."""
QL_TABLE_BYTES = 101**3 * 2 * 8
"""A QL table, 101^3 states x 2 actions of float64: 16.5 MB, all of it resident once learning
writes into it (transparent huge pages; measured 14-16.5 MB a robot). Robots that share one
(``--share``) count it once."""
STEP_BYTES = 8
"""A robot-step's share of what an episode keeps besides its visits' records (measured: 3 bytes)."""
VISIT_BYTES = 768
"""A visit to a station whose records are kept (``fleet run``'s figures and station summary
read them): its frozen record, its log entries and occupancy samples, to the end of the episode
(measured: 650 bytes, tracemalloc over 5,000 visits to a linear charger). Training, evaluation
and sweeps keep none: a visit over is tallied, and costs nothing more. :func:`visit_rate` says
how many a robot-step makes, for robots that charge when they need to; a learner that shuttles
in and out of a station every other step makes 0.5, which the estimate does not assume."""
EPISODE_BYTES = 512
"""A training episode's learning-curve row (kept for the checkpoint and its plot)."""
ROBOT_EPISODE_BYTES = 512
"""A robot's record of a training episode (kept for the run's tables; measured 450 bytes)."""
TASK_BYTES = 1 * KB
"""A task of a stream: the task, its board entry and times (measured: 0.4 KB)."""
STOCHASTIC = frozenset({"fql", "ql", "random"})
"""The policies that run episodes until their successes (and draw)."""

TRACE_STEP_BYTES = 80
"""A robot-step of an episode's trajectory, battery and action lists (measured: 30-70 bytes),
which a run keeps for the episodes it reports and no others (three at most a robot: the one
running, the newest and the last success; ``arp_agent.records.ReportedLists``)."""
FIGURE_STEP_BYTES = 1536
"""A robot-step of ``fleet run``'s figures, drawn from the reported episode: its route
(markers), its battery line, its station samples (measured: 2.8 KB with 2 robots over 200,000
steps, 0.45 KB with 64 robots over 5,000)."""
FIGURE_ROBOT_BYTES = 170 * KB
"""A robot's row of ``fleet run``'s charging Gantt chart: 0.5 inch at 110 dpi across 770
pixels of RGBA (a 5,000-robot chart is 275,000 pixels high)."""
TABLE_ROBOT_EPISODE_BYTES = 768
"""A robot-episode's row of ``episodes.csv``, built whole before it is written."""
FRAME_BYTES = (480 + 200) * 480
"""A frame of ``fleet run --animate``'s GIF (``fleet.reports.animation.FRAME_PIXELS``: a grid
of about 480 pixels a side and a 200-pixel panel, a byte a pixel), one a step, all kept until
the GIF is written."""


def _count(value: float) -> str:
    """A number as the input gave it: ``1000000000000`` (an int, or a float such as ``1e12``
    that is one), else ``1.5e+20``."""
    if isinstance(value, int):
        return str(value)
    return str(int(value)) if value.is_integer() and abs(value) < 1e18 else f"{value:g}"


# --- the estimate ------------------------------------------------------------------------------

Loc = tuple[str | int, ...]


@dataclass(frozen=True)
class Demand:
    """A scenario in the terms the memory estimate counts."""

    size: int
    """The grid's side."""
    policies: tuple[str, ...]
    """Each robot's policy (its method)."""
    stations: int
    steps: int
    """An episode's length (``Scenario.episode_length``)."""
    episodes: int
    """Episodes a run takes at most: ``training.max_episodes`` if a robot trains, else 1."""
    tasks: int = 0
    """Tasks a stream releases in an episode (about ``rate x horizon``); 0: no stream."""
    task_cells: int = 0
    """Distinct cells a stream's tasks name (its dispatcher keeps a field from each)."""
    share: bool = False
    """Whether the learners of one method share one table."""
    visits: float = 0.0
    """Station visits a robot-step makes, about: :func:`visit_rate` of its battery."""
    locs: dict[str, Loc] = field(default_factory=dict, compare=False)
    """Where each term is written (``robots``, ``grid``, ``steps``, ``episodes``, ``tasks``)."""

    @property
    def robots(self) -> int:
        return len(self.policies)

    @property
    def cells(self) -> int:
        return self.size * self.size

    @property
    def robot_steps(self) -> int:
        return self.robots * self.steps


@dataclass(frozen=True)
class Term:
    """One part of an estimate: what it is for, where the scenario sets it, its bytes."""

    name: str
    loc: Loc
    bytes: float
    what: str


def memory_terms(
    demand: Demand, *, traces: bool = False, figures: bool = False, animate: bool = False
) -> list[Term]:
    """The estimate of ``demand``'s memory, term by term: what every command holds (training
    or evaluating); with ``traces``, the per-step lists of the episodes a run reports and its
    stations' records of every visit; with
    ``figures`` (``fleet run``), its figures too, and its GIF with ``animate``."""
    d, locs = demand, demand.locs
    ql = sum(p == "ql" for p in d.policies)
    tables = min(ql, 1) if d.share else ql
    drawing = sum(p in STOCHASTIC for p in d.policies)
    fields = min(FIELDS_KEPT, d.cells, d.task_cells + d.stations) if d.tasks else 0
    robots = d.robots * (ROBOT_BYTES + d.cells) + drawing * DRAWING_ROBOT_BYTES
    robots += tables * QL_TABLE_BYTES
    steps = d.robot_steps * STEP_BYTES
    episodes = d.episodes * (EPISODE_BYTES + d.robots * ROBOT_EPISODE_BYTES)
    if traces or figures:  # (the lists of the episodes reported, the visits' records)
        steps += d.robot_steps * (3 * TRACE_STEP_BYTES + d.visits * VISIT_BYTES)
    if figures:
        steps += d.robot_steps * FIGURE_STEP_BYTES
        robots += d.robots * FIGURE_ROBOT_BYTES
        episodes += d.episodes * d.robots * TABLE_ROBOT_EPISODE_BYTES
    if animate:
        steps += (d.steps + 1) * FRAME_BYTES
    grid = d.cells * (CELL_BYTES + d.stations * STATION_CELL_BYTES + fields * FIELD_CELL_BYTES)
    per_robot = (robots / d.robots if d.robots else 0) / KB
    terms = [
        Term(
            "robots",
            locs.get("robots", ("robots",)),
            robots,
            f"{d.robots} robots at {per_robot:,.0f} KB each on {d.size}x{d.size} cells",
        ),
        Term("grid", locs.get("grid", ("grid", "size")), grid, f"the {d.size}x{d.size} grid"),
        Term(
            "steps",
            locs.get("steps", ("training", "max_steps")),
            steps,
            f"{d.steps} steps x {d.robots} robots",
        ),
        Term(
            "episodes",
            locs.get("episodes", ("training", "max_episodes")),
            episodes,
            f"{d.episodes} episodes x {d.robots} robots",
        ),
        Term("tasks", locs.get("tasks", ("tasks",)), d.tasks * TASK_BYTES, f"{d.tasks} tasks"),
    ]
    return [term for term in terms if term.bytes > 0]


def memory_problem(terms: Sequence[Term], what: str = "the scenario") -> tuple[Loc, str] | None:
    """``(field path, line)`` refusing an estimate past :data:`MEMORY_MB` (or for a malformed
    ``ARP_FLEET_MAX_MEMORY_MB``), at the field of its largest term; None within it."""
    biggest = max(terms, key=lambda t: t.bytes, default=None)
    loc: Loc = biggest.loc if biggest is not None else ()
    try:
        limit = MEMORY_MB.value()
    except LimitError as exc:
        return (), str(exc)
    total = sum(t.bytes for t in terms) / MB
    if total <= limit:
        return None
    parts = ", ".join(
        f"{t.what}: {t.bytes / MB:,.0f} MB"
        for t in sorted(terms, key=lambda t: -t.bytes)[:3]
        if t.bytes >= MB / 2
    )
    message = (
        f"{what} needs about {total:,.0f} MB{f' ({parts})' if parts else ''}, past the limit "
        f"of {limit:,} MB ({MEMORY_MB.env} raises it)"
    )
    return loc, message


def demand(scenario: Any, *, method: str | None = None, share: bool = False) -> Demand:
    """The :class:`Demand` of a scenario (a ``fleet.scenario.model.Scenario``, its robots
    listed or still a generator), every robot on ``method`` if given."""
    robots = scenario.robots
    count = None if isinstance(robots, tuple | list) else int(robots.count)  # (a generator)
    if method is not None:
        policies: tuple[str, ...] = (method,) * (count if count is not None else len(robots))
    elif count is not None:
        policies = (robots.policy or scenario.policy,) * count
    else:
        policies = tuple(robot.policy or scenario.policy for robot in robots)
    episode, training = scenario.episode, scenario.training
    if episode.mode == "lifelong":
        steps, steps_at = episode.horizon or 0, ("episode", "horizon")
    elif episode.max_cycles is not None:
        steps, steps_at = episode.max_cycles, ("episode", "max_cycles")
    else:
        steps, steps_at = training.max_steps, ("training", "max_steps")
    trains = any(p in STOCHASTIC for p in policies)
    tasks, cells, tasks_at = _stream(scenario.tasks, steps)
    battery = scenario.agent.battery
    patches = [robots.agent] if count is not None else [robot.agent for robot in robots]
    drains = {
        visit_rate(
            _number(b, "drain_per_step", battery.drain_per_step),
            _number(b, "capacity", battery.capacity),
        )
        for patch in patches
        if isinstance(patch, dict) and isinstance(b := patch.get("battery"), dict)
    }
    return Demand(
        size=scenario.grid.size,
        policies=policies,
        stations=len(scenario.stations),
        steps=steps,
        episodes=training.max_episodes if trains else 1,
        tasks=tasks,
        task_cells=cells,
        share=share,
        visits=max({visit_rate(battery.drain_per_step, battery.capacity), *drains}),
        locs={
            "robots": ("robots", "count") if count is not None else ("robots",),
            "grid": ("grid", "size"),
            "steps": steps_at,
            "episodes": ("training", "max_episodes"),
            "tasks": tasks_at,
        },
    )


def visit_rate(drain: float, capacity: float) -> float:
    """Station visits a robot-step makes, about: four a battery's worth of moves (a robot
    charges before it is empty, and may top up), at most one every other step."""
    return min(0.5, 4 * drain / capacity) if capacity > 0 else 0.5


def _number(patch: dict, key: str, default: float) -> float:
    """``patch[key]`` if it is a number (the schema checks it later), else ``default``."""
    value = patch.get(key, default)
    ok = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
    return float(value) if ok and value > 0 else default


def _stream(tasks: Any, horizon: int) -> tuple[int, int, Loc]:
    """A task stream's tasks in an episode (about), its distinct cells, and where it is set."""
    if tasks is None:
        return 0, 0, ("tasks",)
    if hasattr(tasks, "rate"):
        cells = {*tasks.destinations, *tasks.pickups, *tasks.dropoffs}
        return int(min(tasks.rate * horizon, 1e15)) + 1, len(cells), ("tasks", "rate")
    named = {cell for task in tasks for cell in task.legs()}
    return len(tasks), len(named), ("tasks",)


def scenario_memory(scenario: Any) -> tuple[Loc, str] | None:
    """The schema's check: ``(field path, line)`` if what every run of ``scenario`` holds (its
    robots' own policies) is past :data:`MEMORY_MB`, else None."""
    return memory_problem(memory_terms(demand(scenario)))


# --- what the commands check besides the schema -------------------------------------------------


def option_problem(value: int, limit: Limit, option: str) -> str | None:
    """The one line refusing a command option's ``value`` past ``limit``: ``--episodes:
    1000000000000 episodes is past the limit of 1,000,000 (ARP_FLEET_MAX_EPISODES raises
    it)``; None within it."""
    problem = limit.problem(value)
    return f"{option}: {problem}" if problem is not None else None


def run_problems(
    scenario: Any,
    *,
    method: str | None = None,
    animate: bool = False,
    where: str = "fleet run",
) -> list[str]:
    """What ``fleet run`` refuses besides the schema: the memory of the scenario's runs with
    every robot on ``method`` (None: its own), with the reported episode's lists and figures
    (and the GIF frames if ``animate``). One line, ``<where>: <field>: ...``, or none."""
    terms = memory_terms(demand(scenario, method=method), figures=True, animate=animate)
    return _lines(where, memory_problem(terms, "a fleet run with its figures"))


def train_problems(
    scenario: Any,
    *,
    method: str | None = None,
    share: bool = False,
    episodes: int | None = None,
    where: str = "fleet train",
) -> list[str]:
    """What ``fleet train`` refuses besides the schema: ``--episodes`` past
    :data:`EPISODES`, and the memory of training ``episodes`` episodes (None: the scenario's
    ``training.max_episodes``) with ``method`` and ``share``. Lines ``<where>: ...``."""
    if episodes is not None and (problem := option_problem(episodes, EPISODES, "--episodes")):
        return [f"{where}: {problem}"]
    found = demand(scenario, method=method, share=share)
    if episodes is not None:
        locs = {**found.locs, "episodes": ("--episodes",)}
        found = dataclasses.replace(found, episodes=episodes, locs=locs)
    return _lines(where, memory_problem(memory_terms(found), "this training"))


def eval_problems(scenario: Any, episodes: int, *, where: str = "fleet eval") -> list[str]:
    """What ``fleet eval`` refuses besides the schema: ``--episodes`` past :data:`EPISODES`
    (an evaluation's memory does not grow with its episodes). Lines ``<where>: ...``."""
    problem = option_problem(episodes, EPISODES, "--episodes")
    return [f"{where}: {problem}"] if problem is not None else []


def _lines(where: str, problem: tuple[Loc, str] | None) -> list[str]:
    if problem is None:
        return []
    loc, message = problem
    path = ".".join(str(step) for step in loc)
    return [f"{where}: {path}: {message}" if path else f"{where}: {message}"]


RUN_BYTES = 2 * KB
"""A finished run of ``fleet reproduce`` besides its two records and their lists (which
:meth:`arp_agent.records.RunResult.reported_only` keeps of it): the result, its row and its
key, held until the results are written. Measured by the peak RSS of ``fleet reproduce
scenarios/paper.yaml --no-figures`` (``/usr/bin/time -v``): 211 MB with 1 seed, 228 MB with 40,
254 MB with 100: 4.1 KB a run in all, with the records and lists of episodes of about 30
steps (the estimate counts the lists at ``training.max_steps``)."""


def reproduce_problems(
    scenarios: Sequence[Any], methods: Sequence[str], seeds: int, *, where: str = "fleet reproduce"
) -> list[str]:
    """What ``fleet reproduce`` refuses: its runs (scenarios x methods x ``--seeds``) past
    :data:`RUNS`, or what it holds past :data:`MEMORY_MB`: every finished run's result (its
    reported and newest episodes, lists and all, and :data:`RUN_BYTES`) until the results are
    written, and the run under way with all its records. Lines ``<where>: ...``."""
    runs = len(scenarios) * len(methods) * seeds
    if (problem := RUNS.problem(runs)) is not None:
        made = f"{len(scenarios)} scenarios x {len(methods)} methods x {seeds} seeds"
        return [f"{where}: --seeds: {made}: {problem}"]
    held, running = 0.0, 0.0
    for scenario in scenarios:
        for method in methods:
            d = demand(scenario, method=method)
            lists = d.robot_steps * TRACE_STEP_BYTES  # (at most: an episode of max_steps)
            held += seeds * (RUN_BYTES + 2 * (d.robots * ROBOT_EPISODE_BYTES + lists))
            running = max(running, d.episodes * d.robots * ROBOT_EPISODE_BYTES + 3 * lists)
    term = Term("runs", ("--seeds",), held + running, f"{runs} runs")
    return _lines(where, memory_problem([term], "this reproduction"))


def env_problems(names: Iterable[Limit] = LIMITS) -> list[str]:
    """One line for each limit whose environment variable is malformed."""
    found = []
    for limit in names:
        try:
            limit.value()
        except LimitError as exc:
            found.append(str(exc))
    return found
