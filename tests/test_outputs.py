"""Output files written whole or not at all, rows appended whole, one writer per folder, and a
folder a stop left half-written marked so (fleet.outputs)."""

from __future__ import annotations

import errno
import os
from pathlib import Path

import pytest

from fleet.outputs import (
    INCOMPLETE,
    LOCK,
    FolderBusy,
    LineFile,
    OutputFolder,
    WriteFailed,
    appending,
    atomic,
)
from fleet.outputs.lock import locked


def _no_partials(folder: Path) -> None:
    assert [p.name for p in folder.iterdir() if ".partial" in p.name] == []


def test_a_failed_write_keeps_the_old_file_and_leaves_no_temporary(tmp_path: Path) -> None:
    target = tmp_path / "summary.json"
    atomic.write_text(target, "old\n")
    with pytest.raises(WriteFailed) as caught, atomic.replaced(target) as temporary:
        temporary.write_text("half of the new")
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
    assert str(caught.value) == f"no space left on device writing {target}"
    assert target.read_text() == "old\n"
    _no_partials(tmp_path)


def test_an_interrupted_write_keeps_the_old_file(tmp_path: Path) -> None:
    target = tmp_path / "fig3.png"
    atomic.write_bytes(target, b"whole")
    with pytest.raises(KeyboardInterrupt), atomic.replaced(target) as temporary:
        temporary.write_bytes(b"ha")
        raise KeyboardInterrupt
    assert target.read_bytes() == b"whole"
    _no_partials(tmp_path)


def test_a_written_file_gets_the_umasks_permissions(tmp_path: Path) -> None:
    before = os.umask(0o022)
    try:
        atomic.write_text(tmp_path / "a.csv", "x\n")
    finally:
        os.umask(before)
    assert (tmp_path / "a.csv").stat().st_mode & 0o777 == 0o644


def test_a_row_cut_off_by_a_full_disk_is_taken_back(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A write that gets only part of a line onto the disk, then fails: the file ends at the
    last whole line, and the error names it."""
    path = tmp_path / "results.csv"
    real_write = os.write

    def half_then_full(fd: int, data: bytes | memoryview) -> int:
        if len(data) > 4:
            return real_write(fd, bytes(data[:4]))
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    with LineFile(path) as file:
        file.write("a,b\n1,2\n")
        monkeypatch.setattr(appending.os, "write", half_then_full)
        with pytest.raises(WriteFailed, match=f"no space left on device writing {path}"):
            file.write("333,444\n")
        monkeypatch.undo()
        file.write("5,6\n")
    assert path.read_text() == "a,b\n1,2\n5,6\n"


def test_a_second_writer_is_refused_with_the_holders_name(tmp_path: Path) -> None:
    pytest.importorskip("fcntl", reason="the folder lock needs POSIX fcntl")
    with locked(tmp_path, "fleet train"):
        with pytest.raises(FolderBusy) as busy, locked(tmp_path, "fleet run"):
            pass
        assert busy.value.problems == [f"{tmp_path}: another fleet train is writing here"]
    assert not (tmp_path / LOCK).exists()
    with locked(tmp_path, "fleet run"):  # free again
        pass


def test_a_stopped_command_marks_its_folder_and_a_finished_one_clears_it(tmp_path: Path) -> None:
    out = tmp_path / "out"
    folder = OutputFolder(out, "fleet run", "run it again")
    with pytest.raises(KeyboardInterrupt), folder.open():
        atomic.write_text(out / "episodes.csv", "x\n")
        raise KeyboardInterrupt
    marker = (out / INCOMPLETE).read_text()
    assert "fleet run stopped before it was done (interrupted)" in marker
    assert "episodes.csv" in marker and "To complete this folder: run it again." in marker
    assert folder.left() == f"wrote episodes.csv ({out / INCOMPLETE} says so)"
    with folder.open():
        atomic.write_text(out / "episodes.csv", "y\n")
    assert sorted(p.name for p in out.iterdir()) == ["episodes.csv"]  # no marker, no lock


def test_a_command_that_wrote_nothing_leaves_no_folder(tmp_path: Path) -> None:
    folder = OutputFolder(tmp_path / "new" / "deeper", "fleet reproduce")
    with pytest.raises(KeyboardInterrupt), folder.open():
        raise KeyboardInterrupt
    assert folder.left() == "nothing was written"
    assert list(tmp_path.iterdir()) == []
