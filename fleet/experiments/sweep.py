"""Running a sweep: every run of a :class:`~fleet.experiments.sweep_spec.Sweep` on an executor.

A row is appended and flushed to ``DIR/results.csv`` (:mod:`fleet.experiments.sweep_results`) as
each run finishes, beside ``DIR/manifest.json``; a resumed sweep skips the runs already in the CSV.
A lock keeps a second sweep out of the folder.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import platform
import time
import traceback
from collections.abc import Iterator
from contextlib import closing, contextmanager, suppress
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING

import fleet
from fleet.experiments import sweep_results as results
from fleet.experiments.executors import ExecutorName, run_tasks
from fleet.experiments.metrics import fleet_episode, summarise
from fleet.experiments.sweep_spec import Run, Sweep, SweepError
from fleet.outputs import FolderBusy, LineFile, OutputFolder, WriteFailed, write_text
from fleet.outputs.parquet import write_parquet

if TYPE_CHECKING:
    from fleet.cli.progress import Progress

MANIFEST = "manifest.json"
"""The manifest's name in a sweep's output folder: what was run, how, and how far it got."""


@dataclass(frozen=True)
class Outcome:
    """What a run sends back: its metrics, or the error that stopped it."""

    run_id: str
    metrics: dict[str, float] | None
    wall_time: float
    """Seconds the run took in its worker."""
    error: str | None = None


def run_task(run: Run) -> Outcome:
    """One sweep run (top level: executors pickle it); an error comes back as a line, not raised."""
    start = time.perf_counter()
    try:
        episode = fleet_episode(run.scenario, run.method, run.seed, share=run.share, traces=False)
        metrics = summarise(episode)
    except Exception as exc:  # reported, not raised: the other runs go on
        frame = traceback.extract_tb(exc.__traceback__)[-1]
        where = f"{Path(frame.filename).name}:{frame.lineno}"
        error = " ".join(f"{type(exc).__name__}: {exc} (at {where})".split())
        return Outcome(run.run_id, None, time.perf_counter() - start, error)
    return Outcome(run.run_id, metrics, time.perf_counter() - start)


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
    progress: Progress | None = None,
    parquet: bool = False,
) -> SweepReport:
    """Make every run of ``sweep`` not yet in ``out/results.csv``, appending one row each, then
    (all in) rewrite it in run order, and with ``parquet`` write it as ``results.parquet`` too.
    ``progress`` counts the runs (the parent's, as each finished run's outcome reaches it) and
    gets the notes. Raises ``SweepError`` if the results exist and ``resume`` is off, or are
    another sweep's, or another sweep is writing to ``out``; ``ExecutorError`` if the executor
    cannot start or broke down (the rows written stand); a ``KeyboardInterrupt`` is passed on
    after the manifest says so."""
    folder = OutputFolder(out, "fleet sweep", f"fleet sweep {sweep.source} --out {out} --resume")
    with _locked(folder):
        csv_path, header = out / results.RESULTS, results.columns(sweep)
        done, codes = _existing(sweep, out, header, resume)
        now = code_digest()
        if progress is not None and (other := [code for code in codes if code != now]):
            made = f"were made by other code ({', '.join(other)}; now {now})"
            note = f"note: runs already in {csv_path} {made}: theirs and this code's may differ"
            progress.say(note, always=True)
        if now not in codes:
            codes.append(now)
        report = SweepReport(planned=len(sweep.runs), skipped=len(done))
        todo = [run for run in sweep.runs if run.run_id not in done]
        by_id = {run.run_id: run for run in todo}
        workers = max(1, min(workers, len(todo)))  # (no idle worker is started)
        how = {"executor": executor, "workers": workers, "started": _now()}
        _write_manifest(out, sweep, header, report, how, codes)
        if progress is not None:
            progress.start(report.planned, done=report.skipped)
        try:
            outcomes = run_tasks(executor, run_task, todo, workers, address) if todo else _none()
            with LineFile(csv_path) as file, closing(outcomes):
                if file.size() == 0:
                    file.write(results.csv_line(header))
                for outcome in outcomes:
                    run = by_id[outcome.run_id]
                    if outcome.error is not None:
                        report.failed.append((run, outcome.error))
                    else:
                        assert outcome.metrics is not None
                        row = results.result_row(header, run, outcome.metrics, outcome.wall_time)
                        file.write(results.csv_line(row))
                        report.done += 1
                    if progress is not None:
                        progress.advance(1, f"{len(report.failed)} failed" if report.failed else "")
            report.status = "incomplete" if report.failed else "complete"
        except BaseException as exc:
            report.status = "interrupted" if isinstance(exc, KeyboardInterrupt) else "failed"
            with suppress(WriteFailed):  # (a full disk: the error that stopped it is said)
                _write_manifest(out, sweep, header, report, how, codes)
            raise
        _write_manifest(out, sweep, header, report, how, codes)
        if report.failed:
            folder.stopped(f"{len(report.failed)} of its runs failed")
        if report.status == "complete":
            results.sort_results(csv_path, header, [run.run_id for run in sweep.runs])
            if parquet:
                floats = [*results.metric_columns(sweep), "wall_time"]  # (a hex id: text)
                write_parquet(csv_path, {"run_id": "str"} | dict.fromkeys(floats, "float"))
        return report


@contextmanager
def _locked(folder: OutputFolder) -> Iterator[None]:
    """``folder`` open for the sweep (a second command into it is refused meanwhile; a stop
    marks it incomplete), a busy folder as a :class:`SweepError`."""
    try:
        with folder.open():
            yield
    except FolderBusy as busy:
        raise SweepError(busy.problems) from None


def not_resumed(out: Path, resume: bool) -> str | None:
    """Why a sweep into ``out`` cannot start: results there already, and no ``resume``."""
    csv_path = out / results.RESULTS
    if resume or not csv_path.is_file() or csv_path.stat().st_size == 0:
        return None
    return f"{csv_path}: exists: pass --resume to go on with it, or choose another --out"


def _existing(
    sweep: Sweep, out: Path, header: list[str], resume: bool
) -> tuple[dict[str, list[str]], list[str]]:
    """Rows already in ``out`` by run id, and their code's digests; refused if another sweep's."""
    csv_path, manifest = out / results.RESULTS, out / MANIFEST
    if not csv_path.is_file() or csv_path.stat().st_size == 0:
        return {}, []
    if message := not_resumed(out, resume):
        raise SweepError([message])
    if not manifest.is_file():
        why = f"{csv_path}: no {MANIFEST} beside it, so nothing says which sweep made it"
        raise SweepError([f"{why}; choose another --out"])
    try:
        written = json.loads(manifest.read_text(encoding="utf-8"))
        made_with, codes = written.get("fingerprint"), written.get("code")
    except (ValueError, AttributeError):
        raise SweepError([f"{manifest}: not a sweep's manifest; choose another --out"]) from None
    if made_with != sweep.fingerprint:
        why = f"made from another scenario, 'set' or seed than {sweep.source}"
        raise SweepError([f"{manifest}: {why} (or seeded by an older fleet); choose another --out"])
    rows = results.read_results(csv_path, header)
    planned = {run.run_id for run in sweep.runs}
    if stale := [row for rid, row in rows.items() if rid not in planned]:
        params = header[1 : header.index("run_seed")]
        first = " ".join(f"{k}={v}" for k, v in zip(params, stale[0][1:], strict=False))
        why = f"holds {len(stale)} runs that are not in {sweep.source} (the first: {first})"
        how = "choose another --out, or put them back in the grid"
        raise SweepError([f"{csv_path}: {why}; a resumed sweep may add runs, not drop them: {how}"])
    if not rows:
        return rows, []
    if codes is None:
        return rows, ["an older fleet"]
    return rows, [codes] if isinstance(codes, str) else list(codes)


def _write_manifest(
    out: Path, sweep: Sweep, header: list[str], report: SweepReport, how: dict, codes: list[str]
) -> None:
    """``how``: the executor, the workers and when the sweep started."""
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
        **how,
        "updated": _now(),
        "python": platform.python_version(),
        "code": codes,
    }
    write_text(out / MANIFEST, json.dumps(manifest, indent=2) + "\n")


def code_digest() -> str:
    """16 hex digits of a hash of the simulator's source: ``arp_agent``, ``stations``, ``fleet``."""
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


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")
