"""Writing output files: atomically, under safe names, with one kind of error.

Every writer of dynscale (reports, figures, exported motions) goes through
:func:`write_atomic`: the data goes to a temporary file in the target's folder, which is
renamed over the target only once it is complete, so a failed write (full disk, a folder
that cannot be written) leaves no half-written file and the old file, if any, untouched.
Its failures raise :class:`~dynscale.errors.OutputError` naming the path.
"""

from __future__ import annotations

import contextlib
import os
import secrets
from pathlib import Path

from .errors import InputError, OutputError

__all__ = ["file_in", "safe_name", "write_atomic"]


def _reason(error: OSError) -> str:
    return error.strerror or str(error) or type(error).__name__


def safe_name(name: str, *, field: str = "name") -> str:
    """``name`` when it can be a file name in a folder: no path separator, not "." or "..".

    Examples
    --------
    >>> safe_name("case1_sets.png")
    'case1_sets.png'
    >>> safe_name("../../x")
    Traceback (most recent call last):
    ...
    dynscale.errors.InputError: name: expected a file name without path separators, got '../../x'
    """
    seps = {os.sep, os.altsep or os.sep, "/", "\\", "\0"}
    if not name or name in (".", "..") or any(s in name for s in seps):
        raise InputError(f"{field}: expected a file name without path separators, got {name!r}")
    return name


def file_in(folder: str | Path, name: str) -> Path:
    """The path of the file ``name`` in ``folder``, refusing names that would leave it."""
    return Path(folder) / safe_name(name)


def write_atomic(path: str | Path, data: str | bytes) -> Path:
    """Write ``data`` (text as UTF-8) to ``path`` atomically; create missing parent folders.

    Parameters
    ----------
    path : str or Path
        The file to write (not a folder).
    data : str or bytes

    Returns
    -------
    Path

    Raises
    ------
    OutputError
        When the folder cannot be made, the file cannot be written (full disk, read-only
        folder, a file where a folder is expected) or ``path`` names a folder. Nothing is
        left behind then.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     path = write_atomic(Path(folder) / "sub" / "a.txt", "λ")
    ...     path.read_bytes()
    b'\\xce\\xbb'
    """
    path = Path(path)
    raw = data.encode("utf-8") if isinstance(data, str) else bytes(data)
    if path.is_dir():
        raise OutputError(f"{path}: cannot write: it is a folder, expected a file name")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise OutputError(f"{path.parent}: cannot make the folder: {_reason(e)}") from e
    tmp = path.with_name(f".{path.name}.{secrets.token_hex(4)}.tmp")
    try:
        # os.open with mode 0o666 lets the umask set the permissions, as for open().
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        try:
            with os.fdopen(fd, "wb") as f:
                f.write(raw)
                f.flush()
                os.fsync(f.fileno())
            os.replace(tmp, path)
        except BaseException:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
            raise
    except OSError as e:
        raise OutputError(f"{path}: cannot write: {_reason(e)}") from e
    return path
