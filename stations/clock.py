"""The SimPy environment of a fleet env, which moves one tick per env step."""

from __future__ import annotations

import simpy


class TickClock(simpy.Environment):
    """A SimPy environment with :meth:`tick`: exactly ``run(until=now + 1)``, cheaper.

    A fleet env runs SimPy one tick per step. ``run`` schedules a stop event, steps it and
    catches the exception it raises, about 6 us a tick whether or not a station has anything
    to do; ``tick`` steps the events due before ``now + 1`` itself and then sets the clock,
    through SimPy's private ``_queue`` and ``_now`` (the only way to set the time without an
    event; ``tests/test_clock.py`` checks that both give the same runs).
    """

    def tick(self) -> None:
        """Process every event due before ``now + 1``, then stand at ``now + 1``."""
        until = self._now + 1
        queue = self._queue
        # An event at exactly ``until`` waits in both cases: run's stop event is urgent, and
        # an event urgent itself is only ever scheduled at the current time. The stop event's
        # id would have come from the counter, but ids only order events of one time and
        # priority, so the order of the others is the same.
        while queue and queue[0][0] < until:
            self.step()
        self._now = until
