"""Float scenes: the contact angle from the meniscus raised beside a berry (a Young-Laplace fit).

Seen edge-on from the side, a column at lateral distance d from a berry's
centre shows water up to the highest point of the surface along its line of
sight. A raised meniscus falls monotonically away from the contact line, so
beyond the berry's silhouette (d > R) that is the meniscus height z(d) of the
exact axisymmetric Young-Laplace profile; a depressed meniscus is hidden
behind the level water in front and shows nothing, and so is a raised one
below what covers the level in every column (the upper half of a surface
line seen edge-on, the meniscus climbing the front glass: the height c of the
water's top in the columns away from the berries), so the top seen is
max(z(d), c). The per-column height of the water's top above the level (as
seen from the air) is measured for ``INNER_R`` R < d < R + ``REACH_L`` l_c
on both sides and fitted (least squares over one parameter) with max(z, c)
for the one-parameter family of raised menisci,
:func:`models.floating.raised_meniscus` (labelled by the radius where the
surface's inclination has decayed to 1e-8). The fitted meniscus meets the
berry, a sphere of radius R whose top stands h above the far-field level
(the measured h/R), at its contact line: polar angle alpha from the lowest
point and surface inclination phi_c there, so the contact angle through the
water is

    theta = 180 deg - phi_c - alpha

(the balance of :mod:`models.floating` with psi = -phi_c). Its standard
error adds in quadrature the statistical one (Gauss-Newton in the profile's
parameter, the residual scatter inflated for correlated neighbouring
columns), the shift for the heights offset by the level's error at the berry
and by the edges' systematic floor ``FLOOR_PX`` (on the rendered scenes of
:mod:`pipeline.kinds.float.synth`, looks and compression included, the
meniscus edge sits up to 0.1 px below its true height) and the shift for h/R moved
by its error. No angle is measured (None, with the reason) where the
meniscus is not seen raised (the mean height in the first capillary length
beyond R under ``MIN_SNR`` standard errors or ``MIN_FLOORS`` floors) or the fitted profile does not meet the
berry at a contact angle in (0, 180 deg).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import minimize_scalar

from models import floating
from pipeline._shared.numerics import autocorrelation_inflation

#: columns used: from this many R (clear of the silhouette's blurred edge) out to R + REACH_L capillary lengths
INNER_R, REACH_L = 1.05, 4.0
#: the meniscus counts as seen when its mean height in the first capillary length is this many standard errors
MIN_SNR = 5.0
#: ... and this many times the edges' systematic floor FLOOR_PX (px), a common offset of the heights
MIN_FLOORS, FLOOR_PX = 2.0, 0.1
#: steepest meniscus integrated (rad)
MAX_INCLINATION = math.pi / 2
#: the fitted profile's parameter (far-field radius, l_c) is searched up to this far beyond R, first on a grid
FAR_SPAN_L, SCAN = 30.0, 61


def berry_columns(x_c: float, radius_px: float, ell_px: float, usable: np.ndarray) -> np.ndarray:
    """Image columns beside a berry centred at ``x_c`` that sample its meniscus (``usable``: a mask per column)."""
    x = np.arange(usable.size)
    d = np.abs(x - x_c)
    return np.flatnonzero(usable & (d > INNER_R * radius_px) & (d < radius_px + REACH_L * ell_px))


def _heights(path, d_l: np.ndarray, cover: float = 0.0) -> np.ndarray:
    """The water's top max(z, cover) (l_c) of the path at distances ``d_l`` (l_c): z = 0 beyond its far end,
    inf inside its near end."""
    r, z, _ = path
    out = np.maximum(np.interp(d_l, r[::-1], z[::-1], right=0.0), cover)
    return np.where(d_l < r[-1], np.inf, out)


def _contact(path, h_over_R: float, radius_l: float) -> tuple[float, float] | None:
    """(alpha, phi_c) in rad where the path first meets the sphere (top h above the level), or None."""
    r, z, phi = path
    zc = (h_over_R - 1.0) * radius_l  # centre height above the far-field level
    gap = np.hypot(r, z - zc) - radius_l
    inside = np.flatnonzero(gap <= 0)
    if inside.size == 0 or inside[0] == 0:
        return None
    i = inside[0]
    w = gap[i - 1] / (gap[i - 1] - gap[i])
    rc, zcl, phic = (a[i - 1] + w * (a[i] - a[i - 1]) for a in (r, z, phi))
    return math.atan2(rc, zc - zcl), float(phic)


def _theta(path, h_over_R: float, radius_l: float) -> float:
    """Contact angle (deg) 180 - phi_c - alpha of a path at the berry, NaN where it does not meet it."""
    hit = _contact(path, h_over_R, radius_l)
    return math.nan if hit is None else 180.0 - math.degrees(hit[0] + hit[1])


def contact_angle(
    d_px: np.ndarray,
    top_px: np.ndarray,
    cover_px: float,
    h_over_R: float,
    h_err: float,
    radius_px: float,
    ell_px: float,
    level_err_px: float,
    floor_px: float,
) -> tuple[float | None, float | None, str | None]:
    """(theta, its standard error, None) in degrees from the water's top beside a berry, or (None, None, why).

    ``d_px``, ``top_px``: the columns' distances from the berry's centre and
    the height of the water's top above the level there (px); ``cover_px``:
    that height in the columns away from the berries, which hides a lower
    meniscus where positive (a surface line's upper half, a wall band: the
    model is max(z, cover)) and is an offset where negative;
    ``level_err_px``: the level's error at the berry; ``floor_px``: the
    edges' systematic uncertainty (px), taken as a common offset of the heights.
    """
    order = np.argsort(d_px)
    offset, cover = min(cover_px, 0.0) / ell_px, max(cover_px, 0.0) / ell_px
    d, rise = d_px[order] / ell_px, top_px[order] / ell_px - offset  # in capillary lengths
    if d.size < 8:
        return None, None, f"only {d.size} clear columns beside the berry to see its meniscus"
    near = d < d.min() + 1.0
    if (~near).sum() < 4:  # the scatter of the heights is taken beyond the first capillary length
        return None, None, f"only {int((~near).sum())} clear columns beside the berry beyond its meniscus"
    stderr = float(np.std(rise[~near])) / math.sqrt(max(int(near.sum()), 1)) * autocorrelation_inflation(rise[~near])
    mean = float(np.mean(rise[near])) - cover
    if mean < MIN_SNR * stderr or mean < MIN_FLOORS * floor_px / ell_px:
        return (
            None,
            None,
            (
                f"no raised meniscus seen beside the berry (mean rise {mean * ell_px:.2f} px over the first capillary "
                f"length, {mean / max(stderr, 1e-12):.1f} standard errors)"
            ),
        )
    radius_l = radius_px / ell_px

    def path(far):
        return floating.raised_meniscus(far, MAX_INCLINATION)

    def sse(far):  # a profile that does not reach the nearest column is no candidate
        return float(np.nan_to_num(np.sum((rise - _heights(path(far), d, cover)) ** 2), posinf=1e30))

    # a coarse scan first (below the cover the sum of squares is flat), then Brent's method around its best
    lo, hi = d.min() + 1e-3, radius_l + FAR_SPAN_L
    grid = np.linspace(lo, hi, SCAN)
    best = int(np.argmin([sse(f) for f in grid]))
    lo, hi = grid[max(best - 1, 0)], grid[min(best + 1, SCAN - 1)]
    far = float(minimize_scalar(sse, bounds=(lo, hi), method="bounded", options={"xatol": 1e-6}).x)
    theta = _theta(path(far), h_over_R, radius_l)
    if not 0.0 < theta < 180.0:
        return None, None, "the fitted meniscus does not meet the berry at a contact angle in (0, 180) deg"
    # linearised about the fit in the profile's parameter: J = d z / d far per column
    step = 1e-4
    jac = (_heights(path(far + step), d, cover) - _heights(path(far - step), d, cover)) / (2 * step)
    dtheta = (_theta(path(far + step), h_over_R, radius_l) - _theta(path(far - step), h_over_R, radius_l)) / (2 * step)
    jj = float(jac @ jac)
    if not (jj > 0 and math.isfinite(dtheta)):
        return None, None, "the meniscus does not constrain the contact angle"
    resid = rise - _heights(path(far), d, cover)
    sigma2 = float(resid @ resid) / max(d.size - 1, 1) * autocorrelation_inflation(resid) ** 2
    from_fit = dtheta * math.sqrt(sigma2 / jj)
    from_level = dtheta * float(jac.sum()) / jj * math.hypot(level_err_px, floor_px) / ell_px
    dh = 1e-3
    best = path(far)
    from_h = (_theta(best, h_over_R + dh, radius_l) - _theta(best, h_over_R - dh, radius_l)) / (2 * dh) * h_err
    err = math.sqrt(from_fit**2 + from_level**2 + from_h**2)
    if not math.isfinite(err):
        return None, None, "the contact angle's error is not finite (the meniscus barely meets the berry)"
    return theta, err, None


def expected_rise(theta_deg: float, h_over_R: float, radius_px: float, ell_px: float) -> float:
    """Mean height (px) the raised meniscus of contact angle ``theta_deg`` would have over the first
    capillary length of the columns used (0 where that meniscus is depressed)."""
    bond = (radius_px / ell_px) ** 2
    alpha = floating.contact_line_angle(h_over_R, bond, theta_deg)
    psi = math.radians(theta_deg) + alpha - math.pi
    if psi >= 0.0:
        return 0.0
    r, z = floating.meniscus_profile(math.sqrt(bond) * math.sin(alpha), psi, n=400)
    d = np.linspace(INNER_R * radius_px, INNER_R * radius_px + ell_px, 50) / ell_px
    return float(np.mean(np.interp(d, r, z, right=0.0))) * ell_px
