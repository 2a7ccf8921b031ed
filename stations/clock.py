"""The SimPy environment of a fleet env, which moves one tick per env step."""

from __future__ import annotations

import simpy


class TickClock(simpy.Environment):
    """A SimPy environment with :meth:`tick`: exactly ``run(until=now + 1)``, cheaper, through
    SimPy's private ``_queue`` and ``_now`` (``tests/test_clock.py`` checks both run alike)."""

    def tick(self) -> None:
        """Process every event due before ``now + 1``, then stand at ``now + 1``."""
        until = self._now + 1
        queue = self._queue
        # An event at exactly ``until`` waits, as under run: its stop event is urgent, and an
        # urgent event is only scheduled at the current time. The others keep their order.
        while queue and queue[0][0] < until:
            self.step()
        self._now = until
