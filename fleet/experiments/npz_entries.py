"""Named ``.npy`` entries of an ``.npz`` archive, each read only once its size is known.

``np.load`` reads an entry as large as its header claims, whatever it is. Here the zip
directory is read first; then an entry's ``.npy`` header alone (:meth:`NpzArchive.entry`),
which must agree with the size the zip directory declares for it, so that the caller can check
its dtype and shape before a byte of its data is read; then its data (:meth:`NpzArchive.read`),
allocating exactly what that header implies, the zip's CRC-32 of the entry checked at its end.
Whatever zipfile, zlib or numpy's header parser make of bytes that are not what they should be
is an :class:`NpzError` of one short line.
"""

from __future__ import annotations

import io
import math
import os
import warnings
import zipfile
import zlib
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import IO

import numpy as np

MAX_HEADER_BYTES = 10_000
"""The longest ``.npy`` header read: numpy's own default (``np.save`` writes about 128 bytes)."""

DEFLATE_RATIO = 1032
"""The most bytes deflate can give for one compressed byte (a 258-byte match coded in 2 bits):
an entry that declares more than this times its compressed size is damaged or crafted."""

CHUNK_BYTES = 1 << 20
"""Bytes decompressed at a time while reading data, so that reading needs little beyond the
array itself."""

_PLAIN_KINDS = "biufcmMSUV"
"""The dtype kinds of fixed-size items read as they are stored: no Python objects."""

_ZIP_START = b"PK\x03\x04"
"""How a zip archive (and so every ``.npz`` numpy writes) begins: its first member's header."""


class NpzError(Exception):
    """An archive or an entry that cannot be read; ``reason`` says why, in one short line."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


@dataclass(frozen=True)
class Entry:
    """One entry as its ``.npy`` header describes it, before its data are read."""

    name: str
    dtype: np.dtype
    shape: tuple[int, ...]
    fortran_order: bool
    offset: int
    """The member's bytes before the data: magic, header length and header."""
    info: zipfile.ZipInfo

    @property
    def nbytes(self) -> int:
        return math.prod(self.shape) * self.dtype.itemsize


class NpzArchive:
    """An ``.npz`` file open for reading: its entries' names, their headers, their data.

    Opening it reads the zip directory only: ``FileNotFoundError`` (or another ``OSError``) if
    the file cannot be opened, :class:`NpzError` if it is no zip archive or a damaged one. An
    entry is named as ``np.load`` names it, its member's name without ``.npy``."""

    def __init__(self, path: Path) -> None:
        self._file = open(path, "rb")  # (closed by close())
        try:
            self._size = os.fstat(self._file.fileno()).st_size
            self._zip, self._members = _directory(self._file)
        except BaseException:
            self._file.close()
            raise

    def __enter__(self) -> NpzArchive:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()

    def close(self) -> None:
        self._zip.close()
        self._file.close()

    @property
    def names(self) -> list[str]:
        """The entries' names, in the archive's order."""
        return list(self._members)

    def entry(self, name: str) -> Entry:
        """Entry ``name`` as its header describes it; its declared size checked, no data read."""
        info, what = self._members[name], f"entry {quoted(name)}"
        if info.compress_type not in (zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED):
            raise NpzError(f"damaged ({what} is compressed by zip method {info.compress_type})")
        if info.header_offset + info.compress_size > self._size:
            raise NpzError(f"damaged ({what} runs past the end of the file)")
        ratio = 1 if info.compress_type == zipfile.ZIP_STORED else DEFLATE_RATIO
        if info.file_size > ratio * info.compress_size:
            held = f"more than its {info.compress_size} compressed bytes can hold"
            raise NpzError(f"damaged ({what} declares {info.file_size} bytes, {held})")
        try:
            with self._zip.open(info) as member:
                shape, fortran_order, dtype, offset = _header(member)
        except Exception as exc:  # bytes from outside: whatever the parsers make of them
            raise NpzError(_damage(what, exc)) from None
        if dtype.hasobject:
            raise NpzError(f"{what} holds pickled Python objects, which are never loaded")
        if dtype.kind not in _PLAIN_KINDS or dtype.names is not None or dtype.subdtype:
            raise NpzError(f"{what} is of dtype {dtype}, not one of plain items")
        shape = tuple(int(n) for n in shape)
        if any(n < 0 for n in shape):
            raise NpzError(f"damaged ({what} has the shape {shape})")
        entry = Entry(name, dtype, shape, fortran_order, offset, info)
        if info.file_size != offset + entry.nbytes:
            implied = f"its .npy header implies {offset + entry.nbytes}"
            raise NpzError(f"damaged ({what} declares {info.file_size} bytes; {implied})")
        return entry

    def read(self, entry: Entry) -> np.ndarray:
        """``entry``'s array, as ``np.load`` gives it; its CRC-32 is checked."""
        what = f"entry {quoted(entry.name)}"
        try:
            # np.ndarray, as numpy's read_array: np.empty mishandles zero-width strings.
            array = np.ndarray(math.prod(entry.shape), dtype=entry.dtype)
        except MemoryError:
            raise NpzError(f"{what} needs {entry.nbytes} bytes, more than there are") from None
        try:
            with self._zip.open(entry.info) as member:
                _read_exactly(member, entry.offset)
                if entry.nbytes:
                    _fill(member, array.view(np.uint8))
                member.read()  # its end (no more bytes: the sizes agree), where the CRC is checked
            if entry.fortran_order:
                return array.reshape(entry.shape[::-1]).transpose()
            return array.reshape(entry.shape)
        except Exception as exc:  # bytes from outside: whatever zipfile and zlib make of them
            raise NpzError(_damage(what, exc)) from None


def _directory(file: IO[bytes]) -> tuple[zipfile.ZipFile, dict[str, zipfile.ZipInfo]]:
    start = file.read(len(_ZIP_START))
    file.seek(0)
    try:
        archive = zipfile.ZipFile(file)
    except Exception as exc:  # bytes from outside: whatever zipfile makes of them
        if start != _ZIP_START:
            raise NpzError("not an .npz archive") from None
        reason = f"its zip directory cannot be read: {_why(exc)}"
        raise NpzError(f"damaged or cut short ({reason})") from None
    members: dict[str, zipfile.ZipInfo] = {}
    for info in archive.infolist():
        name = info.filename.removesuffix(".npy")
        if name in members:
            archive.close()
            raise NpzError(f"damaged (entry {quoted(name)} appears twice)")
        members[name] = info
    return archive, members


def _header(member: IO[bytes]) -> tuple[tuple[int, ...], bool, np.dtype, int]:
    """The shape, order and dtype a member's ``.npy`` header gives, and the header's length;
    the header is read whole only once its length is known to be short."""
    fmt = np.lib.format
    magic = _read_exactly(member, fmt.MAGIC_LEN)
    version = fmt.read_magic(io.BytesIO(magic))
    if version not in ((1, 0), (2, 0)):  # (3.0: only for non-Latin-1 field names)
        raise ValueError(f".npy version {version[0]}.{version[1]}")
    prefix = _read_exactly(member, 2 if version == (1, 0) else 4)
    length = int.from_bytes(prefix, "little")
    if length > MAX_HEADER_BYTES:
        raise ValueError(f"a header of {length} bytes")
    text = _read_exactly(member, length)
    parse = fmt.read_array_header_1_0 if version == (1, 0) else fmt.read_array_header_2_0
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a header numpy has to mend (Python 2's) is not ours
        shape, fortran_order, dtype = parse(io.BytesIO(prefix + text), MAX_HEADER_BYTES)
    return shape, fortran_order, dtype, len(magic) + len(prefix) + length


def _read_exactly(member: IO[bytes], size: int) -> bytes:
    data = member.read(size)
    if len(data) != size:
        raise EOFError(f"{len(data)} of {size} bytes")
    return data


def _fill(member: IO[bytes], buffer: np.ndarray) -> None:
    """``buffer`` (bytes) filled from ``member``, a chunk at a time."""
    filled = 0
    while filled < len(buffer):
        chunk = member.read(min(CHUNK_BYTES, len(buffer) - filled))
        if not chunk:
            raise EOFError(f"{filled} of {len(buffer)} bytes")
        buffer[filled : filled + len(chunk)] = np.frombuffer(chunk, np.uint8)
        filled += len(chunk)


def _damage(what: str, exc: Exception) -> str:
    """The reason for ``exc``, raised reading an entry (``what``)."""
    if isinstance(exc, zlib.error):
        return f"damaged (the compressed data of {what} are corrupt)"
    if isinstance(exc, zipfile.BadZipFile) and "CRC" in str(exc):
        return f"damaged ({what} fails its CRC-32 check)"
    if isinstance(exc, EOFError):
        return f"damaged ({what} ends early)"
    return f"damaged ({what} cannot be read: {_why(exc)})"


def _why(exc: BaseException) -> str:
    text = " ".join(str(exc).split()) or type(exc).__name__
    return text if len(text) <= 80 else text[:77] + "..."


def quoted(name: str) -> str:
    """A name read from a file, as a line may show it: quoted, escaped, 40 characters at most."""
    return repr(name if len(name) <= 40 else name[:37] + "...")
