"""Contact sheet: crops of the media with each detection drawn on it.

:func:`draw_later` renders it in a second thread while the tracker decodes the
rest of the video (its crops are all taken by 11/12 of the frames), so that the
PNG is ready, or nearly, when the tracking ends.
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from pipeline._shared.plot import figure_png

#: crops on a contact sheet (spread evenly over the frames)
SHEET_CROPS = 12

#: grey (0-255) between the cells of the mosaic
GAP_GREY = 255
LABEL_BOX = {"facecolor": "white", "alpha": 0.75, "linewidth": 0, "pad": 1.0}


def contact_sheet(crops: list[dict], title: str, columns: int = 6):
    """A grid of crops (``image``, ``x``, ``y``, ``r``, ``t_s``) with circle and cross; the Figure.

    The crops are pasted into one mosaic image (each in a cell the size of
    the largest, 4 px apart) drawn on a single axes, each crop's time in its
    top left corner: one axes lays out and renders in a fraction of the time of one
    axes per crop. A bare :class:`~matplotlib.figure.Figure`, not pyplot's: :func:`draw_later` draws
    it in a second thread while the main one may draw with pyplot, whose figure registry is shared.
    """
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle

    n = len(crops)
    cols = min(columns, n)
    rows = int(np.ceil(n / cols))
    gap = 4
    cell_h = max(c["image"].shape[0] for c in crops) + gap
    cell_w = max(c["image"].shape[1] for c in crops) + gap
    mosaic = np.full((rows * cell_h, cols * cell_w, 3), GAP_GREY, np.uint8)
    fig = Figure(figsize=(2.0 * cols, 2.0 * rows + 0.3))
    ax = fig.subplots()
    for k, c in enumerate(crops):
        y0, x0 = (k // cols) * cell_h, (k % cols) * cell_w
        h, w = c["image"].shape[:2]
        mosaic[y0 : y0 + h, x0 : x0 + w] = c["image"]
        ax.add_patch(Circle((x0 + c["x"], y0 + c["y"]), c["r"], fill=False, color="yellow", lw=1))
        ax.plot([x0 + c["x"]], [y0 + c["y"]], "+", color="cyan", ms=8)
        ax.text(x0 + 3, y0 + 3, f"t = {c['t_s']:.3f} s", ha="left", va="top", fontsize=7, bbox=LABEL_BOX)
    ax.imshow(mosaic, interpolation="antialiased")
    ax.axis("off")
    ax.set_title(title, fontsize=9)
    fig.subplots_adjust(left=0.01, right=0.99, bottom=0.01, top=0.94)
    return fig


def draw_later(crops: list[dict], title: str) -> Callable[[], bytes]:
    """Start rendering :func:`contact_sheet` of ``crops`` (no longer changed) to PNG in a second thread; the
    function returning its bytes (waiting for them; an error of the drawing is raised there)."""
    pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="contact-sheet")
    job = pool.submit(lambda: figure_png(contact_sheet(crops, title=title)))
    pool.shutdown(wait=False)  # the thread ends with its one job
    return job.result
