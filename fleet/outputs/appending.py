"""A file that grows a line at a time (a sweep's results, a learning curve): each write goes
to the disk whole, unbuffered, and one that fails part-way is cut back off, so the file never
ends in half a line."""

from __future__ import annotations

import os
from pathlib import Path
from types import TracebackType

from fleet.outputs.atomic import WriteFailed, wrote


class LineFile:
    """``path`` opened to append whole lines (``mode="w"``: emptied first)."""

    def __init__(self, path: Path, mode: str = "a") -> None:
        if mode not in ("a", "w"):
            raise ValueError(f"mode must be 'a' or 'w', got {mode!r}")
        self.path = Path(path)
        flags = os.O_WRONLY | os.O_CREAT | (os.O_APPEND if mode == "a" else os.O_TRUNC)
        try:
            self._fd: int | None = os.open(self.path, flags, 0o666)
        except OSError as exc:
            raise WriteFailed(self.path, exc) from None

    def size(self) -> int:
        """Bytes in the file now."""
        assert self._fd is not None, "closed"
        return os.fstat(self._fd).st_size

    def write(self, text: str) -> None:
        """Append ``text`` (whole lines, with their newlines); on a failure the file is cut
        back to where it was and :class:`WriteFailed` raised."""
        assert self._fd is not None, "closed"
        data = memoryview(text.encode("utf-8"))
        before = self.size()
        try:
            while data:
                data = data[os.write(self._fd, data) :]
        except BaseException as exc:  # (a full disk, or a signal between two writes)
            try:
                os.ftruncate(self._fd, before)  # (a full disk still allows shrinking)
            except OSError:
                pass  # (a reader cuts a last line without its newline)
            if isinstance(exc, OSError):
                raise WriteFailed(self.path, exc) from None
            raise

    def close(self) -> None:
        """Close the file (once), telling the listeners it was written."""
        if self._fd is not None:
            fd, self._fd = self._fd, None
            os.close(fd)
            wrote(self.path)

    def __enter__(self) -> LineFile:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        value: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()
