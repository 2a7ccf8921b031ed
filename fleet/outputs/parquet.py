"""A table as Parquet (``--format parquet``): a finished CSV table written again beside it,
typed, for tools that read Parquet. The CSV stays the record (a sweep's is appended to and
resumed from); the ``.parquet`` is made from it once it is complete, whole or not at all.

Each column is one type: ``int64``, ``float64``, ``bool`` or ``string``, as the writer declares
it, else as its values are (whole numbers, as text past the int64 range; numbers;
``True``/``False``; text); an empty field, a missing value (a NaN in the CSV), is a null.
"""

from __future__ import annotations

import csv
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Literal

from fleet.outputs.atomic import replaced

Kind = Literal["int", "float", "bool", "str"]

FORMATS = ("csv", "parquet")
"""The ``--format`` choices: ``parquet`` writes each table as CSV and as Parquet."""

INSTALL = "pip install 'arp-fleet[parquet]'"

_INT = re.compile(r"[+-]?\d+")
_BOOLS = {"True": True, "False": False, "true": True, "false": False}


def parquet_problem(option: str = "--format parquet") -> str | None:
    """The one line refusing ``option`` when pyarrow cannot be imported; None if it can."""
    try:
        import pyarrow.parquet  # noqa: F401  (pyarrow with it)
    except ImportError:
        return f"{option} needs pyarrow, which is not installed: {INSTALL}"
    return None


def write_parquet(csv_path: Path, kinds: Mapping[str, Kind] | None = None) -> Path:
    """Write the CSV table at ``csv_path`` (a header, then rows) as ``.parquet`` beside it,
    whole (:func:`~fleet.outputs.atomic.replaced`); ``kinds``: the type of the columns that
    their values do not tell (a float column whose values are all whole). Returns its path."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    with csv_path.open(newline="", encoding="utf-8") as file:
        header, *rows = list(csv.reader(file))
    types = {"int": pa.int64(), "float": pa.float64(), "bool": pa.bool_(), "str": pa.string()}
    arrays = []
    for j, name in enumerate(header):
        texts = [row[j] for row in rows]
        kind = (kinds or {}).get(name) or kind_of(texts)
        arrays.append(pa.array([value(text, kind) for text in texts], type=types[kind]))
    path = csv_path.with_suffix(".parquet")
    with replaced(path) as temporary:
        pq.write_table(pa.Table.from_arrays(arrays, names=header), temporary)
    return path


def kind_of(texts: list[str]) -> Kind:
    """The type of a column of CSV fields (empty ones left out; none at all: text)."""
    given = [text for text in texts if text != ""]
    if not given:
        return "str"
    if all(text in _BOOLS for text in given):
        return "bool"
    if all(_INT.fullmatch(text) for text in given):  # (past int64: the text, exact)
        return "int" if all(-(2**63) <= int(text) < 2**63 for text in given) else "str"
    try:
        for text in given:
            float(text)
    except ValueError:
        return "str"
    return "float"


def value(text: str, kind: Kind) -> object:
    """A CSV field as a value of ``kind``; the empty field as None (a null)."""
    if text == "":
        return None
    if kind == "int":
        return int(text)
    if kind == "float":
        return float(text)
    if kind == "bool":
        return _BOOLS[text]
    return text
