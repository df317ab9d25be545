"""One of a fixed set of names, with a "did you mean" for a near miss.

Without numpy: the structure of a job file (:mod:`dynscale.io.structure`) is checked with it
before any numerical library loads.
"""

from __future__ import annotations

import difflib
from collections.abc import Callable, Sequence

from .errors import InputError

__all__ = ["choice", "did_you_mean"]


def did_you_mean(value: str, options: Sequence[str]) -> str:
    """`` (did you mean 'x'?)`` for the option closest to ``value``, or "" for none close.

    Examples
    --------
    >>> did_you_mean("elastc", ("elastic", "rigid"))
    " (did you mean 'elastic'?)"
    """
    hint = difflib.get_close_matches(value, list(options), n=1)
    return f" (did you mean {hint[0]!r}?)" if hint else ""


def choice(
    name: str,
    value: object,
    options: Sequence[str],
    *,
    error: Callable[..., InputError] = InputError,
) -> str:
    """``value`` if it is one of ``options``; else ``error`` (called with the message and
    ``field=name``), e.g. ``model: expected one of 'elastic', 'rigid', got 'elastc' (did you
    mean 'elastic'?)``."""
    if value not in options:
        hint = did_you_mean(value, options) if isinstance(value, str) else ""
        raise error(
            f"{name}: expected one of {', '.join(map(repr, options))}, got {value!r}{hint}",
            field=name,
        )
    return str(value)
