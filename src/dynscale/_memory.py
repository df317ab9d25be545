"""Large arrays of a scaling in anonymous memory maps of small pages. Private to the package:
shared by :mod:`dynscale.polynomials`, :mod:`dynscale._rows` and :mod:`dynscale.feasible`.

Every array of a 10⁶-sample scaling is larger than the C library's largest reuse threshold
(32 MB), so each call takes it fresh from the operating system and pays the first touch of
every page; at 10⁵ samples most arrays are recycled from the heap instead. numpy advises
transparent huge pages for its arrays of 4 MB and more, and on the virtual machines the
benchmarks run on the first touch of a huge page costs far more than that of its 512 small
pages (measured, one 10⁶-sample Panda ``scale()``: 2.0 s of system time with numpy's
arrays, 0.9 s with these maps). A map's pages are also backed only when written, so the
planes of coefficients that stay zero take no memory (``np.zeros`` may hand out, and clear,
memory the process used before).
"""

from __future__ import annotations

import math
import mmap

import numpy as np

__all__ = ["MAPPED_BYTES", "RECYCLED_BYTES", "mapped_zeros"]

#: Arrays of at least this many bytes are memory-mapped by default; smaller ones are numpy's.
MAPPED_BYTES = 1 << 20
#: The C library recycles freed blocks up to this size (glibc's largest mmap threshold):
#: an array written whole is best left to numpy below it (no page is touched anew).
RECYCLED_BYTES = 32 << 20


def mapped_zeros(
    shape: tuple[int, ...], dtype: type | np.dtype = float, least: int = MAPPED_BYTES
) -> np.ndarray:
    """Zeros of ``shape`` and ``dtype``, C-ordered: an anonymous map from ``least`` bytes on
    (see the module), else ``np.zeros``.

    Examples
    --------
    >>> a = mapped_zeros((1000, 2000), dtype=np.int8)  # 2 MB: a map
    >>> a.shape, a.dtype, int(a.sum()), a.flags.writeable, a.base is not None
    ((1000, 2000), dtype('int8'), 0, True, True)
    >>> mapped_zeros((1000, 2000), np.int8, least=RECYCLED_BYTES).base is None  # numpy's
    True
    """
    kind = np.dtype(dtype)
    size = math.prod(shape) * kind.itemsize
    if size < least or not hasattr(mmap, "MAP_PRIVATE"):  # (not on Windows)
        return np.zeros(shape, dtype=kind)
    buffer = mmap.mmap(-1, size, flags=mmap.MAP_PRIVATE)
    return np.frombuffer(buffer, dtype=kind).reshape(shape)
