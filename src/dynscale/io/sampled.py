"""Sampled joint positions as read from a file (:class:`Samples`), and the checks every
reader of :mod:`dynscale.io.samples` and :mod:`dynscale.io.ros` makes of them.

Below both readers: each builds its :class:`Samples` with :func:`from_first`, and
:func:`dynscale.io.read_samples` picks the reader by the file's suffix.
"""

from __future__ import annotations

from collections.abc import Collection, Sequence
from dataclasses import dataclass, replace

import numpy as np

from .fields import fail

__all__ = ["RATES", "RATE_NAMES", "Samples", "check_names", "check_steps", "from_first"]


@dataclass(frozen=True, eq=False)
class Samples:
    """Sampled joint positions as read from a file, in the file's joint order.

    Attributes
    ----------
    times : ndarray, shape (samples,)
        s, from 0: the time since the first sample, finite and never decreasing.
    positions : ndarray, shape (samples, joints)
        In the file's units and joint order.
    joint_names : tuple of str, or None
        The file's joint names, None when the file names none.
    source : str
        The file (and topic, message) they came from, for messages.
    offset : float
        The first time in the file, s, which ``times`` are counted from.
    rates : tuple of ndarray
        The time derivatives q̇, q̈ (and q⁽³⁾, q⁽⁴⁾) like ``positions``, as far as the file
        gives them for every joint (dynscale's own CSV and NPZ exports: all four; ROS
        ``velocities`` and ``accelerations``: two); () when it gives fewer than two.
    """

    times: np.ndarray
    positions: np.ndarray
    joint_names: tuple[str, ...] | None
    source: str
    offset: float = 0.0
    rates: tuple[np.ndarray, ...] = ()

    @property
    def velocities(self) -> np.ndarray | None:
        """q̇ as given by the file, or None."""
        return self.rates[0] if self.rates else None

    @property
    def accelerations(self) -> np.ndarray | None:
        """q̈ as given by the file, or None."""
        return self.rates[1] if self.rates else None

    def rates_in_model_order(
        self, names: Sequence[str], *, name: str = "samples"
    ) -> tuple[np.ndarray, ...]:
        """:attr:`rates` as columns in the order of the model's joint ``names`` (as
        :meth:`in_model_order`)."""
        return tuple(
            replace(self, positions=d).in_model_order(names, name=name) for d in self.rates
        )

    def timing_hint(self) -> str:
        """Why a fit may see noise in times of a large offset (absolute timestamps), or "".

        As 64-bit floats, times near 1.7e9 s (UNIX times) resolve 2.4e-7 s: jitter of 5e-5
        of a 5 ms step, enough to drown the fourth derivative. Exact text or integer
        nanoseconds keep it; floats do not, so the hint is given from 1e-8 of the step on.
        """
        steps = np.diff(self.times)
        step = float(steps[steps > 0].min()) if (steps > 0).any() else 0.0
        rounding = float(np.spacing(abs(self.offset)))
        if step == 0.0 or rounding <= 1e-8 * step:
            return ""
        return (
            f" (the times of {self.source} start at {self.offset:.10g} s, absolute "
            f"timestamps: stored as 64-bit floats they resolve only {rounding:.2g} s, "
            f"{rounding / step:.2g} of the {step:.3g} s step; write the time since the first "
            "sample, or exact decimals or nanoseconds)"
        )

    def in_model_order(self, names: Sequence[str], *, name: str = "samples") -> np.ndarray:
        """Positions as columns in the order of the model's joint ``names``.

        Named columns are matched by name in any order; unknown and missing names are
        refused, naming them. Unnamed columns must be the model's joints in order.
        """
        n = len(names)
        q = self.positions
        if self.joint_names is None:
            if q.ndim != 2 or q.shape[1] != n:
                got = q.shape[1] if q.ndim == 2 else 1
                raise fail(
                    name, f"{n} joint columns after the time column", f"{got} in {self.source}"
                )
            return q
        unknown = [j for j in self.joint_names if j not in names]
        if unknown:
            raise fail(
                name,
                "joint names of the model (" + ", ".join(names) + ")",
                "unknown joint " + ", ".join(map(repr, unknown)) + f" in {self.source}",
            )
        lacking = [j for j in names if j not in self.joint_names]
        if lacking:
            raise fail(
                name,
                "a column for every joint of the model",
                "none for " + ", ".join(map(repr, lacking)) + f" in {self.source}",
            )
        order = [self.joint_names.index(j) for j in names]
        return q[:, order]

    def without(self, joints: Collection[str]) -> tuple[Samples, tuple[str, ...]]:
        """These samples without the columns of ``joints``, and the names dropped (in the
        file's order); unnamed columns are kept."""
        if self.joint_names is None:
            return self, ()
        keep = [i for i, j in enumerate(self.joint_names) if j not in joints]
        if len(keep) == len(self.joint_names):
            return self, ()
        dropped = tuple(j for j in self.joint_names if j in joints)
        names = tuple(self.joint_names[i] for i in keep)
        rates = tuple(d[:, keep] for d in self.rates)
        return replace(
            self, positions=self.positions[:, keep], joint_names=names, rates=rates
        ), dropped


def from_first(
    name: str,
    times: np.ndarray,
    positions: np.ndarray,
    names: tuple[str, ...] | None,
    source: str,
    *,
    exact: np.ndarray | None = None,
    rates: Sequence[np.ndarray] = (),
) -> Samples:
    """:class:`Samples` with the times checked (a 1-D array, finite, never decreasing) and
    counted from the first; ``exact`` are those times since the first, computed
    exactly (from text or integers) by the reader, when it could. ``rates`` are the first
    time derivatives the file gives, checked like the positions; an even number of them is
    kept (2 or 4: a Hermite interpolation of odd degree matches them at both ends)."""
    t = np.asarray(times, dtype=float)
    q = np.asarray(positions, dtype=float)  # its shape is checked by the fit
    if t.ndim != 1 or t.size == 0:
        raise fail(name, "one time per sample", f"times of shape {t.shape} in {source}")
    bad = ~np.isfinite(t)
    if bad.any():
        i = int(np.argmax(bad))
        raise fail(name, "finite times", f"t = {t[i]} at sample {i + 1} of {source}")
    check_steps(name, t, source)
    if exact is not None:
        # the floats of times near 1.7e9 s may tie where the exact times go back
        check_steps(name, exact, source, " (counted from the first)")
    since = exact if exact is not None else t - t[0]
    kept = list(rates)[: 2 * (min(len(rates), 4) // 2)]
    given = tuple(_like(name, d, q, RATE_NAMES[k], source) for k, d in enumerate(kept))
    return Samples(since, q, names, source, float(t[0]), given)


def check_steps(
    name: str,
    t: np.ndarray,
    source: str,
    since: str = "",
    *,
    strict: bool = False,
    what: str = "samples",
) -> None:
    """Refuse times ``t`` that decrease (or repeat, if ``strict``), naming the first two
    that do: ``what`` they are (samples, waypoints) and where (``source``)."""
    bad = np.diff(t) <= 0 if strict else np.diff(t) < 0
    if bad.any():
        i = int(np.argmax(bad))
        raise fail(
            name,
            "strictly increasing times" if strict else "times that never decrease",
            f"t = {t[i]:.10g} s then {t[i + 1]:.10g} s{since} at {what} {i + 1} and {i + 2} "
            f"of {source}",
        )


#: The time derivatives a file may give, in order, as its CSV columns and NPZ arrays name them.
RATES = ("dq", "ddq", "d3q", "d4q")
RATE_NAMES = ("velocities", "accelerations", "jerks", "snaps")


def _like(name: str, values: np.ndarray, q: np.ndarray, what: str, source: str) -> np.ndarray:
    """Derivatives of the positions ``q``: finite, one per position."""
    arr = np.asarray(values, dtype=float)
    if arr.shape != q.shape:
        raise fail(name, f"{what} shaped like the positions {q.shape}", f"{arr.shape} in {source}")
    bad = ~np.isfinite(arr)
    if bad.any():
        i = int(np.argwhere(bad)[0][0])
        raise fail(name, f"finite {what}", f"{arr[bad][0]} at sample {i + 1} of {source}")
    return arr


def check_names(name: str, names: Sequence[str], source: str) -> tuple[str, ...]:
    out = tuple(names)
    bad = [j for j in out if not j.strip()]
    if bad:
        raise fail(name, "a name for every joint", f"an empty joint name in {source}")
    seen = {j for j in out if out.count(j) > 1}
    if seen:
        raise fail(name, "each joint named once", "repeated " + ", ".join(map(repr, sorted(seen))))
    return out
