"""What every figure of :mod:`dynscale.plots` shares: styles, axes, panel grids, λ ranges,
joint labels and the one way figures are written to disk.

matplotlib is imported inside the functions that need it.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._checks import is_int, joint_label
from ..errors import InputError, InputTypeError

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    from ..intervals import IntervalSet

__all__ = [
    "DPI",
    "FIGSIZE",
    "JOINT_STYLES",
    "LAM_AXIS_CLIP",
    "LAM_LABEL",
    "TEXT_HINTING",
    "check_joint",
    "check_range",
    "clip",
    "default_lam_range",
    "finite_ends",
    "fixed_figure",
    "fmt_lam",
    "grid_shape",
    "hline",
    "joint_label",
    "joint_style",
    "legend_below",
    "new_axes",
    "new_figure",
    "panel_grid",
    "plain_log_ticks",
    "save_figure",
    "set_margins",
    "text_inches",
]

#: Line styles of joints 1, 2, 3, ...: solid, dashed, then dotted and mixed dashes.
#: Dash-dot ("-.") is kept for the gravity-shifted bounds.
JOINT_STYLES: tuple[Any, ...] = (
    "-",
    "--",
    (0, (1, 1)),
    (0, (6, 2, 1, 2, 1, 2)),
    (0, (8, 3)),
    (0, (3, 1, 1, 1, 1, 1)),
)

#: The default range of a λ axis is clipped to this range.
LAM_AXIS_CLIP = (1e-3, 1e4)

#: The label of every λ axis: which way is faster.
LAM_LABEL = "scaling factor λ (λ > 1: faster than given)"

FIGSIZE = (7.0, 4.3)
DPI = 130


def new_axes(ax: Axes | None) -> Axes:
    """``ax``, or the axes of a new figure (pyplot's, so that it shows in notebooks)."""
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    _, ax = plt.subplots(figsize=FIGSIZE, layout="constrained")
    return ax


def new_figure(figsize: tuple[float, float] = FIGSIZE) -> Figure:
    """A figure outside pyplot (no global state), laid out by constrained layout."""
    from matplotlib.figure import Figure

    return Figure(figsize=figsize, dpi=DPI, layout="constrained")


def fixed_figure(
    figsize: tuple[float, float], rows: int = 1, cols: int = 1, **inches: float
) -> Figure:
    """A figure outside pyplot laid out once, from the shape of its grid of axes
    (:func:`set_margins`; ``inches``: its margins and gaps).

    Constrained layout measures every text of every axes, and the figure is drawn twice per
    save for it: most of the time of a figure of many panels (13.7 s of 16.8 s CPU for the
    Panda job's figures).
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, dpi=DPI)  # (its subplotpars= is reset by its own clear())
    set_margins(fig, rows, cols, **inches)
    return fig


def set_margins(
    fig: Figure,
    rows: int = 1,
    cols: int = 1,
    *,
    left: float = 0.8,
    right: float = 0.2,
    top: float = 0.45,
    bottom: float = 0.6,
    wgap: float = 0.6,
    hgap: float = 0.6,
) -> None:
    """Place the grid of axes of ``fig``: margins and gaps in inches, for the texts the
    figure holds (titles, tick labels, a legend below); ``rows`` and ``cols`` are those of
    the grid (:func:`panel_grid`: twice the panel columns)."""
    w, h = fig.get_size_inches()
    width = (w - left - right - (cols - 1) * wgap) / cols
    height = (h - top - bottom - (rows - 1) * hgap) / rows
    fig.subplots_adjust(
        left / w, bottom / h, 1 - right / w, 1 - top / h, wgap / width, hgap / height
    )


def text_inches(texts: Sequence[str], points: float) -> float:
    """The width in inches of the widest of ``texts`` in the default font at ``points``."""
    from matplotlib.font_manager import FontProperties
    from matplotlib.textpath import text_to_path

    font = FontProperties(size=points)
    widths = [text_to_path.get_text_width_height_descent(t, font, ismath=False)[0] for t in texts]
    return max(widths, default=0.0) / 72.0


def plain_log_ticks(axis: Any) -> None:
    """The decades of a log axis written as plain numbers (0.1, 1, 10), without minor ticks.

    matplotlib writes them as mathtext (10 to the k) by default: its parser is built on first
    use (a tenth of a second or more) and every label is parsed.
    """
    from matplotlib.ticker import FuncFormatter, NullLocator

    axis.set_minor_locator(NullLocator())
    axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))


def hline(ax: Axes, y: float, **kwargs: Any) -> Line2D:
    """A line across ``ax`` at height ``y``, as ``ax.axhline(y, **kwargs)`` draws it.

    ``axhline`` first reads the y limits to decide whether to rescale them, which autoscales
    the axes over everything drawn so far: several ms a line. ``y`` joins the data limits as
    with ``axhline`` (the limits come out the same).
    """
    from matplotlib.lines import Line2D

    line = Line2D([0.0, 1.0], [y, y], transform=ax.get_yaxis_transform(which="grid"), **kwargs)
    return ax.add_line(line)


def grid_shape(n: int) -> tuple[int, int]:
    """(rows, columns) of the panels of ``n`` joints."""
    cols = 1 if n == 1 else 2 if n <= 4 else 3 if n <= 9 else 4
    return -(-n // cols), cols


def panel_grid(fig: Figure, n: int, *, sharey: bool = False) -> list[Axes]:
    """``n`` axes in rows of equal width, with no empty panel: a short last row is centred.

    The x axes are shared; the y axes too when ``sharey``.
    """
    if n < 1:
        raise InputError(f"panels: expected at least 1, got {n}")
    rows, cols = grid_shape(n)
    grid = fig.add_gridspec(rows, 2 * cols)
    axes: list[Axes] = []
    for k in range(n):
        r, c = divmod(k, cols)
        in_row = min(cols, n - r * cols)
        start = (cols - in_row) + 2 * c  # half-column offset centres a short row
        share: dict[str, Any] = {"sharex": axes[0]} if axes else {}
        if sharey and axes:
            share["sharey"] = axes[0]
        axes.append(fig.add_subplot(grid[r, start : start + 2], **share))
    return axes


def joint_style(j: int) -> Any:
    return JOINT_STYLES[j % len(JOINT_STYLES)]


def check_joint(dof: int, joint: object) -> int:
    if not is_int(joint):
        raise InputTypeError(f"joint: expected an int index, got {type(joint).__name__}")
    if not 0 <= joint < dof:
        raise InputError(f"joint: expected an index in [0, {dof - 1}] (0-based), got {joint}")
    return int(joint)


def fmt_lam(lam: float) -> str:
    return "∞" if lam == np.inf else f"{lam:.4g}"


def finite_ends(sets: Sequence[IntervalSet]) -> np.ndarray:
    return np.concatenate([np.empty(0), *(s.finite_ends for s in sets)])


def default_lam_range(
    sets: Sequence[IntervalSet], focus: Sequence[IntervalSet] = ()
) -> tuple[float, float]:
    """From the least finite end / 10 to the greatest * 10, within :data:`LAM_AXIS_CLIP`.

    Ends of ``focus`` sets (the final sets) are always inside the range.
    """
    lo_clip, hi_clip = LAM_AXIS_CLIP
    ends = finite_ends(sets)
    key = finite_ends(focus)
    if ends.size == 0 and key.size == 0:
        return 0.1, 10.0
    both = np.concatenate([ends, key])
    lo = max(float(both.min()) / 10.0, lo_clip)
    hi = min(float(both.max()) * 10.0, hi_clip)
    if key.size:
        lo = min(lo, float(key.min()) / 2.0)
        hi = max(hi, float(key.max()) * 2.0)
    if hi <= lo:
        hi = lo * 100.0
    return float(lo), float(hi)


def check_range(lam_range: Sequence[float]) -> tuple[float, float]:
    lo, hi = (float(x) for x in lam_range)
    if not (0.0 < lo < hi < np.inf):
        raise InputError(f"lam_range: expected 0 < low < high < inf, got ({lo}, {hi})")
    return lo, hi


def clip(x: float, lo: float, hi: float) -> float:
    return float(min(max(x, lo), hi))


def legend_below(ax: Axes, ncol: int, fontsize: str = "small") -> int:
    """Move the legend of the axes below them, out of the way of the curves; returns its
    number of rows."""
    handles, labels = ax.get_legend_handles_labels()
    legend = ax.get_legend()
    if legend is not None:
        legend.remove()
    if not labels:
        return 0
    ax.figure.legend(
        handles,
        labels,
        loc="outside lower center",
        ncol=min(ncol, len(labels)),
        fontsize=fontsize,
        frameon=False,
    )
    return -(-len(labels) // ncol)


#: Beyond 4 × this many samples, Λ(i, t) is drawn per run of samples (see
#: :func:`dynscale.plots.scaling.drawn_sets`).
THIN_BUCKETS = 1000


#: How the texts of every figure file are hinted (``rcParams["text.hinting"]``): not at all.
#: matplotlib 3.11 sets the font size anew for each glyph it draws, and FreeType then re-runs
#: the font's TrueType hinting program (DejaVu Sans) before loading the glyph: 76 µs a glyph
#: against 21 µs unhinted, and the glyphs were most of a job figure's drawing time. At the
#: figures' 100-130 dpi a glyph moves by a fraction of a pixel; what is drawn is the same.
TEXT_HINTING = "no_hinting"


def save_figure(fig: Figure, folder: str | Path, stem: str, *, dpi: float | None = None) -> Path:
    """Write ``fig`` as ``<folder>/<stem>.png`` atomically (:func:`dynscale._files.write_atomic`).

    ``stem`` must be a file name (no path separator: a job named "../x" cannot write outside
    ``folder``); the folder is created when missing. Its texts are drawn unhinted
    (:data:`TEXT_HINTING`). Raises :class:`~dynscale.errors.OutputError` when the file cannot
    be written.
    """
    import io

    import matplotlib

    from .._files import file_in, write_atomic

    path = file_in(folder, f"{stem}.png")
    buffer = io.BytesIO()
    # zlib level 3: 35 % less time than the default 6 for files 18 % larger
    with matplotlib.rc_context({"text.hinting": TEXT_HINTING}):
        fig.savefig(
            buffer,
            format="png",
            dpi=dpi if dpi is not None else "figure",
            pil_kwargs={"compress_level": 3},
        )
    return write_atomic(path, buffer.getvalue())
