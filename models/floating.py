"""A cranberry floating at rest on the surface (paper Sec. III), dimensionless.

Pure buoyancy
-------------
Archimedes' cubic alone, h/R against rho_c/rho_f and back, is
:mod:`models.buoyancy` (imported here: ``floating.cap_height_ratio`` and the
others are the same functions).

With surface tension
--------------------
The paper notes that the meniscus pulls the berry down; quantitatively
(Princen 1969; Rapacchietta & Neumann 1977; Vella 2015, Sec. 2), the
vertical force balance on a sphere whose contact line sits at polar angle
alpha from its lowest point (contact-line radius r_c = R sin alpha, height
z_cl relative to the undisturbed far-field level, contact angle theta
measured through the water) is

    rho_c V g = rho_f g [V_seg(alpha) - pi r_c^2 z_cl] + 2 pi r_c sigma sin(psi),

    V_seg = pi R^3 (1 - cos alpha)^2 (2 + cos alpha) / 3,    psi = theta + alpha - pi,

where psi is the inclination of the free surface at the contact line
(positive: the surface rises away from the berry, i.e. a depressed
meniscus that pushes it up). The first bracket is the hydrostatic pressure
on the wetted surface; the last term is the contact-line force. In units of
R, with the Bond number Bo = rho_f g R^2 / sigma,

    rho = (1 - cos a)^2 (2 + cos a) / 4 - (3/4) sin^2(a) z_cl / R + (3 / (2 Bo)) sin(a) sin(psi),
    h / R = 1 + cos a + z_cl / R        (h: berry top above the far-field level).

The meniscus height z_cl follows from the exact axisymmetric Young-Laplace
equation (Huh & Scriven 1969), lengths in the capillary length
l_c = sqrt(sigma / (rho_f g)) = R / sqrt(Bo), phi the surface inclination,
s the arc length:

    dr/ds = cos(phi),   dz/ds = sin(phi),   dphi/ds = z - sin(phi) / r,

with z -> 0 far away, where it matches the linear solution z = A K0(r). It
is shot from the far field in u = ln(phi) (phi grows monotonically towards
the berry; classical RK4, 2400 steps) for the far-field radius at which
|phi| = 1e-8, until phi = psi at r = r_c (secant steps on that radius). As
Bo -> infinity (sigma -> 0), z_cl / R -> 0 and the contact-line term vanishes: the cubic is recovered. A flat meniscus
(psi = 0, i.e. alpha = pi - theta) gives exactly the cubic at any Bo.

For a real cranberry (R = 7 mm in water at 20 degC, Bo = 6.6) the shift is
not small: at rho_c/rho_f = 0.7 the cubic gives h/R = 0.727, the balance
0.682 (contact angle 60 deg: the raised meniscus pulls the berry down),
0.780 (90 deg) and 0.875 (120 deg); at 0.5, 0.907 / 1.000 / 1.093 against
1.000. A free surface resists being bent, so the berry sits nearer to
h/R = 1 + cos(pi - theta) than the cubic says. The project's default contact
angle, :data:`models.constants.CONTACT_ANGLE_DEG` (45 +- 15 deg), keeps the
meniscus raised, as the paper says, over its density ratios 0.6-0.9.

References
----------
Barotta & Barotta, "The physics of cranberry bogs", Sec. III and Fig. 3(c).
H. M. Princen, in *Surface and Colloid Science* vol. 2 (Wiley, 1969), p. 1.
A. V. Rapacchietta & A. W. Neumann, J. Colloid Interface Sci. 59, 555 (1977).
C. Huh & L. E. Scriven, J. Colloid Interface Sci. 30, 323 (1969).
D. Vella, "Floating versus sinking", Annu. Rev. Fluid Mech. 47, 115 (2015).
"""

from __future__ import annotations

import math

import numba
import numpy as np
from scipy.optimize import brentq
from scipy.special import k0e, k1e

from models import water
from models._validate import positive, scalar_or_array
from models.buoyancy import cap_height_derivative as cap_height_derivative  # the cubic, re-exported
from models.buoyancy import cap_height_ratio as cap_height_ratio
from models.buoyancy import density_ratio_derivative as density_ratio_derivative
from models.buoyancy import density_ratio_error as density_ratio_error
from models.buoyancy import density_ratio_from_cap as density_ratio_from_cap
from models.constants import STANDARD_GRAVITY

#: inclination at which the far-field linear solution hands over to the nonlinear ODE
_PHI_FAR = 1e-8
#: smallest polar angle of the contact line (rad) searched, from either pole
_ALPHA_EDGE = 1e-6
#: below this |psi| (rad) the meniscus is linear theory, z_cl = -tan(psi) K0(r_c) / K1(r_c)
_PSI_LINEAR = 1e-6
#: fixed RK4 steps in ln(phi) from 1e-8 to psi (step <= 0.01: relative error about 1e-10)
_RK4_STEPS = 2400


# -- surface tension ---------------------------------------------------------------


def bond_number(radius_m, temperature_c=20.0, g=STANDARD_GRAVITY):
    """Bo = rho_f g R^2 / sigma for water at ``temperature_c`` (:mod:`models.water`)."""
    r = positive("radius_m", radius_m)
    gg = positive("g", g)
    return scalar_or_array(
        np.asarray(water.density(temperature_c)) * gg * r**2 / np.asarray(water.surface_tension(temperature_c))
    )


@numba.njit(cache=True)
def _slope(r, z, phi):
    """(dr/du, dz/du) of the meniscus ODE in u = ln(phi): phi (cos phi, sin phi) / (z - sin(phi) / r)."""
    phi_s = z - math.sin(phi) / r
    return phi * math.cos(phi) / phi_s, phi * math.sin(phi) / phi_s


@numba.njit(cache=True)
def _meniscus_path(r_far, z_far, u0, u1, n):
    """RK4 in u = ln(phi) of the depressed branch (phi > 0) from (r_far, z_far) at u0 to u1.

    Returns the n + 1 points (r, z) of the path (lengths in l_c).
    """
    du = (u1 - u0) / n
    rs, zs = np.empty(n + 1), np.empty(n + 1)
    rs[0], zs[0] = r_far, z_far
    for i in range(n):
        r, z, u = rs[i], zs[i], u0 + i * du
        k1r, k1z = _slope(r, z, math.exp(u))
        k2r, k2z = _slope(r + 0.5 * du * k1r, z + 0.5 * du * k1z, math.exp(u + 0.5 * du))
        k3r, k3z = _slope(r + 0.5 * du * k2r, z + 0.5 * du * k2z, math.exp(u + 0.5 * du))
        k4r, k4z = _slope(r + du * k3r, z + du * k3z, math.exp(u + du))
        rs[i + 1] = r + du * (k1r + 2.0 * k2r + 2.0 * k3r + k4r) / 6.0
        zs[i + 1] = z + du * (k1z + 2.0 * k2z + 2.0 * k3z + k4z) / 6.0
    return rs, zs


def _shoot(r_far: float, psi: float) -> tuple[np.ndarray, np.ndarray]:
    """The depressed meniscus (psi > 0) that has |phi| = _PHI_FAR at r_far, up to phi = psi."""
    z_far = -math.tan(_PHI_FAR) * k0e(r_far) / k1e(r_far)  # linear far field z = A K0(r)
    return _meniscus_path(r_far, z_far, math.log(_PHI_FAR), math.log(psi), _RK4_STEPS)


def raised_meniscus(far_radius: float, max_inclination: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One member of the one-parameter family of raised menisci around an axisymmetric body, in l_c.

    The meniscus whose inclination has decayed to 1e-8 rad at r = ``far_radius``
    (the linear far field z = A K0(r) beyond), integrated inwards until its
    inclination reaches ``max_inclination`` (rad, in (1e-8, pi/2]), or until it
    turns over (r no longer decreasing): arrays r, z (> 0, above the far-field
    level) and the inclination phi (rad) from the far field inwards. It is the
    mirror image z -> -z of the depressed branch of :func:`meniscus_height`.
    A body whose contact line sits on it at r_c has z_cl = z(r_c) and psi = -phi(r_c).
    """
    r_far = float(positive("far_radius", far_radius))
    top = float(max_inclination)
    if not _PHI_FAR < top <= math.pi / 2:
        raise ValueError(f"max_inclination must lie in ({_PHI_FAR:g}, pi/2] rad, got {max_inclination!r}")
    r, z = _shoot(r_far, top)
    phi = np.exp(np.linspace(math.log(_PHI_FAR), math.log(top), r.size))
    ok = np.isfinite(r) & np.isfinite(z) & (r > 0)
    ok &= np.concatenate([[True], np.diff(r) < 0])
    end = r.size if ok.all() else int(np.argmin(ok))
    return r[:end], -z[:end], phi[:end]


def _meniscus_solution(contact_radius: float, psi: float) -> tuple[np.ndarray, np.ndarray]:
    """Path (r, z) of the depressed meniscus (0 < psi < pi) ending at r = contact_radius, in l_c.

    The end radius grows with the far-field radius about one for one, so
    secant steps converge in a few shots; bisection is the fallback.
    """

    def miss(r_far):
        return _shoot(r_far, psi)[0][-1] - contact_radius

    x0, x1 = contact_radius + 8.0, contact_radius + 9.0
    f0, f1 = miss(x0), miss(x1)
    for _ in range(20):
        if abs(f1) < 1e-12 * max(1.0, contact_radius) or f1 == f0:
            break
        x0, x1, f0 = x1, max(x1 - f1 * (x1 - x0) / (f1 - f0), contact_radius), f1
        f1 = miss(x1)
    if not abs(f1) < 1e-10 * max(1.0, contact_radius):
        lo, hi = contact_radius, contact_radius + 8.0
        while miss(hi) < 0:
            lo, hi = hi, hi + 8.0
        x1 = brentq(miss, lo, hi, xtol=1e-12, rtol=1e-15)
    return _shoot(x1, psi)


def meniscus_height(contact_radius, inclination):
    """Height z_cl / l_c of the contact line above the far-field level (exact axisymmetric meniscus).

    Parameters
    ----------
    contact_radius : r_c / l_c > 0, contact-line radius in capillary lengths
    inclination : psi in (-pi, pi), rad: the free surface's angle to the
        horizontal at the contact line, positive where it rises away from the
        body (a depressed meniscus, z_cl < 0); z(-psi) = -z(psi).
    """
    rc = positive("contact_radius", contact_radius)
    psi = np.asarray(inclination, dtype=float)
    if not np.all(np.isfinite(psi)) or np.any(np.abs(psi) >= np.pi):
        raise ValueError(f"inclination must lie in (-pi, pi) rad, got {inclination!r}")
    rc, psi = np.broadcast_arrays(rc, psi)
    out = np.zeros(rc.shape)
    for idx in np.ndindex(rc.shape):
        p = float(psi[idx])
        if abs(p) < _PSI_LINEAR:  # linear theory, relative error O(psi^2)
            out[idx] = -math.tan(p) * k0e(rc[idx]) / k1e(rc[idx])
        else:
            out[idx] = math.copysign(1.0, p) * _meniscus_solution(float(rc[idx]), abs(p))[1][-1]
    return scalar_or_array(out)


def meniscus_profile(contact_radius: float, inclination: float, n: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """The meniscus as about ``n`` points (r / l_c, z / l_c) from the contact line outwards.

    The points run from the contact line (phi = psi) to where the inclination
    has decayed to 1e-8 rad, evenly spaced in ln |phi| (for |psi| < 1e-6:
    the linear solution out to 20 l_c).
    """
    rc = float(positive("contact_radius", contact_radius))
    psi = float(inclination)
    if not math.isfinite(psi) or abs(psi) >= math.pi:
        raise ValueError(f"inclination must lie in (-pi, pi) rad, got {inclination!r}")
    if abs(psi) < _PSI_LINEAR:
        r = rc + np.linspace(0.0, 20.0, n)
        return r, -math.tan(psi) * k0e(r) / k1e(rc) * np.exp(rc - r)
    r, z = _meniscus_solution(rc, abs(psi))
    step = max(1, (r.size - 1) // (n - 1))
    return r[::-1][::step], math.copysign(1.0, psi) * z[::-1][::step]  # z < 0 on the depressed branch


def _angle(name: str, contact_angle_deg) -> float:
    theta = float(contact_angle_deg)
    if not math.isfinite(theta) or not 0.0 < theta < 180.0:
        raise ValueError(f"{name} must lie in (0, 180) degrees, got {contact_angle_deg!r}")
    return math.radians(theta)


def contact_line_balance(alpha, bond, contact_angle_deg):
    """(rho_c/rho_f, h/R, z_cl/R) of a floating sphere whose contact line is at polar angle ``alpha``.

    Parameters
    ----------
    alpha : polar angle of the contact line from the lowest point, rad, in (0, pi)
    bond : Bond number rho_f g R^2 / sigma (> 0)
    contact_angle_deg : contact angle theta through the water, degrees, in (0, 180)

    Implements the vertical force balance of the module docstring.
    """
    a = float(alpha)
    if not math.isfinite(a) or not 0.0 < a < math.pi:
        raise ValueError(f"alpha must lie in (0, pi) rad, got {alpha!r}")
    bo = float(positive("bond", bond))
    theta = _angle("contact_angle_deg", contact_angle_deg)
    psi = theta + a - math.pi
    sin_a, one_minus_cos = math.sin(a), 2.0 * math.sin(a / 2.0) ** 2
    sq = math.sqrt(bo)
    z_cl = float(meniscus_height(sq * sin_a, psi)) / sq if psi != 0.0 else 0.0
    rho = one_minus_cos**2 * (3.0 - one_minus_cos) / 4.0 - 0.75 * sin_a**2 * z_cl + 1.5 / bo * sin_a * math.sin(psi)
    return rho, 2.0 - one_minus_cos + z_cl, z_cl


def _solve_alpha(target, index: int, bond: float, theta_deg: float, name: str) -> float:
    """The contact-line angle at which ``contact_line_balance(...)[index]`` equals ``target``."""

    def f(a):
        return contact_line_balance(a, bond, theta_deg)[index] - target

    lo, hi = _ALPHA_EDGE, math.pi - _ALPHA_EDGE
    f_lo, f_hi = f(lo), f(hi)
    if f_lo * f_hi > 0:
        span = sorted((f_lo + target, f_hi + target))
        raise ValueError(
            f"{name} = {target!r} has no floating equilibrium at Bo = {bond:.4g}, "
            f"contact angle {theta_deg:g} deg (reachable: {span[0]:.6g} to {span[1]:.6g})"
        )
    return brentq(f, lo, hi, xtol=1e-13)


def contact_line_angle(h_over_R, bond, contact_angle_deg) -> float:
    """Polar angle alpha (rad, from the lowest point) of the contact line of a berry with cap height h/R.

    The root in (0, pi) of h/R = 1 + cos(alpha) + z_cl(alpha)/R of
    :func:`contact_line_balance` (scalar arguments).
    """
    x = float(h_over_R)
    if not math.isfinite(x) or not 0.0 <= x <= 2.0:
        raise ValueError(f"h_over_R must lie in [0, 2], got {h_over_R!r}")
    return _solve_alpha(x, 1, float(positive("bond", bond)), contact_angle_deg, "h_over_R")


def cap_height_ratio_surface_tension(
    radius_m, density_ratio, contact_angle_deg, temperature_c=20.0, g=STANDARD_GRAVITY
):
    """h/R of a floating berry with buoyancy, meniscus and contact-line force (module docstring).

    Parameters
    ----------
    radius_m : berry radius R, m
    density_ratio : rho_c / rho_f
    contact_angle_deg : contact angle through the water, degrees
    temperature_c : water temperature, degC (sets rho_f and sigma)
    g : gravity, m/s^2

    Returns h/R, the height of the berry's top above the undisturbed water
    level in units of R (broadcast over the array arguments).
    """
    r, rho = np.broadcast_arrays(positive("radius_m", radius_m), positive("density_ratio", density_ratio))
    bo = np.broadcast_to(np.asarray(bond_number(r, temperature_c, g)), r.shape)
    out = np.empty(r.shape)
    for idx in np.ndindex(r.shape):
        a = _solve_alpha(float(rho[idx]), 0, float(bo[idx]), contact_angle_deg, "density_ratio")
        out[idx] = contact_line_balance(a, float(bo[idx]), contact_angle_deg)[1]
    return scalar_or_array(out)


def density_ratio_surface_tension(h_over_R, radius_m, contact_angle_deg, temperature_c=20.0, g=STANDARD_GRAVITY):
    """rho_c/rho_f of a berry seen floating with cap height ``h_over_R`` (inverse of the above).

    ``h_over_R`` is the height of the top above the undisturbed far-field
    water level in units of R; the other arguments as in
    :func:`cap_height_ratio_surface_tension`.
    """
    x = np.asarray(h_over_R, dtype=float)
    if not np.all(np.isfinite(x)) or np.any(x < 0) or np.any(x > 2):
        raise ValueError(f"h_over_R must lie in [0, 2], got {h_over_R!r}")
    x, r = np.broadcast_arrays(x, positive("radius_m", radius_m))
    bo = np.broadcast_to(np.asarray(bond_number(r, temperature_c, g)), r.shape)
    out = np.empty(r.shape)
    for idx in np.ndindex(r.shape):
        a = contact_line_angle(float(x[idx]), float(bo[idx]), contact_angle_deg)
        out[idx] = contact_line_balance(a, float(bo[idx]), contact_angle_deg)[0]
    return scalar_or_array(out)
