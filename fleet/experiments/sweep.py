"""Running a sweep: every run of a :class:`~fleet.experiments.sweep_spec.Sweep` on an executor,
one CSV row written as each run finishes.

Results go to ``DIR/results.csv`` (:mod:`fleet.experiments.sweep_results`), a row appended and
flushed per run, beside ``DIR/manifest.json``; a resumed sweep skips the runs already in the CSV.
A lock keeps a second sweep out of the folder.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import platform
import time
import traceback
from collections.abc import Callable, Iterator
from contextlib import closing, contextmanager
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows runs without the lock
    fcntl = None  # type: ignore[assignment]

import fleet
from fleet.experiments.executors import ExecutorError, ExecutorName, run_tasks
from fleet.experiments.metrics import fleet_episode, summarise
from fleet.experiments.sweep_results import (
    RESULTS,
    cell_text,
    columns,
    csv_line,
    read_results,
    result_row,
    sort_results,
)
from fleet.experiments.sweep_spec import Run, Sweep, SweepError

MANIFEST = "manifest.json"
"""The manifest's name in a sweep's output folder: what was run, how, and how far it got."""
LOCK = ".lock"


# --- one run -----------------------------------------------------------------------------


@dataclass(frozen=True)
class Outcome:
    """What a run sends back: its metrics, or the error that stopped it."""

    run_id: str
    metrics: dict[str, float] | None
    wall_time: float
    """Seconds the run took in its worker."""
    error: str | None = None


def run_task(run: Run) -> Outcome:
    """Run one sweep run (top level, so every executor can pickle it); errors come back as
    one line, so one bad run does not stop a sweep."""
    start = time.perf_counter()
    try:
        metrics = summarise(fleet_episode(run.scenario, run.method, run.seed, share=run.share))
    except Exception as exc:  # reported, not raised: the other runs go on
        frame = traceback.extract_tb(exc.__traceback__)[-1]
        where = f"{Path(frame.filename).name}:{frame.lineno}"
        error = " ".join(f"{type(exc).__name__}: {exc} (at {where})".split())
        return Outcome(run.run_id, None, time.perf_counter() - start, error)
    return Outcome(run.run_id, metrics, time.perf_counter() - start)


# --- the sweep ---------------------------------------------------------------------------


@dataclass
class SweepReport:
    """What :func:`run_sweep` did."""

    planned: int
    skipped: int = 0
    """Runs found in the results already (``resume``)."""
    done: int = 0
    """Runs made now."""
    failed: list[tuple[Run, str]] = dataclasses.field(default_factory=list)
    """Runs that raised, with the error; not written, so a resume tries them again."""
    status: str = "running"
    """``complete``, ``incomplete`` (some failed), ``interrupted`` or ``failed``."""


def run_sweep(
    sweep: Sweep,
    out: Path,
    *,
    executor: ExecutorName = "local",
    workers: int = 1,
    address: str | None = None,
    resume: bool = False,
    progress: Callable[[str], None] | None = None,
) -> SweepReport:
    """Make every run of ``sweep`` not yet in ``out/results.csv``, appending one row each.

    When every run is in, the file is rewritten in the sweep's run order. ``progress`` gets one
    line per finished run.

    Raises:
        SweepError: the results exist and ``resume`` is off, or they are another sweep's, or
            another sweep is writing to ``out`` now.
        ExecutorError: the executor cannot start, or broke down (the rows written stand).
        KeyboardInterrupt: passed on, after the manifest says ``interrupted``.
    """
    out.mkdir(parents=True, exist_ok=True)
    with _lock(out):
        return _run_locked(sweep, out, executor, workers, address, resume, progress)


def _run_locked(
    sweep: Sweep,
    out: Path,
    executor: ExecutorName,
    workers: int,
    address: str | None,
    resume: bool,
    progress: Callable[[str], None] | None,
) -> SweepReport:
    results, header = out / RESULTS, columns(sweep)
    done, codes = _existing(sweep, out, header, resume)
    now = code_digest()
    if progress is not None and (other := [code for code in codes if code != now]):
        progress(
            f"note: runs already in {results} were made by other code ({', '.join(other)}; "
            f"now {now}): theirs and this code's may differ"
        )
    if now not in codes:
        codes.append(now)
    report = SweepReport(planned=len(sweep.runs), skipped=len(done))
    todo = [run for run in sweep.runs if run.run_id not in done]
    by_id = {run.run_id: run for run in todo}
    started = _now()
    _write_manifest(out, sweep, header, report, executor, workers, started, codes)
    try:
        outcomes = run_tasks(executor, run_task, todo, workers, address) if todo else _none()
        with results.open("a", encoding="utf-8", newline="") as file, closing(outcomes):
            if file.tell() == 0:
                file.write(csv_line(header))
            file.flush()  # before the workers start: a forked one holds a copy of the buffer
            for outcome in outcomes:
                run = by_id[outcome.run_id]
                if outcome.error is not None:
                    report.failed.append((run, outcome.error))
                else:
                    assert outcome.metrics is not None
                    row = result_row(sweep, run, outcome.metrics, outcome.wall_time)
                    file.write(csv_line(row))
                    file.flush()
                    report.done += 1
                if progress is not None:
                    progress(_progress_line(report, run, outcome))
        report.status = "incomplete" if report.failed else "complete"
    except KeyboardInterrupt:
        report.status = "interrupted"
        raise
    except ExecutorError:
        report.status = "failed"
        raise
    finally:
        _write_manifest(out, sweep, header, report, executor, workers, started, codes)
    if report.status == "complete":
        sort_results(results, header, [run.run_id for run in sweep.runs])
    return report


@contextmanager
def _lock(out: Path) -> Iterator[None]:
    """Hold ``out/.lock`` for the sweep (the system drops it when the process ends)."""
    with (out / LOCK).open("a") as file:
        if fcntl is not None:
            try:
                fcntl.flock(file, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                raise SweepError([f"{out}: another fleet sweep is writing here"]) from None
        yield


def _existing(
    sweep: Sweep, out: Path, header: list[str], resume: bool
) -> tuple[dict[str, list[str]], list[str]]:
    """The rows already in ``out`` by run id, and the digests of the code that made them (see
    :func:`code_digest`); refused if they are not this sweep's."""
    results, manifest = out / RESULTS, out / MANIFEST
    if not results.is_file() or results.stat().st_size == 0:
        return {}, []
    if not resume:
        raise SweepError(
            [f"{results}: exists: pass --resume to go on with it, or choose another --out"]
        )
    if not manifest.is_file():
        raise SweepError(
            [
                f"{results}: no {MANIFEST} beside it, so nothing says which sweep made it; "
                "choose another --out"
            ]
        )
    try:
        written = json.loads(manifest.read_text(encoding="utf-8"))
        made_with, codes = written.get("fingerprint"), written.get("code")
    except (ValueError, AttributeError):
        message = f"{manifest}: not a sweep's manifest; choose another --out"
        raise SweepError([message]) from None
    if made_with != sweep.fingerprint:
        raise SweepError(
            [
                f"{manifest}: made from another scenario, 'set' or seed than {sweep.source} "
                "(or seeded by an older fleet); choose another --out"
            ]
        )
    rows = read_results(results, header)
    planned = {run.run_id for run in sweep.runs}
    if stale := [row for rid, row in rows.items() if rid not in planned]:
        params = header[1 : header.index("run_seed")]
        first = " ".join(f"{k}={v}" for k, v in zip(params, stale[0][1:], strict=False))
        raise SweepError(
            [
                f"{results}: holds {len(stale)} runs that are not in {sweep.source} (the first: "
                f"{first}); a resumed sweep may add runs, not drop them: choose another --out, "
                "or put them back in the grid"
            ]
        )
    if not rows:
        return rows, []
    if codes is None:
        return rows, ["an older fleet"]
    return rows, [codes] if isinstance(codes, str) else list(codes)


def _write_manifest(
    out: Path,
    sweep: Sweep,
    header: list[str],
    report: SweepReport,
    executor: str,
    workers: int,
    started: str,
    codes: list[str],
) -> None:
    manifest = {
        "sweep": sweep.name,
        "file": sweep.source,
        "seed": sweep.seed,
        "fingerprint": sweep.fingerprint,
        "axes": {key: list(values) for key, values in sweep.axes.items()},
        "columns": header,
        "status": report.status,
        "runs": report.planned,
        "written": report.skipped + report.done,
        "failed": [{"run_id": run.run_id, "error": error} for run, error in report.failed],
        "executor": executor,
        "workers": workers,
        "started": started,
        "updated": _now(),
        "python": platform.python_version(),
        "code": codes,
    }
    temporary = out / f"{MANIFEST}.tmp"
    temporary.write_text(json.dumps(manifest, indent=2) + "\n", encoding="utf-8")
    os.replace(temporary, out / MANIFEST)


def code_digest() -> str:
    """16 hex digits of a hash of the simulator's source (``arp_agent``, ``stations``,
    ``fleet``)."""
    import arp_agent
    import stations

    digest = hashlib.sha256()
    for package in (arp_agent, stations, fleet):
        root = Path(package.__file__).parent
        for path in sorted(root.rglob("*.py")):
            digest.update(path.relative_to(root.parent).as_posix().encode() + b"\0")
            digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def _none() -> Iterator[Outcome]:
    yield from ()


def _progress_line(report: SweepReport, run: Run, outcome: Outcome) -> str:
    count = f"[{report.skipped + report.done + len(report.failed)}/{report.planned}]"
    cell = " ".join(f"{key}={cell_text(value)}" for key, value in run.cell.items())
    if outcome.error is not None or outcome.metrics is None:
        return f"{count} {cell}: FAILED: {outcome.error}"
    m = outcome.metrics
    return (
        f"{count} {cell}: completion {m['completion_rate']:.2f}, wait {m['wait_mean']:.1f}, "
        f"depleted {m['depleted']:g}, {outcome.wall_time:.2f} s"
    )


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")
