"""Progress (``fleet.cli.progress``): a live bar in a terminal, a line per tenth elsewhere,
always on stderr; and ``fleet train --tensorboard``'s event files, read back."""

from __future__ import annotations

import importlib.util
import io
from pathlib import Path

import pytest
import yaml
from conftest import corridor, fleet_scenario

from fleet.cli.commands import main
from fleet.cli.progress import STEPS, Progress


class Terminal(io.StringIO):
    """A stream that says it is a terminal."""

    def isatty(self) -> bool:
        return True


def _count(stream: io.StringIO, units: int, **start: int) -> list[str]:
    with Progress("work", "run", stream=stream) as progress:
        progress.start(units, **start)
        for _ in range(units - start.get("done", 0)):
            progress.advance(1, "ok")
    return stream.getvalue().splitlines()


@pytest.mark.parametrize("units", [3, 10, 40, 537])
def test_a_non_terminal_gets_a_line_per_tenth_at_most(units: int) -> None:
    lines = _count(io.StringIO(), units)
    assert len(lines) == min(units, STEPS)
    assert lines[-1].startswith(f"work: 100% {units}/{units} [")
    assert lines[-1].endswith("run/s, ok]")  # the rate, then the note
    assert all("<" in line for line in lines)  # elapsed<remaining: the ETA


def test_a_resume_counts_from_the_units_done() -> None:
    lines = _count(io.StringIO(), 40, done=30)
    assert [line.split()[2] for line in lines] == ["32/40", "36/40", "40/40"]


def test_a_terminal_gets_tqdm_s_live_bar_and_quiet_nothing() -> None:
    terminal = Terminal()
    with Progress("work", "run", stream=terminal) as progress:
        progress.start(40)
        progress.say("a banner")  # above the bar, whole
        for _ in range(40):
            progress.advance(1)
    text = terminal.getvalue()
    assert "\r" in text and "a banner\n" in text and "40/40" in text and "run/s" in text
    silent = io.StringIO()
    with Progress("work", "run", quiet=True, stream=silent) as progress:
        progress.start(40)
        progress.say("a banner")
        progress.say("a note", always=True)
        progress.advance(40)
    assert silent.getvalue() == "a note\n"


def test_work_that_ends_early_shows_where_it_ended() -> None:
    stream = io.StringIO()
    with Progress("work", "episode", stream=stream) as progress:
        progress.start(300)
        for _ in range(37):
            progress.advance(1, "converged")
    assert stream.getvalue().splitlines()[-1].startswith("work:  12% 37/300 [")
    stopped = io.StringIO()
    with pytest.raises(KeyboardInterrupt), Progress("work", "run", stream=stopped) as progress:
        progress.start(300)
        progress.advance(37)
        raise KeyboardInterrupt
    assert stopped.getvalue().count("\n") == 1  # the 10 % line; a stop's line is the command's


def _sweep(folder: Path, runs: int) -> Path:
    path = folder / "sweep.yaml"
    spec = {"scenario": corridor(), "grid": {"policy": ["threshold"], "seed": list(range(runs))}}
    path.write_text(yaml.safe_dump(spec, sort_keys=False), encoding="utf-8")
    return path


def test_a_40_run_sweep_says_ten_lines_on_stderr_and_nothing_on_stdout(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    sweep, out = _sweep(tmp_path, 40), tmp_path / "out"
    assert main(["sweep", str(sweep), "--out", str(out), "--workers", "2", "--no-figures"]) == 0
    said = capsys.readouterr()
    assert "%" not in said.out and "run/s" not in said.out
    meter = [
        line for line in said.err.splitlines() if line.startswith("fleet sweep: ") and "%" in line
    ]
    assert len(meter) == 10
    assert meter[0].startswith("fleet sweep:  10% 4/40 [")
    assert said.err.splitlines()[-1].startswith("fleet sweep: 40 runs made, 0 already there")
    again = ["sweep", str(_sweep(tmp_path, 41)), "--out", str(out), "--resume", "--quiet"]
    assert main([*again, "--no-figures"]) == 0
    err = capsys.readouterr().err.splitlines()
    assert err == [f"fleet sweep: 1 runs made, 40 already there, 0 failed: {out / 'results.csv'}"]


FLEET = fleet_scenario(3, chargers=1, seed=4, drain=6.0, max_steps=40) | {"name": "fleet"}


def _train(tmp_path: Path, *more: str) -> int:
    file = tmp_path / "fleet.yaml"
    file.write_text(yaml.safe_dump(FLEET, sort_keys=False))
    argv = ["train", str(file), "--method", "fql", "--episodes", "3", "--out", str(tmp_path / "o")]
    return main([*argv, *more])


@pytest.mark.skipif(
    importlib.util.find_spec("tensorboard") is None, reason="reads them with tensorboard"
)
def test_train_writes_each_episode_s_scalars_for_tensorboard(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    from fleet.experiments.tensorboard_log import SCALARS

    logs = tmp_path / "tb"
    assert _train(tmp_path, "--tensorboard", str(logs)) == 0
    said = capsys.readouterr()
    events = EventAccumulator(str(logs))
    events.Reload()
    tags = events.Tags()["scalars"]
    assert sorted(tags) == sorted(f"episode/{name}" for name in SCALARS)
    assert "episode/epsilon" in tags and "episode/wait_mean" in tags
    for tag in tags:
        assert [event.step for event in events.Scalars(tag)] == [1, 2, 3]
    curve = (tmp_path / "o" / "curve.csv").read_text().splitlines()
    last = dict(zip(curve[0].split(","), curve[-1].split(","), strict=True))
    for name in ("return_mean", "epsilon", "depleted"):
        assert events.Scalars(f"episode/{name}")[-1].value == pytest.approx(float(last[name]))
    assert "fleet train: 100% 3/3 [" in said.err and "episode/s" not in said.out


def test_tensorboard_without_its_writer_is_one_line_before_any_work(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util,
        "find_spec",
        lambda name, *a: None if name == "tensorboardX" else real(name, *a),
    )
    assert _train(tmp_path, "--tensorboard", str(tmp_path / "tb")) == 2
    assert capsys.readouterr().err == (
        "fleet train: --tensorboard needs tensorboardX, which is not installed: "
        "pip install 'arp-fleet[tensorboard]'\n"
    )
    assert not (tmp_path / "o").exists() and not (tmp_path / "tb").exists()
