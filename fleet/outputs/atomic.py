"""Files written whole or not at all: each is written to a temporary file beside it, flushed to
the disk, then renamed over the target, so a stop (Ctrl-C, a full disk, a kill) leaves the old
file or none, never half of one, and no temporary file behind."""

from __future__ import annotations

import contextlib
import os
import secrets
from collections.abc import Callable, Iterator
from contextvars import ContextVar
from pathlib import Path


class WriteFailed(OSError):
    """Writing ``path`` failed (a full disk, no permission): the one line a command prints."""

    def __init__(self, path: Path, cause: OSError) -> None:
        super().__init__(cause.errno, cause.strerror or str(cause), str(path))
        self.path = path

    def __str__(self) -> str:
        reason = (self.strerror or "cannot write").lower()
        return f"{reason} writing {self.path}"


_listeners: ContextVar[tuple[Callable[[Path], None], ...]] = ContextVar("listeners", default=())
"""Called with each file written, while an :class:`~fleet.outputs.folder.OutputFolder` is open
(it tells what a stop left behind), without every writer passing the folder along."""


def listen(callback: Callable[[Path], None]) -> Callable[[], None]:
    """Have ``callback`` told of every file written from now; returns the call that stops it."""
    token = _listeners.set((*_listeners.get(), callback))
    return lambda: _listeners.reset(token)


def wrote(path: Path) -> None:
    """Tell the listeners that ``path`` was written (whole)."""
    for callback in _listeners.get():
        callback(path)


@contextlib.contextmanager
def replaced(path: Path) -> Iterator[Path]:
    """A temporary path beside ``path`` to write; renamed over ``path`` when the block ends
    normally, removed when it raises. A failed write is raised as :class:`WriteFailed`."""
    path = Path(path)
    temporary = _new_beside(path)
    try:
        yield temporary
        with temporary.open("rb+") as file:  # on the disk before it takes the name
            os.fsync(file.fileno())
        os.replace(temporary, path)
    except OSError as exc:
        temporary.unlink(missing_ok=True)
        raise exc if isinstance(exc, WriteFailed) else WriteFailed(path, exc) from None
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise
    wrote(path)


def _new_beside(path: Path) -> Path:
    """A new empty file beside ``path``, made with the permissions ``path`` would get (the
    umask's), its name keeping the suffix (matplotlib and Pillow choose the format by it)."""
    while True:
        temporary = path.with_name(f".{path.stem}.{secrets.token_hex(4)}.partial{path.suffix}")
        try:
            os.close(os.open(temporary, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
        except FileExistsError:
            continue
        except OSError as exc:
            raise WriteFailed(path, exc) from None
        return temporary


def write_bytes(path: Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` whole (:func:`replaced`); return the path."""
    with replaced(path) as temporary:
        temporary.write_bytes(data)
    return path


def write_text(path: Path, text: str) -> Path:
    """Write ``text`` (UTF-8, newlines as given) to ``path`` whole; return the path."""
    return write_bytes(path, text.encode("utf-8"))
