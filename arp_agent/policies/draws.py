"""Uniform draws for the decisions, a block at a time: the same numbers as one call each
(``rng.random(a)`` then ``rng.random(b)`` is ``rng.random(a + b)`` cut in two), since one numpy
call costs more than the rest of a decision. The generator is read through :attr:`Draws.rng`,
which first puts it where one call per decision would have left it."""

from __future__ import annotations

import numpy as np


class Draws:
    """The uniforms of one policy's generator, drawn ahead for its compiled decisions.

    The block is :attr:`block`; the decisions count the ones they take in ``learner``'s
    ``drawn`` (the policy's :data:`~arp_agent.core.decisions.LEARNER` record). So a policy
    owns its generator: give each its own, and read or set it through :attr:`rng`.
    """

    BLOCK = 1024
    """Doubles drawn at once: about 60 FQL decisions, 500 of QL."""

    def __init__(self, rng: np.random.Generator, learner: np.ndarray) -> None:
        self._rng = rng
        self._learner = learner
        self._start = _state(rng)
        """The generator's state where :attr:`block` began."""
        self.block = np.zeros(0)
        """Uniforms drawn ahead; the first ``drawn`` of them are taken."""
        self._room = 0
        """Uniforms surely left in the block (at most what it holds), without reading
        ``drawn``: each call of :meth:`ensure` counts the most its caller may take."""

    def ensure(self, count: int) -> None:
        """At least ``count`` uniforms in the block not yet taken, for a caller that takes at
        most that many before the next call."""
        if count <= self._room:
            self._room -= count
            return
        left = len(self.block) - int(self._learner[0]["drawn"])
        if count > left:
            self.sync()
            self._start = _state(self._rng)
            self.block = self._rng.random(max(self.BLOCK, count))
            left = len(self.block)
        self._room = left - count

    def taken_elsewhere(self) -> None:
        """A caller took uniforms without counting them here (the single robot's compiled
        loop takes as many as the block holds): the next :meth:`ensure` reads how many."""
        self._room = 0

    def sync(self) -> None:
        """Leave the generator where the uniforms taken so far left it, and drop the rest."""
        drawn = int(self._learner[0]["drawn"])
        if len(self.block):
            _set_state(self._rng, self._start)
            self._rng.random(drawn)
        self.block, self._room = np.zeros(0), 0
        self._learner[0]["drawn"] = 0

    @property
    def rng(self) -> np.random.Generator:
        """The generator, as drawing one call per decision would have left it."""
        self.sync()
        return self._rng

    @rng.setter
    def rng(self, rng: np.random.Generator) -> None:
        self.sync()
        self._rng = rng


def _state(rng: np.random.Generator | np.random.RandomState) -> object:
    """The generator's state (a legacy ``RandomState``'s too)."""
    return rng.bit_generator.state if hasattr(rng, "bit_generator") else rng.get_state()


def _set_state(rng: np.random.Generator | np.random.RandomState, state: object) -> None:
    if hasattr(rng, "bit_generator"):
        rng.bit_generator.state = state
    else:
        rng.set_state(state)
