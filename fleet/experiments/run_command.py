"""``fleet run FILE``: one scenario, trained as :func:`fleet.experiments.fleet_runs.train` does.

:func:`run_scenario` keeps the last episode (the reported one) with its station statistics;
:func:`write_outputs` writes ``episodes.csv``, ``robots.csv``, ``summary.json`` and the figures of
:mod:`fleet.reports.run_figures`.
"""

from __future__ import annotations

import csv
import importlib.util
import io
import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from arp_agent.records import EpisodeRecord
from fleet.experiments.fleet_runs import Training
from fleet.experiments.metrics import EpisodeResult, episode_result, summarise
from fleet.outputs.atomic import write_text
from fleet.outputs.parquet import Kind, write_parquet
from fleet.scenario.model import Scenario
from stations.stats import Sample, SessionRecord

if TYPE_CHECKING:
    from fleet.cli.progress import Progress

EPISODE_COLUMNS: tuple[str, ...] = tuple(
    "episode robot outcome steps final_bl a1 a2 total_reward charges bumps".split()
)
"""The columns of ``episodes.csv``: one row per episode and robot. ``outcome``: ``success``
(at D), ``depleted`` or ``truncated``; in lifelong mode ``horizon`` (it lasted to the horizon)
or ``depleted``."""

ROBOT_COLUMNS: tuple[str, ...] = (
    "robot",
    "method",
    *EPISODE_COLUMNS[2:],
    "wait",
    "tasks_done",
    "converged",
)
"""The columns of ``robots.csv``: the reported episode, one row per robot; ``tasks_done``:
destinations reached (1 or 0 for an episodic robot)."""

REPORTED = "last episode"
"""What the reported episode is (no greedy evaluation exists): ``summary.json``'s ``reported``."""


@dataclass
class RunReport:
    """One scenario run: every episode's records and the reported episode's station data."""

    scenario: Scenario
    method: str | None
    """The ``--method`` given, or None: each robot's own ``policy``."""
    methods: dict[str, str]
    seed: int
    history: dict[str, list[EpisodeRecord]]
    """Each robot's episodes, in order (the last one is the reported one)."""
    result: EpisodeResult
    """The reported (last) episode, with waits and station summaries."""
    converged: dict[str, bool]
    """Whether each robot reached its wanted number of successes."""
    trained: bool = False
    """Whether some robot's method runs episodes until its successes (a learner, random); else
    "converged" means "reached D"."""
    occupancy: list[list[Sample]] = field(default_factory=list)
    """Each station's ``(t, queue_length, in_use)`` samples in the reported episode."""
    sessions: list[list[SessionRecord]] = field(default_factory=list)
    """Each station's visits in the reported episode."""
    wall_time: float = 0.0
    """Seconds the episodes took."""

    @property
    def episodes(self) -> int:
        return self.result.episodes

    @property
    def reported(self) -> dict[str, EpisodeRecord]:
        return self.result.records


def pillow_available() -> bool:
    """Whether Pillow (the GIF writer, a dependency of matplotlib) can be imported."""
    return importlib.util.find_spec("PIL") is not None


def run_scenario(
    scenario: Scenario,
    method: str | None,
    seed: int,
    *,
    share: bool = False,
    progress: Progress | None = None,
) -> RunReport:
    """Run ``method`` (None: each robot's own ``policy``) on ``scenario`` as
    :func:`fleet.experiments.fleet_runs.train` does, keeping the last episode's env data;
    ``progress`` counts the episodes (and the ticks of a long one)."""
    started = time.perf_counter()
    n = len(scenario.robots)
    training = Training(scenario, method, seed, share=share)
    if progress is not None:
        progress.start(training.budget)
        training.on_tick = ticking(training, progress)
    while not training.finished:
        records = training.run_episode()
        if progress is not None:
            done = sum(r.success for r in records.values())
            steps = max(r.steps for r in records.values())
            progress.advance(1, f"{done}/{n} robots reached D, max steps {steps}")
    run = training.result()
    env = run.env
    assert env is not None
    return RunReport(
        scenario=env.scenario,  # (the reported episode's: redrawn, its own map and robots)
        method=method,
        methods=run.methods,
        seed=seed,
        history={a: r.episodes for a, r in run.robots.items()},
        result=episode_result(env, run.last, episodes=run.episodes),
        converged={a: r.converged for a, r in run.robots.items()},
        trained=any(policy.stochastic for policy in run.policies.values()),
        occupancy=[list(s.stats.series.samples) for s in env.stations],
        sessions=[s.stats.records() for s in env.stations],
        wall_time=time.perf_counter() - started,
    )


def ticking(training: Training, progress: Progress) -> Callable[[int], None]:
    """A :attr:`~fleet.experiments.fleet_runs.Training.on_tick` that tells ``progress`` how far
    the episode under way has got (a lifelong one of millions of ticks is one episode)."""
    length = training.scenario.episode_length()

    def tick(ticks: int) -> None:
        note = f"episode {training.episodes}: tick {ticks:,} of {length:,}"
        progress.within(ticks / length, note)

    return tick


def _row(record: EpisodeRecord, lifelong: bool) -> dict[str, Any]:
    row = {key: getattr(record, key) for key in EPISODE_COLUMNS[2:]}
    if lifelong and record.success:  # (no D ends a lifelong episode: it lasted, cut off)
        row["outcome"] = "horizon"
    return row | {key: round(row[key], 6) for key in ("final_bl", "total_reward")}


def _json_number(value: float) -> float | None:
    return None if isinstance(value, float) and not math.isfinite(value) else value


def summary(report: RunReport, files: list[str] | None = None) -> dict[str, Any]:
    """What ``summary.json`` holds."""
    result = report.result
    metrics = {k: _json_number(v) for k, v in summarise(result).items()}
    found = zip(report.scenario.stations, result.chargers, result.stations, strict=True)
    stations = [
        {"position": list(spec.position), "chargers": chargers}
        | {k: _json_number(float(getattr(s, k))) for k in _STATION_FIELDS}
        for spec, chargers, s in found
    ]
    return {
        "scenario": report.scenario.name,
        "method": report.method or "mixed",
        "methods": report.methods,
        "seed": report.seed,
        "episodes": report.episodes,
        "converged": all(report.converged.values()),
        "reported": REPORTED,
        "ticks": report.result.ticks,
        "metrics": metrics,
        "stations": stations,
        "wall_time_s": round(report.wall_time, 3),
        "files": files or [],
    }


_STATION_FIELDS = ("sessions", "mean_wait", "p95_wait", "max_wait", "utilisation", "busy_time")


def write_tables(report: RunReport, out: Path) -> list[Path]:
    """``episodes.csv`` and ``robots.csv`` into ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    tasks = report.result.tasks  # (None: episodic)
    lifelong = tasks is not None
    episodes = [
        {"episode": history[index].episode, "robot": robot, **_row(history[index], lifelong)}
        for index in range(report.episodes)
        for robot, history in report.history.items()
    ]
    robots = [
        {"robot": robot, "method": report.methods[robot], **_row(record, lifelong)}
        | {"wait": report.result.waits[robot], "converged": report.converged[robot]}
        | {"tasks_done": tasks[robot] if tasks is not None else int(record.success)}
        for robot, record in report.reported.items()
    ]
    return [
        _write_csv(out / "episodes.csv", EPISODE_COLUMNS, episodes),
        _write_csv(out / "robots.csv", ROBOT_COLUMNS, robots),
    ]


def _write_csv(path: Path, columns: tuple[str, ...], rows: list[dict[str, Any]]) -> Path:
    buffer = io.StringIO(newline="")
    writer = csv.DictWriter(buffer, columns)
    writer.writeheader()
    writer.writerows(rows)
    return write_text(path, buffer.getvalue())


TABLE_KINDS: dict[str, Kind] = {"robot": "str", "method": "str", "outcome": "str"} | {
    "final_bl": "float",
    "total_reward": "float",
    "wait": "float",
}
"""The Parquet types of the columns whose values may not tell theirs (see ``write_parquet``)."""


def write_outputs(
    report: RunReport, out: Path, *, animate: bool = False, parquet: bool = False
) -> list[Path]:
    """The tables (as Parquet too if ``parquet``), the figures (with ``animate``, the GIF and
    its SVG too) and ``summary.json`` into ``out``; the files written, ``summary.json`` last."""
    from fleet.reports.animation import write_animation
    from fleet.reports.replay import write_replay
    from fleet.reports.run_figures import write_run_figures

    files = write_tables(report, out)
    if parquet:
        files += [write_parquet(path, TABLE_KINDS) for path in files]
    files += write_run_figures(report, out)
    if animate:
        files.append(write_animation(report, out / "animation.gif"))
        files.append(write_replay(report, out / "animation.svg"))
    path = out / "summary.json"
    data = summary(report, [f.name for f in [*files, path]])
    write_text(path, json.dumps(data, indent=2) + "\n")
    return [*files, path]


def format_summary(report: RunReport, out: Path, seconds: float | None = None) -> str:
    """A few lines for stdout: the run, the metrics, where the files went and the time taken
    (``seconds``: the whole command's; else the run's)."""
    m = summarise(report.result)
    if report.trained:
        state = "converged" if all(report.converged.values()) else "not converged"
    else:
        state = "all reached D" if all(report.converged.values()) else "not all reached D"
    lines = [
        f"{report.scenario.name}: {report.method or 'mixed'} seed {report.seed}, "
        f"{report.episodes} episode(s), {state}, reported: {REPORTED}",
        f"  completion {m['completion_rate']:.2f}, depleted {m['depleted']:.0f}, "
        f"wait mean {m['wait_mean']:.2f} max {m['wait_max']:.2f}"
        + (f" ({m['queued_at_end']:.0f} still queued at the end)" if m["queued_at_end"] else "")
        + f", utilisation {m['utilisation']:.2f}, makespan {m['makespan']:.0f}",
    ]
    if "tasks_completed" in m:
        lines.append(
            f"  tasks: {m['tasks_completed']:.0f} of {m['tasks_released']:.0f} done, "
            f"{m['throughput']:.2f} per 100 ticks; wait mean {m['task_wait_mean']:.1f} "
            f"p95 {m['task_wait_p95']:.0f}, completion mean {m['completion_time_mean']:.1f} "
            f"p95 {m['completion_time_p95']:.0f}, {m['deadline_misses']:.0f} deadline misses, "
            f"idle {m['idle_share']:.0%}"
        )
    for robot, record in report.reported.items():
        lines.append(
            f"  {robot} ({report.methods[robot]}): {record.outcome}, {record.steps} steps, "
            f"BL {record.final_bl:.1f}, wait {report.result.waits[robot]:.0f}"
        )
    taken = report.wall_time if seconds is None else seconds
    lines.append(f"  results in {out} ({taken:.1f} s)")
    return "\n".join(lines)
