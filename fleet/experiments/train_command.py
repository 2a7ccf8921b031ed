"""``fleet train``: our learners on a scenario, with a learning curve and checkpoints.

:func:`train_scenario` runs a ``Training`` episode by episode, appending a row to ``curve.csv``
after each and writing ``checkpoint.npz`` every ``checkpoint_every`` episodes and at the end;
resumed, it continues exactly as the unbroken run would have (docs/training.md).
"""

from __future__ import annotations

import csv
import io
import time
from collections.abc import Callable
from contextlib import nullcontext
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from arp_agent.records import EpisodeRecord
from fleet.experiments import checkpoint
from fleet.experiments.checkpoint import CURVE_COLUMNS
from fleet.experiments.fleet_runs import Training
from fleet.experiments.run_command import ticking
from fleet.outputs.appending import LineFile
from fleet.reports.figures import new_figure, save_figure
from fleet.scenario.model import Scenario

if TYPE_CHECKING:
    from fleet.cli.progress import Progress

LEARNERS: tuple[str, ...] = ("fql", "ql")

CURVE = "curve.csv"
CURVE_PLOT = "curve.png"
CHECKPOINT = "checkpoint.npz"


@dataclass
class TrainReport:
    """What a ``fleet train`` run did."""

    training: Training
    curve: list[dict[str, float]]
    out: Path
    resumed_from: int
    """Episodes the checkpoint it resumed from had run (0: a fresh start)."""
    wall_time: float
    """Seconds the command took: the episodes, the checkpoints and the plot."""
    episode_time: float = 0.0
    """Seconds in this run's episodes alone."""
    stopped: bool = False
    """Whether ``stop`` ended it early (its checkpoint holds every episode run)."""

    @property
    def checkpoint(self) -> Path:
        return self.out / CHECKPOINT


def curve_row(training: Training, records: dict[str, EpisodeRecord]) -> dict[str, float]:
    """The learning-curve row (``checkpoint.CURVE_COLUMNS``) of the episode just run."""
    runs = list(records.values())
    learners = [training.policies[a] for a in training.learners]
    epsilons = [p.epsilon for p in learners if hasattr(p, "epsilon")]
    return {
        "episode": float(training.episodes),
        "success_rate": sum(r.success for r in runs) / len(runs),
        "depleted": float(sum(r.outcome == "depleted" for r in runs)),
        "return_mean": sum(r.total_reward for r in runs) / len(runs),
        "steps_mean": sum(r.steps for r in runs) / len(runs),
        "epsilon": sum(epsilons) / len(epsilons) if epsilons else 0.0,
    }


def start_training(
    scenario: Scenario,
    method: str | None,
    seed: int,
    *,
    share: bool = False,
    resume: Path | None = None,
) -> tuple[Training, list[dict[str, float]]]:
    """A fresh training, or the one ``resume`` (a checkpoint) holds, and its curve so far;
    ``CheckpointError`` for a checkpoint that cannot be used, or a run with no learner in it."""
    if resume is not None:
        loaded = checkpoint.load_checkpoint(resume, robots=len(scenario.robots))
        asked = {"--method": (method, loaded.method), "--seed": (seed, loaded.seed)}
        for option, (given, saved) in asked.items():
            if given is not None and given != saved:
                message = f"{resume}: {option} {given} differs from the checkpoint's {saved}"
                raise checkpoint.CheckpointError([message])
        if share and not loaded.share:
            message = f"{resume}: --share, but the checkpoint's tables are not shared"
            raise checkpoint.CheckpointError([message])
        training = checkpoint.training_from(loaded, scenario, same_scenario=True)
        training.traces = False  # (the curve and the checkpoint need no per-step lists)
        return training, loaded.curve
    training = Training(scenario, method, seed, share=share, traces=False)
    if not set(training.methods) & set(LEARNERS):
        trains, methods = " or ".join(LEARNERS), ", ".join(sorted(set(training.methods)))
        why = f"no robot runs one (methods: {methods}); pick one with --method"
        message = f"scenario '{scenario.name}': fleet train trains {trains}, and {why}"
        raise checkpoint.CheckpointError([message])
    return training, []


def train_scenario(
    training: Training,
    curve: list[dict[str, float]],
    out: Path,
    *,
    episodes: int | None = None,
    checkpoint_every: int = 10,
    progress: Progress | None = None,
    stop: Callable[[], bool] | None = None,
    tensorboard: Path | None = None,
) -> TrainReport:
    """Train until ``episodes`` episodes in all (None: the scenario's rule), writing the curve
    and checkpoints into ``out`` (and each episode's scalars into ``tensorboard``, a folder:
    :mod:`fleet.experiments.tensorboard_log`). ``stop`` is asked after every episode: True ends
    training there, with a checkpoint of every episode run (a Ctrl-C in ``fleet train``)."""
    from fleet.experiments.tensorboard_log import EpisodeLog

    out.mkdir(parents=True, exist_ok=True)
    started, resumed_from = time.perf_counter(), training.episodes
    in_episodes, stopped = 0.0, False
    total = episodes if episodes is not None else training.budget
    log = EpisodeLog(tensorboard) if tensorboard is not None else nullcontext()
    if progress is not None:  # (after the writer's imports, which may take seconds: torch)
        progress.start(total, done=training.episodes)
        training.on_tick = ticking(training, progress)

    def more() -> bool:
        return training.episodes < total and (episodes is not None or not training.finished)

    with LineFile(out / CURVE, "w") as file, log:
        file.write(_csv_lines([list(CURVE_COLUMNS), *map(_as_text, curve)]))
        while more():
            tick = time.perf_counter()
            records = training.run_episode()
            in_episodes += time.perf_counter() - tick
            row = curve_row(training, records)
            curve.append(row)
            file.write(_csv_lines([_as_text(row)]))
            if isinstance(log, EpisodeLog):
                log.add(training, records, row)
            if training.episodes % checkpoint_every == 0:
                checkpoint.save_checkpoint(training, out / CHECKPOINT, curve)
            if progress is not None:
                progress.advance(1, _progress_note(row))
            # Asked after the last one too (a Ctrl-C's grace ends there), but done then anyway.
            if stop is not None and stop() and more():
                stopped = True
                break
    checkpoint.save_checkpoint(training, out / CHECKPOINT, curve)
    if curve:
        plot_curve(curve, out / CURVE_PLOT, title=training.scenario.name)
    wall = time.perf_counter() - started
    return TrainReport(training, curve, out, resumed_from, wall, in_episodes, stopped)


def plot_curve(curve: list[dict[str, float]], path: Path, title: str = "") -> Path:
    """Success rate, depletions, return and epsilon against episode, four panels."""
    fig = new_figure(9.0, 6.0)
    axes = fig.subplots(2, 2, sharex=True)
    episode = [row["episode"] for row in curve]
    panels = [
        ("success_rate", "robots at D (share)"),
        ("depleted", "robots depleted"),
        ("return_mean", "mean return"),
        ("epsilon", "epsilon"),
    ]
    for ax, (key, label) in zip(axes.flat, panels, strict=True):
        values = [row[key] for row in curve]
        ax.plot(episode, values, linewidth=0.8, color="tab:blue", alpha=0.5)
        window = max(1, len(values) // 20)
        if window > 1:
            starts = [max(0, i - window + 1) for i in range(len(values))]
            smooth = [sum(values[s : i + 1]) / (i + 1 - s) for i, s in enumerate(starts)]
            ax.plot(episode, smooth, linewidth=1.5, color="tab:blue", label=f"mean of {window}")
            ax.legend(loc="best", fontsize="small")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("episode")
    if title:
        fig.suptitle(title)
    return save_figure(fig, path)


def format_report(report: TrainReport) -> str:
    """A few lines on what the run did and where it wrote."""
    training = report.training
    last = report.curve[-1] if report.curve else None
    lines = [
        f"{training.scenario.name}: {training.method or 'own policies'}, seed {training.seed}, "
        f"{training.episodes} episodes"
        + (f" (resumed at {report.resumed_from})" if report.resumed_from else "")
        + f": {report.episode_time:.1f} s of episodes, {report.wall_time:.1f} s in all",
        "converged: "
        + ", ".join(f"{a} {training.wins[a]}/{training.wanted[a]}" for a in training.learners),
    ]
    if last is not None:
        lines.append(
            f"last episode: {last['success_rate']:.0%} at D, {int(last['depleted'])} depleted, "
            f"mean return {last['return_mean']:.2f}, eps {last['epsilon']:.4f}"
        )
    lines.append(f"wrote {report.out / CURVE}, {report.out / CURVE_PLOT}, {report.checkpoint}")
    return "\n".join(lines)


def _progress_note(row: dict[str, float]) -> str:
    return (
        f"{row['success_rate']:.0%} at D, {int(row['depleted'])} depleted, eps {row['epsilon']:.4f}"
    )


def _csv_lines(rows: list[list[str]]) -> str:
    """``rows`` as CSV lines (the excel dialect's, as ``curve.csv`` always had)."""
    buffer = io.StringIO(newline="")
    csv.writer(buffer).writerows(rows)
    return buffer.getvalue()


def _as_text(row: dict[str, float]) -> list[str]:
    return [repr(float(row[k])) if k != "episode" else str(int(row[k])) for k in CURVE_COLUMNS]
