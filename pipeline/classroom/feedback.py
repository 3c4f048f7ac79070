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


def _ok(x) -> bool:
    return isinstance(x, (int, float)) and math.isfinite(x)


def plot_rows(path: Path, rows: pd.DataFrame) -> Path:
    """One panel per graded row: reference +- uncertainty, pass band, the student's value +- theirs."""
    plt = _plt()
    fig, axes = plt.subplots(len(rows), 1, figsize=(6.5, 1.25 * len(rows) + 0.4), squeeze=False)
    for ax, r in zip(axes[:, 0], rows.to_dict("records")):
        ref, ref_err, err = (
            r["reference"],
            r["reference_err"] if _ok(r["reference_err"]) else 0.0,
            r["uncertainty"] if _ok(r["uncertainty"]) else 0.0,
        )
        half = max(r["tolerance_rel"] * abs(ref), Z_PASS * math.hypot(ref_err, err))
        ax.axvspan(ref - half, ref + half, color="#cde8d4", label="pass band")
        if ref_err:
            ax.axvspan(ref - ref_err, ref + ref_err, color="#8fbf9b", label="reference ± 1σ")
        ax.axvline(ref, color="k", lw=1.2, label="reference")
        ax.errorbar(
            [r["value"]],
            [0],
            xerr=[err] if err else None,
            fmt="o",
            color="#1a7f37" if r["pass"] else "#b3001b",
            capsize=4,
            label="your value",
        )
        span = max(half, abs(r["value"] - ref), err) * 1.6 or abs(ref) * 0.1 or 1.0
        ax.set_xlim(ref - span, ref + span)
        ax.set_yticks([])
        ax.set_title(
            f"{r['scene']}: {r['quantity']} ({r['unit']}) — {'pass' if r['pass'] else 'fail'}", fontsize=9, loc="left"
        )
    axes[0, 0].legend(fontsize=7, loc="upper right", ncols=4)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=100)
    plt.close(fig)
    return path


def write_feedback(grades: pd.DataFrame, out_dir: str | Path, results_dir: str | Path | None = None) -> list[Path]:
    """Write ``out_dir/<student>.html`` for every student in ``grades``; return the pages."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    pages = []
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
            png = plot_rows(out_dir / f".{name}.png", graded)
            body.append(figure(png, "your values on the measurement (band: what passes)"))
            png.unlink()
        if results_dir is not None:
            for scene in sorted(set(graded["scene"])):
                folder = Path(results_dir) / scene
                body += [figure(p, f"{scene}: {p.name}") for p in images(folder)]
        path = out_dir / f"{name}.html"
        with atomic_path(path) as tmp:
            tmp.write_text(page(f"feedback: {student}", "\n".join(body)), encoding="utf-8")
        pages.append(path)
    return pages
