"""A signal stops every command at once, with one line and ``128 + signal`` (130 for Ctrl-C),
never a traceback, and leaves its output folder complete or marked incomplete."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from io import StringIO
from pathlib import Path

import pytest

from fleet.cli import commands as cli
from fleet.cli.progress import Progress
from fleet.cli.signals import Interrupted, interrupting
from fleet.outputs import INCOMPLETE, LOCK

REPO = Path(__file__).resolve().parents[1]
LIFELONG = REPO / "scenarios" / "examples" / "lifelong.yaml"
LONG_RUN = [str(LIFELONG), "--set", "episode.horizon=3000000", "--method", "threshold"]
"""A run of minutes: two robots that recharge, three million ticks (stopped long before)."""
ROOMY = {**os.environ, "ARP_FLEET_MAX_MEMORY_MB": "100000"}
"""Room for the figures such a run would draw at its end (fleet.limits)."""


def test_a_signal_swallowed_by_a_finaliser_is_delivered_again() -> None:
    """Python ignores an exception raised while a generator is collected ("Exception ignored
    in ..."): a Ctrl-C landing there would be lost, and the command would go on."""

    def process():
        try:
            yield
        finally:
            raise Interrupted(signal.SIGINT)  # as the handler would, inside the finaliser

    with interrupting(), pytest.raises(Interrupted) as caught:
        running = process()
        next(running)
        del running  # collected here: the Interrupted is swallowed
        deadline = time.monotonic() + 5
        while time.monotonic() < deadline:  # ... and raised again here
            pass
    assert caught.value.status == 130


def test_sigterm_is_its_own_status() -> None:
    stop = Interrupted(signal.SIGTERM)
    assert (stop.status, stop.why) == (143, "stopped by SIGTERM")


def test_a_signal_raised_inside_a_simpy_process_is_raised_again_as_it_was() -> None:
    """SimPy re-raises a process's exception as ``type(exc)(*exc.args)``; a pool, by pickle."""
    import pickle

    import simpy

    env = simpy.Environment()

    def stopped(env: simpy.Environment):
        yield env.timeout(1)
        raise Interrupted(signal.SIGTERM)

    env.process(stopped(env))
    with pytest.raises(Interrupted) as caught:
        env.run()
    again = pickle.loads(pickle.dumps(caught.value))
    assert (caught.value.status, str(caught.value), again.status) == (
        143,
        "stopped by SIGTERM",
        143,
    )


def _start(
    argv: list[str], tmp_path: Path, *, own_group: bool = False
) -> tuple[subprocess.Popen, Path]:
    """``fleet ARGV`` started in ``tmp_path``, its stderr to a file (``own_group``: in a
    process group of its own, to signal it whole)."""
    err = tmp_path / "stderr.txt"
    process = subprocess.Popen(
        [sys.executable, "-m", "fleet", *argv],
        stdout=subprocess.DEVNULL,
        stderr=err.open("w"),
        cwd=tmp_path,
        env=ROOMY,
        start_new_session=own_group,
    )
    return process, err


def _wait_for(err: Path, text: str, process: subprocess.Popen) -> None:
    deadline = time.monotonic() + 120
    while text not in err.read_text() and process.poll() is None:
        assert time.monotonic() < deadline, err.read_text()
        time.sleep(0.02)


def _stop(process: subprocess.Popen, signum: int) -> int:
    process.send_signal(signum)
    return process.wait(timeout=60)


def _whole(out: Path) -> None:
    """No half-written file: no temporary, no lock; the folder is gone, complete or marked."""
    if not out.exists():
        return
    names = {p.name for p in out.iterdir()}
    assert not [n for n in names if ".partial" in n] and LOCK not in names, names
    assert INCOMPLETE in names or "summary.json" in names or not names, names


@pytest.mark.slow
@pytest.mark.parametrize("after", [0.0, 0.3, 1.0])
def test_ctrl_c_stops_a_run_at_once_with_one_line(tmp_path: Path, after: float) -> None:
    out = tmp_path / "out"
    process, err = _start(["run", *LONG_RUN, "--out", str(out)], tmp_path)
    _wait_for(err, "fleet run ", process)
    time.sleep(after)
    started = time.monotonic()
    assert _stop(process, signal.SIGINT) == 130, err.read_text()
    assert time.monotonic() - started < 10
    said = err.read_text()
    assert said.splitlines()[-1] == "fleet run: interrupted; nothing was written", said
    assert "Traceback" not in said and "Exception ignored" not in said
    _whole(out)


SLOW_SWEEP = f"""\
name: slow
base: {LIFELONG}
grid:
  policy: [threshold]
  episode.horizon: [50, 60, 20000]
"""
"""Two runs at once, then one of several seconds."""


@pytest.mark.slow
def test_sigterm_stops_a_sweep_marks_its_folder_and_resume_completes_it(tmp_path: Path) -> None:
    sweep, out = tmp_path / "slow.yaml", tmp_path / "out"
    sweep.write_text(SLOW_SWEEP)
    argv = ["sweep", str(sweep), "--out", str(out), "--workers", "1", "--no-figures"]
    process, err = _start(argv, tmp_path)
    _wait_for(err, " 2/3 [", process)  # (a line a third of the sweep: a pipe is no terminal)
    status = _stop(process, signal.SIGTERM)
    said = err.read_text()
    assert status == 143, said
    assert said.splitlines()[-1] == (
        "fleet sweep: stopped by SIGTERM; the rows written stand: go on with --resume"
    )
    assert "Traceback" not in said
    _whole(out)
    marker = (out / INCOMPLETE).read_text()
    assert f"fleet sweep {sweep} --out {out} --resume" in marker
    assert len((out / "results.csv").read_text().splitlines()) == 3  # the header, two rows
    assert cli.main([*argv, "--resume"]) == 0
    assert not (out / INCOMPLETE).exists()
    assert len((out / "results.csv").read_text().splitlines()) == 4


def test_ctrl_c_while_reproduce_draws_its_figures_says_what_it_left(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """The figures are drawn after results.csv: a stop there leaves the CSV and the figures
    drawn so far, each whole, and says so."""
    import fleet.reports.figures as figures

    real = figures.fig3_epochs

    def then_stop(*args: object, **kwargs: object) -> object:
        real(*args, **kwargs)
        raise KeyboardInterrupt

    monkeypatch.setattr(figures, "fig3_epochs", then_stop)
    out = tmp_path / "out"
    paper = REPO / "scenarios" / "paper.yaml"
    assert cli.main(["reproduce", str(paper), "--out", str(out), "--methods", "fis"]) == 130
    line = capsys.readouterr().err.splitlines()[-1]
    assert line == (
        f"fleet reproduce: interrupted; wrote results.csv, fig3_epochs.png ({out / INCOMPLETE} "
        "says so)"
    )
    assert sorted(p.name for p in out.iterdir()) == [INCOMPLETE, "fig3_epochs.png", "results.csv"]


@pytest.mark.slow
def test_ctrl_c_in_a_long_training_episode_stops_after_its_grace(tmp_path: Path) -> None:
    """fleet train's first Ctrl-C waits for the episode under way (to checkpoint it), but for
    no more than its grace: an episode of millions of steps is interrupted."""
    from fleet.cli.train import STOP_GRACE

    out = tmp_path / "out"
    argv = ["train", str(LIFELONG), "--set", "episode.horizon=3000000", "--method", "fql"]
    process, err = _start([*argv, "--out", str(out)], tmp_path)
    _wait_for(err, "fleet train ", process)
    time.sleep(0.5)
    started = time.monotonic()
    assert _stop(process, signal.SIGINT) == 130, err.read_text()
    assert time.monotonic() - started < STOP_GRACE + 8
    said = err.read_text()
    assert said.splitlines()[-1] == (
        "fleet train: interrupted; it stopped before the first checkpoint: nothing to resume"
    )
    assert "Traceback" not in said
    _whole(out)


@pytest.mark.slow
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_to_a_sweeps_process_group_stops_its_workers_at_once(
    tmp_path: Path, signum: int
) -> None:
    """As a terminal's Ctrl-C or a batch system's stop does: the whole group gets the signal;
    the workers leave it to the sweep, which stops them, without a traceback from each."""
    sweep, out = tmp_path / "slow.yaml", tmp_path / "out"
    sweep.write_text(SLOW_SWEEP.replace("[50, 60, 20000]", "[20000, 20001, 20002, 20003]"))
    argv = ["sweep", str(sweep), "--out", str(out), "--workers", "2", "--no-figures"]
    process, err = _start(argv, tmp_path, own_group=True)
    _wait_for(err, "fleet sweep ", process)
    time.sleep(1.5)  # (the workers are running their first runs)
    started = time.monotonic()
    os.killpg(process.pid, signum)
    assert process.wait(timeout=60) == 128 + signum, err.read_text()
    assert time.monotonic() - started < 5
    said = err.read_text()
    assert "Traceback" not in said and said.splitlines()[-1].startswith("fleet sweep: ")
    _whole(out)


def test_a_long_episode_shows_its_progress(monkeypatch: pytest.MonkeyPatch) -> None:
    """A lifelong episode of millions of ticks is one episode: it says every so many ticks
    that it is going, in fleet run and fleet train alike."""
    import fleet.experiments.fleet_runs as fleet_runs
    from fleet.experiments.run_command import run_scenario
    from fleet.scenario.loader import load_one_scenario

    monkeypatch.setattr(fleet_runs, "PROGRESS_TICKS", 100)
    scenario = load_one_scenario(LIFELONG, None, ())
    stream = StringIO()  # no terminal: a line per tenth of the work, here a quarter each
    with Progress("fleet run", "episode", stream=stream) as progress:
        run_scenario(scenario, "threshold", 0, progress=progress)
    lines = stream.getvalue().splitlines()
    percents = [f"fleet run: {share:3}" for share in (25, 50, 75, 100)]
    assert [line.split("%")[0] for line in lines] == percents
    shown = [line.split(", ")[-1] for line in lines]
    assert shown == [f"episode 1: tick {t} of 400]" for t in (100, 200, 300, 400)]
