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
from collections.abc import Iterator
from pathlib import Path

from .errors import InputError, OutputError

__all__ = [
    "atomic_path",
    "check_parent",
    "file_in",
    "make_parent",
    "output_error",
    "safe_name",
    "temporary_beside",
    "write_atomic",
]


def _reason(error: OSError) -> str:
    return error.strerror or str(error) or type(error).__name__


def output_error(path: str | Path, error: OSError) -> OutputError:
    """The :class:`OutputError` of a failed write of ``path``, naming it and the reason."""
    return OutputError(f"{path}: cannot write: {_reason(error)}")


def check_parent(path: str | Path) -> None:
    """Refuse (OutputError) a ``path`` whose folder cannot be made because a file is in the
    way, as :func:`make_parent` would, without making anything."""
    parent = Path(path).parent
    for folder in (parent, *parent.parents):
        if folder.exists():
            if not folder.is_dir():
                raise OutputError(
                    f"{parent}: cannot make the folder: Not a directory ({folder} is a file)"
                )
            break


def make_parent(path: str | Path) -> None:
    """Create the folder of ``path`` and its parents where missing (OutputError if not)."""
    parent = Path(path).parent
    check_parent(path)
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise OutputError(f"{parent}: cannot make the folder: {_reason(e)}") from e


def temporary_beside(path: str | Path) -> Path:
    """A fresh hidden name in the folder of ``path`` (a rename there stays on one disk)."""
    path = Path(path)
    return path.with_name(f".{path.name}.{secrets.token_hex(4)}.tmp")


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary file name beside ``path``; it replaces ``path`` when the block ends.

    For writers that need a file name (numpy, csv, yaml). When the block raises, the
    temporary file is removed and ``path`` is left as it was; an ``OSError`` becomes an
    :class:`OutputError` naming ``path``.
    """
    path = Path(path)
    if path.is_dir():
        raise OutputError(f"{path}: cannot write: it is a folder, expected a file name")
    make_parent(path)
    tmp = temporary_beside(path)
    try:
        yield tmp
        os.replace(tmp, path)
    except OSError as e:
        raise output_error(path, e) from e
    finally:
        with contextlib.suppress(OSError):
            tmp.unlink()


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
    raw = data.encode("utf-8") if isinstance(data, str) else bytes(data)
    with atomic_path(path) as tmp:
        # os.open with mode 0o666 lets the umask set the permissions, as for open().
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        with os.fdopen(fd, "wb") as f:
            f.write(raw)
            f.flush()
            os.fsync(f.fileno())
    return Path(path)
