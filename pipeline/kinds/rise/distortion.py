"""Rise scenes: what an uncalibrated lens's distortion may do to v_T, tau_s and the radius.

A scale read off a ruler (``reference: {a, b, length_m}``) on a picture whose
lens was not calibrated (no ``camera:`` lens file) carries the lens's radial
distortion twice: in the ruler's length and, differently, in the berry's
track, which lies elsewhere in the picture and spans other radii. The
distortion magnifies the track by a position-dependent factor, so it moves
v_T (the scale at the track against the ruler's) and tau_s (the warp bends
the shape of z(t)) as well as a measured radius.

Phone cameras correct most of their lenses' distortion themselves; what is
left is of the order of a per cent or two at the picture's corners. The
track, the ruler's two points and the radii are undistorted with the first
radial term p_u = c + (p_d - c)(1 + k1 |p_d - c|^2 / r_n^2) (c the picture's
centre, r_n its half-diagonal, k1 > 0 barrel) at k1 = :data:`K1_SYST`, taken
as one standard uncertainty of that residual, and the rise is measured and
fitted again: the shifts of v_T, tau_s and the moment radius are their
standard uncertainties from the lens, fully correlated (one k1 moves them
all). On the ray-traced rise of ``validation/samples/rise-s1-d060`` (barrel
k1 = 0.02 by that definition, 0.6 m) the shifts are -0.64 % (v_T) and
-1.6 % (tau_s) against measured-minus-true errors of +0.85 % and +1.6 %,
+0.2 % and 0.0 % once undistorted with a lens file.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np

from pipeline.core.detections import Detections
from pipeline.core.errors import CranberryError
from pipeline.core.scene import Scene
from pipeline.kinds.rise.measure import measure

#: one standard uncertainty of an uncalibrated phone lens's residual radial distortion: the first radial
#: coefficient normalised by the picture's half-diagonal (2 % at the corners)
K1_SYST = 0.02


def _centre_r2(points, width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
    """(offsets of pixel points (N, 2) from the picture's centre c, their squared radii over the half-diagonal's)."""
    c = np.array([(width - 1) / 2.0, (height - 1) / 2.0])
    d = np.asarray(points, dtype=float) - c
    return d, (d**2).sum(axis=-1) / float(c @ c)


def radial_undistort(points, width: int, height: int, k1: float) -> np.ndarray:
    """Pixel points (N, 2) of a picture width x height px undistorted by the first radial term:
    p_u = c + (p_d - c)(1 + k1 |p_d - c|^2 / r_n^2), c = ((width - 1) / 2, (height - 1) / 2), r_n = |c|."""
    d, r2 = _centre_r2(points, width, height)
    return np.asarray(points, dtype=float) + d * (k1 * r2)[..., None]


def lens_shifts(
    scene: Scene, detections: Detections, measured: tuple[float, float, float], radius_px: float, fit: Callable
) -> dict | None:
    """Relative shifts of v_T, tau_s, the paper's line's v_T and the moment radius when the picture is
    undistorted at k1 = :data:`K1_SYST` (module docstring), or None where the scale needs none of it: a
    lens file corrects the distortion, a printed target or a given px_per_m is no ruler read off the picture.

    ``measured``: (v_T in m/s, tau_s in s, the line's v_T in m/s or NaN) as fitted; ``radius_px``: the
    track's median moment radius; ``fit(t, z)``: the same fits on another track, returning such a triple.
    A warped track that can no longer be measured (the fit window lost) gives None; a line missing from
    either fit, a shift of 0 for it.
    """
    if scene.lens is not None or scene.target is not None or len(scene.reference_points) != 2:
        return None
    w, h = int(detections.meta["width"]), int(detections.meta["height"])
    table = detections.table.copy()
    xy = radial_undistort(table[["x_px", "y_px"]].to_numpy(), w, h, K1_SYST)
    r2 = _centre_r2(xy, w, h)[1]
    table["x_px"], table["y_px"] = xy[:, 0], xy[:, 1]
    table["r_px"] = table["r_px"] * (1.0 + 2.0 * K1_SYST * r2)  # the mean of radial (3 k1) and tangential (k1)
    ratio = math.dist(*radial_undistort(scene.reference_points, w, h, K1_SYST)) / math.dist(*scene.reference_points)
    try:
        track = measure(
            dataclasses.replace(scene, px_per_m=scene.px_per_m * ratio), dataclasses.replace(detections, table=table)
        )
    except CranberryError:
        return None
    f = track.fit
    warped = fit(f["t_s"].to_numpy(), f["z_m"].to_numpy())
    v, tau, line = (
        w1 / w0 - 1.0 if math.isfinite(w0) and math.isfinite(w1) else 0.0 for w0, w1 in zip(measured, warped)
    )
    return {
        "k1": K1_SYST,
        "v_T": v,
        "tau_s": tau,
        "v_T_linear": line,
        "radius": track.radius_px / ratio / radius_px - 1.0,
    }
