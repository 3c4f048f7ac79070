"""Contact sheet: crops of the media with each detection drawn on it."""

from __future__ import annotations

import numpy as np

from pipeline._shared.plot import pyplot


def contact_sheet(crops: list[dict], title: str, columns: int = 6):
    """A grid of crops (``image``, ``x``, ``y``, ``r``, ``t_s``) with circle and cross; the Figure."""
    plt = pyplot()

    n = len(crops)
    cols = min(columns, n)
    rows = int(np.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(2.0 * cols, 2.2 * rows), squeeze=False)
    for ax in axes.ravel():
        ax.axis("off")
    for ax, c in zip(axes.ravel(), crops):
        ax.imshow(c["image"])
        ax.add_patch(plt.Circle((c["x"], c["y"]), c["r"], fill=False, color="yellow", lw=1))
        ax.plot([c["x"]], [c["y"]], "+", color="cyan", ms=8)
        ax.set_title(f"t = {c['t_s']:.3f} s", fontsize=8)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    return fig
