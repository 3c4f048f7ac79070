"""Numerics the scene kinds share: robust scale, redness, residual correlation, jackknife, circle and line fits.

Everything here is a function of arrays (pixels or SI units, as the caller's
arrays are); nothing reads media or files.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

#: the standard normal's third quartile Phi^-1(3/4): median |x - median x| of N(0, 1) samples
NORMAL_MAD = 0.6744897501960817


def median(x) -> np.floating:
    """The median of all of ``x`` (NaN if it holds one), exactly :func:`numpy.median`'s value and dtype.

    One partition of the flattened array, the two middle values averaged in its own dtype as NumPy does:
    a fifth of :func:`numpy.median`'s time on the small windows a tracker takes per video frame, where its
    argument handling costs more than the partition.
    """
    flat = np.ravel(x)
    if not np.issubdtype(flat.dtype, np.inexact):
        flat = flat.astype(float)  # as numpy.median averages integers
    n = flat.size
    if n == 0:
        return np.median(flat)  # NaN, with NumPy's warning
    k = n // 2
    if n % 2:
        part = np.partition(flat, (k, n - 1))  # the last: NaNs sort there
        mid = part[k]
    else:
        part = np.partition(flat, (k - 1, k, n - 1))
        mid = (part[k - 1] + part[k]) / 2
    return part[-1] if np.isnan(part[-1]) else mid


def robust_sigma(x, axis=None, center: float | None = None) -> np.ndarray | float:
    """Gaussian-consistent robust scale: median |x - c| / Phi^-1(3/4) = 1.4826 median |x - c| (NaNs propagate).

    c is the median of x by default, or ``center`` (0 for residuals about a
    fit, whose scale is their spread about zero); no values give NaN.
    :func:`scipy.stats.median_abs_deviation` with ``scale="normal"``, in NumPy alone (it is called
    per video frame, where SciPy's argument handling cost more than the median, and SciPy's stats
    module takes a second to import).
    """
    x = np.asarray(x, dtype=float)
    if x.size == 0:
        return math.nan
    if axis is None:
        return float(median(np.abs(x - (median(x) if center is None else center))) / NORMAL_MAD)
    c = np.median(x, axis=axis, keepdims=True) if center is None else center
    s = np.median(np.abs(x - c), axis=axis) / NORMAL_MAD
    return float(s) if np.ndim(s) == 0 else s


def redness(y, cr, cb, light: np.ndarray | None = None) -> np.ndarray:
    """Shading-invariant redness 64 (Cr - Cb) / (Y + 16) of YCrCb planes (float32).

    Chroma scales with the light, and so does Y, so the ratio is nearly
    independent of shading; the 128 offsets of Cb and Cr cancel in the
    difference. ``y``, ``cr``, ``cb``: 8-bit-scaled planes of any dtype;
    ``light``: Y + 16 in float32 where the caller has it already (``y`` is then not read).
    """
    if light is None:
        light = np.asarray(y, np.float32) + 16.0
    return 64.0 * (np.asarray(cr, np.float32) - cb) / light


def autocorrelation_inflation(residuals: np.ndarray) -> float:
    """Standard-error inflation sqrt((1 + r1) / (1 - r1)) of an AR(1) residual series.

    r1 is the lag-1 autocorrelation of ``residuals`` (clipped to [0, 0.9]):
    neighbouring frames or image rows share blur and compression errors, so
    n correlated residuals carry the information of about
    n (1 - r1) / (1 + r1) independent ones. Fewer than 4 residuals, or all
    equal, give 1. Where the correlation extends over many samples (a
    profile's residuals) use :func:`correlation_length` instead.
    """
    r = residuals - residuals.mean()
    denom = float(np.dot(r, r))
    if r.size < 4 or denom == 0:
        return 1.0
    r1 = min(max(float(np.dot(r[1:], r[:-1]) / denom), 0.0), 0.9)
    return math.sqrt((1 + r1) / (1 - r1))


def block_jackknife(t: np.ndarray, z: np.ndarray, result, statistic: Callable, blocks: int = 8) -> np.ndarray:
    """Covariance of ``statistic(params)`` from a delete-one-block jackknife over contiguous samples.

    cov = (B - 1) / B * sum_b (theta_b - mean)(theta_b - mean)^T over the B refits
    of the lmfit ``result`` (``result.model.fit(z, params, t=t)``) that each leave
    out one block of consecutive samples; ``statistic`` maps refitted Parameters
    to the vector theta. It sees slowly varying errors (light, lens, a detection
    bias that depends on the position) that the residual scatter does not.
    """
    edges = np.linspace(0, t.size, blocks + 1).astype(int)
    thetas = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        keep = np.r_[0:lo, hi : t.size]
        thetas.append(statistic(result.model.fit(z[keep], result.params.copy(), t=t[keep]).params))
    dev = np.asarray(thetas, dtype=float) - np.mean(thetas, axis=0)
    return (blocks - 1) / blocks * dev.T @ dev


def correlation_length(residuals: np.ndarray) -> float:
    """Integrated autocorrelation 1 + 2 sum_k rho_k up to the first rho_k <= 0 (samples, >= 1).

    The variance of a mean of n correlated residuals is sigma^2 l / n, so a
    standard error from them is inflated by sqrt(l). Fewer than 6 residuals,
    or all equal, give 1. For lag-1 (AR(1)) series see
    :func:`autocorrelation_inflation`.
    """
    r = residuals - residuals.mean()
    denom = float(r @ r)
    if r.size < 6 or denom == 0:
        return 1.0
    total = 1.0
    for lag in range(1, r.size // 3):
        rho = float(r[lag:] @ r[:-lag]) / denom
        if rho <= 0:
            break
        total += 2 * rho
    return total


class Circle(NamedTuple):
    """A fitted circle: centre (cx, cy), radius r, their 3x3 covariance, orthogonal residuals."""

    cx: float
    cy: float
    r: float
    cov: np.ndarray
    residuals: np.ndarray


def kasa_circle(x: np.ndarray, y: np.ndarray) -> tuple[float, float, float]:
    """Algebraic (Kasa) circle: least squares on x^2 + y^2 + D x + E y + F = 0; (cx, cy, r)."""
    a = np.column_stack([x, y, np.ones_like(x)])
    sol = np.linalg.lstsq(a, -(x * x + y * y), rcond=None)[0]
    cx, cy = -sol[0] / 2, -sol[1] / 2
    return float(cx), float(cy), math.sqrt(max(cx * cx + cy * cy - sol[2], 1e-12))


def circle_fit(
    x: np.ndarray, y: np.ndarray, start: tuple[float, float, float] | None = None, iterations: int = 20
) -> Circle:
    """Geometric least-squares circle: minimises sum (hypot(x_i - cx, y_i - cy) - r)^2.

    Gauss-Newton from ``start`` (default: :func:`kasa_circle`), stopping when
    no parameter moves by 1e-6. The covariance is (J^T J)^-1 s^2 with
    s^2 = sum res^2 / (n - 3) (infinite when J^T J is singular).
    """
    cx, cy, r = kasa_circle(x, y) if start is None else (float(v) for v in start)
    for _ in range(iterations):
        dx, dy = x - cx, y - cy
        d = np.maximum(np.hypot(dx, dy), 1e-12)
        jac = np.column_stack([-dx / d, -dy / d, -np.ones_like(d)])
        step = np.linalg.lstsq(jac, -(d - r), rcond=None)[0]
        cx, cy, r = cx + step[0], cy + step[1], r + step[2]
        if np.abs(step).max() < 1e-6:
            break
    dx, dy = x - cx, y - cy
    d = np.maximum(np.hypot(dx, dy), 1e-12)
    res = d - r
    jac = np.column_stack([-dx / d, -dy / d, -np.ones_like(d)])
    s2 = float(res @ res) / max(x.size - 3, 1)
    try:
        cov = np.linalg.inv(jac.T @ jac) * s2
    except np.linalg.LinAlgError:
        cov = np.full((3, 3), np.inf)
    return Circle(float(cx), float(cy), float(r), cov, res)


def robust_circle_fit(
    x: np.ndarray, y: np.ndarray, min_points: int = 8, floor: float = 0.05, rounds: int = 3
) -> tuple[Circle, np.ndarray]:
    """:func:`circle_fit` rejecting points beyond 3 robust sigma of the residuals; (circle, inlier mask).

    Up to ``rounds`` times: fit the inliers, then keep the points with
    |res| < 3 s, s = :func:`robust_sigma` of the inliers' orthogonal
    residuals about zero + ``floor`` (the units of x, y; the floor keeps
    nearly exact points from rejecting each other), stopping when the
    inliers do not change or fewer than ``min_points`` would remain. The
    circle returned is the fit of the final inliers. Non-finite points are never inliers;
    fewer than ``min_points`` finite points raise ValueError.
    """
    keep = np.isfinite(x) & np.isfinite(y)
    if keep.sum() < min_points:
        raise ValueError("too few points for a circle")
    for _ in range(rounds):
        c = circle_fit(x[keep], y[keep])
        res = np.hypot(x - c.cx, y - c.cy) - c.r
        scale = robust_sigma(res[keep], center=0.0) + floor
        new = np.isfinite(res) & (np.abs(res) < 3 * scale)
        if new.sum() < min_points or np.array_equal(new, keep):
            break
        keep = new
    return circle_fit(x[keep], y[keep]), keep


#: Huber's tuning constant (95 % efficiency for Gaussian residuals), in robust sigma
HUBER_K = 1.345


class Line(NamedTuple):
    """A line y = intercept + slope x against its points: (intercept, slope) covariance, weights, residuals.

    ``weights`` are the fit's per-point weights (0 for a point left out),
    ``residuals`` y - line for every point.
    """

    intercept: float
    slope: float
    cov: np.ndarray
    weights: np.ndarray
    residuals: np.ndarray

    @property
    def slope_err(self) -> float:
        """Standard error of the slope, sqrt(cov[1, 1])."""
        return math.sqrt(float(self.cov[1, 1]))


def line_errors(
    x: np.ndarray, y: np.ndarray, intercept: float, slope: float, weights: np.ndarray | None = None, floor: float = 0.0
) -> Line:
    """The :class:`Line` of a given line y = a + b x with per-point weights w (default 1).

    The covariance of (a, b) is the weighted least-squares one,
    sigma^2 [[1/S_w + x_w^2/S_xx, -x_w/S_xx], [-x_w/S_xx, 1/S_xx]] with
    S_w = sum w, x_w = sum w x / S_w, S_xx = sum w (x - x_w)^2, and
    sigma^2 = sum w r^2 / (n - 2) over the n points of nonzero weight, at
    least ``floor``^2 (the location error of one point, in y units). The
    residuals are independent here: inflate ``cov`` for correlated ones
    (:func:`correlation_length`).
    """
    w = np.ones_like(x, dtype=float) if weights is None else np.asarray(weights, float)
    sw = float(w.sum())
    xm = float(w @ x) / sw
    dx = x - xm
    sxx = float(w @ (dx * dx))
    res = y - (intercept + slope * x)
    sigma2 = max(float(w @ (res * res)) / max(int(np.count_nonzero(w)) - 2, 1), floor**2)
    cov = sigma2 * np.array([[1 / sw + xm * xm / sxx, -xm / sxx], [-xm / sxx, 1 / sxx]])
    return Line(float(intercept), float(slope), cov, w, res)


def weighted_line(x: np.ndarray, y: np.ndarray, weights: np.ndarray | None = None, floor: float = 0.0) -> Line:
    """Weighted least-squares line y = a + b x (weights w, default 1; 0 leaves a point out).

    b = sum w (x - x_w)(y - y_w) / S_xx, a = y_w - b x_w (weighted means
    x_w, y_w); errors as :func:`line_errors`. Needs two distinct x of
    nonzero weight.
    """
    w = np.ones_like(x, dtype=float) if weights is None else np.asarray(weights, float)
    sw = float(w.sum())
    xm, ym = float(w @ x) / sw, float(w @ y) / sw
    dx = x - xm
    slope = float(w @ (dx * (y - ym))) / float(w @ (dx * dx))
    return line_errors(x, y, ym - slope * xm, slope, w, floor)


def huber_line(x: np.ndarray, y: np.ndarray, k: float = HUBER_K, iterations: int = 20, floor: float = 0.0) -> Line:
    """Huber M-estimate of y = a + b x by iteratively reweighted least squares; ValueError under 4 points.

    Each pass weights the points w = min(1, k s / |r|), s the robust sigma
    of the last fit's residuals (+1e-6), until a and b move by less than
    1e-7 (relative) or ``iterations`` passes; errors as
    :func:`line_errors` with the final weights.
    """
    if x.size < 4 or np.ptp(x) == 0:
        raise ValueError("too few points for a line fit")
    line = weighted_line(x, y, floor=floor)
    for _ in range(iterations):
        scale = robust_sigma(line.residuals) + 1e-6
        w = np.minimum(1.0, k * scale / np.maximum(np.abs(line.residuals), 1e-12))
        new = weighted_line(x, y, w, floor)
        done = abs(new.slope - line.slope) < 1e-7 * (1 + abs(line.slope)) and abs(
            new.intercept - line.intercept
        ) < 1e-7 * (1 + abs(line.intercept))
        line = new
        if done:
            break
    return line


def theil_sen_line(x: np.ndarray, y: np.ndarray, cut: float = 3.0, pad: float = 0.0, floor: float = 0.0) -> Line:
    """Least-squares line through the inliers of a Theil-Sen line (points with |r| < cut sigma + pad).

    Theil-Sen slope s (median of pairwise slopes) with the intercept
    median(y - s x) (:func:`scipy.stats.theilslopes`, ``method="joint"``:
    with the points in two groups median(y) - s median(x) can fall between
    them); sigma = 1.4826 median |r| of its residuals (about 0:
    ``robust_sigma(r, center=0.0)``); ``pad`` (y units) keeps a noiseless set's near
    points. The inliers' fit
    and errors are :func:`weighted_line`'s with 0/1 weights.
    """
    from scipy import stats

    s, i, *_ = stats.theilslopes(y, x, method="joint")
    res = y - (i + s * x)
    good = np.abs(res) < cut * robust_sigma(res, center=0.0) + pad
    return weighted_line(x, y, good.astype(float), floor)
