"""Progress lines for long jobs, on stderr or to a callback."""

from __future__ import annotations

import sys
import time
from collections.abc import Callable

from .errors import InputError

__all__ = ["Reporter", "Throttle", "check_progress", "reporter"]

Reporter = Callable[[str], None]


def check_progress(progress: object, *, auto: bool = False) -> None:
    """Refuse a ``progress`` that is neither True, False nor a callable (None too, with
    ``auto``: the caller's own default): a string such as "no" would be taken as true.

    >>> check_progress("no")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    dynscale.errors.InputError: progress: expected True, False or a function ..., got 'no'
    """
    if callable(progress) or isinstance(progress, bool) or (auto and progress is None):
        return
    also = ", None" if auto else ""
    raise InputError(
        f"progress: expected True, False{also} or a function taking one line, got {progress!r}",
        field="progress",
    )


def reporter(progress: bool | Reporter) -> Reporter:
    """A function taking one progress line: the callback itself, a printer to stderr (True),
    or one that drops the line (False); anything else is refused (:func:`check_progress`)."""
    check_progress(progress)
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
