"""One figure style for every plot: the Okabe–Ito colour-blind-safe palette and Agg figures."""

from __future__ import annotations

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

ORANGE = "#E69F00"
SKY = "#56B4E9"
GREEN = "#009E73"
BLUE = "#0072B2"
VERMILLION = "#D55E00"
PURPLE = "#CC79A7"
GREY = "#555555"


def new_figure(width_in: float, height_in: float) -> Figure:
    """A figure with a constrained layout on an Agg canvas (no screen, no pyplot state)."""
    fig = Figure(figsize=(width_in, height_in), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


#: Largest side of a raster image handed to matplotlib [pixels]: a figure shows at most a few
#: thousand pixels, and matplotlib's resampling holds about 90 bytes per image pixel (a 20 km
#: corridor at 1 m cells doubled the peak memory of `cover --plot`).
MAX_IMAGE_SIDE = 2048


def block_max(codes: np.ndarray, max_side: int = MAX_IMAGE_SIDE) -> tuple[np.ndarray, int]:
    """``codes`` (ny, nx) reduced to at most ``max_side`` pixels a side, and ``k`` (1: unchanged).

    Each pixel holds the largest code of its k×k block.

    With codes ordered by concern (outside < seen in time < expired < never seen), a reduced
    pixel shows the worst cell it holds: a single missed cell stays visible.
    """
    ny, nx = codes.shape
    k = max(1, -(-max(ny, nx) // max_side))
    if k == 1:
        return codes, 1
    py, px = -(-ny // k) * k, -(-nx // k) * k
    pad = np.full((py, px), codes.min(initial=0), dtype=codes.dtype)
    pad[:ny, :nx] = codes
    return pad.reshape(py // k, k, px // k, k).max(axis=(1, 3)), k
