"""Pure buoyancy of a cranberry floating at rest (paper Sec. III, Fig. 3c), dimensionless.

Archimedes for a sphere of radius R with a cap of height h above the
waterline (paper eq. for Fig. 3c):

    rho_c / rho_f = 1 - (3/4 (h/R)^2 - 1/4 (h/R)^3) = (2 - h/R)^2 (1 + h/R) / 4.

The factored right-hand form is used for the forward map: it has no
cancellation as h/R -> 2. The inverse takes the trigonometric root of the
cubic x^3 - 3 x^2 + 4 (1 - rho) = 0 that lies in [0, 2]:

    x = 2 sin^2(a/6) + sqrt(3) sin(a/3),   a = 2 atan2(sqrt(1 - rho), sqrt(rho)),

which keeps full relative accuracy at both double-root ends
(rho -> 1: x ~ sqrt(4 (1 - rho) / 3); rho -> 0: x -> 2 - sqrt(4 rho / 3)).

Surface tension's correction to it is :mod:`models.floating`; this module
holds only the cubic, so that what needs it (the bobbing of
:mod:`models.bobbing`) does not import the meniscus solver and its numba.
"""

from __future__ import annotations

import numpy as np

from models._validate import scalar_or_array


def cap_height_ratio(density_ratio):
    """h/R in [0, 2]: the physical root of the buoyancy cubic for rho_c/rho_f in [0, 1]."""
    rho = np.asarray(density_ratio, dtype=float)
    if not np.all(np.isfinite(rho)) or np.any(rho < 0) or np.any(rho > 1):
        raise ValueError(f"density_ratio must lie in [0, 1] for a floating berry, got {density_ratio!r}")
    a = 2.0 * np.arctan2(np.sqrt(1.0 - rho), np.sqrt(rho))
    return scalar_or_array(2.0 * np.sin(a / 6.0) ** 2 + np.sqrt(3.0) * np.sin(a / 3.0))


def density_ratio_from_cap(h_over_R):
    """rho_c/rho_f = (2 - h/R)^2 (1 + h/R) / 4 for h/R in [0, 2]."""
    x = np.asarray(h_over_R, dtype=float)
    if not np.all(np.isfinite(x)) or np.any(x < 0) or np.any(x > 2):
        raise ValueError(f"h_over_R must lie in [0, 2], got {h_over_R!r}")
    return scalar_or_array((2.0 - x) ** 2 * (1.0 + x) / 4.0)


def density_ratio_derivative(h_over_R):
    """d(rho_c/rho_f)/d(h/R) = -3/4 h/R (2 - h/R), for error propagation."""
    x = np.asarray(h_over_R, dtype=float)
    return scalar_or_array(-0.75 * x * (2.0 - x))


def density_ratio_error(h_over_R, h_over_R_err):
    """The error of rho_c/rho_f = f(h/R) (the cubic above) from h/R's error, through the cubic itself.

    f is monotone (falling) on [0, 2] and flat at both ends (f' = -3/4 x (2 - x)
    vanishes at x = 0 and 2), so near an end the linear |f'| err misses most of
    interval: at h/R = 1.87 +- 0.34 it gives 0.062 where f(1.53) - f(1.87) is
    0.128 (and f(1.19) - f(1.87) 0.347). The density's two-sigma interval is the image of h/R's,
    [f(min(x + 2 err, 2)), f(max(x - 2 err, 0))]; returned is half its wider
    side from f(x), max(f(x - 2 err) - f(x), f(x) - f(x + 2 err)) / 2 (ends
    clipped to [0, 2]), which is |f'(x)| err for a small err. Dimensionless;
    ``h_over_R`` in [0, 2], ``h_over_R_err`` >= 0.
    """
    x = np.asarray(h_over_R, dtype=float)
    e = np.asarray(h_over_R_err, dtype=float)
    if not np.all(np.isfinite(e)) or np.any(e < 0):
        raise ValueError(f"h_over_R_err must be finite and >= 0, got {h_over_R_err!r}")
    centre = np.asarray(density_ratio_from_cap(x))
    lo = np.asarray(density_ratio_from_cap(np.minimum(x + 2.0 * e, 2.0)))  # f falls: the upper h/R end
    hi = np.asarray(density_ratio_from_cap(np.maximum(x - 2.0 * e, 0.0)))
    return scalar_or_array(0.5 * np.maximum(hi - centre, centre - lo))


def cap_height_derivative(density_ratio):
    """d(h/R)/d(rho_c/rho_f) = -4 / (3 x (2 - x)) at x = h/R(rho); infinite at rho = 0 and 1."""
    x = np.asarray(cap_height_ratio(density_ratio), dtype=float)
    with np.errstate(divide="ignore"):
        return scalar_or_array(-4.0 / (3.0 * x * (2.0 - x)))
