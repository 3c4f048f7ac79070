"""Matplotlib set-up shared by every figure module (private)."""

from __future__ import annotations

from pathlib import Path

from pipeline.core.atomic import atomic_path


def pyplot():
    """matplotlib.pyplot on the non-interactive Agg backend (no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


#: resolution of the saved figures, dots per inch
DPI = 110


def save_figure(fig, path: str | Path, dpi: int = DPI) -> Path:
    """Save ``fig`` to ``path`` atomically and close it."""
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi)
    pyplot().close(fig)
    return path


def figure_png(fig, dpi: int = DPI) -> bytes:
    """The PNG file :func:`save_figure` would write of ``fig`` (same bytes), in memory; ``fig`` is closed."""
    import io

    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi)
    pyplot().close(fig)
    return buffer.getvalue()
