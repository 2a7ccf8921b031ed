"""Reading the files a command is given, with the same problem lines for every file; light on
imports, so the command line checks its paths with it before loading the schema."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

IS_A_FOLDER = "is a folder, not a file"
"""What a command says of a folder given where a file was asked for."""


def read_text(path: str | Path, name: str, error: Callable[[list[str]], Exception]) -> str:
    """The UTF-8 text of the file at ``path``, or ``error`` (made from its one problem line,
    which names the file ``name``) raised to say why it cannot be read."""
    try:
        return Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise error([f"{name}: no such file"]) from None
    except IsADirectoryError:
        raise error([f"{name}: {IS_A_FOLDER}"]) from None
    except UnicodeDecodeError as exc:
        raise error([f"{name}: not UTF-8 text ({exc.reason} at byte {exc.start})"]) from None
    except OSError as exc:
        raise error([f"{name}: cannot read the file: {exc.strerror or exc}"]) from None


def missing_file(path: str | Path) -> list[str]:
    """The problem of a path that is no file (a folder, or nothing there), or none."""
    if Path(path).is_dir():
        return [f"{path}: {IS_A_FOLDER}"]
    return [] if Path(path).is_file() else [f"{path}: no such file"]
