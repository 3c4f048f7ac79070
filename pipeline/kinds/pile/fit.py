"""Pile scenes: the angle of repose against the friction and geometric models of :mod:`models.pile`.

Photo: the flank angles of the one profile (:mod:`pipeline.kinds.pile.measure`).
The reported left/right angles are the lines tangent to the berry tops
(``tangent``); their uncertainty combines the statistical one (that fit's)
with a systematic one in quadrature: the disagreement with it of the other
estimators of the same line (``SAME_LINE``: the upper envelope of all
columns) beyond what their own statistical errors explain,

    syst^2 = sum_i w_i max(0, (x_i - x_t)^2 - s_i^2 - s_t^2) / sum_i w_i,  w_i = 1 / (s_i^2 + s_t^2),

so an estimator that is unstable on a short flank (large s_i) neither
inflates nor dominates it; the mean angle likewise. The estimators of
other lines (whole flank, lower half and best window of the mean profile,
arctan(H/L) and arctan(2H/D) through the outermost berry) are reported
for comparison only: with a few berries per flank they differ from the
tangent by the summit and toe berries' shapes, not by chance. The base line (plate edge) has already
taken out the camera roll, reported as ``roll_deg``: the base line's
inclination atan(dy/dx) in the picture (y down: positive when the plate
runs down to the right on screen), with ``plate_edge_found`` and
``roll_deg_err`` (the base line's slope error: the plate-edge line's, or
the supporting line's where no edge is seen). A base line turned by d
turns the left flank by +d and the right by -d, so that error is added in
quadrature to the left and right errors (``left_deg_roll_err``,
``right_deg_roll_err``) and not to the mean angle's.

Video of a growing heap: the same per frame gives the angle against time
(``angle_vs_time.csv``); an avalanche is a fall of the (3-frame median)
angle by more than max(1 deg, 4 x the frame-to-frame noise) below its
running maximum; the angle just before each avalanche is the maximum angle
of stability. The final angle is the median over the settled frames at the
end (the trailing frames whose angle and height stay within tolerance of
the last ones), with the errors of the median frame.

Against the models: the static friction coefficient a pure-friction
picture would need, mu_s = tan(theta), and the difference from the
geometric angle of a heap of equal spheres (23.8 deg) in units of the
uncertainty.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import ndimage

from models import pile
from pipeline._shared.numerics import robust_sigma
from pipeline.core.detections import Detections
from pipeline.core.errors import CranberryError
from pipeline.core.kind import Analysis
from pipeline.core.scene import Scene
from pipeline.kinds.pile import figures
from pipeline.kinds.pile.detect import picture
from pipeline.kinds.pile.measure import ESTIMATORS, SAME_LINE, measure_profile

AVALANCHE_MIN_DEG = 1.0
SETTLED_TOL_DEG, SETTLED_TOL_PX = 0.5, 1.5


def _combine(value: float, stat: float, others: list[tuple[float, float]]) -> tuple[float, float]:
    """(systematic, total) of ``value`` +- ``stat`` against the other estimators' (value, stat error) (deg).

    The systematic error is the precision-weighted excess disagreement of
    the module docstring (non-finite estimators left out); the total its
    quadrature sum with ``stat``.
    """
    x = np.array([v for v, e in others if math.isfinite(v) and math.isfinite(e)])
    var = np.array([e * e for v, e in others if math.isfinite(v) and math.isfinite(e)]) + stat * stat
    syst = math.sqrt(float(np.sum(np.maximum(0.0, (x - value) ** 2 - var) / var) / np.sum(1 / var))) if x.size else 0.0
    return syst, math.hypot(stat, syst)


def frame_angles(u: np.ndarray, h: np.ndarray, toe_inset: float) -> dict:
    """One profile's angles (deg) with statistical, systematic and total errors, and the estimators; ``toe_inset``
    (px): the toes' (:func:`~pipeline.kinds.pile.measure.measure_profile`)."""
    m = measure_profile(u, h, toe_inset)
    out = {k: m[k] for k in ("H_px", "D_px", "H_px_err", "radius_px_err")}
    reported, others = ESTIMATORS[0], SAME_LINE
    for side in ("left", "right"):
        f = m[side]
        stat = f[f"{reported}_err"]
        syst, total = _combine(f[reported], stat, [(f[e], f[f"{e}_err"]) for e in others])
        out.update(
            {
                f"{side}_deg": f[reported],
                f"{side}_deg_err": total,
                f"{side}_deg_stat_err": stat,
                f"{side}_deg_syst_err": syst,
            }
        )
    stat = m[f"mean_{reported}_err"]
    syst, total = _combine(m[f"mean_{reported}"], stat, [(m[f"mean_{e}"], m[f"mean_{e}_err"]) for e in others])
    out.update(
        {
            "angle_deg": m[f"mean_{reported}"],
            "angle_deg_err": total,
            "angle_deg_stat_err": stat,
            "angle_deg_syst_err": syst,
            "radius_px": m["radius_px"],
        }
    )
    out["estimators"] = {
        e: {
            "left_deg": m["left"][e],
            "right_deg": m["right"][e],
            "mean_deg": m[f"mean_{e}"],
            "left_err": m["left"][f"{e}_err"],
            "right_err": m["right"][f"{e}_err"],
            "mean_err": m[f"mean_{e}_err"],
        }
        for e in ESTIMATORS
    }
    out["estimators"]["height"]["mean_deg"] = m["mean_height"]  # arctan(2H/D)
    out["profile"] = m
    return out


def count_avalanches(t: np.ndarray, angle: np.ndarray) -> tuple[list[float], list[float], float]:
    """(onset times of the avalanches, angle just before each, threshold deg) of an angle series.

    The onset is the last frame still within a quarter of the threshold of the peak.
    """
    a = ndimage.median_filter(angle, size=3, mode="nearest")
    noise = robust_sigma(np.diff(a)) if a.size > 3 else 0.0
    thr = max(AVALANCHE_MIN_DEG, 4 * noise)
    times, peaks = [], []
    top, top_i, armed, low = a[0], 0, True, a[0]
    for i, v in enumerate(a):
        if armed:
            if v > top:
                top, top_i = v, i
            elif v < top - thr:
                onset = top_i + int(np.flatnonzero(a[top_i : i + 1] >= top - 0.25 * thr)[-1])
                times.append(float(t[onset]))
                peaks.append(float(top))
                armed, low = False, v
        else:
            low = min(low, v)
            if v > low + 0.5 * thr:
                armed, top, top_i = True, v, i
    return times, peaks, thr


def settled_frames(angle: np.ndarray, height: np.ndarray) -> np.ndarray:
    """Indices of the trailing frames whose angle and height stay near those of the last three frames."""
    ref_a, ref_h = float(np.median(angle[-3:])), float(np.median(height[-3:]))
    k = angle.size
    while k > 0 and abs(angle[k - 1] - ref_a) < SETTLED_TOL_DEG and abs(height[k - 1] - ref_h) < SETTLED_TOL_PX:
        k -= 1
    return np.arange(k, angle.size)


def analyze(scene: Scene, detections: Detections, out_dir: Path, progress: bool = False) -> Analysis:
    """The angles of every frame and the fit against the models (see the module docstring).

    Returns the measurement fields and the outputs: ``annotated.png`` (the
    measured frame, read from the media, annotated), that frame as
    ``heap.jpg`` with its profile points and base line as ``heap_profile.csv``
    (the paper's Fig. 6(c) draws them; the fields ``flank_lines`` hold the
    fitted flanks in the base frame, px) and, for a video,
    ``angle_vs_time.csv`` and ``angle_vs_time.png``; ``out_dir`` is not used.
    """
    table = detections.table
    missing = [c for c in ("toe_inset_px", "toe_inset_err_px") if c not in table]
    if missing:
        raise CranberryError(
            f"the detections lack {', '.join(missing)} (made by an older version): track the scene again", scene.media
        )
    warnings = detections.warnings
    frames = []
    for frame, g in table.groupby("frame", sort=True):
        try:
            a = frame_angles(g["u_px"].to_numpy(), g["h_px"].to_numpy(), float(g["toe_inset_px"].iloc[0]))
        except ValueError as exc:
            warnings.append(f"frame {frame}: no flank fit ({exc})")
            continue
        roll_err = float(g["roll_deg_err"].iloc[0]) if "roll_deg_err" in g else 0.0
        a.update(
            frame=int(frame),
            t_s=float(g["t_s"].iloc[0]),
            roll_deg=float(g["roll_deg"].iloc[0]),
            roll_deg_err=roll_err,
            plate_edge=bool(g["plate_edge"].iloc[0]),
        )
        for side in ("left", "right"):  # a base line turned by d turns the flanks by +d and -d: not the mean
            a[f"{side}_deg_roll_err"] = roll_err
            a[f"{side}_deg_err"] = math.hypot(a[f"{side}_deg_err"], roll_err)
        base_err = float(g["base_err_px"].iloc[0]) if "base_err_px" in g else 0.0
        turn = math.radians(roll_err)  # a base line turned by d about its point lifts the apex by d u_apex
        a["H_px_err"] = math.hypot(a["H_px_err"], base_err, turn * a["profile"]["apex_u_px"])
        doubt = float(g["toe_doubt_px"].iloc[0]) if "toe_doubt_px" in g else 0.0
        inset_err = float(g["toe_inset_err_px"].iloc[0])
        a["D_px_err"] = math.hypot(turn * a["profile"]["toe_dh_px"], doubt, inset_err)
        frames.append(a)
    if not frames:
        raise CranberryError("no frame gave a flank fit (too few profile points on the flanks)", scene.media)
    is_video = not detections.meta.get("is_image", scene.is_image)
    out: dict = {}
    if is_video and len(frames) >= 3:
        series = pd.DataFrame(
            [
                {
                    k: f[k]
                    for k in (
                        "frame",
                        "t_s",
                        "left_deg",
                        "right_deg",
                        "angle_deg",
                        "angle_deg_err",
                        "H_px",
                        "D_px",
                        "roll_deg",
                    )
                }
                for f in frames
            ]
        )
        angle = series["angle_deg"].to_numpy()
        times, peaks, thr = count_avalanches(series["t_s"].to_numpy(), angle)
        settled = settled_frames(angle, series["H_px"].to_numpy())
        if settled.size < 3:
            warnings.append(
                f"the heap has not settled at the end ({settled.size} still frames): "
                "the final angle is from the last 3 frames"
            )
            settled = np.arange(max(angle.size - 3, 0), angle.size)
        median_i = int(settled[np.argsort(angle[settled])[settled.size // 2]])
        chosen = frames[median_i]
        final = {k: float(np.median([frames[i][k] for i in settled])) for k in ("left_deg", "right_deg", "angle_deg")}
        out.update(
            {
                "angle_csv": "angle_vs_time.csv",
                "n_avalanches": len(times),
                "avalanche_times_s": times,
                "max_angle_deg": float(np.median(peaks)) if peaks else math.nan,
                "avalanche_threshold_deg": thr,
                "n_frames_measured": len(frames),
                "settled_frames": [int(frames[settled[0]]["frame"]), int(frames[settled[-1]]["frame"])],
                "settled_from_s": float(frames[settled[0]]["t_s"]),
            }
        )
    else:
        chosen, final, series, settled = frames[-1], {}, None, None
    angle_keys = ("left_deg", "right_deg", "angle_deg")
    result = {k: final.get(k, chosen[k]) for k in angle_keys}
    for k in angle_keys:
        for suffix in ("_err", "_stat_err", "_syst_err", "_roll_err"):
            if k + suffix in chosen:
                result[k + suffix] = chosen[k + suffix]
    px, rel = scene.px_per_m, scene.scale_rel_err
    mu, theta = pile.friction_coefficient(result["angle_deg"]), math.radians(result["angle_deg"])
    geometric = pile.geometric_angle_deg()
    out = {
        **result,
        "estimators": chosen["estimators"],
        "height_m": chosen["H_px"] / px,
        "height_m_err": math.hypot(chosen["H_px_err"], chosen["H_px"] * rel) / px,  # the scale's too
        "base_diameter_m": chosen["D_px"] / px,
        "base_diameter_m_err": math.hypot(chosen["D_px_err"], chosen["D_px"] * rel) / px,
        "height_px": chosen["H_px"],
        "height_px_err": chosen["H_px_err"],
        "base_diameter_px": chosen["D_px"],
        "base_diameter_px_err": chosen["D_px_err"],
        "radius_px": chosen["radius_px"],
        "radius_px_err": chosen["radius_px_err"],
        "scale_rel_err": rel,
        "roll_deg": chosen["roll_deg"],
        "roll_deg_err": chosen["roll_deg_err"],
        "plate_edge_found": chosen["plate_edge"],
        "measured_frame": chosen["frame"],
        "friction_coefficient": mu,
        "friction_coefficient_err": math.radians(result["angle_deg_err"]) / math.cos(theta) ** 2,
        "geometric_angle_deg": geometric,
        "disc_angle_deg": pile.disc_angle_deg(),
        "geometric_z_score": (result["angle_deg"] - geometric) / result["angle_deg_err"],
        **out,
    }
    profile = chosen["profile"]
    out["flank_lines"] = {side: {k: float(v) for k, v in profile[side]["fit"].items()} for side in ("left", "right")}
    out["heap_image"], out["heap_profile_csv"] = "heap.jpg", "heap_profile.csv"
    image = picture(scene, chosen["frame"])
    rows = table.loc[table["frame"] == chosen["frame"], list(figures.PROFILE_COLUMNS)].reset_index(drop=True)
    outputs = {
        "annotated.png": lambda: figures.plot_annotated(image, rows, out, scene.name).figure,
        "heap.jpg": image,
        "heap_profile.csv": rows,
    }
    if series is not None:
        outputs["angle_vs_time.csv"] = series
        outputs["angle_vs_time.png"] = lambda: figures.plot_angle_vs_time(series, out, scene.name).figure
    out["figures"] = [name for name in outputs if name.endswith(".png")]
    return Analysis(fields=out, outputs=outputs)
