"""Uniform draws, a block at a time, the same numbers as one call each: for the learners and
the random policy."""

from __future__ import annotations

import numpy as np

_REWINDABLE = (np.random.PCG64, np.random.PCG64DXSM)
"""Bit generators that can be wound back (``advance`` by a negative count): numpy's default
and its successor. Their ``random`` turns one 64-bit output into one double."""


class Uniforms:
    """The uniform doubles of ``rng.random(k)``, call after call, drawn from ``rng`` in blocks.

    A learner draws two uniforms per firing rule at every decision. One numpy call a decision
    costs about 1.8 us, most of an FQL decision's draw; a slice of a block drawn ahead costs
    a tenth of that, and gives the very same numbers in the same order: ``random(a)`` then
    ``random(b)`` is ``random(a + b)`` cut in two.

    The generator runs ahead by the numbers drawn but not yet taken. :meth:`sync` winds it
    back, so a generator read through its learner (``learner.rng``, as checkpoints do) is
    where drawing per decision would have left it, and a state set through that read is
    drawn from next. Only PCG64 (numpy's default) and PCG64DXSM can be wound back; any other
    bit generator is drawn from once per ``take``, as before.

    So a learner owns its generator. Give each learner its own (as
    :func:`~arp_agent.runner.robot_generators` does), and read or set its state through
    ``learner.rng`` each time, not through a reference kept from before the learner acted:
    while the learner holds a block, another consumer of the same generator gets the numbers
    after the block, and a state set through a stale reference is not seen until the block
    runs out.
    """

    BLOCK = 1024
    """Doubles drawn at once: about 60 FQL decisions, 500 of QL."""

    __slots__ = ("_ahead", "_array", "_block", "_next", "rng")

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng
        """The generator the draws come from."""
        self._block: list[float] = []
        self._next = 0
        """Index in ``_block`` of the next double to take."""
        self._ahead = type(getattr(rng, "bit_generator", None)) in _REWINDABLE
        """Whether blocks are drawn ahead (otherwise every take is its own call, which also
        serves generators without a bit generator, such as a legacy ``RandomState``)."""
        self._array: np.ndarray | None = None
        """A block given back as an array (:meth:`attach`), made a list when next drawn
        from: the compiled loop hands its block back after every episode."""

    def __setstate__(self, state: tuple[dict | None, dict] | dict) -> None:
        # Slots pickle as (None, {slot: value}); a Uniforms pickled before the compiled loop
        # gave it ``_array`` has none.
        self._array = None
        for part in state if isinstance(state, tuple) else (state,):
            for name, value in (part or {}).items():
                setattr(self, name, value)

    def one(self) -> float:
        """The next uniform in [0, 1): what ``rng.random()`` would give."""
        i = self._next
        if i < len(self._block):
            self._next = i + 1
            return self._block[i]
        return self.take(1)[0] if self._ahead else self.rng.random()

    def take(self, k: int) -> list[float]:
        """The next ``k`` uniforms in [0, 1): what ``rng.random(k).tolist()`` would give."""
        start = self._next
        end = start + k
        if end > len(self._block):
            if self._array is not None:
                self._settle()
                return self.take(k)
            if not self._ahead:
                return self.rng.random(k).tolist()
            # The rest of the block first: those are the next numbers of the stream.
            self._block = self._block[start:] + self.rng.random(max(self.BLOCK, k)).tolist()
            start, end = 0, k
        self._next = end
        return self._block[start:end]

    @property
    def draws_ahead(self) -> bool:
        """Whether blocks are drawn ahead (PCG64 and PCG64DXSM, which can be wound back)."""
        return self._ahead

    def detach(self) -> list[float] | np.ndarray:
        """The doubles drawn ahead and not yet taken, handed to a caller that takes them
        itself (the compiled loop); this object holds none until :meth:`attach`."""
        if self._array is not None:
            block, self._array = self._array, None
            return block
        block = self._block[self._next :]
        self._block, self._next = [], 0
        return block

    def attach(self, block: np.ndarray) -> None:
        """Take back ``block``: the doubles drawn from :attr:`rng` and not yet taken, the next
        of the stream first (what a caller of :meth:`detach` leaves)."""
        self._array, self._block, self._next = block, [], 0

    def _settle(self) -> None:
        """Make an attached array the block drawn from."""
        if self._array is not None:
            self._block, self._next, self._array = self._array.tolist(), 0, None

    def sync(self) -> None:
        """Wind the generator back by the doubles drawn ahead and not taken, and drop them."""
        self._settle()
        unused = len(self._block) - self._next
        self._block, self._next = [], 0
        if unused:
            bit_generator = self.rng.bit_generator
            state = bit_generator.state
            bit_generator.advance(-unused)
            # advance also clears the half of a 64-bit output kept for a 32-bit draw (and the
            # stale one left after it was used); doubles never touch either, so both are put
            # back as they were.
            wound = bit_generator.state
            if (wound["has_uint32"], wound["uinteger"]) != (
                state["has_uint32"],
                state["uinteger"],
            ):
                wound["has_uint32"], wound["uinteger"] = state["has_uint32"], state["uinteger"]
                bit_generator.state = wound


class DrawsUniforms:
    """A policy that draws its uniforms through :class:`Uniforms` from a generator of its own:
    ``rng`` reads it as drawing one call at a time would have left it, and sets a new one."""

    _uniforms: Uniforms

    def __setstate__(self, state: dict) -> None:
        # A policy pickled before its draws went through Uniforms kept its generator as a
        # plain ``rng`` attribute, which the property now shadows: wrap it on the way in.
        rng = state.pop("rng", None)
        self.__dict__.update(state)
        if "_uniforms" not in state and rng is not None:
            self.rng = rng

    @property
    def rng(self) -> np.random.Generator:
        """This robot's generator, as drawing every decision's uniforms on their own would
        have left it. The policy owns it: read or set its state through this property
        each time (see :class:`Uniforms`)."""
        self._uniforms.sync()
        return self._uniforms.rng

    @rng.setter
    def rng(self, rng: np.random.Generator) -> None:
        self._uniforms = Uniforms(rng)

    @property
    def uniforms(self) -> Uniforms:
        """The block drawer behind :attr:`rng`, for a loop that takes the draws itself (see
        :meth:`Uniforms.detach`)."""
        return self._uniforms
