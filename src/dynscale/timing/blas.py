"""One BLAS thread for IPOPT's linear solver while a timing NLP is solved.

CasADi's wheels link MUMPS, IPOPT's linear solver, to an OpenBLAS of their own
(``libcasadi-tp-openblas``), which starts a thread per CPU. MUMPS calls it on the small dense
fronts of the timing NLP's KKT matrix, where the extra threads only spin between calls
(``sched_yield``, counted as system time). Measured on 2 cores, the 12-waypoint Panda tour,
elastic: 55.6 s of CPU (20.9 s of it system time) in 35.7 s, against 35.5 s of CPU in 35.1 s
with one thread. numpy's own BLAS is another library and is not touched.
"""

from __future__ import annotations

import ctypes
import os
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

__all__ = ["casadi_openblas", "one_blas_thread"]


_LOADED: list[ctypes.CDLL] = []


def casadi_openblas() -> ctypes.CDLL | None:
    """The copy of CasADi's bundled OpenBLAS that its MUMPS has loaded (None before IPOPT's
    plugin is loaded, or where the wheel has none).

    The wheel holds the library under several names, as copies (a wheel has no links), and
    loading one by its path would load a second copy beside MUMPS's: so each name is only
    looked up among the libraries already loaded (``RTLD_NOLOAD``).
    """
    if _LOADED:
        return _LOADED[0]
    import casadi

    noload = getattr(os, "RTLD_NOLOAD", None)
    if noload is None:
        return None
    for path in sorted(Path(casadi.__file__).parent.glob("libcasadi-tp-openblas*")):
        try:
            lib = ctypes.CDLL(path.name, mode=noload)
        except OSError:  # not loaded under this name
            continue
        if hasattr(lib, "openblas_set_num_threads") and hasattr(lib, "openblas_get_num_threads"):
            _LOADED.append(lib)
            return lib
    return None


_LOCK = threading.Lock()
_DEPTH = [0, 0]  # the solves inside one_blas_thread now, and the thread count before them


@contextmanager
def one_blas_thread() -> Iterator[None]:
    """Run the block with CasADi's OpenBLAS on one thread, then restore its thread count
    (when the last of the blocks running at once, in threads of a process, ends).

    Examples
    --------
    >>> with one_blas_thread():
    ...     pass
    """
    lib = casadi_openblas()
    if lib is None:
        yield
        return
    with _LOCK:
        if _DEPTH[0] == 0:
            _DEPTH[1] = int(lib.openblas_get_num_threads())
            lib.openblas_set_num_threads(1)
        _DEPTH[0] += 1
    try:
        yield
    finally:
        with _LOCK:
            _DEPTH[0] -= 1
            if _DEPTH[0] == 0:
                lib.openblas_set_num_threads(_DEPTH[1])
