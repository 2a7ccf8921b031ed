"""The compiled planner against :class:`~arp_agent.planner.Planner`, route for route."""

from __future__ import annotations

import numpy as np
import pytest
from arp_agent.planner import Planner
from hypothesis import given, settings
from hypothesis import strategies as st

from arp_agent import compiled_episodes
from arp_agent.config import ApfConfig

pytestmark = pytest.mark.skipif(
    compiled_episodes.load_compiled() is None, reason="numba is not installed"
)
from arp_agent import compiled_loop  # noqa: E402
from arp_agent import compiled_planner as compiled  # noqa: E402


def both(planner: Planner, start, goal, known: frozenset):
    size = planner.size
    mask = np.zeros(size * size, dtype=np.bool_)
    for x, y in known:
        mask[x * size + y] = True
    out = np.empty(size * size, dtype=np.int64)
    arrays = planner.compiled_arrays(compiled_loop)
    first, last = start[0] * size + start[1], goal[0] * size + goal[1]
    length = arrays.plan(first, last, mask, out)
    if length == compiled.DEAR_FIELD:  # the Python planner's kept field, passed in
        length = arrays.plan(first, last, mask, out, np.asarray(planner._field(known, goal)))
    expected = planner.plan(start, goal, known)
    return length, out[: max(length, 0)].tolist(), expected


@st.composite
def maps(draw):
    size = draw(st.integers(2, 9))
    cell = st.tuples(st.integers(0, size - 1), st.integers(0, size - 1))
    known = draw(st.frozensets(cell, max_size=size * size // 2))
    return size, draw(cell), draw(cell), known


@settings(max_examples=400, deadline=None)
@given(
    case=maps(), method=st.sampled_from(["apf", "shortest"]), rho0=st.sampled_from([0.5, 2.0, 3.5])
)
def test_routes_are_the_planners(case, method, rho0):
    size, start, goal, known = case
    planner = Planner(size, ApfConfig(rho0=rho0), method, compiled=False)
    length, route, expected = both(planner, start, goal, known)
    if length == compiled.NEAR_TIE:  # the loop asks Python for these
        return
    if expected is None:
        assert length == compiled.UNREACHABLE
    else:
        assert route == [x * size + y for x, y in expected]


def test_a_near_tie_is_left_to_python():
    """(1, 0) towards (1, 2) between obstacles at (0, 1) and (2, 1), with a reach of 4: the
    walk's neighbours (0, 0) and (2, 0) score the same but for float noise (their repulsions
    are subtracted in other orders), where the Python walk compares them rounded."""
    planner = Planner(3, ApfConfig(rho0=4.0), "apf", compiled=False)
    length, _, expected = both(planner, (1, 0), (1, 2), frozenset({(0, 1), (2, 1)}))
    assert length == compiled.NEAR_TIE
    assert expected == [(1, 1), (1, 2)]


def test_a_planner_pickled_before_the_compiled_planner_plans_on():
    """A planner whose state has neither ``use_compiled`` nor ``_compiled`` (pickled before
    they were added) finds the compiled planner when it first plans."""
    import pickle

    planner = Planner(5, ApfConfig())
    state = planner.__getstate__()
    del state["use_compiled"], state["_compiled"]
    old = Planner.__new__(Planner)
    old.__dict__.update(state)
    assert old.plan((0, 0), (4, 4), frozenset({(1, 1)})) == planner.plan(
        (0, 0), (4, 4), frozenset({(1, 1)})
    )
    assert old.compiled is not None
    copy = pickle.loads(pickle.dumps(old))
    assert copy.plan((0, 4), (4, 0), frozenset()) == planner.plan((0, 4), (4, 0), frozenset())


def test_a_dear_field_is_the_python_planners():
    """A long reach over many obstacles: the compiled planner asks for the field instead of
    working it out, and plans with the one the Python planner keeps."""
    planner = Planner(12, ApfConfig(rho0=6.0), "apf", compiled=False)
    known = frozenset((x, y) for x in range(1, 11) for y in range(1, 11, 3))  # 40 obstacles
    size = 12
    mask = np.zeros(size * size, dtype=np.bool_)
    for x, y in known:
        mask[x * size + y] = True
    arrays = planner.compiled_arrays(compiled_loop)
    out = np.empty(size * size, dtype=np.int64)
    assert arrays.plan(0, size * size - 1, mask, out) == compiled.DEAR_FIELD
    length, route, expected = both(planner, (0, 0), (11, 11), known)
    assert length == len(expected)
    assert route == [x * size + y for x, y in expected]
    assert Planner(12, ApfConfig(rho0=6.0)).plan((0, 0), (11, 11), known) == expected


def test_numba_is_loaded_once_python_planning_has_cost_as_much():
    """In a fresh process: a few plans stay in Python and import no numba; once Python's
    plans have taken START_SECONDS, the next plan loads the compiled planner."""
    import subprocess
    import sys
    from pathlib import Path

    script = (
        "import sys\n"
        "from arp_agent.config import ApfConfig\n"
        "from arp_agent.planner import Planner\n"
        "from arp_agent import compiled_routes\n"
        "planner = Planner(10, ApfConfig())\n"
        "first = planner.plan((0, 0), (9, 9), frozenset({(5, 5)}))\n"
        "before = 'numba' in sys.modules\n"
        "compiled_routes.planned_in_python(compiled_routes.START_SECONDS)\n"
        "second = planner.plan((0, 1), (9, 9), frozenset({(5, 5)}))\n"
        "print(before, 'numba' in sys.modules, planner.compiled is not None)\n"
        "reference = Planner(10, ApfConfig(), compiled=False)\n"
        "assert first == reference.plan((0, 0), (9, 9), frozenset({(5, 5)}))\n"
        "assert second == reference.plan((0, 1), (9, 9), frozenset({(5, 5)}))\n"
    )
    root = Path(__file__).resolve().parents[1]
    done = subprocess.run([sys.executable, "-c", script], cwd=root, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["False", "True", "True"]
