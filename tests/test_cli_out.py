"""Paths that cannot be what the command line says they are: an ``--out`` that cannot be a
folder, a folder given as the file. One line and exit status 2, before any work."""

from __future__ import annotations

from pathlib import Path

import pytest

from fleet.cli import args as cli_args
from fleet.cli import commands as cli

REPO = Path(__file__).resolve().parents[1]
FLEET = str(REPO / "scenarios" / "fleet_one_charger.yaml")
COMMANDS = {
    "run": ["run", FLEET, "--method", "fql"],
    "train": ["train", FLEET, "--method", "fql"],
    "eval": ["eval", FLEET],
    "reproduce": ["reproduce", "--no-figures"],
    "sweep": ["sweep", str(REPO / "scenarios" / "sweeps" / "smoke.yaml")],
}


@pytest.mark.parametrize("command", COMMANDS.values(), ids=COMMANDS.keys())
@pytest.mark.parametrize(
    ("where", "said"),
    [("a-file", "is a file"), ("a-file/sub", "cannot make"), ("/proc/self", "cannot write")],
)
def test_an_out_that_cannot_be_a_folder_is_refused_first(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], command: list[str], where: str, said: str
) -> None:
    if where.startswith("/proc") and not Path(where).is_dir():
        pytest.skip("no /proc here")
    (tmp_path / "a-file").write_text("mine\n")
    out = tmp_path / where
    assert cli.main([*command, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.splitlines()[-1].startswith(f"{out}: {said}")
    assert "episode" not in err and "Traceback" not in err  # nothing ran
    assert (tmp_path / "a-file").read_text() == "mine\n"


def test_train_refuses_to_write_over_another_checkpoint(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "t"
    args = ["train", FLEET, "--method", "fql", "--episodes", "2", "--out", str(out)]
    assert cli.main(args) == 0
    kept = (out / "checkpoint.npz").read_bytes()
    assert cli.main(args) == 2
    assert capsys.readouterr().err.splitlines()[-1] == (
        f"{out / 'checkpoint.npz'}: exists: go on with it with --resume "
        f"{out / 'checkpoint.npz'}, or choose another --out"
    )
    assert (out / "checkpoint.npz").read_bytes() == kept
    resume = ["--resume", str(out / "checkpoint.npz"), "--episodes", "3"]
    assert cli.main([*args[:4], *resume, "--out", str(out)]) == 0  # its own: goes on


@pytest.mark.parametrize(
    "command",
    [["validate"], ["run", "--method", "fis"], ["train"], ["eval"], ["sweep"], ["reproduce"]],
    ids=lambda c: c[0],
)
def test_a_folder_given_as_the_file_is_named_as_one(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], command: list[str]
) -> None:
    assert cli.main([command[0], str(tmp_path), *command[1:]]) == 2
    assert capsys.readouterr().err.splitlines()[-1] == f"{tmp_path}: is a folder, not a file"


REFUSED_AFTER_THE_OUT_CHECK = {
    "reproduce, a bad scenario file": ["reproduce", "BAD", "--no-figures"],
    "train, no learner": ["train", FLEET, "--method", "fis"],
    "eval, no such checkpoint": ["eval", FLEET, "--checkpoint", "MISSING"],
}


@pytest.mark.parametrize(
    "argv", REFUSED_AFTER_THE_OUT_CHECK.values(), ids=REFUSED_AFTER_THE_OUT_CHECK.keys()
)
def test_a_command_refused_after_the_out_check_leaves_no_folder(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str]
) -> None:
    bad = tmp_path / "bad.yaml"  # found wrong when reproduce loads it
    bad.write_text(Path(FLEET).read_text().replace("chargers: 1", "chargers: 0"))
    names = {"BAD": str(bad), "MISSING": str(tmp_path / "missing.npz")}
    out = tmp_path / "new" / "deeper"
    assert cli.main([names.get(a, a) for a in argv] + ["--out", str(out)]) == 2
    assert "Traceback" not in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.yaml"]


def test_an_out_with_a_nul_is_one_line() -> None:
    assert cli_args.out_problems(Path("out\0x") / "deeper") == [
        "out\0x/deeper: cannot make the folder: embedded null byte"
    ]
