"""``fleet train --tensorboard DIR``: each episode's scalars as TensorBoard event files, written
with tensorboardX (no torch or TensorFlow needed; the ``tensorboard`` extra), one step per
episode, numbered as ``curve.csv`` numbers them (a resumed training goes on from its episode)."""

from __future__ import annotations

import importlib.util
from pathlib import Path
from types import TracebackType
from typing import Any

from arp_agent.records import EpisodeRecord
from fleet.experiments.checkpoint import CURVE_COLUMNS
from fleet.experiments.fleet_runs import Training
from fleet.experiments.metrics import episode_result

EXTRA = "pip install 'arp-fleet[tensorboard]'"
"""How to get the writer."""

SCALARS: tuple[str, ...] = (*CURVE_COLUMNS[1:], "wait_mean", "charges_mean")
"""The scalars of every episode, each tagged ``episode/NAME``: ``curve.csv``'s columns (the share
of robots at D, the robots depleted, the mean return and steps over robots, the learners' mean
eps), the mean ticks a robot queued at a station and the mean visits that recharged it."""


def writer_problem(option: str = "--tensorboard") -> str | None:
    """The line refusing ``option`` where tensorboardX is not installed, else None."""
    if importlib.util.find_spec("tensorboardX") is None:
        return f"{option} needs tensorboardX, which is not installed: {EXTRA}"
    return None


class EpisodeLog:
    """The event files in ``folder``; a context manager that closes (and flushes) them."""

    def __init__(self, folder: Path) -> None:
        from tensorboardX import SummaryWriter

        self.writer: Any = SummaryWriter(logdir=str(folder))

    def add(
        self, training: Training, records: dict[str, EpisodeRecord], row: dict[str, float]
    ) -> None:
        """The episode just run (``records``, its ``curve.csv`` ``row``), at its number."""
        waits = episode_result(training.env, records).waits
        values = {key: row[key] for key in CURVE_COLUMNS[1:]}
        values["wait_mean"] = sum(waits.values()) / len(waits)
        values["charges_mean"] = sum(r.charges for r in records.values()) / len(records)
        for name in SCALARS:  # (the one list of tags, which the docs and tests read too)
            self.writer.add_scalar(f"episode/{name}", values[name], training.episodes)

    def __enter__(self) -> EpisodeLog:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        trace: TracebackType | None,
    ) -> None:
        self.writer.close()
