"""The SimPy environment of a fleet env, which moves one tick per env step."""

from __future__ import annotations

import simpy


class TickClock(simpy.Environment):
    """A SimPy environment with :meth:`tick`: exactly ``run(until=now + 1)``, cheaper when
    nothing is due.

    A fleet env runs SimPy one tick per step, and in most ticks of a small fleet no station
    has anything to do (no robot queued or charging). ``run`` would still schedule its stop
    event, step it and catch the exception it raises, about 6 us a tick; ``tick`` then only
    moves the clock, reading SimPy's private ``_now`` (the only way to set the time without an
    event; ``tests/test_clock.py`` checks that both give the same runs).
    """

    def tick(self) -> None:
        """Process every event due before ``now + 1``, then stand at ``now + 1``."""
        until = self._now + 1
        # An event at exactly ``until`` waits in both cases: run's stop event is urgent, and
        # an event urgent itself is only ever scheduled at the current time.
        if self.peek() < until:
            self.run(until=until)
        else:
            self._now = until
