"""Charge models: levels and ticks to full, computed by hand, and their consistency."""

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from stations import CcCvCharge, InstantCharge, LinearCharge, make_charge_model


def test_instant_is_full_in_zero_ticks():
    model = InstantCharge()
    assert model.charge(20.0, 0) == 100.0
    assert model.charge(0.0, 5, capacity=50.0) == 50.0
    assert model.ticks_to_full(20.0) == 0
    assert model.ticks_to_full(100.0) == 0


def test_linear_from_20_at_10_per_tick_takes_8_ticks():
    model = LinearCharge(10.0)
    assert [model.charge(20.0, t) for t in range(10)] == [
        20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0, 90.0, 100.0, 100.0,
    ]  # fmt: skip
    assert model.ticks_to_full(20.0) == 8
    assert model.ticks_to_full(25.0) == 8  # 7.5 ticks, rounded up
    assert model.ticks_to_full(100.0) == 0


def test_linear_with_an_infinite_rate_is_instant():
    model = LinearCharge(math.inf)
    assert model.charge(20.0, 0) == 100.0
    assert model.ticks_to_full(20.0) == 0


def test_cccv_fast_to_the_knee_then_slow():
    # 20 -> 80 at 10 %/tick: 6 ticks; 80 -> 100 at 2 %/tick: 10 ticks; 16 in all.
    model = CcCvCharge(fast_rate=10.0, slow_rate=2.0, knee=80.0)
    assert model.ticks_to_full(20.0) == 16
    assert model.charge(20.0, 6) == 80.0
    assert model.charge(20.0, 7) == 82.0
    assert model.charge(20.0, 15) == 98.0
    assert model.charge(20.0, 16) == 100.0
    assert model.ticks_to_full(80.0) == 10
    assert model.ticks_to_full(90.0) == 5


def test_cccv_tick_across_the_knee_is_split():
    # From 75: half a tick at 10 reaches 80, the other half at 2 adds 1.
    model = CcCvCharge(10.0, 2.0)
    assert model.charge(75.0, 1) == 81.0
    assert model.ticks_to_full(75.0) == 11  # 0.5 + 10 = 10.5 ticks


def test_cccv_knee_above_the_capacity_is_linear():
    model = CcCvCharge(10.0, 2.0, knee=80.0)
    assert model.ticks_to_full(20.0, capacity=60.0) == 4
    assert model.charge(20.0, 4, capacity=60.0) == 60.0


def test_floating_point_does_not_add_a_tick():
    # (100 - 70.7) / 0.1 is 292.99999999999994 or so in floats: still 293 ticks.
    model = LinearCharge(0.1)
    assert model.ticks_to_full(70.7) == 293
    assert model.charge(70.7, 293) == 100.0
    assert model.charge(70.7, 292) < 100.0


def test_any_shortfall_takes_a_tick_unless_instant():
    level = 100.0 - 1e-14
    assert LinearCharge(7.5).ticks_to_full(level) == 1
    assert LinearCharge(7.5).charge(level, 0) == level
    assert LinearCharge(math.inf).ticks_to_full(level) == 0


@pytest.mark.parametrize(
    ("build", "message"),
    [
        (lambda: LinearCharge(-1), '"rate" must be > 0, got -1.'),
        (lambda: LinearCharge(0), '"rate" must be > 0, got 0.'),
        (lambda: LinearCharge(math.nan), '"rate" must be > 0, got nan.'),
        (lambda: CcCvCharge(0, 1), '"fast_rate" must be > 0, got 0.'),
        (lambda: CcCvCharge(10, -2), '"slow_rate" must be > 0, got -2.'),
        (lambda: CcCvCharge(2, 10), '"slow_rate" must be <= "fast_rate" (2), got 10.'),
        (lambda: CcCvCharge(10, 2, knee=-5), '"knee" must be >= 0 and finite, got -5.'),
        (lambda: make_charge_model("solar"), "unknown charge model \"name\": 'solar'"),
    ],
)
def test_bad_parameters_are_named(build, message):
    with pytest.raises(ValueError) as info:
        build()
    assert message in str(info.value)


@pytest.mark.parametrize(
    ("call", "word"),
    [
        (lambda m: m.charge(-1.0, 1), '"level" must be in [0, 100.0], got -1.0.'),
        (lambda m: m.charge(101.0, 1), '"level" must be in [0, 100.0], got 101.0.'),
        (lambda m: m.charge(50.0, -1), '"ticks" must be >= 0, got -1.'),
        (lambda m: m.ticks_to_full(50.0, capacity=0), '"capacity" must be > 0, got 0.'),
    ],
)
@pytest.mark.parametrize("model", [InstantCharge(), LinearCharge(5), CcCvCharge(10, 2)])
def test_bad_arguments_are_named(model, call, word):
    with pytest.raises(ValueError) as info:
        call(model)
    assert word in str(info.value)


def test_factory_builds_each_model():
    assert make_charge_model("instant") == InstantCharge()
    assert make_charge_model("linear", rate=5) == LinearCharge(5)
    assert make_charge_model("cccv", fast_rate=10, slow_rate=2, knee=70) == CcCvCharge(10, 2, 70)
    with pytest.raises(TypeError):
        make_charge_model("linear", speed=5)


RATES = st.floats(0.5, 60)
MODELS = st.one_of(
    st.just(InstantCharge()),
    st.builds(LinearCharge, RATES),
    st.builds(
        lambda fast, share, knee: CcCvCharge(fast, fast * share, knee),
        RATES,
        st.floats(0.1, 1),
        st.floats(0, 120),
    ),
)


@settings(max_examples=60, deadline=None)
@given(model=MODELS, level=st.floats(0, 100), split=st.integers(0, 40))
def test_ticks_to_full_is_exact_and_pieces_add_up(model, level, split):
    n = model.ticks_to_full(level)
    assert model.charge(level, n) == 100.0
    if n > 0:
        assert model.charge(level, n - 1) < 100.0
    # Charging never goes down, and charging in two pieces equals charging at once.
    levels = [model.charge(level, t) for t in range(n + 2)]
    assert levels == sorted(levels)
    first = model.charge(level, split)
    assert model.charge(first, n) == pytest.approx(model.charge(level, split + n), abs=1e-6)


@settings(max_examples=300, deadline=None)
@given(
    rate=st.one_of(st.floats(1e-3, 1e3), st.just(math.inf)),
    capacity=st.floats(1e-3, 1e4),
    share=st.floats(0, 1),
    ticks=st.one_of(st.integers(0, 400), st.floats(0, 400)),
)
def test_linear_is_the_taper_with_one_rate_bit_for_bit(rate, capacity, share, ticks):
    # LinearCharge writes out the two-rate taper with both rates equal and the knee at the
    # capacity: every answer must be the taper's, to the last bit.
    level = capacity * share
    linear, taper = LinearCharge(rate), CcCvCharge(rate, rate, knee=capacity)
    assert linear.charge(level, ticks, capacity) == taper.charge(level, ticks, capacity)
    assert linear.ticks_to_full(level, capacity) == taper.ticks_to_full(level, capacity)
    full = linear.ticks_to_full(level, capacity)
    for t in (full - 1, full, full + 1):
        if t >= 0:
            assert linear.charge(level, t, capacity) == taper.charge(level, t, capacity)
