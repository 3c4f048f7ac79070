"""Pile scenes: flank angles of a heap profile, by several estimators side by side.

The profile (u along the base line, h above it, pixels) comes from
:mod:`pipeline.kinds.pile.detect`. The summit is the highest point of the profile
smoothed over 5 px; H its height. Each flank is the part of the profile on
one side of the summit. The angle of repose is the slope of the heap's free
surface: the line tangent to the tops of the surface berries. Five
estimators are computed per flank:

``tangent`` (the reported angle)
    the line through the berry tops. A first upper envelope is the
    ENVELOPE_QUANTILE regression quantile line of the flank (heights TOE H
    to (1 - APEX) H, columns more than APEX H from the summit); the berry
    tops are the local maxima of the profile's residual from it standing
    out by max(TOP_PROMINENCE_PX, 4 x the profile's pixel noise) and by at
    least TOP_RELATIVE of the flank's median top prominence (a berry behind,
    seen in the gap between two surface berries, stands out of that gap by
    far less than the surface berries do of theirs). The berry
    radius R is measured from the image as half the median spacing of
    adjacent tops along the flanks, spacing = du sqrt(1 + s^2) (surface
    berries in contact). Tops within R of the summit (the summit berry) or
    lower than 2R (the toe berry resting on the plate) are left out, and a
    line is fitted to the rest (Huber from 4 tops, least squares from 2).
    Its slope error is sigma / sqrt(sum (u_i - u_mean)^2), sigma the tops'
    residual scale but at least TOP_SCATTER_R R: how far a top stands off
    the tangent line depends on the berry's size and how it sits, a fraction
    of the berries' radius (in pixels it grows with the berries' size in the
    picture; a few tops' own scatter can fall well below it by chance). It
    is set on the coverage benchmark's floor seeds, synthetic and ray-traced
    (``benchmarks/bench_coverage.py --split floor [--raytraced]``). One point
    per berry, so no correlation inflation; a few tops' scatter is itself
    uncertain, so that scatter is widened by t_0.975(n - 2) / z_0.975 (Student's
    t over the normal quantile, n tops, at least 1 degree of freedom: 2.2 at
    4 tops, 1.1 at 15) before the floor is applied, sigma = max(t/z x scale,
    TOP_SCATTER_R R): the floor is a known least scatter, not estimated from
    the tops, so it is not widened; the 2-sigma interval is a 95 % one. With fewer
    than 2 tops, the envelope line of the band between those exclusions
    is used instead (the ``envelope`` estimator).
``envelope``
    the ENVELOPE_QUANTILE regression quantile line of all columns between
    those exclusions: the same tangent line from every column instead of
    the tops, with the correlation-inflated error of its residuals.
``whole``
    robust (Huber) line fit to the flank between the toe and the apex:
    the columns spanned by the heights from the toe (:func:`toe_height`:
    where the profile leaves the line of the upper flank, at least TOE H)
    to (1 - APEX) H, leaving out the rounded summit and the curved toe (all
    columns of that span, so the dips between berries are not cut off at
    the band's ends, which would flatten the line).
``lower``
    the same on the lower half, heights from the toe to H/2.
``window``
    the most linear stretch: of the windows spanning WINDOW of that band in
    height (stepped by 0.05 H), the one with the smallest residual scatter.
``height``
    arctan(H / L) with L the horizontal distance from the summit to the toe
    (the outermost profile point): for the mean of both flanks this is the
    classic arctan(2H/D) with D the base diameter. Summit and toe are known
    to a berry radius each, so its error is R / sqrt(H^2 + L^2) rad.

The flank angle is arctan of the fitted slope dh/du (positive on both
sides). The statistical uncertainty of ``whole``, ``lower`` and ``window``
is the fit's standard error (Huber weights, residual scale) inflated by
sqrt(l) for the correlation length l (in samples) of the residuals, since
neighbouring columns see the same berries. An estimator whose fit has too
few points is NaN.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage, optimize, signal, stats

from pipeline._shared.numerics import Line, correlation_length, huber_line, line_errors, robust_sigma, weighted_line
from pipeline.kinds.pile.detect import EDGE_INSET_PX, EDGE_LOC_PX

TOE, APEX, CORE = 0.15, 0.15, 0.4
WINDOW = 0.4
ESTIMATORS = ("tangent", "envelope", "whole", "lower", "window", "height")
#: the estimators of the same line as ``tangent`` (its systematic error); the others are shown for comparison
SAME_LINE = ("envelope",)
#: the upper envelope's regression quantile; a berry top's prominence (px, at least)
ENVELOPE_QUANTILE, TOP_PROMINENCE_PX = 0.9, 0.5
#: a top's least prominence, as a fraction of its flank's median top prominence: set on the coverage benchmark's
#: ray-traced floor seeds (60016: berries behind seen in the gaps, prominence 0.6-0.8 px against the surface
#: tops' 1.8-11.7 px, halved four spacings and the radius, 8.5 px for 15.7)
TOP_RELATIVE = 0.25
#: the least scatter of the berry tops about the tangent line, in berry radii (module docstring)
TOP_SCATTER_R = 0.05
#: the least error of the berry radius from the tops' spacing, in berry radii (:func:`radius_error`)
RADIUS_FLOOR_R = 0.02


def _correlated(line: Line) -> Line:
    """``line`` with its covariance inflated by the residuals' :func:`correlation_length` (neighbouring columns)."""
    return line._replace(cov=line.cov * correlation_length(line.residuals))


def quantile_line(u: np.ndarray, h: np.ndarray, tau: float = ENVELOPE_QUANTILE) -> tuple[float, float]:
    """(a, b) of the regression quantile line h = a + b u: minimises sum of tau r+ + (1 - tau) r- (linear program)."""
    n = u.size
    cost = np.r_[0.0, 0.0, np.full(n, tau), np.full(n, 1.0 - tau)]
    eye = np.eye(n)
    res = optimize.linprog(
        cost,
        A_eq=np.c_[np.ones(n), u, eye, -eye],
        b_eq=h,
        bounds=[(None, None)] * 2 + [(0, None)] * (2 * n),
        method="highs",
    )
    return float(res.x[0]), float(res.x[1])


def _fit_or_nan(u: np.ndarray, h: np.ndarray, sign: float) -> tuple[float, float]:
    """(angle, error) of a Huber line (deg), or NaN when too few points."""
    try:
        return _angle(_correlated(huber_line(u, h)), sign)
    except ValueError:
        return math.nan, math.nan


def _angle(fit: Line, sign: float) -> tuple[float, float]:
    b = sign * fit.slope
    return math.degrees(math.atan(b)), math.degrees(fit.slope_err / (1 + b * b))


def toe_height(u: np.ndarray, h: np.ndarray, height: float) -> float:
    """Height (px) below which the flank leaves its straight line: the toe.

    The line is fitted on the upper flank, heights in [CORE, 1 - APEX] H;
    going down from CORE H, the toe starts at the highest point whose running
    median residual (over 7 points) lies above the line by more than
    3 residual scales + 1/2 px (the toe spreads out above the extended flank
    line); never below TOE H.
    """
    core = (h >= CORE * height) & (h <= (1 - APEX) * height)
    if core.sum() < 6:
        return TOE * height
    fit = huber_line(u[core], h[core])
    res = h - (fit.intercept + fit.slope * u)
    scale = robust_sigma(res[core])
    low = h < CORE * height
    if low.sum() < 3:
        return TOE * height
    med = ndimage.median_filter(res, size=7, mode="nearest")
    off = low & (med > 3 * scale + 0.5)
    return max(TOE * height, float(h[off].max()) if off.any() else 0.0)


def berry_tops(u: np.ndarray, h: np.ndarray, height: float, apex_u: float) -> tuple[np.ndarray, float]:
    """(indices of the berry tops, slope of the envelope) of one flank, u sorted (see the module docstring)."""
    band = (h >= TOE * height) & (h <= (1 - APEX) * height) & (np.abs(u - apex_u) >= APEX * height)
    if band.sum() < 4:
        return np.zeros(0, int), math.nan
    a, b = quantile_line(u[band], h[band])
    noise = robust_sigma(np.diff(h, 2), center=0.0) / math.sqrt(6) if h.size > 2 else 0.0
    tops, peaks = signal.find_peaks(
        ndimage.uniform_filter1d(h - (a + b * u), 3), prominence=max(TOP_PROMINENCE_PX, 4 * noise)
    )
    prominence = peaks["prominences"]
    return tops[prominence >= TOP_RELATIVE * np.median(prominence)] if tops.size else tops, b


def berry_radius(flanks: list[tuple[np.ndarray, np.ndarray, float]], height: float) -> float:
    """Berry radius (px): half the median spacing sqrt(du^2 + dh^2) ~ du sqrt(1 + s^2) of adjacent tops.

    ``flanks`` holds (u, tops, envelope slope) per flank; APEX H/2 when no
    flank has two tops.
    """
    spacing = np.concatenate([np.diff(u[t]) * math.sqrt(1 + b * b) for u, t, b in flanks if t.size > 1])
    return 0.5 * float(np.median(spacing)) if spacing.size else 0.5 * APEX * height


def _outer(u: np.ndarray, h: np.ndarray, apex_u: float, radius: float) -> np.ndarray:
    """The flank columns clear of the summit berry (|u - u_apex| >= R) and of the toe berry (h >= 2R)."""
    return (np.abs(u - apex_u) >= radius) & (h >= 2 * radius)


def envelope_line(u: np.ndarray, h: np.ndarray, outer: np.ndarray) -> Line | None:
    """The ENVELOPE_QUANTILE line of the ``outer`` columns, with a correlation-inflated error; None if too few."""
    if outer.sum() < 4 or np.ptp(u[outer]) == 0:
        return None
    a, b = quantile_line(u[outer], h[outer])
    return _correlated(line_errors(u[outer], h[outer], a, b))


def tangent_line(u: np.ndarray, h: np.ndarray, tops: np.ndarray, outer: np.ndarray, radius: float) -> Line | None:
    """The line through the berry tops among the ``outer`` columns (see the module docstring), or None;
    ``radius``: the berries' (px)."""
    keep = tops[outer[tops]]
    widen = float(stats.t.ppf(0.975, max(keep.size - 2, 1)) / stats.norm.ppf(0.975))
    floor = TOP_SCATTER_R * radius / widen  # a known least scatter: not widened (module docstring)
    if keep.size >= 4:
        line = huber_line(u[keep], h[keep], floor=floor)
    elif keep.size >= 2 and np.ptp(u[keep]) > 0:
        line = weighted_line(u[keep], h[keep], floor=floor)
    else:
        return envelope_line(u, h, outer)
    return line._replace(cov=line.cov * widen**2)


def flank(
    u: np.ndarray, h: np.ndarray, height: float, sign: float, apex_u: float, tops: np.ndarray, radius: float
) -> dict:
    """The estimators on one flank (``sign`` +1 for the left flank, -1 for the right); u sorted."""
    out: dict = {}
    outer = _outer(u, h, apex_u, radius)
    tangent, envelope = tangent_line(u, h, tops, outer, radius), envelope_line(u, h, outer)
    if tangent is None:
        raise ValueError("too few profile points on a flank for a tangent line")
    out["tangent"], out["tangent_err"] = _angle(tangent, sign)
    out["envelope"], out["envelope_err"] = _angle(envelope, sign)
    out["n_tops"] = int(tops.size)
    toe = toe_height(u, h, height)
    top = (1 - APEX) * height
    in_band = (h >= toe) & (h <= top)
    band = (u >= u[in_band].min()) & (u <= u[in_band].max()) if in_band.any() else in_band
    out["whole"], out["whole_err"] = _fit_or_nan(u[band], h[band], sign)
    out["n_points"] = int(band.sum())
    out["fit"] = {
        "slope": tangent.slope,
        "intercept": tangent.intercept,
        "h_lo": 2 * radius,
        "h_hi": tangent.intercept + tangent.slope * (apex_u - sign * radius),
    }
    lower = (h >= toe) & (h <= max(0.5 * height, toe + 0.2 * height))
    out["lower"], out["lower_err"] = _fit_or_nan(u[lower], h[lower], sign)
    span = WINDOW * (top - toe)
    best = None
    for lo in np.arange(toe, top - span + 1e-9, 0.05 * height):
        sel = (h >= lo) & (h <= lo + span)
        if sel.sum() < 8:
            continue
        f = _correlated(huber_line(u[sel], h[sel]))
        rms = float(np.sqrt(np.mean(f.residuals**2)))
        if best is None or rms < best[2]:
            best = (f, lo, rms)
    if best is None:
        out["window"], out["window_err"], out["window_h"] = out["whole"], out["whole_err"], [toe, top]
    else:
        out["window"], out["window_err"] = _angle(best[0], sign)
        out["window_h"] = [best[1], best[1] + span]
    return out


def radius_error(flanks: list[tuple[np.ndarray, np.ndarray, float]], radius: float) -> float:
    """Standard error (px) of :func:`berry_radius`: half the median's, sqrt(pi/2) s / sqrt(n) for n spacings
    of robust scatter s (at least TOP_SCATTER_R R each, a top's least scatter), in quadrature with
    RADIUS_FLOOR_R R (a top missed between two berries doubles a spacing and moves the median up; set on the
    coverage benchmark's floor seeds 30000-30023: radius rms z 0.92 there, 0.77 with 3 %); ``radius`` itself
    (nothing measured) when fewer than 2 spacings."""
    spacing = np.concatenate([np.diff(u[t]) * math.sqrt(1 + b * b) for u, t, b in flanks if t.size > 1])
    if spacing.size < 2:
        return radius
    scatter = max(robust_sigma(spacing), TOP_SCATTER_R * radius)
    return math.hypot(0.5 * math.sqrt(math.pi / 2) * scatter / math.sqrt(spacing.size), RADIUS_FLOOR_R * radius)


def height_error(h: np.ndarray) -> float:
    """H error in px of the profile alone (the base line's is added by the fit).

    A profile point's location noise is sigma_p = robust sigma of the second
    differences / sqrt(6); an outline edge's location, EDGE_LOC_PX about its
    mean inset (:mod:`pipeline.kinds.pile.detect`, corrected in
    :func:`measure_profile`): the top edge's location and sigma_p / sqrt(5)
    (the 5-px smoothing). D has no error of the profile's: its ends are measured
    in the picture from the outermost columns' pixel edges
    (:func:`~pipeline.kinds.pile.detect.toe_insets`, whose error the fit adds).
    """
    noise = robust_sigma(np.diff(h, 2), center=0.0) / math.sqrt(6) if h.size > 2 else 0.0
    return math.sqrt(EDGE_LOC_PX**2 + noise**2 / 5)


def measure_profile(u: np.ndarray, h: np.ndarray, toe_inset: float) -> dict:
    """Left, right and mean flank angles (deg) of one profile, each estimator with its error.

    Returns a dict with ``H_px`` (the smoothed profile's highest point, raised
    by the 1/R that the 5-px smoothing lowers a summit berry of radius R,
    mean(k^2) / (2R) for k = -2..2, and by the top edge's inset EDGE_INSET_PX),
    ``D_px`` (the outline's extent along the base line: from the outer edge of
    one outermost column's pixel to the other's, u_max - u_min + 1, widened by
    ``toe_inset``, the toes' insets measured in the picture:
    :func:`~pipeline.kinds.pile.detect.toe_insets`), ``apex_u_px``, ``radius_px`` (the berry
    radius measured from the tops), the errors ``H_px_err`` (the profile's alone:
    :func:`height_error`) and ``radius_px_err``
    (:func:`radius_error`), ``toe_dh_px`` (the toes' height difference: a
    base line turned by d changes D by d times it), ``left`` and ``right``
    (per-flank estimator dicts, see :func:`flank`) and, for each estimator,
    ``mean_<name>`` = the mean of both flanks and ``mean_<name>_err`` =
    half the quadrature sum of theirs (``mean_height`` is arctan(2H/D)).
    """
    order = np.argsort(u)
    u, h = u[order], h[order]
    smooth = ndimage.uniform_filter1d(h, 5)
    i = int(np.argmax(smooth))
    height = float(smooth[i])
    if height <= 0:
        raise ValueError("the profile has no height above the base line")
    apex_u = float(u[i])
    toe_l, toe_r = float(u[0]), float(u[-1])
    sides = ((u[: i + 1], h[: i + 1], +1.0), (u[i:], h[i:], -1.0))
    tops = [berry_tops(fu, fh, height, apex_u) for fu, fh, _ in sides]
    spaced = [(fu, t, b) for (fu, _, _), (t, b) in zip(sides, tops)]
    radius = berry_radius(spaced, height)
    left, right = (flank(fu, fh, height, sign, apex_u, t, radius) for (fu, fh, sign), (t, _) in zip(sides, tops))
    for f, run in ((left, apex_u - toe_l), (right, toe_r - apex_u)):
        run = max(run, 1e-9)
        f["height"] = math.degrees(math.atan(height / run))
        f["height_err"] = math.degrees(radius / math.hypot(height, run))
    out = {
        "H_px": height + 1.0 / radius + EDGE_INSET_PX,
        "D_px": toe_r - toe_l + 1.0 + toe_inset,
        "H_px_err": height_error(h),
        "apex_u_px": apex_u,
        "radius_px": radius,
        "radius_px_err": radius_error(spaced, radius),
        "toe_dh_px": float(h[-1] - h[0]),
        "left": left,
        "right": right,
    }
    for name in ESTIMATORS:
        out[f"mean_{name}"] = 0.5 * (left[name] + right[name])
        out[f"mean_{name}_err"] = 0.5 * math.hypot(left[f"{name}_err"], right[f"{name}_err"])
    out["mean_height"] = math.degrees(math.atan(2 * out["H_px"] / out["D_px"]))
    return out
