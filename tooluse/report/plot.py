"""What the report's figures share: matplotlib's Agg canvas without pyplot's state, PNG bytes
at :data:`DPI`, fixed margins, a grid of panels, a log time axis and the colours."""

from __future__ import annotations

import io
import math

from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

__all__ = ["COLOURS", "DPI", "grid", "log_seconds", "margins", "render_png", "seconds_label"]

DPI = 120
COLOURS = ("#4c72b0", "#dd8452", "#55a868", "#c44e52", "#8172b3", "#937860", "#da8bc3",
           "#8c8c8c", "#ccb974")
"""The colour cycle of the figures (blue, orange, green, red, ...)."""


def render_png(fig: Figure) -> bytes:
    """The figure as PNG bytes at :data:`DPI` (no timestamp in the metadata)."""
    FigureCanvasAgg(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI, metadata={"Software": None})
    return buf.getvalue()


def seconds_label(x: float, _pos: object = None) -> str:
    """A tick of a time axis in plain text (no mathtext: it is slow to lay out)."""
    if x <= 0:
        return "0"
    if x < 1e-3:
        return f"{x * 1e6:g} µs"
    if x < 1:
        return f"{x * 1e3:g} ms"
    return f"{x:g} s"


def log_seconds(ax: Axes) -> None:
    """A log y axis of times with plain tick labels."""
    ax.set_yscale("log")
    ax.yaxis.set_major_locator(LogLocator(base=10, numticks=12))
    ax.yaxis.set_major_formatter(FuncFormatter(seconds_label))
    ax.yaxis.set_minor_locator(LogLocator(base=10, subs=(2.0, 5.0), numticks=12))
    ax.yaxis.set_minor_formatter(NullFormatter())


def margins(fig: Figure, left: float = 1.0, right: float = 0.2, top: float = 0.75,
            bottom: float = 0.6, wspace: float = 0.85, hspace: float = 0.95) -> None:
    """Fixed margins in inches (constrained layout measures every tick label: slow)."""
    w, h = fig.get_size_inches()
    gs = fig.axes[0].get_gridspec() if fig.axes else None
    rows, cols = gs.get_geometry() if gs is not None else (1, 1)
    cell_w = (w - left - right - wspace * (cols - 1)) / cols
    cell_h = (h - top - bottom - hspace * (rows - 1)) / rows
    fig.subplots_adjust(left=left / w, right=1 - right / w, top=1 - top / h, bottom=bottom / h,
                        wspace=wspace / cell_w, hspace=hspace / cell_h)


def grid(n: int, width: float = 5.2, height: float = 3.6) -> tuple[Figure, list[Axes]]:
    """A figure of ``n`` panels, two per row, each ``width`` × ``height`` inches."""
    cols = min(n, 2)
    rows = math.ceil(n / cols)
    fig = Figure(figsize=(width * cols, height * rows))
    axes = fig.subplots(rows, cols, squeeze=False).ravel().tolist()
    for ax in axes[n:]:
        ax.set_visible(False)
    margins(fig)
    return fig, axes[:n]
