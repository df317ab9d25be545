"""What dynscale's numba kernels share: the on-disk cache and the notice of a cold compile.

Every kernel module (:mod:`dynscale.jets`, :mod:`dynscale._roots`, :mod:`dynscale.feasible`)
decorates with :func:`njit` instead of ``numba.njit``:

* the kernels are cached on disk (``cache=True``): next to the source, else in numba's
  user-wide cache; where neither can be written (a system-wide install run by a user without
  a writable home) in a folder of the user's own under the temporary directory, else not at
  all;
* a kernel's numba dispatcher is made at its first call (:class:`Kernel`), not when its
  module is imported: a command makes those of the kernels it runs, not all ~50;
* the first time a kernel of dynscale really compiles in a process (a cold cache: a new
  install, a new version of a kernel's source), one line, :data:`COMPILE_NOTICE`, goes to
  stderr when it is a terminal; loads from the cache say nothing. The compile is seen through
  numba's event API (``numba:compile`` is broadcast on a cache miss only), so no cache file is
  read twice and a warm call costs nothing extra.

Kernels that work on independent rows or samples take the range ``first:last`` they compute
and release the GIL: :func:`run_chunks` runs one on a few Python threads, chunk by chunk.
Each row or sample is computed alone by the same code, so the results are the same for any
number of threads (``NUMBA_NUM_THREADS``, default: the idle CPUs, :func:`thread_count`). Plain
threads rather than numba's ``parallel=True``: no threading layer to load at start-up, none
that spins on a loaded machine, and safe in forked processes and threaded callers.
"""

from __future__ import annotations

import functools
import inspect
import os
import stat
import sys
import tempfile
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numba
from numba.core import event
from numba.extending import typeof_impl

from ._cpus import cpus

__all__ = [
    "COMPILE_NOTICE",
    "LOADAVG",
    "Kernel",
    "load_target",
    "njit",
    "others_running",
    "run_chunks",
    "thread_count",
]

#: Said on stderr (a terminal), once per process, when a kernel compiles that no cache spares.
COMPILE_NOTICE = (
    "dynscale: compiling its numba kernels for this machine (once, up to half a minute; "
    "later runs load them from numba's cache)"
)


def njit(*signatures: Any, **options: Any) -> Any:
    """``numba.njit`` (``cache=True`` by default) that works where no cache can be written.

    Used as ``numba.njit`` is: ``@njit``, ``@njit(**options)`` or ``@njit(signature,
    **options)``; without a signature it returns a :class:`Kernel`, whose dispatcher is made
    at its first call (with a signature numba compiles at decoration, so it is made then).
    numba looks for a cache folder next to the source, then in the user's cache folder (or
    ``NUMBA_CACHE_DIR``), and raises when it makes the dispatcher if none is writable. Then:
    a private folder under the temporary directory (set as numba's cache folder), else no
    on-disk cache; either silently.
    """
    options.setdefault("cache", True)
    if len(signatures) == 1 and inspect.isfunction(signatures[0]):  # bare @njit
        return Kernel(options, signatures[0])
    if signatures:  # compiled at decoration, as numba does
        return lambda func: _decorate(signatures, options, func)
    return lambda func: Kernel(options, func)


class Kernel:
    """A kernel whose numba dispatcher is made at its first use, not on import.

    Making one costs about 0.5 ms of CPU and a test file written in its cache folder (2 ms
    of wall time on a loaded machine); dynscale's modules define some 50 kernels and
    helpers, of which a small job calls three, loaded from the cache: the helpers they
    inline are then never needed. Called, or used as a global by another kernel being
    compiled (numba types it through :func:`numba.extending.typeof_impl`, as a dispatcher),
    it is the dispatcher; its attributes (``py_func``, ``signatures``, ``stats`` ...) are
    the dispatcher's.
    """

    def __init__(self, options: dict[str, Any], func: Callable) -> None:
        self._options = options
        self._made: Any = None
        self._lock = threading.Lock()  # run_chunks may make the first call on threads
        functools.update_wrapper(self, func)

    @property
    def dispatcher(self) -> Any:
        """The numba dispatcher, made on the first call."""
        made = self._made
        if made is None:
            with self._lock:
                if self._made is None:
                    self._made = _decorate((), self._options, self.__wrapped__)
                made = self._made
        return made

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        made = self._made  # read directly: a simulation calls small kernels ~10^4 times
        return (made if made is not None else self.dispatcher)(*args, **kwargs)

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_"):  # copy, pickle, inspect (and __init__) probe these
            raise AttributeError(name)
        return getattr(self.dispatcher, name)


@typeof_impl.register(Kernel)
def _typeof_kernel(kernel: Kernel, context: Any) -> Any:
    """A kernel met as a global while numba compiles another: its dispatcher's type."""
    return typeof_impl(kernel.dispatcher, context)


def _decorate(signatures: tuple, options: dict[str, Any], func: Callable) -> Any:
    if not options["cache"]:
        return numba.njit(*signatures, **options)(func)
    try:
        return numba.njit(*signatures, **options)(func)
    except RuntimeError:  # "cannot cache function ...: no locator available"
        pass
    config: Any = numba.config
    folder = None if config.CACHE_DIR else _private_folder()
    if folder is not None:
        config.CACHE_DIR = str(folder)
        try:
            return numba.njit(*signatures, **options)(func)
        except RuntimeError:
            pass
    return numba.njit(*signatures, **{**options, "cache": False})(func)


def _private_folder() -> Path | None:
    """A folder under the temporary directory that only this user can write, or None.

    numba's cache files are pickles: a folder another user could write into is no cache.
    """
    getuid = getattr(os, "getuid", None)
    if getuid is None:
        return None
    folder = Path(tempfile.gettempdir()) / f"dynscale-numba-{getuid()}"
    try:
        folder.mkdir(mode=0o700, exist_ok=True)
        info = folder.lstat()
    except OSError:
        return None
    private = stat.S_ISDIR(info.st_mode) and not info.st_mode & (stat.S_IWGRP | stat.S_IWOTH)
    return folder if private and info.st_uid == getuid() and os.access(folder, os.W_OK) else None


class _Notice(event.Listener):
    """Prints :data:`COMPILE_NOTICE` at the start of the first compile of a dynscale kernel
    in this process (it stays registered, silent: numba broadcasts while iterating over the
    listeners, so it cannot remove itself then)."""

    due = True

    def on_start(self, ev: event.Event) -> None:
        if not self.due:
            return
        data = ev.data if isinstance(ev.data, dict) else {}
        func = getattr(data.get("dispatcher"), "py_func", None)
        if not str(getattr(func, "__module__", None) or "").startswith("dynscale."):
            return  # numba's own helpers, or a kernel of the user's
        self.due = False
        if _terminal():
            print(COMPILE_NOTICE, file=sys.stderr, flush=True)

    def on_end(self, ev: event.Event) -> None:
        pass


def _terminal() -> bool:
    try:
        return sys.stderr.isatty()
    except (AttributeError, ValueError):
        return False


_NOTICE = _Notice()
event.register("numba:compile", _NOTICE)


def load_target() -> None:
    """Initialise numba's CPU target now rather than at the first kernel call.

    numba does it before it loads any kernel, even from its cache: it imports all its
    implementations (and the scipy.linalg of its BLAS check) and makes some 60,000
    long-lived objects. Called by the command line's start-up, with the collector paused,
    so that they are frozen with the imports' objects: left to the first kernel call, they
    cost a warm ``dynscale scale examples/case1.toml`` 121 young and 10 middle-generation
    collections (0.1 s of its 1.2 s CPU, measured on a loaded machine), 13 and 1 this way.
    Nothing where numba's registry has moved (the kernels then initialise it as before).
    """
    try:
        from numba.core.registry import cpu_target

        refresh = cpu_target.target_context.refresh
    except (ImportError, AttributeError):
        return
    refresh()


def thread_count() -> int:
    """Threads for :func:`run_chunks`: ``NUMBA_NUM_THREADS`` when it is set; else the CPUs
    this process may run on that no other task is running on now (:func:`others_running`),
    at least one.

    On a loaded machine more threads than idle CPUs only wait for each other at every
    chunk's end (measured: a 100,000-sample Panda scale() took twice the wall time on 2
    threads as on 1 at a load of 4.4 on 2 CPUs); the results are the same either way.
    """
    config: Any = numba.config
    if os.environ.get("NUMBA_NUM_THREADS"):
        return max(1, int(config.NUMBA_NUM_THREADS))
    allowed = cpus()
    idle = int(allowed - others_running() + 0.5)
    return max(1, min(int(config.NUMBA_NUM_THREADS), allowed, idle))


#: Linux's count of the tasks running or waiting for a CPU now ("running/total" in it).
LOADAVG = "/proc/loadavg"


def others_running() -> float:
    """Tasks other than this thread running or waiting for a CPU: Linux's current count
    (:data:`LOADAVG`) less this thread; where there is none, the 1-minute load average
    less one (it counts this thread once it has run a while), or 0.

    Not the load average where the current count exists: it trails the last minute, and
    counts this process's own threads of the calls before (a scale() on 2 threads makes
    it 2 on an idle 2-CPU machine, which then looks busy: the rule before this one never
    chose 2 threads there), and a load just ended.
    """
    try:  # os.read: a third of open()'s 50 µs here
        fd = os.open(LOADAVG, os.O_RDONLY)
        try:
            text = os.read(fd, 256)
        finally:
            os.close(fd)
        return max(0.0, float(text.split()[3].split(b"/")[0]) - 1.0)
    except (OSError, IndexError, ValueError):
        pass
    getload = getattr(os, "getloadavg", None)
    try:
        return max(0.0, getload()[0] - 1.0) if getload is not None else 0.0
    except OSError:
        return 0.0


def run_chunks(kernel: Callable, args: tuple, size: int, chunk: int) -> None:
    """``kernel(*args, first, last)`` over ``0:size`` in chunks of ``chunk`` (a multiple of
    what the kernel needs its ``first`` to be), on :func:`thread_count` threads.

    One chunk, or one thread, runs in the calling thread; a failing chunk raises here.
    """
    starts = range(0, size, chunk)
    threads = min(thread_count(), len(starts)) if len(starts) > 1 else 1
    if threads <= 1:
        kernel(*args, 0, size)
        return
    from concurrent.futures import ThreadPoolExecutor  # not on a small job's start-up path

    with ThreadPoolExecutor(threads, thread_name_prefix="dynscale") as pool:
        done = [pool.submit(kernel, *args, s, min(s + chunk, size)) for s in starts]
        for future in done:
            future.result()
