"""The check the calibration page shows: the scene kind's own detector run on the chosen frame.

The frame is written losslessly (PNG) into a temporary folder and the
kind's ``detect`` stage runs on it as a one-picture scene with the proposed
calibration (``roi``, ``waterline``, scale). What it found is returned as
shapes in image pixels, read off the detections' columns (circles from
``x_px, y_px`` with ``r_px`` or ``radius_px``; the waterline from
``waterline_y_px, waterline_slope``; the boom from ``boom_*_px``; a heap's
outline from ``x_px, y_px`` alone), with lengths in millimetres on the
proposed scale (``length_mm = length_px / px_per_m * 1000``) so that a wrong
scale shows as an implausible berry.
"""

from __future__ import annotations

import dataclasses
import tempfile
from pathlib import Path

import cv2
import numpy as np

from models.constants import PLAUSIBLE_RADIUS_M
from pipeline._shared.camera import VideoWriter
from pipeline.core.downscale import downscaled_scene, full_point, whole_factor
from pipeline.core.errors import CranberryError
from pipeline.core.scene import Scene
from pipeline.kinds import get_kind

#: frames of a video the check runs on: the chosen one and the next (the cluster detector needs 3)
CHECK_FRAMES = 3


def _mm(px: float, px_per_m: float) -> float:
    return float(px) / px_per_m * 1e3


def _length(px: float, px_per_m: float, digits: int = 1) -> str:
    """``px`` in mm on the proposed scale, or in pixels where the scene has none yet (a printed target's
    scale is measured in the analysis)."""
    return f"{_mm(px, px_per_m):.{digits}f} mm" if np.isfinite(px_per_m) else f"{float(px):.{digits}f} px"


def shapes(table, px_per_m: float, width: int) -> tuple[list[dict], list[str]]:
    """(shapes to draw, lines of text) of one frame's detections ``table`` (a kind's detections columns)."""
    if "found" in table:
        table = table[table["found"].astype(bool)]
    out, notes = [], []
    radius = next((c for c in ("r_px", "radius_px") if c in table), None)
    drawn = (
        ["x_px", "y_px"]
        + ([radius] if radius else [])
        + [c for c in ("waterline_y_px", "waterline_slope") if c in table]
    )
    table = table[np.isfinite(table[drawn].to_numpy(float)).all(axis=1)]
    if table.empty:
        return out, ["the detector found nothing on this frame"]
    if radius is not None:
        for row in table.itertuples():
            out.append({"type": "circle", "x": row.x_px, "y": row.y_px, "r": getattr(row, radius), "label": "berry"})
        r = table[radius].to_numpy(float)
        r_mm = _mm(np.median(r), px_per_m)
        lo, hi = (1e3 * v for v in PLAUSIBLE_RADIUS_M)
        notes.append(
            f"{len(r)} {'berry' if len(r) == 1 else 'berries'} found; radius "
            f"{_length(np.median(r), px_per_m, 2)}{' (median)' if len(r) > 1 else ''} on this scale"
            + (
                ""
                if not np.isfinite(r_mm) or lo <= r_mm <= hi
                else f": a cranberry is {lo:g}-{hi:g} mm, check the ruler's ends and length"
            )
        )
        if not np.isfinite(px_per_m):
            notes.append("the scale comes from the printed target, measured when the scene is analysed")
    else:
        order = np.argsort(table["x_px"].to_numpy(float))
        points = table[["x_px", "y_px"]].to_numpy(float)[order]
        out.append({"type": "polyline", "points": points.tolist(), "label": "heap outline"})
        span = np.ptp(points, axis=0)
        notes.append(f"heap outline: {_length(span[0], px_per_m)} wide, {_length(span[1], px_per_m)} high")
    if "waterline_y_px" in table:
        first = table.iloc[0]
        y_at = lambda x: float(first["waterline_y_px"] + first["waterline_slope"] * (x - first["x_px"]))  # noqa: E731
        out.append({"type": "line", "a": [0.0, y_at(0.0)], "b": [width - 1.0, y_at(width - 1.0)], "label": "waterline"})
        notes.extend(
            f"berry {i + 1}: h/R = {row.h_over_R:.4f} +- {row.h_over_R_err:.4f}"
            + (" (cut by the picture's edge)" if row.cut_by_edge else "")
            for i, row in enumerate(table.itertuples())
        )
    if "boom_r_px" in table:
        first = table.iloc[0]
        out.append(
            {
                "type": "circle",
                "x": first["boom_cx_px"],
                "y": first["boom_cy_px"],
                "r": first["boom_r_px"],
                "label": "boom",
            }
        )
        notes.append(f"boom radius {_length(first['boom_r_px'], px_per_m)} on this scale")
    return out, notes


def _write_clip(folder: Path, frames: list[tuple[np.ndarray, float]]) -> Path:
    """The frames as the check's media in ``folder``: an H.264 video at crf 0 (their times), or a PNG of the
    first alone (one frame, or a size H.264 cannot hold: odd)."""
    if len(frames) == 1 or any(n % 2 for n in frames[0][0].shape[:2]):
        path = folder / "frame.png"
        if not cv2.imwrite(str(path), cv2.cvtColor(frames[0][0], cv2.COLOR_RGB2BGR)):
            raise CranberryError("could not write the frame for the check", path)
        return path
    path = folder / "clip.mp4"
    t0 = frames[0][1]
    fps = (len(frames) - 1) / max(frames[-1][1] - t0, 1e-6)
    with VideoWriter(path, fps, crf=0) as video:
        for rgb, t in frames:
            video.write(rgb, t - t0)
    return path


def check(scene: Scene, frames: list[tuple[np.ndarray, float]], name: str) -> dict:
    """Run ``scene``'s detector on ``frames`` ((RGB uint8, t_s): the chosen frame and, for a video, the
    CHECK_FRAMES - 1 after it, which a detector of motion needs); what the page draws for the first.

    ``{"shapes": [...], "notes": [...], "warnings": [...]}``, or ``{"error": "..."}`` where the detector
    finds nothing it can use (a one-line reason, ``name`` for the media: the calibration may still be right).
    """
    detect = get_kind(scene.kind, scene.yaml_path).stages().detect
    height, width = frames[0][0].shape[:2]
    k = whole_factor(width, height)
    if k > 1:  # as the analysis does (pipeline.core.downscale); the shapes are drawn back at full size
        frames = [(cv2.resize(rgb, (width // k, height // k), interpolation=cv2.INTER_AREA), t) for rgb, t in frames]
    with tempfile.TemporaryDirectory(prefix="cranberry-calibrate-") as tmp:
        media = _write_clip(Path(tmp), frames)
        one = dataclasses.replace(scene, folder=Path(tmp), media=media, frame_rate=None)
        one = downscaled_scene(one, k, media) if k > 1 else one
        try:
            det = detect(one, progress=False)
        except CranberryError as exc:
            return {"error": str(exc).replace(str(one.yaml_path), "scene.yaml").replace(str(media), name)}
    table = det.table[det.table["frame"] == det.table["frame"].min()]
    drawn, notes = shapes(table, one.px_per_m, frames[0][0].shape[1])
    if k > 1:
        drawn = [_enlarged(shape, k) for shape in drawn]
        notes.append(f"checked at 1/{k} scale, as the analysis measures a photo this large")
    return {"shapes": drawn, "notes": notes, "warnings": list(det.warnings)}


def _enlarged(shape: dict, k: int) -> dict:
    """A shape drawn on a picture downscaled by ``k``, in the full picture's pixels (centres at integers)."""
    out = dict(shape)
    if "x" in out:
        out["x"], out["y"] = full_point([out["x"], out["y"]], k)
    if "r" in out:
        out["r"] = float(out["r"]) * k
    for key in ("a", "b"):
        if key in out:
            out[key] = full_point(out[key], k)
    if "points" in out:
        out["points"] = [full_point(p, k) for p in out["points"]]
    return out
