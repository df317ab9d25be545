"""Progress lines for long jobs, on stderr or to a callback."""

from __future__ import annotations

import sys
import time
from collections.abc import Callable

__all__ = ["Reporter", "Throttle", "reporter"]

Reporter = Callable[[str], None]


def reporter(progress: bool | Reporter) -> Reporter:
    """A function taking one progress line: the callback itself, a printer to stderr (True),
    or one that drops the line (False)."""
    if callable(progress):
        return progress
    if progress:
        return lambda line: print(line, file=sys.stderr, flush=True)
    return lambda line: None


class Throttle:
    """When a progress line is due: not before ``after`` seconds from the start, then at most
    once every ``every`` seconds (the first line is due at once after ``after``).

    Shared by the progress of a simulation and of a sweep, so both pace their lines alike.

    Examples
    --------
    >>> gate = Throttle(every=1.0, clock=lambda: 0.0)
    >>> gate.due(0.0), gate.due(0.5), gate.due(1.0), gate.reported
    (True, False, True, True)
    """

    def __init__(
        self, *, every: float, after: float = 0.0, clock: Callable[[], float] = time.perf_counter
    ) -> None:
        self.every, self.after, self.clock = every, after, clock
        self.start = self.last = clock()
        self.reported = False

    def due(self, now: float | None = None, *, force: bool = False) -> bool:
        """Whether a line is due at ``now`` (default: the clock); if so it counts as printed."""
        now = self.clock() if now is None else now
        if not force:
            if now - self.start < self.after:
                return False
            if self.reported and now - self.last < self.every:
                return False
        self.reported, self.last = True, now
        return True
