"""Uniforms drawn ahead in blocks (:class:`~arp_agent.policies.draws.Draws`) are the numbers,
and leave the generator where, one ``rng.random`` call per decision would."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from arp_agent.config import AgentConfig, FuzzyConfig
from arp_agent.core.decisions import LEARNER
from arp_agent.core.fuzzy import firing
from arp_agent.core.world_arrays import rule_sets
from arp_agent.policies.base import Percept
from arp_agent.policies.draws import Draws
from arp_agent.policies.factory import make_policy

PERCEPT = Percept(55.0, 40.0, 70.0, False, 1.8245)


class SmallBlocks(Draws):
    """Many refills, and takes across the ends of blocks."""

    BLOCK = 16


BIT_GENERATORS = [np.random.PCG64, np.random.PCG64DXSM, np.random.MT19937, np.random.SFC64]


def learner() -> np.ndarray:
    """A decision maker's record: its ``drawn`` counts the uniforms taken from the block."""
    return np.zeros(1, LEARNER)


def taken(draws: Draws, me: np.ndarray, count: int) -> list[float]:
    """What a decision taking ``count`` uniforms from the block gets (as the compiled
    decisions take them: from ``drawn`` on)."""
    at = int(me[0]["drawn"])
    assert len(draws.block) - at >= count
    me[0]["drawn"] = at + count
    return draws.block[at : at + count].tolist()


def same_state(a: object, b: object) -> bool:
    """Generator states are equal (MT19937's holds an array)."""
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(same_state(a[k], b[k]) for k in a)
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return bool(np.array_equal(a, b))
    return a == b


operations = st.one_of(
    st.tuples(st.just("take"), st.integers(0, 20)),  # one decision: ensure, then take
    st.tuples(st.just("one"), st.just(1)),  # the random policy's one draw: random() itself
    st.tuples(st.just("rng"), st.just(0)),  # the generator read mid-block (a checkpoint)
    st.tuples(  # the single robot's loop: decisions until fewer than `each` are left
        st.just("loop"), st.integers(1, 20), st.lists(st.integers(0, 20), max_size=40)
    ),
)


@settings(max_examples=60, deadline=None)
@given(
    st.sampled_from(BIT_GENERATORS),
    st.integers(0, 2**32),
    st.lists(operations, max_size=120),
    st.integers(0, 2),
)
def test_blocks_are_the_calls_and_leave_the_generator_where_they_would(
    bit_generator, seed, script, halves
):
    ours, reference = (np.random.Generator(bit_generator(seed)) for _ in range(2))
    # A 32-bit draw keeps half of a 64-bit output for the next one; the next uses it and
    # leaves it behind, stale: both are part of the state.
    for _ in range(halves):
        ours.integers(0, 10, dtype=np.uint32)
        reference.integers(0, 10, dtype=np.uint32)
    me = learner()
    draws = SmallBlocks(ours, me)
    for kind, count, *rest in script:
        if kind == "take":
            draws.ensure(count)
            assert taken(draws, me, count) == reference.random(count).tolist()
        elif kind == "one":
            draws.ensure(1)
            assert taken(draws, me, 1) == [reference.random()]
        elif kind == "rng":
            assert same_state(draws.rng.bit_generator.state, reference.bit_generator.state)
        else:
            draws.ensure(count)
            draws.taken_elsewhere()
            for k in rest[0]:
                if len(draws.block) - int(me[0]["drawn"]) < count:
                    break
                k = min(k, count)
                assert taken(draws, me, k) == reference.random(k).tolist()
    draws.sync()
    assert same_state(ours.bit_generator.state, reference.bit_generator.state)
    assert ours.integers(0, 2**32, dtype=np.uint32) == reference.integers(0, 2**32, dtype=np.uint32)
    draws.ensure(3)
    assert taken(draws, me, 3) == reference.random(3).tolist()


def test_a_take_larger_than_a_block():
    ours, reference = np.random.default_rng(1), np.random.default_rng(1)
    me = learner()
    draws = Draws(ours, me)
    draws.ensure(5)
    assert taken(draws, me, 5) == reference.random(5).tolist()
    draws.ensure(3 * Draws.BLOCK)
    assert len(draws.block) - int(me[0]["drawn"]) >= 3 * Draws.BLOCK
    assert taken(draws, me, 3 * Draws.BLOCK) == reference.random(3 * Draws.BLOCK).tolist()
    draws.ensure(2)
    assert taken(draws, me, 2) == reference.random(2).tolist()
    assert draws.rng.bit_generator.state == reference.bit_generator.state


def _after_decisions(method: str, decisions: int) -> dict:
    """The generator's state after ``decisions`` at :data:`PERCEPT`, drawn per decision:
    two uniforms per firing rule for FQL, two a decision for QL."""
    rng = np.random.default_rng(3)
    rules, _ = firing(PERCEPT.bl, PERCEPT.drd, PERCEPT.drc, rule_sets(FuzzyConfig()))
    per_decision = 2 * len(rules) if method == "fql" else 2
    rng.random(decisions * per_decision)
    return rng.bit_generator.state


@pytest.mark.parametrize("method", ["fql", "ql"])
def test_a_generator_read_and_set_through_the_learner_is_drawn_from_next(method):
    """What a checkpoint does: read ``learner.rng``'s state, later set it back; the learner
    then draws what a learner started from that state draws."""
    agent = AgentConfig()
    policy = make_policy(method, agent, np.random.default_rng(3))
    for _ in range(7):
        policy.act(PERCEPT)
    saved = policy.rng.bit_generator.state
    assert saved == _after_decisions(method, 7)
    for _ in range(5):
        policy.act(PERCEPT)
    policy.rng.bit_generator.state = saved
    fresh = make_policy(method, agent, np.random.default_rng())
    fresh.rng.bit_generator.state = saved
    policy.table.steps = fresh.table.steps = 0
    assert [policy.act(PERCEPT) for _ in range(40)] == [fresh.act(PERCEPT) for _ in range(40)]
    assert policy.rng.bit_generator.state == fresh.rng.bit_generator.state


@pytest.mark.parametrize("method", ["random", "fql", "ql"])
def test_a_generator_set_through_rng_is_drawn_from_next(method):
    policy = make_policy(method, AgentConfig(), np.random.default_rng(7))
    for _ in range(9):  # mid-block
        policy.act(PERCEPT)
    policy.rng = np.random.default_rng(8)
    fresh = make_policy(method, AgentConfig(), np.random.default_rng(8))
    if method != "random":
        policy.table.steps = fresh.table.steps = 0
    assert [policy.act(PERCEPT) for _ in range(30)] == [fresh.act(PERCEPT) for _ in range(30)]
    assert policy.rng.bit_generator.state == fresh.rng.bit_generator.state


def test_the_random_policy_draws_what_one_call_a_step_draws():
    """Its choices and its generator's state, read mid-block, against ``rng.random() < 0.5``
    a step."""
    policy = make_policy("random", AgentConfig(), np.random.default_rng(11))
    reference = np.random.default_rng(11)
    for steps in (1, 5, Draws.BLOCK, 3):
        choices = [policy.act(PERCEPT) for _ in range(steps)]
        assert choices == [int(reference.random() < 0.5) for _ in range(steps)]
        assert policy.rng.bit_generator.state == reference.bit_generator.state


@pytest.mark.parametrize("method", ["random", "fql", "ql"])
def test_a_pickled_policy_keeps_its_stream(method):
    """Pickled mid-block, a policy draws on as the original does, and as one never pickled."""
    policy = make_policy(method, AgentConfig(), np.random.default_rng(5))
    twin = make_policy(method, AgentConfig(), np.random.default_rng(5))
    assert [policy.act(PERCEPT) for _ in range(11)] == [twin.act(PERCEPT) for _ in range(11)]
    copy = pickle.loads(pickle.dumps(policy))
    assert copy.draws is not policy.draws and copy.learner is not policy.learner
    runs = [[p.act(PERCEPT) for _ in range(60)] for p in (copy, policy, twin)]
    assert runs[0] == runs[1] == runs[2]
    assert len(set(runs[0])) == 2  # (a stream that could differ)
    states = [p.rng.bit_generator.state for p in (copy, policy, twin)]
    assert states[0] == states[1] == states[2]
