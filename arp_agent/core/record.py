"""The core's records: numpy structured dtypes, their fields named, one type per group."""

from __future__ import annotations

import numpy as np


def record(*groups: tuple[type, str] | tuple[type, str, tuple[int, ...]]) -> np.dtype:
    """A structured dtype from groups of ``(type, "names separated by spaces"[, shape])``."""
    fields = []
    for kind, names, *shape in groups:
        fields += [(name, kind, shape[0] if shape else ()) for name in names.split()]
    return np.dtype(fields)
