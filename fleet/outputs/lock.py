"""One writer per output folder: a command holds ``DIR/.lock`` (an advisory ``flock``) while it
writes there, a second one is refused at once, and the lock file goes when the first is done."""

from __future__ import annotations

import contextlib
import os
import time
from collections.abc import Iterator
from pathlib import Path

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows runs without the lock
    fcntl = None  # type: ignore[assignment]

LOCK = ".lock"
"""The lock file's name in a folder being written."""
PATIENCE = 0.25
"""Seconds :func:`locked` tries again before it refuses (a probe holds the lock briefly)."""


class FolderBusy(Exception):
    """Another command is writing in the folder: its one problem line in ``problems``."""

    def __init__(self, out: Path, holder: str) -> None:
        self.problems = [f"{out}: another {holder} is writing here"]
        super().__init__(self.problems[0])


def holder(out: Path) -> str | None:
    """The command writing in ``out`` now (``"fleet train"``), or None: a check before any
    work, so a second writer is refused at once (:func:`locked` still decides)."""
    path = out / LOCK
    if fcntl is None or not path.is_file():
        return None
    try:
        with path.open("r") as lock:
            try:
                fcntl.flock(lock, fcntl.LOCK_SH | fcntl.LOCK_NB)
            except BlockingIOError:
                return lock.read(200).strip() or "fleet command"
    except OSError:
        return None
    return None


@contextlib.contextmanager
def locked(out: Path, command: str) -> Iterator[None]:
    """Hold ``out``'s lock while ``command`` (``"fleet sweep"``) writes there; raise
    :class:`FolderBusy`, naming the holder, if another command holds it."""
    path = out / LOCK
    deadline = time.monotonic() + PATIENCE
    while True:
        lock = path.open("a+")
        if fcntl is None:
            break
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            lock.seek(0)
            name = lock.read(200).strip() or "fleet command"
            lock.close()
            if time.monotonic() < deadline:  # (perhaps a :func:`holder` probe, or a holder
                time.sleep(0.01)  # about to let go)
                continue
            raise FolderBusy(out, name) from None
        with contextlib.suppress(FileNotFoundError):
            if os.stat(path).st_ino == os.fstat(lock.fileno()).st_ino:
                break
        lock.close()  # (the file it locked was removed by its holder before: lock the new one)
    with contextlib.suppress(OSError):  # (who holds it is for the refusal line only)
        lock.truncate(0)
        lock.write(command)
        lock.flush()
    try:
        yield
    finally:
        path.unlink(missing_ok=True)  # (while still held: a command waiting on it tries again)
        lock.close()
