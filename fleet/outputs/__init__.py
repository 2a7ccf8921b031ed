"""Writing a command's output folder safely: every file whole or not at all
(:mod:`~fleet.outputs.atomic`), rows appended whole (:mod:`~fleet.outputs.appending`), one
writer per folder (:mod:`~fleet.outputs.lock`), and a folder left half-written marked so
(:mod:`~fleet.outputs.folder`)."""

from fleet.outputs.appending import LineFile
from fleet.outputs.atomic import WriteFailed, replaced, write_bytes, write_text
from fleet.outputs.folder import INCOMPLETE, OutputFolder
from fleet.outputs.lock import LOCK, FolderBusy

__all__ = [
    "INCOMPLETE",
    "LOCK",
    "FolderBusy",
    "LineFile",
    "OutputFolder",
    "WriteFailed",
    "replaced",
    "write_bytes",
    "write_text",
]
