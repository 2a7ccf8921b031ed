"""Uniforms drawn in blocks are the numbers, and leave the generator where, one call each would."""

from __future__ import annotations

import pickle
import random

import numpy as np
import pytest
from arp_agent.navigation import Percept
from arp_agent.policies.uniforms import Uniforms
from hypothesis import given, settings
from hypothesis import strategies as st

from arp_agent.config import AgentConfig
from arp_agent.policies.factory import make_policy


class SmallBlocks(Uniforms):
    """Many refills, and takes across the ends of blocks."""

    BLOCK = 16


BIT_GENERATORS = [np.random.PCG64, np.random.PCG64DXSM, np.random.MT19937, np.random.SFC64]


@settings(max_examples=60, deadline=None)
@given(
    st.sampled_from(BIT_GENERATORS),
    st.integers(0, 2**32),
    st.lists(st.one_of(st.integers(0, 20), st.just("one")), max_size=200),
    st.integers(0, 2),
)
def test_takes_are_the_calls_and_sync_leaves_the_generator_where_they_would(
    bit_generator, seed, sizes, halves
):
    ours, reference = (np.random.Generator(bit_generator(seed)) for _ in range(2))
    # A 32-bit draw keeps half of a 64-bit output for the next one; the next uses it and
    # leaves it behind, stale: both are part of the state.
    for _ in range(halves):
        ours.integers(0, 10, dtype=np.uint32)
        reference.integers(0, 10, dtype=np.uint32)
    uniforms = SmallBlocks(ours)
    for k in sizes:
        if k == "one":  # the random policy's single draw, a scalar random() call
            assert uniforms.one() == reference.random()
        else:
            assert uniforms.take(k) == reference.random(k).tolist()
    uniforms.sync()
    assert same_state(ours.bit_generator.state, reference.bit_generator.state)
    assert ours.integers(0, 2**32, dtype=np.uint32) == reference.integers(0, 2**32, dtype=np.uint32)
    assert uniforms.take(3) == reference.random(3).tolist()


def same_state(a: object, b: object) -> bool:
    """Generator states are equal (MT19937's holds an array)."""
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(same_state(a[k], b[k]) for k in a)
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return bool(np.array_equal(a, b))
    return a == b


def test_a_take_larger_than_a_block():
    ours, reference = np.random.default_rng(1), np.random.default_rng(1)
    uniforms = Uniforms(ours)
    assert uniforms.take(5) == reference.random(5).tolist()
    assert uniforms.take(3 * Uniforms.BLOCK) == reference.random(3 * Uniforms.BLOCK).tolist()
    assert uniforms.take(2) == reference.random(2).tolist()


@pytest.mark.parametrize("method", ["fql", "ql"])
def test_a_generator_read_and_set_through_the_learner_is_drawn_from_next(method):
    """What a checkpoint does: read ``learner.rng``'s state, later set it back; the learner
    then draws what a learner started from that state draws."""
    agent = AgentConfig()
    percept = Percept(55.0, 40.0, 70.0, False, 1.8245)
    learner = make_policy(method, agent, np.random.default_rng(3))
    for _ in range(7):
        learner.act(percept)
    saved = learner.rng.bit_generator.state
    assert saved == _after_decisions(method, 7)
    for _ in range(5):
        learner.act(percept)
    learner.rng.bit_generator.state = saved
    fresh = make_policy(method, agent, np.random.default_rng())
    fresh.rng.bit_generator.state = saved
    learner.table.steps = fresh.table.steps = 0
    assert [learner.act(percept) for _ in range(40)] == [fresh.act(percept) for _ in range(40)]
    assert learner.rng.bit_generator.state == fresh.rng.bit_generator.state


def test_the_random_policy_draws_what_one_call_a_step_draws():
    """Its choices and its generator's state, read mid-block, against ``rng.random() < 0.5``
    a step."""
    policy = make_policy("random", AgentConfig(), np.random.default_rng(11))
    reference = np.random.default_rng(11)
    percept = Percept(55.0, 40.0, 70.0, False, 1.8245)
    for steps in (1, 5, Uniforms.BLOCK, 3):
        choices = [policy.act(percept) for _ in range(steps)]
        assert choices == [int(reference.random() < 0.5) for _ in range(steps)]
        assert policy.rng.bit_generator.state == reference.bit_generator.state


@pytest.mark.parametrize("legacy", [np.random.RandomState, random.Random])
def test_the_random_policy_takes_a_generator_without_a_bit_generator(legacy):
    """As before its draws went through blocks: a legacy generator is drawn from each step."""
    policy = make_policy("random", AgentConfig(), legacy(5))
    reference = legacy(5)
    percept = Percept(55.0, 40.0, 70.0, False, 1.8245)
    assert [policy.act(percept) for _ in range(50)] == [
        int(reference.random() < 0.5) for _ in range(50)
    ]
    assert policy.rng is not reference and policy.rng.random() == reference.random()


@pytest.mark.parametrize("method", ["random", "fql", "ql"])
def test_a_policy_pickled_with_a_plain_rng_attribute_loads_and_draws_on(method):
    """The state of a policy pickled before the blocks: its generator as ``rng``."""
    percept = Percept(55.0, 40.0, 70.0, False, 1.8245)
    policy = make_policy(method, AgentConfig(), np.random.default_rng(7))
    old_state = {k: v for k, v in vars(policy).items() if k != "_uniforms"}
    old_state["rng"] = np.random.default_rng(8)
    loaded = type(policy).__new__(type(policy))
    loaded.__setstate__(pickle.loads(pickle.dumps(old_state)))
    fresh = make_policy(method, AgentConfig(), np.random.default_rng(8))
    if method != "random":
        loaded.table.steps = fresh.table.steps = 0
    assert [loaded.act(percept) for _ in range(30)] == [fresh.act(percept) for _ in range(30)]
    assert loaded.rng.bit_generator.state == fresh.rng.bit_generator.state
    # A policy pickled now keeps its place in the block.
    again = pickle.loads(pickle.dumps(loaded))
    assert [again.act(percept) for _ in range(30)] == [fresh.act(percept) for _ in range(30)]


def _after_decisions(method: str, decisions: int) -> dict:
    """The generator's state after ``decisions`` at the test's percept, drawn per decision:
    two uniforms per firing rule for FQL, two a decision for QL."""
    rng = np.random.default_rng(3)
    learner = make_policy(method, AgentConfig(), np.random.default_rng())
    per_decision = 2 * len(learner.rules.firing(55.0, 40.0, 70.0).slots) if method == "fql" else 2
    rng.random(decisions * per_decision)
    return rng.bit_generator.state


@pytest.mark.parametrize("then", ["take", "one", "sync", "detach", "pickle"])
def test_a_block_detached_and_attached_as_an_array_draws_on_the_same(then):
    """The compiled loop takes the block out (:meth:`Uniforms.detach`), uses some and hands
    the rest back as an array (:meth:`Uniforms.attach`): the stream goes on unchanged."""
    seen, expected = Uniforms(np.random.default_rng(5)), np.random.default_rng(5).random(2048)
    assert seen.take(3) == expected[:3].tolist()
    block = np.asarray(seen.detach())
    assert block.tolist() == expected[3 : 3 + len(block)].tolist()
    seen.attach(block[4:])  # four taken by the caller
    if then == "take":
        assert seen.take(2) == expected[7:9].tolist()
    elif then == "one":
        assert seen.one() == expected[7]
    elif then == "sync":
        seen.sync()
        assert seen.rng.random(2).tolist() == expected[7:9].tolist()
    elif then == "detach":
        assert np.asarray(seen.detach()).tolist() == block[4:].tolist()
    else:
        assert pickle.loads(pickle.dumps(seen)).take(2) == expected[7:9].tolist()


def test_a_uniforms_pickled_before_it_had_an_array_slot_draws_on():
    """Pickled by the code before the compiled loop: no ``_array`` in its state."""
    seen = Uniforms(np.random.default_rng(9))
    first = seen.take(3)
    _, slots = seen.__reduce_ex__(2)[2]
    del slots["_array"]
    old = Uniforms.__new__(Uniforms)
    old.__setstate__((None, slots))
    expected = np.random.default_rng(9).random(8).tolist()
    assert first + old.take(5) == expected
    old.sync()
    assert old.rng.random() == np.random.default_rng(9).random(9)[8]
