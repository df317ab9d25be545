"""How the figure files draw their texts: unhinted glyphs (the cost of matplotlib 3.11's
per-glyph hinting), and the combining dot of θ̇ above its θ, not beside it."""

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest
from matplotlib.artist import Artist
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from dynscale.plots import style
from dynscale.quantities import by_kind


class _Probe(Artist):
    """Records the hinting in force whenever the figure is drawn."""

    def __init__(self, seen):
        super().__init__()
        self.seen = seen

    def draw(self, renderer):
        self.seen.append(matplotlib.rcParams["text.hinting"])


def test_figure_files_are_drawn_unhinted_and_rcparams_left_as_they_were(tmp_path):
    seen: list[str] = []
    fig = style.fixed_figure((3.0, 2.0))
    fig.add_subplot().set_title("θ̇ / limit")
    fig.add_artist(_Probe(seen))
    with matplotlib.rc_context({"text.hinting": "default"}):  # matplotlib's own default
        path = style.save_figure(fig, tmp_path, "probe", dpi=50)
        assert matplotlib.rcParams["text.hinting"] == "default"
    assert seen == ["no_hinting"] == [style.TEXT_HINTING]
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def _ink(text: str, rotation: float) -> tuple[int, int, int, int]:
    """(left, top, right, bottom) in pixels of what ``text`` draws, large, unhinted."""
    fig = Figure(figsize=(2.0, 2.0), dpi=100)
    # anchored at the start of the baseline, which the dot does not move
    fig.text(0.5, 0.5, text, fontsize=40, rotation=rotation, rotation_mode="anchor", va="baseline")
    canvas = FigureCanvasAgg(fig)
    with matplotlib.rc_context({"text.hinting": style.TEXT_HINTING}):
        canvas.draw()
    dark = np.asarray(canvas.buffer_rgba())[:, :, 0] < 128
    rows, cols = np.flatnonzero(dark.any(axis=1)), np.flatnonzero(dark.any(axis=0))
    return int(cols[0]), int(rows[0]), int(cols[-1]), int(rows[-1])


@pytest.mark.skipif(
    tuple(int(p) for p in matplotlib.__version__.split(".")[:2]) < (3, 11),
    reason="the combining dot is laid out over its letter by matplotlib >= 3.11's text layout",
)
def test_the_combining_dot_of_theta_dot_is_drawn_over_the_theta():
    """The motor velocity's symbol θ̇ is θ and U+0307: laid out by matplotlib ≥ 3.11 (its
    complex text layout) the dot sits above the θ; without it, it would be a glyph of its
    own beside the θ (a wider, not a taller, ink box)."""
    symbol = by_kind("motor_velocity").label.split(" [")[0]
    assert symbol == "θ\u0307"
    left, top, right, bottom = _ink("θ", 0)
    dleft, dtop, dright, dbottom = _ink(symbol, 0)
    assert abs((dright - dleft) - (right - left)) <= 2  # no wider
    assert dbottom == bottom and dtop < top - 3  # taller, above
    # rotated as on a y axis: the dot to the left of the θ's top, the ink no taller
    left, top, right, bottom = _ink("θ", 90)
    dleft, dtop, dright, dbottom = _ink(symbol, 90)
    assert abs((dbottom - dtop) - (bottom - top)) <= 2
    assert dright == right and dleft < left - 3
