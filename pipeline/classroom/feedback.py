"""Per-student feedback pages: each submitted number drawn on the plot of its measurement.

For every graded row the page shows the reference value (measurement or
hidden truth) with its standard uncertainty and the pass band (the relative
tolerance, widened to ``Z_PASS`` combined uncertainties where that is wider),
and the student's value with their uncertainty; rows that could not be graded
are listed with their message. Where the scene was analysed, its own figures
(e.g. the rise fit with the model curve) follow.
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import pandas as pd

from pipeline.classroom.grading import Z_PASS
from pipeline.classroom.html import esc, figure, fmt, images, page, safe_names, table
from pipeline.core.atomic import atomic_path


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


#: a panel's x axis spans at most this many pass bands each side of the reference: a value farther off is
#: drawn as an arrow at the edge (else the band would shrink to a line)
MAX_BANDS = 20.0
#: no axis limit beyond this magnitude (matplotlib's tick arithmetic overflows near the float maximum)
AXIS_LIMIT = 1e300


def _ok(x) -> bool:
    return isinstance(x, (int, float)) and math.isfinite(x)


def axis_range(ref: float, half: float, value: float, err: float) -> tuple[float, float]:
    """A panel's x axis: the reference's pass band (``half`` wide each side) and the student's value
    +- ``err``, at most :data:`MAX_BANDS` bands each side and within twice :data:`AXIS_LIMIT`: finite,
    distinct limits for any finite numbers (a value beyond them is drawn at the edge)."""
    visible = max(abs(ref) * 1e-6, 1e-300) < half < math.inf  # else the band has no width on the axis
    band = half if visible else (abs(ref) * 0.1 if abs(ref) > 1e-300 else 1.0)
    span = max(min(max(half, abs(value - ref), err) * 1.6, MAX_BANDS * band), band)
    centre, span = min(max(ref, -AXIS_LIMIT), AXIS_LIMIT), min(span, AXIS_LIMIT)
    return centre - span, centre + span


def _panel(ax, r: dict) -> None:
    """One graded row on ``ax``: pass band, reference +- its uncertainty, the student's value +- theirs."""
    ref, ref_err, err = (
        r["reference"],
        r["reference_err"] if _ok(r["reference_err"]) else 0.0,
        r["uncertainty"] if _ok(r["uncertainty"]) else 0.0,
    )
    half = max(r["tolerance_rel"] * abs(ref), Z_PASS * math.hypot(ref_err, err))
    lo, hi = axis_range(ref, half, r["value"], err)

    def clip(x: float) -> float:
        return min(max(x, lo), hi)

    ax.axvspan(clip(ref - half), clip(ref + half), color="#cde8d4", label="pass band")
    if ref_err:
        ax.axvspan(clip(ref - ref_err), clip(ref + ref_err), color="#8fbf9b", label="reference ± 1σ")
    ax.axvline(clip(ref), color="k", lw=1.2, label="reference")
    x = clip(r["value"])
    ax.errorbar(
        [x],
        [0],
        xerr=[min(err, hi - lo)] if err else None,
        fmt="o" if x == r["value"] else (">" if x == hi else "<"),  # an arrow at the edge: off the axis
        color="#1a7f37" if r["pass"] else "#b3001b",
        capsize=4,
        label="your value",
    )
    ax.set_xlim(lo, hi)
    ax.set_yticks([])
    ax.set_title(
        f"{r['scene']}: {r['quantity']} ({r['unit']}) — {'pass' if r['pass'] else 'fail'}", fontsize=9, loc="left"
    )


def plot_rows(path: Path, rows: pd.DataFrame) -> Path:
    """One panel per graded row (:func:`_panel`), saved to ``path``."""
    plt = _plt()
    fig, axes = plt.subplots(len(rows), 1, figsize=(6.5, 1.25 * len(rows) + 0.4), squeeze=False)
    try:
        for ax, r in zip(axes[:, 0], rows.to_dict("records")):
            _panel(ax, r)
        axes[0, 0].legend(fontsize=7, loc="upper right", ncols=4)
        fig.tight_layout()
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=100)
    finally:
        plt.close(fig)
    return path


def write_feedback(grades: pd.DataFrame, out_dir: str | Path, results_dir: str | Path | None = None) -> list[Path]:
    """Write ``out_dir/<student>.html`` for every student in ``grades``; return the pages.

    Every page is made before the first is written: a failure leaves no page (nor the folder) behind.
    """
    out_dir = Path(out_dir)
    pages = feedback_pages(grades, results_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    for name, html in pages.items():
        with atomic_path(out_dir / name) as tmp:
            tmp.write_text(html, encoding="utf-8")
    return [out_dir / name for name in pages]


def feedback_pages(grades: pd.DataFrame, results_dir: str | Path | None = None) -> dict[str, str]:
    """The feedback page of every student in ``grades``: file name (``<student>.html``) -> HTML."""
    pages = {}
    names = safe_names(str(s) for s in grades["student"].unique())  # one page per student, never shared
    for student, rows in grades.groupby("student", sort=True):
        name = names[str(student)]
        graded = rows[rows["status"] == "graded"]
        body = [
            f"<h1>Feedback for {esc(student)}</h1>",
            f"<p>{int(graded['pass'].sum())} of {len(rows)} submitted values pass.</p>",
        ]
        body.append(
            table(
                [
                    "scene",
                    "quantity",
                    "unit",
                    "your value",
                    "your uncertainty",
                    "reference",
                    "reference uncertainty",
                    "difference",
                    "z",
                    "result",
                    "message",
                ],
                [
                    [
                        esc(r["scene"]),
                        esc(r["quantity"]),
                        esc(r["unit"]),
                        fmt(r["value"], 6),
                        fmt(r["uncertainty"], 3),
                        fmt(r["reference"], 6),
                        fmt(r["reference_err"], 3),
                        fmt(r["difference"], 3),
                        fmt(r["z"], 3),
                        (
                            '<span class="pass">pass</span>'
                            if r["pass"]
                            else '<span class="fail">'
                            + ("fail" if r["status"] == "graded" else "not graded")
                            + "</span>"
                        ),
                        esc(r["message"]),
                    ]
                    for r in rows.to_dict("records")
                ],
            )
        )
        if len(graded):
            with tempfile.TemporaryDirectory(prefix="cranberry-feedback-") as tmp:
                png = plot_rows(Path(tmp) / f"{name}.png", graded)
                body.append(figure(png, "your values on the measurement (band: what passes)"))
        if results_dir is not None:
            for scene in sorted(set(graded["scene"])):
                folder = Path(results_dir) / scene
                body += [figure(p, f"{scene}: {p.name}") for p in images(folder)]
        pages[f"{name}.html"] = page(f"feedback: {student}", "\n".join(body))
    return pages
