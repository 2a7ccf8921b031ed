"""A command's output folder while the command writes it (:meth:`OutputFolder.open`): locked
against a second writer, and marked by an ``INCOMPLETE`` file from before its first file until
the command is done, so a folder a command left half-written says so whatever stopped it (a
signal, a full disk, a kill); a stop it sees rewrites the marker with what it wrote and how
to go on."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path

from fleet.outputs import atomic
from fleet.outputs.lock import locked

INCOMPLETE = "INCOMPLETE"
"""The marker of a folder a command has not finished writing."""


@dataclass
class OutputFolder:
    """What a command wrote into ``path`` so far; :meth:`stopped` says it stopped early."""

    path: Path
    command: str
    """``"fleet run"``: who writes here."""
    go_on: str = "run the command again"
    """How to complete the folder, for the marker (``"fleet sweep FILE --resume"``)."""
    written: list[Path] = field(default_factory=list)
    """Files written whole by this command, in order (each named once)."""
    marked: bool = False
    """Whether :meth:`stopped` was called."""

    @property
    def marker(self) -> Path:
        return self.path / INCOMPLETE

    def _wrote(self, path: Path) -> None:
        if path not in self.written and path != self.marker:
            self.written.append(path)

    def left(self) -> str:
        """What the command left in the folder, for its closing line."""
        if not self.written:
            return "nothing was written"
        names = [_name(path, self.path) for path in self.written]
        shown = ", ".join(names[:4]) + (f" and {len(names) - 4} more" if len(names) > 4 else "")
        return f"wrote {shown} ({self.marker} says so)"

    def stopped(self, why: str) -> None:
        """Say in the marker that the command stopped before it was done, ``why``, what it
        wrote and how to go on. Best effort: a full disk may refuse even that (the marker
        written at the start stays)."""
        self.marked = True
        if self.written:
            written = ", ".join(_name(path, self.path) for path in self.written)
            lines = [
                f"{self.command} stopped before it was done ({why}), {_now()}.",
                f"Written whole before it stopped: {written}.",
                f"To complete this folder: {self.go_on}.",
            ]
            with contextlib.suppress(OSError):
                atomic.write_text(self.marker, "\n".join(lines) + "\n")

    @contextlib.contextmanager
    def open(self) -> Iterator[OutputFolder]:
        """The folder (made if missing) locked for :attr:`command` and marked incomplete while
        the block writes it, the files written recorded. A block that ends normally takes the
        marker away, unless it called :meth:`stopped`; one that raises leaves it, saying why.
        A command that wrote nothing leaves the folder as it found it. Raises
        :class:`~fleet.outputs.lock.FolderBusy` if another command holds the folder."""
        made = [folder for folder in (self.path, *self.path.parents) if not folder.exists()]
        self.path.mkdir(parents=True, exist_ok=True)
        self.written, self.marked = [], False
        try:
            with locked(self.path, self.command):
                earlier = _text(self.marker)
                started = f"{self.command} started writing here {_now()} and has not finished"
                atomic.write_text(self.marker, f"{started}.\nTo complete it: {self.go_on}.\n")
                stop_listening = atomic.listen(self._wrote)
                try:
                    yield self
                except BaseException as exc:
                    if not self.marked:
                        self.stopped(_why(exc))
                    raise
                finally:
                    stop_listening()
                    if not self.written:  # (as found: an earlier stop's marker stays)
                        _restore(self.marker, earlier)
                    elif not self.marked:
                        self.marker.unlink(missing_ok=True)
        finally:
            for folder in made if not self.written else ():  # (deepest first)
                with contextlib.suppress(OSError):  # (something else wrote there)
                    folder.rmdir()


def _text(path: Path) -> str | None:
    try:
        return path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError):
        return None


def _restore(path: Path, text: str | None) -> None:
    with contextlib.suppress(OSError):
        if text is None:
            path.unlink(missing_ok=True)
        else:
            atomic.write_text(path, text)


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


def _why(exc: BaseException) -> str:
    if isinstance(exc, KeyboardInterrupt):
        return str(exc) or "interrupted"
    return " ".join(str(exc).split()) or type(exc).__name__


def _name(path: Path, folder: Path) -> str:
    try:
        return str(path.relative_to(folder))
    except ValueError:
        return str(path)
