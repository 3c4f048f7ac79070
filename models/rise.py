"""A cranberry rising through still water (paper Sec. II), SI units.

A sphere of radius R and density rho_c in a fluid of density rho_f feels
gravity F_g = rho_c V g, buoyancy F_B = rho_f V g, quadratic drag
F_D = 1/2 rho_f c_D pi R^2 v|v| and the added-mass reaction
F_A = C_m rho_f V dv/dt with C_m = 1/2 (V = 4/3 pi R^3). With rho = rho_c/rho_f
the equation of motion is

    (rho + C_m) dv/dt = (1 - rho) g - 3 c_D v|v| / (8 R).

For constant c_D it integrates, from rest at t = 0, to

    v(t) = v_T tanh(t / tau_s),      z(t) = v_T tau_s ln cosh(t / tau_s),

with the terminal velocity and transient time of the paper

    v_T   = sqrt(8 g R (1 - rho) / (3 c_D)),
    tau_s = v_T (rho + C_m) / ((1 - rho) g),

and the time to rise a depth dz from rest

    T_R = tau_s arccosh(exp(dz / (v_T tau_s))).

For a Reynolds-number dependent drag coefficient the ODE is solved
numerically (:func:`solve_rise`), with the sphere correlation of Morrison
(2013) for c_D(Re).

References
----------
Barotta & Barotta, "The physics of cranberry bogs", Sec. II and Fig. 2.
F. A. Morrison, *An Introduction to Fluid Mechanics* (CUP, 2013), eq. 8.83.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from models import water
from models._validate import nonnegative, open_unit, positive, scalar_or_array
from models.constants import ADDED_MASS_COEFFICIENT, DRAG_COEFFICIENT, STANDARD_GRAVITY

_DENSITY_WHY = " (rho_c/rho_f; a berry at least as dense as water does not rise)"


def _check(radius_m, density_ratio, drag_coefficient, g):
    return (
        positive("radius_m", radius_m),
        open_unit("density_ratio", density_ratio, _DENSITY_WHY),
        positive("drag_coefficient", drag_coefficient),
        positive("g", g),
    )


def terminal_velocity(radius_m, density_ratio, drag_coefficient=DRAG_COEFFICIENT, g=STANDARD_GRAVITY):
    """Terminal rise velocity v_T = sqrt(8 g R (1 - rho) / (3 c_D)), m/s."""
    r, rho, cd, g = _check(radius_m, density_ratio, drag_coefficient, g)
    return scalar_or_array(np.sqrt(8.0 * g * r * (1.0 - rho) / (3.0 * cd)))


def transient_time(radius_m, density_ratio, drag_coefficient=DRAG_COEFFICIENT, g=STANDARD_GRAVITY):
    """Transient time tau_s = v_T (rho + 1/2) / ((1 - rho) g), s."""
    r, rho, cd, g = _check(radius_m, density_ratio, drag_coefficient, g)
    v_t = np.sqrt(8.0 * g * r * (1.0 - rho) / (3.0 * cd))
    return scalar_or_array(v_t * (rho + ADDED_MASS_COEFFICIENT) / ((1.0 - rho) * g))


def log_cosh(x):
    """ln cosh(x) to full relative accuracy and without overflow.

    log1p(2 sinh^2(x/2)) for |x| < 20 (no cancellation as x -> 0, where
    ln cosh x ~ x^2/2), and |x| + log1p(exp(-2|x|)) - ln 2 beyond.
    """
    a = np.abs(np.asarray(x, dtype=float))
    small = np.minimum(a, 20.0)
    out = np.where(a < 20.0, np.log1p(2.0 * np.sinh(0.5 * small) ** 2), a + np.log1p(np.exp(-2.0 * a)) - np.log(2.0))
    return scalar_or_array(out)


def arccosh_exp(x):
    """arccosh(exp(x)) for x >= 0 without overflow or cancellation.

    arccosh(e^x) = x + log1p(sqrt(1 - e^(-2x))), with 1 - e^(-2x) taken as
    -expm1(-2x) so that small x keeps full relative accuracy
    (arccosh(e^x) ~ sqrt(2x) as x -> 0).
    """
    x = nonnegative("x", x)
    return scalar_or_array(x + np.log1p(np.sqrt(-np.expm1(-2.0 * x))))


def velocity(t_s, radius_m, density_ratio, drag_coefficient=DRAG_COEFFICIENT, g=STANDARD_GRAVITY):
    """Rise velocity v(t) = v_T tanh(t / tau_s) after release from rest at t = 0, m/s."""
    v_t = np.asarray(terminal_velocity(radius_m, density_ratio, drag_coefficient, g))
    tau = np.asarray(transient_time(radius_m, density_ratio, drag_coefficient, g))
    return scalar_or_array(v_t * np.tanh(np.asarray(t_s, dtype=float) / tau))


def height(t_s, radius_m, density_ratio, drag_coefficient=DRAG_COEFFICIENT, g=STANDARD_GRAVITY):
    """Height risen z(t) = v_T tau_s ln cosh(t / tau_s) after release from rest, m."""
    v_t = np.asarray(terminal_velocity(radius_m, density_ratio, drag_coefficient, g))
    tau = np.asarray(transient_time(radius_m, density_ratio, drag_coefficient, g))
    return scalar_or_array(v_t * tau * np.asarray(log_cosh(np.asarray(t_s, dtype=float) / tau)))


def rise_time(depth_m, radius_m, density_ratio, drag_coefficient=DRAG_COEFFICIENT, g=STANDARD_GRAVITY):
    """Time T_R = tau_s arccosh(exp(dz / (v_T tau_s))) to rise ``depth_m`` from rest, s.

    Evaluated through :func:`arccosh_exp`, so it neither overflows in deep
    water or for tiny berries (dz / (v_T tau_s) large, T_R -> dz/v_T + tau_s ln 2)
    nor loses accuracy in shallow water (T_R -> sqrt(2 dz tau_s / v_T)).
    """
    depth = nonnegative("depth_m", depth_m)
    v_t = np.asarray(terminal_velocity(radius_m, density_ratio, drag_coefficient, g))
    tau = np.asarray(transient_time(radius_m, density_ratio, drag_coefficient, g))
    return scalar_or_array(tau * np.asarray(arccosh_exp(depth / (v_t * tau))))


def density_ratio_from_rise(terminal_velocity_m_s, transient_time_s, g=STANDARD_GRAVITY):
    """Density ratio from a measured (v_T, tau_s): rho = (k - 1/2) / (k + 1), k = g tau_s / v_T.

    Inverts tau_s = v_T (rho + 1/2) / ((1 - rho) g); independent of c_D and R.
    Raises ValueError when the pair is unphysical (k <= 1/2 means rho <= 0).
    """
    v_t = positive("terminal_velocity_m_s", terminal_velocity_m_s)
    tau = positive("transient_time_s", transient_time_s)
    k = positive("g", g) * tau / v_t
    if np.any(k <= ADDED_MASS_COEFFICIENT):
        raise ValueError(f"g tau_s / v_T = {k!r} <= 1/2: no positive density ratio gives this (v_T, tau_s) pair")
    return scalar_or_array((k - ADDED_MASS_COEFFICIENT) / (k + 1.0))


def drag_coefficient_from_rise(terminal_velocity_m_s, radius_m, density_ratio, g=STANDARD_GRAVITY):
    """Drag coefficient c_D = 8 g R (1 - rho) / (3 v_T^2) from a measured v_T."""
    v_t = positive("terminal_velocity_m_s", terminal_velocity_m_s)
    r = positive("radius_m", radius_m)
    rho = open_unit("density_ratio", density_ratio, _DENSITY_WHY)
    return scalar_or_array(8.0 * positive("g", g) * r * (1.0 - rho) / (3.0 * v_t**2))


def density_ratio_from_terminal(terminal_velocity_m_s, radius_m, drag_coefficient=DRAG_COEFFICIENT, g=STANDARD_GRAVITY):
    """Density ratio rho = 1 - 3 c_D v_T^2 / (8 g R) from v_T at a known c_D."""
    v_t = positive("terminal_velocity_m_s", terminal_velocity_m_s)
    r = positive("radius_m", radius_m)
    rho = 1.0 - 3.0 * positive("drag_coefficient", drag_coefficient) * v_t**2 / (8.0 * positive("g", g) * r)
    if np.any(rho <= 0):
        raise ValueError(
            f"v_T = {terminal_velocity_m_s!r} m/s is too fast for R = {radius_m!r} m at c_D = {drag_coefficient!r}"
        )
    return scalar_or_array(rho)


def forces(
    radius_m,
    density_ratio,
    velocity_m_s,
    acceleration_m_s2,
    drag_coefficient=DRAG_COEFFICIENT,
    fluid_density=998.2,
    g=STANDARD_GRAVITY,
):
    """The four forces of the paper on the berry, N, upward positive.

    Returns a dict with ``F_g = -rho_c V g``, ``F_B = rho_f V g``,
    ``F_D = -1/2 rho_f c_D pi R^2 v|v|`` and the added-mass reaction
    ``F_A = -C_m rho_f V dv/dt``; their sum equals rho_c V dv/dt on a
    trajectory of the model.
    """
    r, rho, cd, g = _check(radius_m, density_ratio, drag_coefficient, g)
    rho_f = positive("fluid_density", fluid_density)
    v = np.asarray(velocity_m_s, dtype=float)
    a = np.asarray(acceleration_m_s2, dtype=float)
    vol = 4.0 / 3.0 * np.pi * r**3
    out = {
        "F_g": -rho * rho_f * vol * g,
        "F_B": rho_f * vol * g,
        "F_D": -0.5 * rho_f * cd * np.pi * r**2 * v * np.abs(v),
        "F_A": -ADDED_MASS_COEFFICIENT * rho_f * vol * a,
    }
    return {k: scalar_or_array(np.asarray(val)) for k, val in out.items()}


def drag_coefficient_sphere(reynolds):
    """Drag coefficient of a smooth sphere, Morrison (2013) correlation, Re < 1e6.

    c_D = 24/Re + 2.6 (Re/5) / (1 + (Re/5)^1.52)
          + 0.411 (Re/2.63e5)^-7.94 / (1 + (Re/2.63e5)^-8) + 0.25 (Re/1e6) / (1 + Re/1e6).
    """
    re = positive("reynolds", reynolds)
    return scalar_or_array(_cd_times_re(re) / re)


def _cd_times_re(re: np.ndarray) -> np.ndarray:
    """c_D(Re) * Re for the Morrison correlation, finite (24) as Re -> 0."""
    x = re / 2.63e5
    tail = 2.6 * (re / 5.0) / (1.0 + (re / 5.0) ** 1.52)
    crisis = 0.411 * x**0.06 / (1.0 + x**8)  # = 0.411 x^-7.94 / (1 + x^-8), overflow-free
    return 24.0 + re * (tail + crisis + 0.25 * (re / 1e6) / (1.0 + re / 1e6))


@dataclass(frozen=True)
class RiseSolution:
    """Numerical rise trajectory: times (s), height risen z (m), velocity v (m/s)."""

    t_s: np.ndarray
    z_m: np.ndarray
    v_m_s: np.ndarray
    n_rhs: int


def solve_rise(
    radius_m,
    density_ratio,
    t_eval_s,
    drag="morrison",
    drag_coefficient=DRAG_COEFFICIENT,
    temperature_c=20.0,
    g=STANDARD_GRAVITY,
    method="LSODA",
    rtol=1e-8,
    atol=1e-12,
    v0_m_s=0.0,
):
    """Integrate (rho + C_m) dv/dt = (1 - rho) g - 3 c_D v|v| / (8 R) numerically.

    Parameters
    ----------
    radius_m, density_ratio : float
        Berry radius (m) and rho_c / rho_f in (0, 1).
    t_eval_s : array
        Increasing times (s) from release (t = 0) at which to report z and v.
    drag : {"morrison", "constant"}
        ``"constant"`` uses ``drag_coefficient`` (then the solution is the
        tanh law, which makes it a reference for solver accuracy);
        ``"morrison"`` uses c_D(Re) of :func:`drag_coefficient_sphere` with
        Re = 2 R |v| / nu(T). The drag term is evaluated as
        3 nu (c_D Re) v / (16 R^2), regular at v = 0.
    method, rtol, atol : passed to :func:`scipy.integrate.solve_ivp`.
    """
    r = float(positive("radius_m", radius_m))
    rho = float(open_unit("density_ratio", density_ratio, _DENSITY_WHY))
    t_eval = np.asarray(t_eval_s, dtype=float)
    if t_eval.ndim != 1 or np.any(np.diff(t_eval) < 0) or t_eval[0] < 0:
        raise ValueError("t_eval_s must be a 1-D non-decreasing array of times >= 0")
    buoy = (1.0 - rho) * float(g)
    inertia = rho + ADDED_MASS_COEFFICIENT
    if drag == "constant":
        k = 3.0 * float(positive("drag_coefficient", drag_coefficient)) / (8.0 * r)

        def rhs(_t, y):
            return (y[1], (buoy - k * y[1] * abs(y[1])) / inertia)
    elif drag == "morrison":
        nu = float(water.kinematic_viscosity(temperature_c))
        k = 3.0 * nu / (16.0 * r * r)

        def rhs(_t, y):
            re = max(2.0 * r * abs(y[1]) / nu, 1e-300)
            return (y[1], (buoy - k * float(_cd_times_re(np.asarray(re))) * y[1]) / inertia)
    else:
        raise ValueError(f"drag must be 'morrison' or 'constant', got {drag!r}")
    sol = solve_ivp(
        rhs, (0.0, float(t_eval[-1])), [0.0, float(v0_m_s)], method=method, t_eval=t_eval, rtol=rtol, atol=atol
    )
    if not sol.success:
        raise RuntimeError(f"rise ODE failed: {sol.message}")
    return RiseSolution(t_s=sol.t, z_m=sol.y[0], v_m_s=sol.y[1], n_rhs=int(sol.nfev))
