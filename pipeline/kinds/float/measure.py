"""Float scenes: per-frame berry fits to one cap height per berry (a video is averaged over its frames).

Each berry's h/R, R and position are the means over the frames it was
measured in. The statistical uncertainty of the mean is the larger of the
typical per-frame fit error and the frame-to-frame scatter, each divided by
sqrt(n_frames) (frames of berries at rest differ by noise only; the larger
one also covers fits whose error estimate is optimistic). Two parts of h/R's
error are the same in every frame, so no averaging removes them: the level's,
``h_over_R_level_err`` = sigma_level cos(slope) / R (R the one h/R is in; the
same waterline and the same edge error of its columns, and with the camera off
level where in the surface band the level lies), and the outline's common shift
at the cap's top, :func:`pipeline.kinds.float.detect.edge_shift_px` / R (where
the outline lies within a blurred, compressed edge depends on colours, noise and
the berry's skin; measured by the circle fit's residual scatter). Both are taken
out of the frames' errors before and added back after (their mean over the frames).
The contact angle (:mod:`pipeline.kinds.float.contact`) is the first frame's.
"""

from __future__ import annotations

import math

import numpy as np

from pipeline.core.detections import Detections
from pipeline.core.errors import CranberryError
from pipeline.core.scene import Scene
from pipeline.kinds.float.detect import edge_shift_px


def _mean_err(values: np.ndarray, errors: np.ndarray) -> tuple[float, float]:
    n = values.size
    scatter = float(np.std(values, ddof=1)) if n > 1 else 0.0
    return float(np.mean(values)), max(float(np.median(errors)), scatter) / math.sqrt(n)


def _contact(rows) -> dict:
    """The contact angle measured on the berry's first frame (detect.py), NaN with the reason where none."""
    if "contact_angle_deg" not in rows:
        return {
            "contact_angle_deg": math.nan,
            "contact_angle_err_deg": math.nan,
            "contact_angle_scale_deg": math.nan,
            "contact_angle_note": "not measured",
            "meniscus_cover_px": math.nan,
        }
    first = rows.sort_values("frame").iloc[0]
    note = first["contact_angle_note"]
    return {
        "contact_angle_deg": float(first["contact_angle_deg"]),
        "contact_angle_err_deg": float(first["contact_angle_err_deg"]),
        # detections of an older version have no sensitivity to the scale: none counted
        "contact_angle_scale_deg": float(first.get("contact_angle_scale_deg", 0.0)),
        "contact_angle_note": note if isinstance(note, str) else "",
        "meniscus_cover_px": float(first["meniscus_cover_px"]),
    }


def _vertical(rows) -> dict:
    """The vertical semi-axis h/R is in (px) and its error, averaged as R is (:func:`_mean_err`) over the frames
    that use it; NaN where none does (or the detections have no such column)."""
    used = rows[np.isfinite(rows["radius_vertical_px"].to_numpy(float))] if "radius_vertical_px" in rows else rows[:0]
    if used.empty:
        return {"radius_vertical_px": math.nan, "radius_vertical_err_px": math.nan}
    rv, rv_err = _mean_err(used["radius_vertical_px"].to_numpy(float), used["radius_vertical_err_px"].to_numpy(float))
    return {"radius_vertical_px": rv, "radius_vertical_err_px": rv_err}


def _r_used(rows) -> np.ndarray:
    """Per frame, the R (px) that h/R is in: the vertical semi-axis where used (detect.py), else the cap's circle."""
    rv = rows["radius_vertical_px"].to_numpy(float) if "radius_vertical_px" in rows else np.full(len(rows), np.nan)
    return np.where(np.isfinite(rv), rv, rows["radius_px"].to_numpy(float))


def _level_err(rows) -> np.ndarray:
    """Per frame, the level's part of h/R's error: sigma_level cos(slope) / R (:func:`_r_used`)."""
    slope = rows["waterline_slope"].to_numpy(float)
    return rows["waterline_err_px"].to_numpy(float) / np.sqrt(1.0 + slope**2) / _r_used(rows)


def _edge_err(rows) -> np.ndarray:
    """Per frame, the outline's common shift's part of h/R's error: edge_shift_px(rms_px) / R (:func:`_r_used`)."""
    return edge_shift_px(rows["rms_px"].to_numpy(float)) / _r_used(rows)


def measure(scene: Scene, detections: Detections) -> list[dict]:
    """One dict per berry, left to right: position, R, h/R with errors, frame count and flags."""
    table = detections.table
    needed = {
        "berry",
        "x_px",
        "y_px",
        "radius_px",
        "radius_err_px",
        "h_over_R",
        "h_over_R_err",
        "cut_by_edge",
        "rms_px",
    }
    if table.empty or not needed <= set(table.columns):
        raise CranberryError(f"float detections need the columns {', '.join(sorted(needed))}", scene.media)
    berries = []
    for _, rows in table.groupby("berry"):
        level, edge = _level_err(rows), _edge_err(rows)
        own = np.sqrt(np.maximum(rows["h_over_R_err"].to_numpy(float) ** 2 - level**2 - edge**2, 0.0))
        hr, hr_err = _mean_err(rows["h_over_R"].to_numpy(float), own)
        r, r_err = _mean_err(rows["radius_px"].to_numpy(float), rows["radius_err_px"].to_numpy(float))
        hr_err = math.sqrt(hr_err**2 + float(np.mean(edge)) ** 2 + float(np.mean(level)) ** 2)
        berries.append(
            {
                "x_px": float(rows["x_px"].mean()),
                "y_px": float(rows["y_px"].mean()),
                "radius_px": r,
                "radius_px_err": r_err,
                "h_over_R": hr,
                "h_over_R_err": hr_err,
                "waterline_y_px": float(rows["waterline_y_px"].mean()),
                "waterline_err_px": float(rows["waterline_err_px"].mean()),
                "h_over_R_level_err": float(np.mean(level)),
                "waterline_slope": float(rows["waterline_slope"].mean()),
                "n_frames": len(rows),
                "n_points": int(rows["n_points"].median()),
                "arc_deg": float(rows["arc_deg"].median()),
                "band_px": float(rows["band_px"].median()),
                "rms_px": float(rows["rms_px"].median()),
                "cut_by_edge": bool(rows["cut_by_edge"].astype(bool).any()),
                "thin_cap": bool(rows["thin_cap"].astype(bool).any()),
                **_vertical(rows),
                **_contact(rows),
            }
        )
    berries.sort(key=lambda b: b["x_px"])
    return berries
