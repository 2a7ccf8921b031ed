"""A field is the same whether the repelled cells come from the per-grid table or are worked
out per field (the way a large grid with a long rho0 goes, to keep memory bounded)."""

from __future__ import annotations

import arp_agent.fields as fields
import numpy as np
import pytest
from arp_agent.fields import FieldMaker
from hypothesis import given, settings
from hypothesis import strategies as st


@st.composite
def cases(draw: st.DrawFn) -> tuple[int, float, tuple[int, int], np.ndarray]:
    size = draw(st.integers(1, 14))
    rho0 = draw(st.sampled_from([0.5, 1.0, 2.0, 3.5, 9.0]))
    goal = (draw(st.integers(0, size - 1)), draw(st.integers(0, size - 1)))
    cells = draw(st.sets(st.integers(0, size * size - 1), max_size=size * size))
    return size, rho0, goal, np.array(sorted(cells), dtype=np.int64)


@settings(max_examples=300, deadline=None)
@given(cases())
def test_the_table_and_the_rows_worked_out_give_the_same_field(case) -> None:
    size, rho0, goal, obstacles = case
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(fields, "TABLE_LIMIT", 0)
        untabled = FieldMaker(size, 2.3, 61.5, rho0)
    tabled = FieldMaker(size, 2.3, 61.5, rho0)
    assert tabled._repelled is not None and untabled._repelled is None
    np.testing.assert_array_equal(tabled.scores(goal, obstacles), untabled.scores(goal, obstacles))


def test_a_table_too_large_is_not_made() -> None:
    assert FieldMaker(64, 2.3, 61.5, 2.0)._repelled is not None
    assert FieldMaker(256, 2.3, 61.5, 10.0)._repelled is None  # 65,536 cells x 308 offsets
