"""A full disk is one line naming the file and how to go on, exit status 1, and leaves no half
line, no temporary file and no lock: on a small tmpfs in a private mount namespace
(``unshare -rm``), skipped where this machine cannot make one."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from fleet.outputs import LOCK

REPO = Path(__file__).resolve().parents[1]
SMOKE = REPO / "scenarios" / "sweeps" / "smoke.yaml"
FLEET = REPO / "scenarios" / "fleet_one_charger.yaml"
PAGE = 4096
SIZE = 64 * PAGE


def _small_disk_or_skip(tmp_path: Path) -> None:
    if shutil.which("unshare") is None:
        pytest.skip("no unshare: cannot make a small tmpfs here")
    disk = tmp_path / "probe"
    disk.mkdir()
    probe = subprocess.run(
        ["unshare", "-rm", "sh", "-c", f"mount -t tmpfs -o size={PAGE} tmpfs {disk}"],
        capture_output=True,
        text=True,
        check=False,
    )
    if probe.returncode != 0:
        pytest.skip(f"cannot mount a small tmpfs (unshare -rm): {probe.stderr.strip()[:200]}")


def _on_small_disk(tmp_path: Path, free_pages: int, commands: list[list[str]]) -> list[int]:
    """Run each of ``commands`` (``fleet`` arguments; ``DISK`` stands for the tmpfs) in turn
    with ``free_pages`` pages left free on the disk, then the next with the space given back;
    copy the disk to ``tmp_path / "after<i>"`` after each. Their exit statuses."""
    disk = tmp_path / "disk"
    disk.mkdir()
    fill = (SIZE // PAGE - free_pages) * PAGE
    lines = [
        "set -u",
        f"mount -t tmpfs -o size={SIZE} tmpfs {disk}",
        f"head -c {fill} /dev/zero > {disk}/filler",
    ]
    for i, argv in enumerate(commands):
        words = " ".join(f"'{word.replace('DISK', str(disk))}'" for word in argv)
        err = tmp_path / f"err{i}"
        lines += [
            f"{sys.executable} -m fleet {words} > /dev/null 2> {err}; echo $? > {tmp_path}/rc{i}",
            f"rm -f {disk}/filler",
            f"cp -a {disk} {tmp_path}/after{i}",
        ]
    subprocess.run(["unshare", "-rm", "sh", "-c", "\n".join(lines)], check=True, cwd=tmp_path)
    return [int((tmp_path / f"rc{i}").read_text()) for i in range(len(commands))]


def _left_whole(folder: Path) -> None:
    names = [p.name for p in folder.rglob("*")]
    assert not [n for n in names if ".partial" in n or n == LOCK], names
    for path in folder.rglob("*.csv"):
        text = path.read_bytes()
        assert not text or text.endswith(b"\n"), path
    for path in folder.rglob("*.json"):
        json.loads(path.read_text())


@pytest.mark.slow
@pytest.mark.parametrize("free_pages", [1, 2, 3])
def test_a_sweep_on_a_full_disk_is_one_line_and_resumes(tmp_path: Path, free_pages: int) -> None:
    _small_disk_or_skip(tmp_path)
    sweep = ["sweep", str(SMOKE), "--out", "DISK/out", "--workers", "1", "--no-figures"]
    reference = tmp_path / "reference"
    subprocess.run(
        [sys.executable, "-m", "fleet", *sweep[:3], str(reference), *sweep[4:]],
        check=True,
        capture_output=True,
    )
    first, again = _on_small_disk(tmp_path, free_pages, [sweep, [*sweep, "--resume"]])
    said = (tmp_path / "err0").read_text()
    assert first == 1, said
    disk = tmp_path / "disk"
    last = said.splitlines()[-1]
    assert last.startswith(f"fleet sweep: no space left on device writing {disk}/out"), said
    assert last.endswith("free some space, then go on with --resume") and "Traceback" not in said
    _left_whole(tmp_path / "after0" / "out")
    assert again == 0, (tmp_path / "err1").read_text()
    rows = (tmp_path / "after1" / "out" / "results.csv").read_text().splitlines()
    want = (reference / "results.csv").read_text().splitlines()
    assert [r.rsplit(",", 1)[0] for r in rows] == [r.rsplit(",", 1)[0] for r in want]


@pytest.mark.slow
@pytest.mark.parametrize(("command", "free_pages"), [("run", 3), ("run", 30), ("train", 3)])
def test_a_run_or_a_training_on_a_full_disk_is_one_line(
    tmp_path: Path, command: str, free_pages: int
) -> None:
    """The folder is left as it was (nothing written), or marked incomplete."""
    _small_disk_or_skip(tmp_path)
    argv = [command, str(FLEET), "--method", "fql", "--out", "DISK/out"]
    argv += ["--episodes", "30", "--checkpoint-every", "1"] if command == "train" else []
    (status,) = _on_small_disk(tmp_path, free_pages, [argv])
    said = (tmp_path / "err0").read_text()
    assert status == 1, said
    last = said.splitlines()[-1]
    assert last.startswith(f"fleet {command}: no space left on device writing "), said
    assert "Traceback" not in said
    out = tmp_path / "after0" / "out"
    if last.endswith("; nothing was written: free some space and run it again"):
        assert not out.exists()
    else:
        _left_whole(out)
        assert (out / "INCOMPLETE").is_file()
