"""Find one red berry in a chroma window: segmentation plus a sub-pixel centroid.

The berry is located on the red-difference map ``red = Cr - Cb`` (large for
red, negative for blue-green water, about 0 for grey), which is insensitive
to brightness changes, so shadows and uneven light matter little. In a
window around the prediction the background level and noise are estimated
robustly (median, MAD); the berry is the connected region above half way
between the background and the berry's own interior level (the half-maximum
contour of a blurred edge lies on the true edge), with holes from the
specular highlight filled. The centre is the centroid of the soft weights
w = clip((red - bg) / (interior - bg), 0, 1); the radius is 2 sqrt(lambda_min)
of their second moments (for a disc, the variance along any axis is R^2/4;
the minor axis is unaffected by vertical motion blur).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from pipeline._shared.numerics import median, robust_sigma

#: minimal berry/background contrast in robust noise units and in chroma levels
MIN_SNR = 6.0
MIN_CONTRAST = 6.0


@dataclass(frozen=True)
class Blob:
    """A berry in plane coordinates (pixels of the map that was searched)."""

    x: float
    y: float
    r: float
    r_area: float
    contrast: float
    touches_edge: bool  # the region reaches the border of the searched window


def _sample(img: np.ndarray, max_samples: int = 1024) -> np.ndarray:
    """A regular subsample of a map, about ``max_samples`` values (a view)."""
    stride = max(1, int(np.sqrt(img.size / max_samples)))
    return img[::stride, ::stride]


def _background(img: np.ndarray) -> tuple[float, float]:
    """Robust level and noise (median, :func:`robust_sigma` + 0.5) of a map, from :func:`_sample`.

    The berry covers a small part of the map, so it does not move the median.
    """
    sample = _sample(img)
    return float(median(sample)), robust_sigma(sample) + 0.5


#: 4-neighbourhood structuring element: two dilations by it reach the pixels within city-block distance 2
CROSS = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))


def fill_holes(mask: np.ndarray) -> np.ndarray:
    """``mask`` (2-D bool) with its holes filled: the pixels outside it that no 4-connected path of such
    pixels joins to the border (:func:`scipy.ndimage.binary_fill_holes`; a flood fill, a fraction of its time)."""
    outside = cv2.copyMakeBorder((~mask).view(np.uint8), 1, 1, 1, 1, cv2.BORDER_CONSTANT, value=1)
    cv2.floodFill(outside, None, (0, 0), 2, flags=4)
    return outside[1:-1, 1:-1] != 2


def find_blob(
    red: np.ndarray, luma: np.ndarray | None = None, min_area: float = 4.0, guess: tuple[float, float] | None = None
) -> Blob | None:
    """Locate the berry in ``red`` (2-D float32 map); None when nothing stands out.

    With ``guess`` the candidate region nearest to it wins, else the one with
    the highest peak. ``red`` may be a ratio chroma / (luma + c); then pass
    ``luma + c`` as ``luma``, and an edge pixel's coverage alpha is found by
    inverting the mixture of berry (ratio q_b, luma Y_b) and background
    (q_w, Y_w): alpha = Y_w (q - q_w) / (Y_b (q_b - q) + Y_w (q - q_w)),
    since a ratio does not mix linearly.
    """
    smooth = cv2.blur(red, (3, 3))
    bg, sigma = _background(smooth)
    peak = float(smooth.max())
    if peak - bg < max(MIN_SNR * sigma, MIN_CONTRAST):
        return None
    mask = (smooth > bg + 0.5 * (peak - bg)).view(np.uint8)
    # 16-bit labels where they cannot overflow (8-connected regions are a pixel apart: one per 2 x 2
    # block at most, and the background): OpenCV labels them in a third of the time of 32-bit ones
    rows, cols = mask.shape
    ltype = cv2.CV_16U if ((rows + 1) // 2) * ((cols + 1) // 2) < 2**16 - 1 else cv2.CV_32S
    n, labels, stats, cents = cv2.connectedComponentsWithStats(mask, connectivity=8, ltype=ltype)
    if n < 2:
        return None
    areas = stats[1:, cv2.CC_STAT_AREA]
    ok = np.flatnonzero(areas >= min_area) + 1
    if ok.size == 0:
        return None
    if ok.size == 1:
        best = int(ok[0])
    elif guess is not None:
        best = int(ok[np.argmin(np.hypot(cents[ok, 0] - guess[0], cents[ok, 1] - guess[1]))])
    else:  # the region holding the highest peak, else the largest
        at_peak = int(labels.flat[int(np.argmax(smooth))])
        best = at_peak if at_peak in ok else int(ok[int(np.argmax(stats[ok, cv2.CC_STAT_AREA]))])
    x0, y0, w, h = stats[best, :4].tolist()
    pad = 3
    ys0, xs0 = max(y0 - pad, 0), max(x0 - pad, 0)
    ys1, xs1 = min(y0 + h + pad, red.shape[0]), min(x0 + w + pad, red.shape[1])
    # interior level from the region itself (inside its padded bounding box: the same values in the same
    # order as over the whole window, at a fraction of the cost), then the half-level contour again
    region = labels[ys0:ys1, xs0:xs1] == best
    interior = float(median(smooth[ys0:ys1, xs0:xs1][region]))
    level = bg + 0.5 * (interior - bg)
    sub = red[ys0:ys1, xs0:xs1]
    core = fill_holes(region)
    near = cv2.dilate(core.view(np.uint8), CROSS, iterations=2).view(bool)
    if luma is None:
        weight = np.clip((sub - bg) / max(interior - bg, 1e-6), 0.0, 1.0)
    else:
        lsub = luma[ys0:ys1, xs0:xs1]
        y_b = float(median(lsub[core])) if core.any() else float(median(lsub))
        y_w = float(median(_sample(luma)))  # the water's level (its noise is not needed)
        q = np.clip(sub, bg, interior)
        berry = y_w * (q - bg)
        weight = berry / np.maximum(y_b * (interior - q) + berry, 1e-6)
    weight = weight * near  # a new array (C order: the float32 sums below run in that order)
    weight[core & (sub < level)] = 1.0  # fill highlight holes (the weights are at most 1)
    total = float(weight.sum())
    if total < min_area:
        return None
    xs, ys = np.arange(xs0, xs1), np.arange(ys0, ys1)[:, None]  # the pixel grid, broadcast (not built)
    cx, cy = float((weight * xs).sum() / total), float((weight * ys).sum() / total)
    dx, dy = xs - cx, ys - cy
    wdx, wdy = weight * dx, weight * dy
    sxy = (wdx * dy).sum()
    cov = np.array([[(wdx * dx).sum(), sxy], [sxy, (wdy * dy).sum()]]) / total
    lam_min = float(np.linalg.eigvalsh(cov)[0])
    touches = bool(x0 <= 0 or y0 <= 0 or x0 + w >= red.shape[1] or y0 + h >= red.shape[0])
    return Blob(cx, cy, 2.0 * np.sqrt(max(lam_min, 0.0)), np.sqrt(total / np.pi), interior - bg, touches)
