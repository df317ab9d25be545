"""Exceptions of dynscale.

Bad input at the public boundary raises :class:`InputError` (a ``ValueError``) or
:class:`InputTypeError` (a ``TypeError`` and an ``InputError``); the message names the
argument and says what was expected and what was got. The command line maps these, and only
these, to exit status 2: any other exception is an internal error. A file or stream that cannot
be written raises :class:`OutputError` (an ``OSError``; exit status 3).
"""

from __future__ import annotations


class InputError(ValueError):
    """An argument, file or field has a value dynscale cannot use."""


class InputTypeError(InputError, TypeError):
    """An argument has a type dynscale cannot use."""


class OutputError(OSError):
    """A file or stream dynscale was asked to write cannot be written (the message names it)."""
