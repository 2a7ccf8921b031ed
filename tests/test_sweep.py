"""Sweeps: the grid's product, seeds from the values, rows that no executor or stop can
change, duplicate or lose (beyond the runs in flight), and one-line problems for bad files."""

from __future__ import annotations

import contextlib
import csv
import http.server
import io
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import yaml
from conftest import corridor

from fleet.cli.commands import main
from fleet.cli.progress import Progress
from fleet.experiments import sweep as sweep_module
from fleet.experiments.executors import PARENT_CHECK_SECONDS, ExecutorError, run_local
from fleet.experiments.sweep import MANIFEST, code_digest, run_sweep
from fleet.experiments.sweep_keys import assign, canonical_key
from fleet.experiments.sweep_results import RESULTS, columns
from fleet.experiments.sweep_spec import Sweep, SweepError, load_sweep, run_seed
from fleet.reports.sweep_plots import plot_contention
from fleet.scenario.loader import ScenarioError

REPO = Path(__file__).resolve().parents[1]
SMOKE = REPO / "scenarios" / "sweeps" / "smoke.yaml"


def write_sweep(folder: Path, grid: dict[str, Any], **top: Any) -> Path:
    """A sweep file over the corridor of :mod:`conftest` (runs of a few milliseconds)."""
    spec = {"scenario": corridor(), "grid": grid, **top}
    path = folder / "sweep.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False), encoding="utf-8")
    return path


GRID = {
    "robots.count": [1, 2, 3],
    "stations[0].chargers": [1, 2],
    "policy": ["threshold", "fis"],
    "seed": [0, 1],
}


def rows(results: Path) -> list[dict[str, str]]:
    """The CSV's rows without the wall time, the one column allowed to differ."""
    with results.open(encoding="utf-8", newline="") as file:
        return [{k: v for k, v in row.items() if k != "wall_time"} for row in csv.DictReader(file)]


def run_ids(results: Path) -> list[str]:
    return [row["run_id"] for row in rows(results)]


# --- the grid and the seeds ----------------------------------------------------------------


def test_product_columns_and_scenarios(tmp_path: Path) -> None:
    sweep = load_sweep(write_sweep(tmp_path, GRID))
    assert len(sweep.runs) == 3 * 2 * 2 * 2
    assert columns(sweep)[:6] == [
        "run_id",
        "robots.count",
        "stations[0].chargers",
        "policy",
        "seed",
        "run_seed",
    ]
    assert columns(sweep)[-1] == "wall_time"
    first, last = sweep.runs[0], sweep.runs[-1]
    assert first.cell == dict(zip(GRID, [1, 1, "threshold", 0], strict=True))
    assert len(first.scenario.robots) == 1 and first.scenario.stations[0].chargers == 1
    assert len(last.scenario.robots) == 3 and last.scenario.stations[0].chargers == 2
    assert len({run.run_id for run in sweep.runs}) == len(sweep.runs)
    # Paired: the two policies of a cell share its seed; every other cell has its own.
    assert len({run.seed for run in sweep.runs}) == len(sweep.runs) // 2


def test_policies_of_a_cell_are_paired_and_replicates_differ(tmp_path: Path) -> None:
    sweep = load_sweep(write_sweep(tmp_path, {**GRID, "share": [False, True]}))
    seeds: dict[str, set[int]] = {}
    for run in sweep.runs:
        environment = {k: v for k, v in run.cell.items() if k not in ("policy", "share")}
        seeds.setdefault(str(sorted(environment.items())), set()).add(run.seed)
    assert len(seeds) == 3 * 2 * 2  # sizes x chargers x replicates
    assert all(len(found) == 1 for found in seeds.values())  # 2 policies x 2 shares: one seed
    assert len(set().union(*seeds.values())) == len(seeds)  # each replicate and size its own
    cell = {"robots.count": 2, "stations[0].chargers": 1, "seed": 0}
    fis = run_seed(0, {**cell, "policy": "fis"})
    assert fis == run_seed(0, {**cell, "policy": "fql", "share": True})
    assert fis != run_seed(0, {**cell, "policy": "fis", "seed": 1})
    assert fis != run_seed(0, {**cell, "policy": "fis", "robots.count": 3})


def test_seed_comes_from_the_values_not_the_order(tmp_path: Path) -> None:
    forward = load_sweep(write_sweep(tmp_path, GRID))
    backward = {key: list(reversed(values)) for key, values in reversed(GRID.items())}
    (tmp_path / "b").mkdir()
    reordered = load_sweep(write_sweep(tmp_path / "b", backward))
    seeds = {run.run_id: run.seed for run in forward.runs}
    assert {run.run_id: run.seed for run in reordered.runs} == seeds
    assert [run.run_id for run in reordered.runs] != list(seeds)  # another order indeed
    # A value added to an axis leaves the other runs' seeds alone.
    (tmp_path / "c").mkdir()
    wider = load_sweep(write_sweep(tmp_path / "c", {**GRID, "seed": [0, 1, 2]}))
    assert seeds.items() <= {run.run_id: run.seed for run in wider.runs}.items()


def test_sweep_seed_changes_every_run_seed() -> None:
    cell = {"policy": "fis", "seed": 0}
    assert run_seed(0, cell) != run_seed(1, cell)
    assert run_seed(0, cell) == run_seed(0, dict(reversed(cell.items())))
    assert 0 <= run_seed(0, cell) < 2**63


def test_key_spellings() -> None:
    assert canonical_key("stations.0.chargers") == "stations[0].chargers"
    assert canonical_key("stations[0].chargers") == "stations[0].chargers"
    assert canonical_key("stations[*].charge_model.rate") == "stations[*].charge_model.rate"
    assert canonical_key("agent.apf.rho0") == "agent.apf.rho0"
    for bad in ("", "a..b", "stations[x]", "a.", "[0]b"):
        assert canonical_key(bad) is None, bad


def test_assign_walks_lists() -> None:
    data: dict[str, Any] = {"robots": [{"start": 1}, {"start": 2}, {"start": 3}], "stations": [{}]}
    assert assign(data, ("robots", "count"), 2) is None
    assert data["robots"] == [{"start": 1}, {"start": 2}]
    assert assign(data, ("robots", "*", "destination"), [5, 0]) is None
    assert [r["destination"] for r in data["robots"]] == [[5, 0], [5, 0]]
    assert assign(data, ("agent", "apf", "rho0"), 1.5) is None  # missing mappings are made
    assert data["agent"] == {"apf": {"rho0": 1.5}}
    assert "has 1 items, no [3]" in str(assign(data, ("stations", 3, "chargers"), 2))
    assert "1 to 2" in str(assign(data, ("robots", "count"), 5))
    assert "is a list" in str(assign(data, ("robots", "start"), 5))


# --- executors and workers -----------------------------------------------------------------


def test_rows_are_the_same_for_one_and_two_workers(tmp_path: Path) -> None:
    sweep = load_sweep(write_sweep(tmp_path, GRID))
    run_sweep(sweep, tmp_path / "one", workers=1)
    run_sweep(sweep, tmp_path / "two", workers=2)
    one, two = rows(tmp_path / "one" / RESULTS), rows(tmp_path / "two" / RESULTS)
    assert one == two
    assert [row["run_id"] for row in one] == [run.run_id for run in sweep.runs]  # run order


def test_ray_gives_the_same_rows(tmp_path: Path) -> None:
    pytest.importorskip("ray", reason="Ray is not installed (the [ray] extra)")
    sweep = load_sweep(write_sweep(tmp_path, {"robots.count": [1, 3], "policy": ["fis"]}))
    run_sweep(sweep, tmp_path / "local", workers=1)
    run_sweep(sweep, tmp_path / "ray", executor="ray", workers=2)
    assert rows(tmp_path / "ray" / RESULTS) == rows(tmp_path / "local" / RESULTS)


def test_local_executor_reports_a_dead_worker() -> None:
    with pytest.raises(ExecutorError, match="worker process died"):
        list(run_local(os._exit, [1, 1, 1], workers=2))


# --- stops and resumes ---------------------------------------------------------------------


@pytest.mark.parametrize("workers", [1, 2])
def test_interrupted_sweep_resumes_with_every_run_once(tmp_path: Path, workers: int) -> None:
    sweep = load_sweep(write_sweep(tmp_path, GRID))
    out = tmp_path / "out"

    class CtrlCAfterFive(Progress):
        def advance(self, units: int = 1, note: str = "") -> None:
            super().advance(units, note)
            if self.done == 5:
                raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sweep(sweep, out, workers=workers, progress=CtrlCAfterFive("s", "run", quiet=True))
    assert len(run_ids(out / RESULTS)) == 5
    assert '"status": "interrupted"' in (out / MANIFEST).read_text()
    report = run_sweep(sweep, out, workers=2, resume=True)
    assert (report.skipped, report.done) == (5, len(sweep.runs) - 5)
    assert run_ids(out / RESULTS) == [run.run_id for run in sweep.runs]


@contextlib.contextmanager
def _sweep_writing_rows(tmp_path: Path) -> Iterator[tuple[Path, Path, subprocess.Popen]]:
    """A sweep of 600 runs on 2 workers, in a session of its own, once it has written 20 rows:
    (its file, its folder, its process). Whatever is left of it is killed on the way out."""
    path = write_sweep(tmp_path, {"policy": ["threshold"], "seed": list(range(600))})
    out = tmp_path / "out"
    command = [sys.executable, "-m", "fleet", "sweep", str(path), "--out", str(out)]
    process = subprocess.Popen(
        [*command, "--workers", "2", "--no-figures"],
        cwd=REPO,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and process.poll() is None:
            if (out / RESULTS).is_file() and (out / RESULTS).read_bytes().count(b"\n") > 20:
                break
            time.sleep(0.01)
        assert process.poll() is None, "the sweep ended before it could be killed"
        yield path, out, process
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(process.pid, signal.SIGKILL)
        process.wait()


def test_killed_sweep_resumes_with_every_run_once(tmp_path: Path) -> None:
    """The whole process group killed (parent and workers) while rows are being written."""
    with _sweep_writing_rows(tmp_path) as (path, out, process):
        os.killpg(process.pid, signal.SIGKILL)
    written = run_ids(out / RESULTS)
    assert 20 <= len(written) < 600 and len(set(written)) == len(written)
    sweep = load_sweep(path)
    report = run_sweep(sweep, out, workers=1, resume=True)
    assert report.skipped == len(written)
    assert run_ids(out / RESULTS) == [run.run_id for run in sweep.runs]


def _alive_in_group(group: int) -> bool:
    """Whether a process of ``group`` is running (a zombie has ended: it waits to be reaped)."""
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue  # ended while we looked
        if int(fields[2]) == group and fields[0] != "Z":
            return True
    return False


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc")
def test_workers_end_when_their_parent_is_killed_alone(tmp_path: Path) -> None:
    """SIGKILL to the parent only: its workers end too, and the folder can be resumed."""
    with _sweep_writing_rows(tmp_path) as (path, out, process):
        os.kill(process.pid, signal.SIGKILL)
        process.wait()
        deadline = time.monotonic() + 10 * PARENT_CHECK_SECONDS + 5
        while _alive_in_group(process.pid):
            assert time.monotonic() < deadline, "the workers outlived their parent"
            time.sleep(0.05)
    sweep = load_sweep(path)
    report = run_sweep(sweep, out, workers=1, resume=True)  # the lock went with them
    assert run_ids(out / RESULTS) == [run.run_id for run in sweep.runs]
    assert report.skipped >= 20  # the rows seen before the kill (it may come right after)


def test_torn_last_line_is_dropped_on_resume(tmp_path: Path) -> None:
    sweep = load_sweep(write_sweep(tmp_path, GRID))
    out = tmp_path / "out"
    run_sweep(sweep, out, workers=1)
    complete = rows(out / RESULTS)
    lines = (out / RESULTS).read_text().splitlines(keepends=True)
    torn = lines[-3][: len(lines[-3]) // 2]  # the third last row, cut in the middle
    (out / RESULTS).write_text("".join(lines[:-3]) + torn)
    report = run_sweep(sweep, out, workers=1, resume=True)
    assert (report.skipped, report.done) == (len(sweep.runs) - 3, 3)
    assert rows(out / RESULTS) == complete


def test_a_failing_run_is_reported_and_not_written(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    sweep = load_sweep(write_sweep(tmp_path, GRID))
    real = sweep_module.fleet_episode

    def broken(scenario: Any, method: str, seed: int, **kwargs: Any) -> Any:
        if len(scenario.robots) == 3 and method == "fis":
            raise RuntimeError("boom")
        return real(scenario, method, seed, **kwargs)

    monkeypatch.setattr(sweep_module, "fleet_episode", broken)
    report = run_sweep(sweep, tmp_path / "out", workers=1)
    assert report.status == "incomplete" and len(report.failed) == 4
    for _, error in report.failed:
        assert error.startswith("RuntimeError: boom (at test_sweep.py:")
    monkeypatch.setattr(sweep_module, "fleet_episode", real)
    report = run_sweep(sweep, tmp_path / "out", workers=1, resume=True)
    assert (report.done, report.status) == (4, "complete")
    assert run_ids(tmp_path / "out" / RESULTS) == [run.run_id for run in sweep.runs]


def test_existing_results_need_resume_and_the_same_sweep(tmp_path: Path) -> None:
    path = write_sweep(tmp_path, {"policy": ["fis"]})
    run_sweep(load_sweep(path), tmp_path / "out")
    with pytest.raises(SweepError, match="exists: pass --resume"):
        run_sweep(load_sweep(path), tmp_path / "out")
    changed = write_sweep(tmp_path, {"policy": ["fis"]}, set={"training.max_steps": 7})
    with pytest.raises(SweepError, match="made from another scenario"):
        run_sweep(load_sweep(changed), tmp_path / "out", resume=True)


def test_a_resumed_sweep_may_add_runs_but_not_drop_them(tmp_path: Path) -> None:
    path = write_sweep(tmp_path, {"policy": ["fis", "threshold"]})
    run_sweep(load_sweep(path), tmp_path / "out")
    grown = write_sweep(tmp_path, {"policy": ["fis", "threshold"], "seed": [0, 1]})
    report = run_sweep(load_sweep(grown), tmp_path / "out", resume=True)
    assert (report.skipped, report.done) == (2, 2)
    before = (tmp_path / "out" / "results.csv").read_bytes()
    shrunk = write_sweep(tmp_path, {"policy": ["fis"], "seed": [0, 1]})
    with pytest.raises(SweepError, match=r"holds 2 runs that are not in .*policy=threshold"):
        run_sweep(load_sweep(shrunk), tmp_path / "out", resume=True)
    assert (tmp_path / "out" / "results.csv").read_bytes() == before  # nothing lost


@pytest.mark.parametrize("junk", [b"\xff\xfe\n", b"a,\x00b\n"], ids=["not utf-8", "nul"])
def test_a_results_file_that_is_not_ours_is_refused_on_resume(
    tmp_path: Path, junk: bytes, capsys: pytest.CaptureFixture[str]
) -> None:
    path = write_sweep(tmp_path, {"policy": ["fis"], "seed": [0, 1]})
    run_sweep(load_sweep(path), tmp_path / "out")  # its manifest stays
    (tmp_path / "out" / "results.csv").write_bytes(junk + b"torn")
    argv = ["sweep", str(path), "--out", str(tmp_path / "out"), "--resume", "--no-figures"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "not a sweep's results" in err or "the columns are not this sweep's" in err
    assert (tmp_path / "out" / "results.csv").read_bytes() == junk + b"torn"  # untouched


def test_results_without_their_manifest_are_refused(tmp_path: Path) -> None:
    path = write_sweep(tmp_path, {"policy": ["fis"]})
    run_sweep(load_sweep(path), tmp_path / "out")
    (tmp_path / "out" / MANIFEST).unlink()
    changed = write_sweep(tmp_path, {"policy": ["fis"]}, set={"training.max_steps": 7})
    with pytest.raises(SweepError, match=r"no manifest\.json beside it"):
        run_sweep(load_sweep(changed), tmp_path / "out", resume=True)


def test_a_resume_says_when_the_rows_came_from_other_code(tmp_path: Path) -> None:
    path = write_sweep(tmp_path, {"policy": ["fis"]})
    run_sweep(load_sweep(path), tmp_path / "out")
    grown = write_sweep(tmp_path, {"policy": ["fis"], "seed": [0, 1]})

    def said(path: Path) -> tuple[list[str], sweep_module.SweepReport]:
        stream = io.StringIO()  # quiet: the notes alone
        progress = Progress("s", "run", quiet=True, stream=stream)
        report = run_sweep(load_sweep(path), tmp_path / "out", resume=True, progress=progress)
        return stream.getvalue().splitlines(), report

    assert said(grown)[0] == []  # the same code
    manifest = tmp_path / "out" / MANIFEST
    manifest.write_text(manifest.read_text().replace(code_digest(), "0123456789abcdef"))
    grown = write_sweep(tmp_path, {"policy": ["fis"], "seed": [0, 1, 2]})
    lines, report = said(grown)
    assert lines[0].startswith("note: runs already in ") and "0123456789abcdef" in lines[0]
    assert (report.skipped, report.done) == (2, 1)  # a note: the rows stand
    lines, _ = said(grown)
    assert "0123456789abcdef" in lines[0]  # said again: the folder still holds those rows


def test_two_sweeps_never_write_one_folder(tmp_path: Path) -> None:
    pytest.importorskip("fcntl", reason="the folder lock needs POSIX fcntl")
    from fleet.outputs.lock import locked

    path = write_sweep(tmp_path, {"policy": ["fis"]})
    (tmp_path / "out").mkdir()
    with locked(tmp_path / "out", "fleet sweep"):
        with pytest.raises(SweepError, match="another fleet sweep is writing here"):
            run_sweep(load_sweep(path), tmp_path / "out")
    assert run_sweep(load_sweep(path), tmp_path / "out").status == "complete"


# --- bad files -----------------------------------------------------------------------------

BASE = """\
scenario:
  name: c
  grid: {size: 3, ascii: "...\\n###\\n###"}
  robots: [{start: [0, 0], destination: [2, 0]}]
  stations: [{position: [1, 0]}]
"""


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        (BASE + "grid:\n  policy: [fiss]\n", ["s.yaml:7: grid.policy[0]: unknown method 'fiss'"]),
        (BASE + "grid:\n  robots.count: [1]\n", ["s.yaml:6: grid: needs a 'policy' axis"]),
        (BASE + "grid:\n  policy: fis\n", ["s.yaml:7: grid.policy: Input should be a valid list"]),
        (
            BASE + "grid:\n  policy: [fis]\n  stations[0].chargers:\n    - 1\n    - 0\n",
            [
                "s.yaml:10: grid.stations[0].chargers=0: stations[0].chargers: "
                "Input should be greater than or equal to 1, got 0"
            ],
        ),
        (
            BASE + "grid:\n  policy: [fis]\n  robots.count: [1, 2]\n",
            ["s.yaml:8: grid.robots.count=2: count keeps the first N of the 1 items of robots"],
        ),
        (
            BASE + "grid:\n  policy: [fis, fis]\n  seed: [-1]\n",
            ["s.yaml:7: grid.policy[1]: 'fis' is also grid.policy[0]", "s.yaml:8: grid.seed[0]"],
        ),
        (
            BASE + "set:\n  training.max_steps: 0\ngrid:\n  policy: [fis]\n",
            ["s.yaml:7: set.training.max_steps=0: training.max_steps: Input should be greater"],
        ),
        (
            BASE + "gird:\n  policy: [fis]\n",
            ["s.yaml:6: gird: unknown field (allowed: name, description, base, scenario"],
        ),
        ("base: nowhere.yaml\ngrid: {policy: [fis]}\n", ["s.yaml:1: base: ", "no such file"]),
        (BASE.replace("[0, 0]", "[9, 9]") + "grid: {policy: [fis]}\n", ["s.yaml:4: scenario.rob"]),
        (BASE + "name: ../x\ngrid: {policy: [fis]}\n", ["s.yaml:6: name: names a folder: no '/'"]),
        ("grid: [1\n", ["s.yaml:2: YAML syntax error"]),
        ("- 1\n", ["s.yaml:1: the top level must be a mapping"]),
        (
            BASE + "grid:\n  policy: [threshold]\n  policy: [fis]\n",
            ["s.yaml:8: grid.policy: duplicate key (first at line 7)"],
        ),
        (BASE + "grid:\n  policy: " + "[" * 500 + "]" * 500 + "\n", ["s.yaml: nested too deeply"]),
    ],
)
def test_bad_sweep_files_give_one_line_problems(
    tmp_path: Path, text: str, expected: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "s.yaml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ScenarioError) as caught:
        load_sweep(path)
    problems = [line.removeprefix(f"{tmp_path}/") for line in caught.value.problems]
    assert all("\n" not in line for line in problems)
    for part in expected:
        assert any(part in line for line in problems), (part, problems)
    assert main(["sweep", str(path), "--out", str(tmp_path / "out")]) == 2
    assert capsys.readouterr().err.count("\n") == len(problems)


def test_an_unreadable_sweep_file_or_base_says_why_as_a_scenario_file_does(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    binary = tmp_path / "binary.yaml"
    binary.write_bytes(b"\xff\xfe grid")
    (tmp_path / "folder.yaml").mkdir()
    (tmp_path / "s.yaml").write_text("base: folder.yaml\ngrid: {policy: [fis]}\n")
    cases = {
        binary: f"{binary}: not UTF-8 text (invalid start byte at byte 0)",
        tmp_path / "folder.yaml": f"{tmp_path / 'folder.yaml'}: is a folder, not a file",
        tmp_path / "none.yaml": f"{tmp_path / 'none.yaml'}: no such file",
        tmp_path / "s.yaml": f"{tmp_path / 's.yaml'}:1: base: {tmp_path / 'folder.yaml'}: "
        "is a folder, not a file",
    }
    for path, problem in cases.items():
        with pytest.raises(SweepError) as caught:
            load_sweep(path)
        assert caught.value.problems == [problem]
    assert main(["sweep", str(binary), "--out", str(tmp_path / "out")]) == 2
    assert capsys.readouterr().err.strip().endswith("not UTF-8 text (invalid start byte at byte 0)")


def test_problems_of_a_base_file_name_its_lines(tmp_path: Path) -> None:
    (tmp_path / "base.yaml").write_text(yaml.safe_dump(corridor()).replace("corridor", "''"))
    path = tmp_path / "s.yaml"
    path.write_text("base: base.yaml\ngrid: {policy: [fis]}\n")
    with pytest.raises(ScenarioError, match=r"base\.yaml:\d+: name: String should have"):
        load_sweep(path)


def test_base_file_relative_to_the_sweep(tmp_path: Path) -> None:
    (tmp_path / "scen").mkdir()
    (tmp_path / "scen" / "c.yaml").write_text(yaml.safe_dump(corridor()))
    (tmp_path / "sweeps").mkdir()
    path = tmp_path / "sweeps" / "s.yaml"
    path.write_text("base: ../scen/c.yaml\ngrid: {policy: [fis], robots.count: [1, 3]}\n")
    sweep = load_sweep(path)
    assert [len(run.scenario.robots) for run in sweep.runs] == [1, 3]


# --- the command line and the smoke sweep --------------------------------------------------


def test_smoke_sweep_on_the_command_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "smoke"
    assert main(["sweep", str(SMOKE), "--out", str(out), "--workers", "1"]) == 0
    err = capsys.readouterr().err.splitlines()
    sweep: Sweep = load_sweep(SMOKE)
    assert len(sweep.runs) == 18
    meter = [line for line in err if line.startswith("fleet sweep: ") and "/18 [" in line]
    assert len(meter) == 10  # not a line per run: a pipe's line per tenth
    assert len(rows(out / RESULTS)) == 18
    assert (out / "contention.png").stat().st_size > 0
    assert (out / "contention_depletion_rate.png").stat().st_size > 0
    assert main(["sweep", str(SMOKE), "--out", str(out), "--resume", "--no-figures"]) == 0
    assert len(rows(out / RESULTS)) == 18


def test_no_figure_without_a_fleet_size_axis(tmp_path: Path) -> None:
    sweep = load_sweep(write_sweep(tmp_path, {"policy": ["fis"]}))
    run_sweep(sweep, tmp_path / "out")
    assert plot_contention(tmp_path / "out" / RESULTS, tmp_path / "out") == []
    assert not list((tmp_path / "out").glob("*.png"))


def test_a_ray_that_cannot_start_writes_no_results(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("ray", reason="Ray is not installed (the [ray] extra)")
    out = tmp_path / "out"
    argv = ["sweep", str(SMOKE), "--out", str(out), "--no-figures"]
    assert main([*argv, "--executor", "ray", "--address", "http://"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err[-1].startswith("fleet sweep: cannot start Ray at http://: ")
    assert not (out / RESULTS).exists()
    assert main([*argv, "--workers", "1"]) == 0  # a plain rerun: nothing in its way


def test_address_needs_the_ray_executor(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["sweep", str(SMOKE), "--address", "auto"]) == 2
    assert "--address is for --executor ray" in capsys.readouterr().err


def test_a_share_axis_notes_the_policies_it_changes_nothing_for(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    grid = {"policy": ["fql", "fis", "threshold"], "share": [False, True]}
    sweep = load_sweep(write_sweep(tmp_path, grid, set={"training.max_episodes": 2}))
    assert sweep.share_changes_nothing_for == ("fis", "threshold")
    assert (
        main(["sweep", str(tmp_path / "sweep.yaml"), "--out", str(tmp_path / "o"), "--no-figures"])
        == 0
    )
    assert (
        "note: share: true changes nothing for fis, threshold (no table to share): their runs "
        "are the ones they would be without it" in " ".join(capsys.readouterr().err.split())
    )
    unshared = load_sweep(write_sweep(tmp_path, {**grid, "share": [False]}))
    assert unshared.share_changes_nothing_for == ()


def test_an_unreachable_ray_address_writes_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("ray", reason="Ray is not installed (the [ray] extra)")
    with socket.socket() as probe:  # a port nothing listens on: it was just freed
        probe.bind(("127.0.0.1", 0))
        address = f"127.0.0.1:{probe.getsockname()[1]}"
    out = tmp_path / "out"
    argv = ["sweep", str(SMOKE), "--out", str(out), "--executor", "ray", "--address", address]
    assert main(argv) == 2
    assert capsys.readouterr().err.splitlines()[-1] == (
        f"fleet sweep: cannot start Ray at {address}: nothing takes a connection there "
        "(Connection refused)"
    )
    assert not out.exists()


def test_an_address_that_is_not_rays_writes_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """An HTTP server (a cluster's dashboard, the port a user may paste by mistake) takes
    connections; ``ray.init`` would wait on it for minutes."""
    pytest.importorskip("ray", reason="Ray is not installed (the [ray] extra)")
    server = http.server.HTTPServer(("127.0.0.1", 0), http.server.BaseHTTPRequestHandler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    address = f"127.0.0.1:{server.server_address[1]}"
    out = tmp_path / "out"
    argv = ["sweep", str(SMOKE), "--out", str(out), "--executor", "ray", "--address", address]
    try:
        assert main(argv) == 2
    finally:
        server.shutdown()
        server.server_close()
    last = capsys.readouterr().err.splitlines()[-1]  # (after the server's own log lines)
    assert last.startswith(
        f"fleet sweep: cannot start Ray at {address}: something takes connections there, but "
        "it does not answer as Ray does (gRPC)"
    )
    assert not out.exists()
