"""How every long command shows how far it has got, on the standard error (the standard output
keeps its results, so pipes stay clean): tqdm's live bar with rate and ETA in a terminal;
elsewhere (CI, a pipe, a file) one short line per tenth of the work, the same meter as text.

The command makes a :class:`Progress` and hands it to the work, which calls :meth:`~Progress.start`
once it knows how much there is, :meth:`~Progress.advance` as units (runs, episodes) finish and
:meth:`~Progress.within` inside a long unit (an episode's ticks). Workers in other processes do not
report: their results reach the parent, which advances the bar as they arrive.
"""

from __future__ import annotations

import functools
import math
import sys
from types import TracebackType
from typing import TYPE_CHECKING, TextIO

if TYPE_CHECKING:
    from tqdm import tqdm

STEPS = 10
"""Lines a non-terminal shows for the whole work: one per tenth."""


@functools.cache
def _bar_class() -> type[tqdm]:
    """tqdm without its monitor thread: a second thread would make a sweep spawn its workers
    instead of forking them (:func:`fleet.experiments.executors.start_method`). Imported when a
    bar starts, not with the command line (``fleet validate`` and ``--help`` draw none)."""
    from tqdm import tqdm

    class Bar(tqdm):
        monitor_interval = 0

    return Bar


class _Nowhere:
    """Where a non-terminal's bar draws: nowhere (:class:`Progress` writes its lines)."""

    def write(self, text: str) -> int:
        return len(text)

    def flush(self) -> None:
        pass


def is_terminal(stream: TextIO) -> bool:
    """Whether ``stream`` is a terminal (a closed or odd stream is not)."""
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False


class Progress:
    """One command's progress over ``unit``s (``run``, ``episode``), labelled ``what``; silent
    if ``quiet``. A context manager: leaving it ends the bar (a terminal's on a line of its own,
    so a stop's one line follows it cleanly)."""

    def __init__(
        self, what: str, unit: str, *, quiet: bool = False, stream: TextIO | None = None
    ) -> None:
        self.what, self.unit, self.quiet = what, unit, quiet
        self.stream = stream if stream is not None else sys.stderr
        self.live = not quiet and is_terminal(self.stream)
        """Whether it draws tqdm's live bar (a terminal), else lines."""
        self.done = 0
        self.total = 0
        self._bar: tqdm | None = None
        self._shown = 0
        """Tenths already shown as lines (a non-terminal)."""

    def start(self, total: int, done: int = 0) -> None:
        """The work is ``total`` units, ``done`` of them done already (a resume)."""
        self.close()
        self.total, self.done = total, done
        self._shown = self._tenths(done)
        self._bar = _bar_class()(
            total=total,
            initial=done,
            desc=self.what,
            unit=self.unit,
            file=self.stream if self.live else _Nowhere(),
            disable=self.quiet,
            dynamic_ncols=True,
            mininterval=0.2 if self.live else math.inf,
        )

    def advance(self, units: int = 1, note: str = "") -> None:
        """``units`` more finished; ``note`` says how the last went (shown beside the meter)."""
        if self._bar is None:
            return
        self.done += units
        self._bar.set_postfix_str(note, refresh=False)
        self._move(self.done)
        self._line(self.done, note)

    def within(self, share: float, note: str) -> None:
        """The unit under way is ``share`` (0-1) done, as ``note`` says (a long episode): the
        bar moves on by that share, so its rate and ETA hold inside one long unit too."""
        if self._bar is None:
            return
        position = self.done + round(min(max(share, 0.0), 1.0), 2)
        self._bar.set_postfix_str(note, refresh=False)
        self._move(position)
        self._line(position, note)

    def _move(self, position: float) -> None:
        """The bar at ``position``, through tqdm's update (which keeps its rate)."""
        bar = self._bar
        assert bar is not None
        if position > bar.n:
            bar.update(position - bar.n)
        bar.n = position  # (exact, not a sum of float steps)
        if self.live:
            bar.refresh()

    def say(self, line: str, always: bool = False) -> None:
        """A line of its own (a command's banner; a note if ``always``: shown even quiet),
        above a terminal's bar."""
        if self.quiet and not always:
            return
        if self._bar is not None and self.live:
            self._bar.write(line, file=self.stream)
        else:
            print(line, file=self.stream, flush=True)

    def close(self, finished: bool = False) -> None:
        """End the bar; ``finished``: the work is done (a non-terminal shows where it ended if
        that was no tenth, as when training converges early)."""
        if self._bar is None:
            return
        if finished and self._shown < STEPS:
            self._line(self.done, self._bar.postfix or "", force=True)
        self._bar.close()
        self._bar = None

    def __enter__(self) -> Progress:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        trace: TracebackType | None,
    ) -> None:
        self.close(finished=kind is None)

    def _tenths(self, position: float) -> int:
        return STEPS if not self.total else math.floor(position * STEPS / self.total + 1e-9)

    def _line(self, position: float, note: str, force: bool = False) -> None:
        """A non-terminal's line, when ``position`` reaches the next tenth (or ``force``)."""
        if self.live or self.quiet or self._bar is None:
            return
        tenths = self._tenths(position)
        if tenths <= self._shown and not force:
            return
        self._shown = max(tenths, self._shown)
        whole = position == int(position)
        meter = dict(self._bar.format_dict, ncols=0, postfix=note or None)
        meter["n"] = int(position) if whole else round(position, 2)
        print(self._bar.format_meter(**meter), file=self.stream, flush=True)
