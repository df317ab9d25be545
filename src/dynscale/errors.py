"""Exceptions of dynscale.

Bad input at the public boundary raises :class:`InputError` (a ``ValueError``) or
:class:`InputTypeError` (a ``TypeError`` and an ``InputError``); the message names the
argument and says what was expected and what was got. The command line maps these, and only
these, to exit status 2. A file that cannot be written raises :class:`OutputError` (an
``OSError``), exit status 3.
"""

from __future__ import annotations


class InputError(ValueError):
    """An argument, file or field has a value dynscale cannot use."""


class InputTypeError(InputError, TypeError):
    """An argument has a type dynscale cannot use."""


class OutputError(OSError):
    """A result cannot be written (unwritable folder, full disk, a target in the way)."""
