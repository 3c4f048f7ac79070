"""The berry's radius from its silhouette edge, independent of the limb's shading.

The moment radius of :mod:`pipeline.kinds.rise.blob` (2 sqrt(lambda_min) of
the redness weights) weights the limb by r^2; a limb darkened by shading or
greyed by reflections (a waxy berry under a lamp, seen through glass) pulls
it in by 5-10 %. Here the edge is located along rays from the detected
centre, in full-resolution colour: per ray, the berry's colour c_in (median
over 0.3-0.7 r) and the background's c_out (median over OUTSIDE_R = 1.2-1.6 r,
the water just outside the silhouette) define a line in RGB, each sample is
projected on it (a = 0 berry, 1 background), and the edge is the first
outward crossing of a = 1/2 beyond 0.7 r (linear interpolation between
samples; the half-way point of a blurred step is the step). A dark limb
projects below 0 and so stays "berry" whatever its shade. The background is
taken close to the silhouette: a printed board or the tank's wall a few
pixels further out, taken for it, makes the water between count as berry
(water lies less than half way from red to white), and the edge lands on
the board (a ChArUco board 0.3 squares beside the path gave 14.2-14.5 px
edge radii for 12.3 on the rendered tilted preset when c_out was the median
over 1.5-2.2 r). Rays within EDGE_HALF_ANGLE_DEG of the horizontal only
(rolling shutter stretches the vertical extent); rays with less than
MIN_RAY_CONTRAST between c_in and c_out are skipped. A geometric circle
(:func:`pipeline._shared.numerics.circle_fit`) through the edge points, with
points beyond 3 robust sigma removed, gives the radius in pixels.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from pipeline._shared.numerics import circle_fit, robust_sigma

N_RAYS = 40
EDGE_HALF_ANGLE_DEG = 50.0
MIN_RAY_CONTRAST = 12.0  # RGB levels between the berry's and the background's colour on a ray
MIN_EDGE_POINTS = 10
STEP_PX = 0.25
#: the background's annulus on each ray, in moment radii (the moment radius is 0-10 % below the edge's)
OUTSIDE_R = (1.2, 1.6)


def _ray_angles() -> np.ndarray:
    """Ray directions (rad): N_RAYS spread over the two horizontal sectors of +-EDGE_HALF_ANGLE_DEG."""
    half = math.radians(EDGE_HALF_ANGLE_DEG)
    side = np.linspace(-half, half, N_RAYS // 2)
    return np.concatenate([side, np.pi + side])


def edge_radius(rgb: np.ndarray, cx: float, cy: float, r: float) -> float:
    """Silhouette radius (px) of the berry centred near (cx, cy) with moment radius r; NaN when not measurable.

    ``rgb``: H x W x 3 image (any dtype) holding the berry and at least 1.6 r
    of background around it; (cx, cy) in its pixel coordinates (pixel centres
    at integers).
    """
    if not (np.isfinite(r) and r >= 2.0):
        return math.nan
    img = np.ascontiguousarray(rgb, dtype=np.float32)
    angles = _ray_angles()
    s = np.arange(0.0, OUTSIDE_R[1] * r + STEP_PX, STEP_PX)
    xs = (cx + np.cos(angles)[:, None] * s[None, :]).astype(np.float32)
    ys = (cy + np.sin(angles)[:, None] * s[None, :]).astype(np.float32)
    prof = cv2.remap(img, xs, ys, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=(np.nan,) * 3)
    inside = (s >= 0.3 * r) & (s <= 0.7 * r)
    outside = (s >= OUTSIDE_R[0] * r) & (s <= OUTSIDE_R[1] * r)
    c_in = np.median(prof[:, inside], axis=1)  # rays x 3
    c_out = np.median(prof[:, outside], axis=1)
    d = c_out - c_in
    norm2 = np.einsum("ij,ij->i", d, d)
    ok = np.isfinite(norm2) & (norm2 > MIN_RAY_CONTRAST**2)
    a = np.einsum("ijk,ik->ij", prof - c_in[:, None, :], d) / np.where(ok, norm2, 1.0)[:, None]
    start = np.searchsorted(s, 0.7 * r)
    px, py = [], []
    for i in np.flatnonzero(ok):
        above = np.flatnonzero(a[i, start:] >= 0.5)
        if above.size == 0 or above[0] == 0:
            continue
        k = start + above[0]
        a0, a1 = a[i, k - 1], a[i, k]
        if not (np.isfinite(a0) and np.isfinite(a1)):
            continue
        edge = s[k - 1] + (0.5 - a0) / (a1 - a0) * STEP_PX
        px.append(cx + math.cos(angles[i]) * edge)
        py.append(cy + math.sin(angles[i]) * edge)
    px, py = np.asarray(px), np.asarray(py)
    keep = np.ones(px.size, bool)
    for _ in range(3):
        if keep.sum() < MIN_EDGE_POINTS:
            return math.nan
        fit = circle_fit(px[keep], py[keep])
        res = np.hypot(px - fit.cx, py - fit.cy) - fit.r
        new = np.abs(res) < 3.0 * robust_sigma(res[keep]) + 0.1
        if np.array_equal(new, keep):
            break
        keep = new
    if keep.sum() < MIN_EDGE_POINTS:
        return math.nan
    return float(circle_fit(px[keep], py[keep]).r)
