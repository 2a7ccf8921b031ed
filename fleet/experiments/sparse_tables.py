"""QL tables in a checkpoint as their written states only.

For each state whose Q is not all zero a checkpoint keeps its table, its state index and its
values; reading puts them back into zero tables, bit for bit (a -0.0 is kept).
"""

from __future__ import annotations

import numpy as np


def to_sparse(tables: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``tables`` (m, *states, actions) as (positions, values): the (table, *state) of every
    state with a value whose bits are not zero, in C order, and that state's values."""
    written = tables.view(np.uint64).any(axis=-1)
    positions = np.argwhere(written).astype(np.int64)
    return positions, tables[written]


def to_dense(
    positions: np.ndarray, values: np.ndarray, count: int, shape: tuple[int, ...]
) -> np.ndarray:
    """The ``count`` tables of ``shape`` (*states, actions) that :func:`to_sparse` gave
    ``positions`` and ``values`` for; ``ValueError`` saying what does not fit."""
    *states, actions = shape
    if positions.ndim != 2 or positions.shape[1] != 1 + len(states) or positions.dtype.kind != "i":
        found = f"{positions.dtype.name} of shape {positions.shape}"
        raise ValueError(f"positions are {found}, not integers of shape (k, {1 + len(states)})")
    if values.shape != (len(positions), actions) or values.dtype.kind != "f":
        found = f"{values.dtype.name} of shape {values.shape}"
        raise ValueError(f"values are {found}, not floats of shape ({len(positions)}, {actions})")
    outside = (positions < 0) | (positions >= np.array([count, *states]))
    if outside.any():
        row = int(np.flatnonzero(outside.any(axis=1))[0])
        where, grid = positions[row].tolist(), "x".join(map(str, states))
        raise ValueError(f"position {where} is outside {count} table(s) of {grid} states")
    if len(np.unique(positions, axis=0)) != len(positions):
        raise ValueError("a state is listed twice")
    tables = np.zeros((count, *shape))
    tables[tuple(positions.T)] = values
    return tables
