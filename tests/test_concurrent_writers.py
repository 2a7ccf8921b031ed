"""One command writes in an output folder at a time: a second one, of any kind, is refused
at once with one line naming the first, and the lock goes with the first."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from fleet.cli import commands as cli
from fleet.outputs import LOCK
from fleet.outputs.lock import locked

pytest.importorskip("fcntl", reason="the folder lock needs POSIX fcntl")

REPO = Path(__file__).resolve().parents[1]
FLEET = str(REPO / "scenarios" / "fleet_one_charger.yaml")
LIFELONG = str(REPO / "scenarios" / "examples" / "lifelong.yaml")
LONG = {
    "train": ["train", FLEET, "--method", "fql", "--episodes", "100000"],
    "run": ["run", LIFELONG, "--set", "episode.horizon=3000000", "--method", "threshold"],
}
"""Commands that run for minutes: the first writer."""
SECOND = {
    "train": ["train", FLEET, "--method", "fql", "--episodes", "2"],
    "run": ["run", FLEET, "--method", "fis"],
}


@pytest.mark.slow
@pytest.mark.parametrize("first", ["train", "run"])
@pytest.mark.parametrize("second", ["train", "run"])
def test_a_second_writer_is_refused_while_the_first_runs(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], first: str, second: str
) -> None:
    out = tmp_path / "out"
    err = tmp_path / "stderr.txt"
    process = subprocess.Popen(
        [sys.executable, "-m", "fleet", *LONG[first], "--out", str(out)],
        stdout=subprocess.DEVNULL,
        stderr=err.open("w"),
        env={**os.environ, "ARP_FLEET_MAX_MEMORY_MB": "100000"},  # (its figures: never drawn)
    )
    try:
        deadline = time.monotonic() + 120
        while not (out / LOCK).exists() or not (out / LOCK).read_text():
            assert process.poll() is None and time.monotonic() < deadline, err.read_text()
            time.sleep(0.02)
        assert cli.main([*SECOND[second], "--out", str(out)]) == 2
        said = capsys.readouterr().err.splitlines()
        assert said[-1] == f"{out}: another fleet {first} is writing here"
    finally:
        process.send_signal(signal.SIGINT)
        status = process.wait(timeout=60)
    assert status == 130, err.read_text()
    assert not (out / LOCK).exists()


def test_a_run_into_a_folder_a_sweep_holds_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    out.mkdir()
    with locked(out, "fleet sweep"):
        assert cli.main([*SECOND["run"], "--out", str(out)]) == 2
    assert capsys.readouterr().err.splitlines()[-1] == f"{out}: another fleet sweep is writing here"
    assert list(out.iterdir()) == []


@pytest.mark.parametrize("command", ["train", "run"])
def test_a_finished_command_leaves_no_lock_and_no_marker(tmp_path: Path, command: str) -> None:
    out = tmp_path / "out"
    assert cli.main([*SECOND[command], "--out", str(out)]) == 0
    names = {p.name for p in out.iterdir()}
    assert LOCK not in names and "INCOMPLETE" not in names and names
