"""What one fleet episode tells about contention: completions, queue waits, charger use, pace.

:func:`fleet_episode` runs a method on a scenario and keeps the last episode as an
:class:`EpisodeResult`; :func:`episode_result` reads one from a finished env; :func:`summarise`
turns it into the flat numbers of :data:`METRICS`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from arp_agent.records import EpisodeRecord
from fleet.env import FleetEnv
from fleet.experiments.fleet_runs import train
from fleet.scenario.model import Scenario
from stations.stats import StationSummary, nearest_rank

METRICS: tuple[str, ...] = tuple(
    "robots episodes completion_rate depleted wait_mean wait_p95 wait_max queued_at_end "
    "utilisation final_bl_mean steps_per_task makespan throughput".split()
)
"""The keys of :func:`summarise`, in the order a table shows them."""


@dataclass(frozen=True)
class EpisodeResult:
    """The last episode of a method on a fleet: each robot's record and wait, each station's
    summary."""

    records: dict[str, EpisodeRecord]
    """Each robot's episode, by agent name."""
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


def episode_result(
    env: FleetEnv, records: dict[str, EpisodeRecord], episodes: int = 1
) -> EpisodeResult:
    """The :class:`EpisodeResult` of the episode ``env`` just finished, whose records are
    ``records`` (what :func:`fleet.experiments.fleet_runs.policy_episode` returned)."""
    return EpisodeResult(
        records=dict(records),
        waits={name: float(env.robots[name].wait) for name in records},
        stations=tuple(station.summary() for station in env.stations),
        chargers=tuple(station.capacity for station in env.stations),
        ticks=int(env.sim.now),
        episodes=episodes,
        tasks={name: env.robots[name].tasks_done for name in records} if env.lifelong else None,
        queued_at_end=sum(
            robot.session is not None and robot.session.state == "queued"
            for robot in (env.robots[name] for name in records)
        ),
    )


def fleet_episode(
    scenario: Scenario,
    method: str,
    seed: int,
    *,
    share: bool = False,
    max_cycles: int | None = None,
) -> EpisodeResult:
    """Run ``method`` on ``scenario`` as :func:`fleet.experiments.fleet_runs.train` does, and keep
    its last episode (a baseline's only one, or a learner's last training episode)."""
    run = train(scenario, method, seed, share=share, max_cycles=max_cycles)
    assert run.env is not None
    return episode_result(run.env, run.last, episodes=run.episodes)


def summarise(result: EpisodeResult) -> dict[str, float]:
    """The episode's numbers, keyed as :data:`METRICS`; NaN where one is undefined.

    - ``completion_rate``: robots that reached D over robots; in lifelong mode, where D is
      only the end of one task, robots that lasted to the horizon without running out (their
      tasks count in ``throughput``). ``depleted``: robots that ran out.
    - ``wait_mean``, ``wait_p95`` (nearest rank), ``wait_max``: ticks queued, over every robot
      (0 for one that never queued). ``queued_at_end``: robots still queued when the episode
      ended, whose waits stop there: with any, the three are lower bounds.
    - ``utilisation``: charger-busy time over chargers x ticks, all stations together (so each
      station weighs by its chargers).
    - ``final_bl_mean``: the battery level each robot ended with, averaged.
    - ``steps_per_task``: mean steps of the robots that reached D (NaN if none did); in
      lifelong mode, all robots' steps over all destinations reached.
    - ``makespan``: ticks until the last robot finished, or the episode's cap if one did not.
    - ``throughput``: tasks done per 100 ticks, tasks x 100 / makespan; a task is a robot at D
      (episodic) or a destination reached (lifelong).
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
        steps = sum(r.steps for r in records)
        values["steps_per_task"] = steps / tasks if tasks else math.nan
        values["throughput"] = tasks * 100 / makespan if makespan > 0 else math.nan
    return {key: float(values[key]) for key in METRICS}


def episode_metrics(env: FleetEnv, records: dict[str, EpisodeRecord]) -> dict[str, float]:
    """:func:`summarise` of the episode ``env`` just finished, with ``records`` its records."""
    return summarise(episode_result(env, records))


def _mean(values: list[float] | list[int]) -> float:
    return sum(values) / len(values) if values else math.nan
