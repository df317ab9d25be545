"""Exceptions of dynscale: every one is a :class:`DynscaleError`.

Bad input at the public boundary raises :class:`InputError` (a ``ValueError``) or
:class:`InputTypeError` (a ``TypeError`` and an ``InputError``); the message names the
argument and says what was expected and what was got. The command line maps these, and only
these, to exit status 2: any other exception is an internal error. A file or stream that cannot
be written, or a service that cannot be reached, raises :class:`OutputError` (an ``OSError``;
exit status 3).

``field`` names the argument or field the message is about (``None`` when it names none):
the command line uses it to name its own option instead, e.g. ``--scheduler`` for the
``scheduler`` of :func:`dynscale.sweep.execute`.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator, Mapping

__all__ = ["DynscaleError", "InputError", "InputTypeError", "OutputError", "renamed_fields"]


class DynscaleError(Exception):
    """The base of dynscale's exceptions.

    Attributes
    ----------
    field : str or None
        The argument or (dotted) field the message is about, e.g. ``"limits.torque"``.
    """

    def __init__(self, message: str = "", *, field: str | None = None):
        self.field = field
        super().__init__(message)


class InputError(DynscaleError, ValueError):
    """An argument, file or field has a value dynscale cannot use."""


class InputTypeError(InputError, TypeError):
    """An argument has a type dynscale cannot use."""


class OutputError(DynscaleError, OSError):
    """A file or stream dynscale was asked to write cannot be written, or a service it was
    asked to use cannot be reached (the message names it)."""


@contextlib.contextmanager
def renamed_fields(
    names: Mapping[str, str], *, error: Callable[..., DynscaleError] | None = None
) -> Iterator[None]:
    """Errors about one of the fields ``names`` lists, raised again under its new name.

    ``stiffness: expected ...`` (``field`` "stiffness") becomes ``elasticity.stiffness:
    expected ...`` for ``{"stiffness": "elasticity.stiffness"}``: how a job file names a
    robot's parameter, or the command line an argument (``--scheduler``). ``error`` is the
    new exception's type (default: OutputError for an OutputError, else InputError); errors
    about other fields pass unchanged.
    """
    try:
        yield
    except DynscaleError as e:
        new = names.get(e.field or "")
        text = str(e)
        if new is None or not text.startswith(f"{e.field}:"):
            raise
        kind = error or (OutputError if isinstance(e, OutputError) else InputError)
        raise kind(new + text[len(e.field or "") :], field=new) from e
