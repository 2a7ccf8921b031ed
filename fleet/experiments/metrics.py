"""What one fleet episode tells about contention: completions, queue waits, charger use, pace.

:func:`fleet_episode` keeps a method's last episode on a scenario as an :class:`EpisodeResult`;
:func:`summarise` turns one into the flat numbers of :data:`METRICS`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from arp_agent.records import EpisodeRecord
from fleet.env import FleetEnv
from fleet.experiments.fleet_runs import train
from fleet.scenario.model import Scenario
from fleet.scheduling.board import TASK_METRICS
from stations.stats import StationSummary, nearest_rank

METRICS: tuple[str, ...] = tuple(
    "robots episodes completion_rate depleted wait_mean wait_p95 wait_max queued_at_end "
    "utilisation final_bl_mean steps_per_task makespan throughput".split()
)
"""The keys of :func:`summarise`, in the order a table shows them."""


@dataclass(frozen=True)
class EpisodeResult:
    """A method's last episode on a fleet: each robot's record and wait, each station's summary."""

    records: dict[str, EpisodeRecord]
    waits: dict[str, float]
    """Ticks each robot spent in station queues this episode, over all its visits."""
    stations: tuple[StationSummary, ...]
    """Each station's summary over the episode (open sessions counted up to its end)."""
    chargers: tuple[int, ...]
    """Chargers of each station, in the order of :attr:`stations`."""
    ticks: int
    """Length of the episode in ticks: SimPy's clock when it ended."""
    episodes: int = 1
    """Episodes run to get here: the training episodes and this one (1 for the baselines)."""
    tasks: dict[str, int] | None = None
    """Destinations each robot reached (lifelong mode reaches several); None: one per success."""
    queued_at_end: int = 0
    """Robots still waiting for a charger when the episode ended (their waits count up to it)."""
    scheduling: dict[str, float] | None = None
    """The task stream's metrics (:data:`~fleet.scheduling.board.TASK_METRICS`); None: no stream."""
    horizon: int = 0
    """Ticks the episode was to last (its ``max_cycles``)."""


def episode_result(
    env: FleetEnv, records: dict[str, EpisodeRecord], episodes: int = 1
) -> EpisodeResult:
    """The :class:`EpisodeResult` of the episode ``env`` just finished, ``records`` its records."""
    robots = [env.robots[name] for name in records]
    return EpisodeResult(
        records=dict(records),
        waits={name: float(env.robots[name].wait) for name in records},
        stations=tuple(station.summary() for station in env.stations),
        chargers=tuple(station.capacity for station in env.stations),
        ticks=int(env.sim.now),
        episodes=episodes,
        tasks={name: env.robots[name].tasks_done for name in records} if env.lifelong else None,
        queued_at_end=sum(r.session is not None and r.session.state == "queued" for r in robots),
        scheduling=env.dispatching.summary(env.max_cycles) if env.dispatching else None,
        horizon=env.max_cycles,
    )


def fleet_episode(
    scenario: Scenario,
    method: str,
    seed: int,
    *,
    share: bool = False,
    max_cycles: int | None = None,
    traces: bool = True,
) -> EpisodeResult:
    """Run ``method`` on ``scenario`` as :func:`fleet.experiments.fleet_runs.train` does, and keep
    its last episode (a baseline's only one, or a learner's last training episode).
    ``traces=False``: records without their per-step lists, which :func:`summarise` does not
    read (a sweep's memory then does not grow with the episodes' steps)."""
    run = train(scenario, method, seed, share=share, max_cycles=max_cycles, traces=traces)
    assert run.env is not None
    return episode_result(run.env, run.last, episodes=run.episodes)


def summarise(result: EpisodeResult) -> dict[str, float]:
    """The episode's numbers, keyed as :data:`METRICS` (then :data:`TASK_METRICS` with a
    task stream); NaN where one is undefined.

    - ``completion_rate``: robots at D over robots; in lifelong mode, robots that lasted to the
      horizon without running out. ``depleted``: robots that ran out.
    - ``wait_mean``, ``wait_p95`` (nearest rank), ``wait_max``: ticks queued over every robot (0
      if it never queued); lower bounds if ``queued_at_end`` (robots still queued at the end) > 0.
    - ``utilisation``: charger-busy time over chargers x ticks, all stations together.
    - ``steps_per_task``: mean steps of the robots at D (NaN if none); in lifelong mode, all
      robots' steps over all destinations reached. ``makespan``: ticks until the last robot
      finished (or the cap). ``throughput``: tasks (robots at D; in lifelong mode, destinations
      reached) x 100 / makespan; with a task stream, tasks done x 100 / the horizon.
    - With a task stream, :meth:`fleet.scheduling.board.TaskBoard.summary`'s metrics.
    """
    records = list(result.records.values())
    waits = list(result.waits.values())
    done = [r for r in records if r.success]
    makespan = max((r.steps for r in records), default=0)
    busy = sum(s.busy_time for s in result.stations)
    capacity = sum(c * s.elapsed for c, s in zip(result.chargers, result.stations, strict=True))
    values: dict[str, float] = {
        "robots": len(records),
        "episodes": result.episodes,
        "completion_rate": len(done) / len(records),
        "depleted": sum(r.outcome == "depleted" for r in records),
        "wait_mean": _mean(waits),
        "wait_p95": nearest_rank(waits, 0.95),
        "wait_max": max(waits, default=math.nan),
        "queued_at_end": result.queued_at_end,
        "utilisation": busy / capacity if capacity > 0 else math.nan,
        "final_bl_mean": _mean([r.final_bl for r in records]),
        "steps_per_task": _mean([r.steps for r in done]),
        "makespan": makespan,
        "throughput": len(done) * 100 / makespan if makespan > 0 else math.nan,
    }
    if result.tasks is not None:
        tasks = sum(result.tasks.values())
        span = makespan
        if result.scheduling is not None:  # (destinations reached count pickups and charges)
            tasks, span = int(result.scheduling["tasks_completed"]), result.horizon
        steps = sum(r.steps for r in records)
        values["steps_per_task"] = steps / tasks if tasks else math.nan
        values["throughput"] = tasks * 100 / span if span > 0 else math.nan
    keys = METRICS
    if result.scheduling is not None:
        values.update(result.scheduling)
        keys += TASK_METRICS
    return {key: float(values[key]) for key in keys}


def episode_metrics(env: FleetEnv, records: dict[str, EpisodeRecord]) -> dict[str, float]:
    """:func:`summarise` of the episode ``env`` just finished, with ``records`` its records."""
    return summarise(episode_result(env, records))


def _mean(values: list[float] | list[int]) -> float:
    return sum(values) / len(values) if values else math.nan
