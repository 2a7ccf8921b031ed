"""Planned routes kept for reuse in bounded memory: plans are pure, so the cache may forget.

A plan is a function of the known obstacle map, the planner, its ends and (a detour) one cell
avoided. Maps are numbers: 0 knows nothing, 1 is the true map (full sensing), and
:func:`grown_map` numbers a map with one more cell, so that robots finding the same obstacles
share plans. The cache is ``(entries, grown, pool, meta)``: two hash tables probed over
:data:`WINDOW` slots and overwritten when full, and a ring of route cells new plans are
written into; a robot's held route says how to plan it again should the ring overwrite it.
"""

from __future__ import annotations

import numpy as np

from arp_agent.core.jit import jit
from arp_agent.core.planner import UNREACHABLE, plan
from arp_agent.core.record import record

ENTRY = record((np.int64, "map planner origin target length offset wrap"))
"""A plan: its map (-1: a free slot), planner and ends; its length (-1: no route) and where
its cells are in the ring, written in which round."""

GROWN = record((np.int64, "map cell number"))
"""A grown map: ``number`` is map ``map`` with ``cell`` added (``map`` -1: a free slot)."""

META = record((np.int64, "cursor wrap maps"))
"""The ring's next free cell and its rounds so far, and the map numbers given out."""

NOTHING_KNOWN, ALL_KNOWN = 0, 1
"""The maps every robot starts an episode on: bumping (Algorithm 1), or full sensing."""
WINDOW = 8
"""Slots a key may take in a table, from its hash on."""

Cache = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
"""``(entries, grown, pool, meta)``."""


def new_cache(n_cells: int) -> Cache:
    """An empty cache for a grid of ``n_cells``: tables of about 16 slots a cell (at most
    2**18) and a ring of 32 cells a cell (at least 2**16), so that a plan is seldom made
    twice, whatever the episode's length."""
    slots = 1 << max(12, min(18, (16 * n_cells - 1).bit_length()))
    entries = np.zeros(slots, ENTRY)
    entries["map"] = -1
    grown = np.zeros(slots, GROWN)
    grown["map"] = -1
    meta = np.zeros(1, META)
    meta[0]["maps"] = ALL_KNOWN + 1
    return entries, grown, np.zeros(max(1 << 16, 32 * n_cells), np.int32), meta


@jit
def _slot(a: int, b: int, c: int, d: int, slots: int) -> int:
    """Where a key's probe starts in a table of ``slots`` (a power of two)."""
    return ((a % 1000003) * 92821 + b * 68917 + c * 40503 + d * 17) % slots


@jit
def valid(meta: np.ndarray, offset: int, wrap: int, length: int) -> bool:
    """Whether a route written at ``offset`` in round ``wrap`` is still in the ring (one of
    no cells always is)."""
    now = meta[0]
    if length <= 0 or wrap == now["wrap"]:
        return True
    return wrap == now["wrap"] - 1 and offset >= now["cursor"]


@jit
def grown_map(cache: Cache, known: int, cell: int) -> int:
    """The number of map ``known`` with ``cell`` added."""
    grown, meta = cache[1], cache[3]
    slots = grown.size
    first = _slot(known, cell, 0, 0, slots)
    free = -1
    for k in range(WINDOW):
        at = (first + k) % slots
        if grown[at]["map"] == known and grown[at]["cell"] == cell:
            return grown[at]["number"]
        if free < 0 and grown[at]["map"] < 0:
            free = at
    if free < 0:
        free = first
    number = meta[0]["maps"]
    meta[0]["maps"] = number + 1
    grown[free]["map"], grown[free]["cell"], grown[free]["number"] = known, cell, number
    return number


@jit
def planned(
    cache: Cache, world: tuple, known: np.ndarray, key: tuple, avoid: int
) -> tuple[int, int, int]:
    """The plan ``key`` = ``(map, planner, origin, target)`` on the obstacles ``known`` (and
    ``avoid``, if not -1), from the cache or planned and kept: ``(length, offset, wrap)``,
    length -1 for no route."""
    entries, _, pool, meta = cache
    known_map, planner, origin, target = key
    slots = entries.size
    first = _slot(known_map, planner, origin, target, slots)
    free = -1
    for k in range(WINDOW):
        at = (first + k) % slots
        row = entries[at]
        same = row["map"] == known_map and row["planner"] == planner
        if same and row["origin"] == origin and row["target"] == target:
            if valid(meta, row["offset"], row["wrap"], row["length"]):
                return row["length"], row["offset"], row["wrap"]
            free = at
            break
        if free < 0 and (row["map"] < 0 or not valid(meta, row["offset"], row["wrap"], 1)):
            free = at
    if free < 0:
        free = first
    length, offset, wrap = plan_into(pool, meta, world, known, key, avoid)
    row = entries[free]
    row["map"], row["planner"], row["origin"], row["target"] = known_map, planner, origin, target
    row["length"], row["offset"], row["wrap"] = length, offset, wrap
    return length, offset, wrap


@jit
def plan_into(
    pool: np.ndarray, meta: np.ndarray, world: tuple, known: np.ndarray, key: tuple, avoid: int
) -> tuple[int, int, int]:
    """Plan ``key`` (see :func:`planned`) straight into the ring: ``(length, offset, wrap)``."""
    _, planner, origin, target = key
    n_cells = known.size
    now = meta[0]
    if now["cursor"] + n_cells > pool.size:  # a route never wraps round the ring's end
        now["wrap"] += 1
        now["cursor"] = 0
    offset = now["cursor"]
    was = False
    if avoid >= 0:
        was = known[avoid]
        known[avoid] = True  # (as an obstacle for this plan only)
    length = plan(origin, target, known, world, planner, pool[offset : offset + n_cells])
    if avoid >= 0:
        known[avoid] = was
    if length == UNREACHABLE:
        return -1, 0, now["wrap"]
    now["cursor"] = offset + length
    return length, offset, now["wrap"]
