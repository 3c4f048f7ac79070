"""A cranberry bobbing at the surface after its rise: the linearised heave oscillator, SI units.

The rise model's forces (:mod:`models.rise`: buoyancy, added mass, drag),
linearised about the floating equilibrium of :mod:`models.buoyancy` (pure
buoyancy: cap height x = h/R of the cubic, V_sub = rho V with
rho = rho_c/rho_f and V = 4/3 pi R^3). A vertical displacement zeta of the
berry changes the buoyancy by -rho_f g pi a^2 zeta, with the waterline
radius a = R sqrt(x (2 - x)), so

    (rho_c V + A) zeta'' + (B_rad + b_visc + b_drag) zeta' + rho_f g pi a^2 zeta = 0,

    omega_0^2 = rho_f g pi a^2 / (rho_c V + A) = 3 g x (2 - x) / (4 R rho (1 + C_m)),   A = C_m rho_f V_sub,

    damping ratio z = (B_rad + b_visc + b_drag) / (2 (rho_c V + A) omega_0),

a free decay zeta(t) ~ exp(-z omega_0 t) cos(omega_0 sqrt(1 - z^2) t).

Added mass A and wave radiation B_rad. A body heaving in a free surface
makes waves: its added mass depends on the frequency through K a,
K = omega^2 / g, and it loses energy to the waves. For the floating
hemisphere (the berry at rho = 1/2) Hulme (1982) tabulates
a33 = A / (rho_f V_h) and b33 = B_rad / (rho_f V_h omega), V_h = 2/3 pi a^3:
a33 = 0.831 at K a = 0 (rigid lid), 0.43 at K a = 1, -> 1/2 as K a -> infinity
(the free surface a node of the potential: half the added mass of the whole
sphere, 1/2 rho_f V_h, the rise model's C_m = 1/2 of the submerged volume).
A bobbing berry has omega_0^2 R / g = 3 x (2 - x) / (4 rho (1 + C_m)), about
0.3-1: between both limits, where a33 is 0.43-0.72 and radiation is the
largest damping. Used here: the berry's A and B_rad are those of the
hemisphere of its own waterline radius a at K a (exact at rho = 1/2), taken
from Hulme's table (linear interpolation) at the oscillator's own frequency
(a fixed point of omega_0^2 = rho_f g pi a^2 / (rho_c V + A(omega_0))), so
C_m = a33 V_h / V_sub. ``added_mass_coefficient`` fixes C_m instead.

Viscous damping. The oscillatory boundary layer of Stokes' oscillating
sphere (Landau & Lifshitz, Fluid Mechanics, Sec. 24): the dissipative force
6 pi mu R (1 + R / delta) zeta', delta = sqrt(2 nu / omega) (about 0.2 mm
for a berry: R / delta ~ 30, the boundary-layer term dominates and scales
with the wetted area), taken in proportion to the wetted fraction of the
sphere's surface, (2 - x) / 2.

Quadratic drag. The rise model's 1/2 rho_f c_D S v|v| (S = pi R^2 when the
centre is under water, pi a^2 otherwise), linearised for a velocity
amplitude U by equal dissipation per cycle (Lorentz): b_drag = (8 / (3 pi))
1/2 rho_f c_D S U. It makes the decay amplitude dependent (faster at the
start); at the small Keulegan-Carpenter numbers of bobbing (amplitude
below R) the steady c_D overstates it, so it is reported separately.

Left out: surface tension (the meniscus adds a stiffness of order sigma and
changes the waves at the capillary length 2.7 mm; Bo ~ 6 for a berry),
a pinned contact line, and the nonlinear first overshoot (the berry arrives
at v_T, and its first swing is of order R).

References
----------
A. Hulme, "The wave forces acting on a floating hemisphere undergoing forced
periodic oscillations", J. Fluid Mech. 121, 443 (1982), Table 1 (heave).
L. D. Landau & E. M. Lifshitz, *Fluid Mechanics* (2nd ed.), Sec. 24, problem 5.
"""

from __future__ import annotations

import numpy as np

from models import water
from models._validate import nonnegative, open_unit, positive, scalar_or_array
from models.buoyancy import cap_height_ratio
from models.constants import DRAG_COEFFICIENT, STANDARD_GRAVITY

#: Hulme (1982), heave of a floating hemisphere of radius a: K a, a33 = A/(rho V_h), b33 = B/(rho V_h omega)
HULME_KA = np.array([0.0, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.2, 1.4, 1.6, 1.8, 2.0, 2.5, 3.0])
HULME_A33 = np.array(
    [0.8310, 0.8764, 0.8627, 0.7938, 0.7157, 0.6452, 0.5861, 0.5381, 0.4999, 0.4698]
    + [0.4464, 0.4284, 0.4047, 0.3924, 0.3871, 0.3864, 0.3884, 0.3988, 0.4111]
)
HULME_B33 = np.array(
    [0.0, 0.1036, 0.1816, 0.2793, 0.3254, 0.3410, 0.3391, 0.3271, 0.3098, 0.2899]
    + [0.2691, 0.2484, 0.2096, 0.1756, 0.1469, 0.1229, 0.1031, 0.0674, 0.0452]
)
_WHY = " (rho_c/rho_f: a berry floats only below 1)"


def waterline_radius_ratio(density_ratio):
    """a/R = sqrt(x (2 - x)) at the cubic's cap height x = h/R (:func:`models.buoyancy.cap_height_ratio`)."""
    x = np.asarray(cap_height_ratio(open_unit("density_ratio", density_ratio, _WHY)))
    return scalar_or_array(np.sqrt(x * (2.0 - x)))


def hemisphere_coefficients(ka):
    """(a33, b33) of Hulme's heaving hemisphere at K a (linear interpolation; K a beyond 3: its last row)."""
    k = nonnegative("ka", ka)
    return scalar_or_array(np.interp(k, HULME_KA, HULME_A33)), scalar_or_array(np.interp(k, HULME_KA, HULME_B33))


def _oscillator(r, rho, g, fixed):
    """(C_m = A / (rho_f V_sub), omega_0^2 in 1/s^2, b33 at omega_0): Hulme's a33 at its fixed point, or ``fixed``."""
    a_r = np.asarray(waterline_radius_ratio(rho))
    hemi = 0.5 * a_r**3 / rho  # V_h / V_sub
    if fixed is not None:
        cm = np.broadcast_to(nonnegative("added_mass_coefficient", fixed), np.broadcast(r, rho).shape)
    else:
        cm = 0.5 * hemi  # start at the high-frequency limit
        for _ in range(100):  # converges: K a and a33 move against each other, |d a33 / d(K a)| < 1
            w2 = 0.75 * g * a_r**2 / (r * rho * (1.0 + cm))
            cm_new = np.asarray(hemisphere_coefficients(w2 * a_r * r / g)[0]) * hemi
            done = np.all(np.abs(cm_new - cm) < 1e-13)
            cm = cm_new
            if done:
                break
    w2 = 0.75 * g * a_r**2 / (r * rho * (1.0 + cm))
    return cm, w2, np.asarray(hemisphere_coefficients(w2 * a_r * r / g)[1])


def natural_frequency(radius_m, density_ratio, added_mass_coefficient=None, g=STANDARD_GRAVITY):
    """omega_0 = sqrt(3 g x (2 - x) / (4 R rho (1 + C_m))), rad/s, of a berry floating at rest (module docstring).

    ``added_mass_coefficient`` None: C_m from Hulme's hemisphere at the
    oscillator's own K a (:func:`added_mass_coefficient`); a number: that
    C_m = A / (rho_f V_sub). At rho = 1/2 with the high-frequency C_m = 1/2,
    omega_0 = sqrt(g / R); as rho -> 0 or 1 the waterline shrinks and omega_0 -> 0.
    """
    r = positive("radius_m", radius_m)
    rho = open_unit("density_ratio", density_ratio, _WHY)
    return scalar_or_array(np.sqrt(_oscillator(r, rho, float(positive("g", g)), added_mass_coefficient)[1]))


def added_mass_coefficient(radius_m, density_ratio, g=STANDARD_GRAVITY):
    """C_m = A / (rho_f V_sub) of the bobbing berry: Hulme's a33 at its own K a, times V_h / V_sub."""
    r = positive("radius_m", radius_m)
    rho = open_unit("density_ratio", density_ratio, _WHY)
    return scalar_or_array(np.asarray(_oscillator(r, rho, float(positive("g", g)), None)[0]))


def damping_ratio(
    radius_m,
    density_ratio,
    velocity_amplitude_m_s=0.0,
    drag_coefficient=DRAG_COEFFICIENT,
    added_mass_coefficient=None,
    radiation=True,
    temperature_c=20.0,
    g=STANDARD_GRAVITY,
):
    """Damping ratio z = (B_rad + b_visc + b_drag) / (2 m omega_0) of the bobbing berry (module docstring).

    Parameters
    ----------
    radius_m, density_ratio : berry radius R (m) and rho_c / rho_f in (0, 1)
    velocity_amplitude_m_s : U (m/s) at which the quadratic drag is linearised (0: no drag term)
    drag_coefficient : c_D of the quadratic drag
    added_mass_coefficient : None (Hulme's, frequency dependent) or a fixed C_m = A / (rho_f V_sub)
    radiation : include the wave radiation B_rad = b33(K a) rho_f V_h omega_0
    temperature_c : water temperature, degC (density, viscosity); g : m/s^2

    m = rho_c V + A and omega_0 as in :func:`natural_frequency`.
    """
    r = positive("radius_m", radius_m)
    rho = open_unit("density_ratio", density_ratio, _WHY)
    u = nonnegative("velocity_amplitude_m_s", velocity_amplitude_m_s)
    cd = nonnegative("drag_coefficient", drag_coefficient)
    cm, w2, b33 = _oscillator(r, rho, float(positive("g", g)), added_mass_coefficient)
    w = np.sqrt(w2)
    a_r = np.asarray(waterline_radius_ratio(rho))
    x = np.asarray(cap_height_ratio(rho))
    rho_f = float(water.density(temperature_c))
    mu = float(water.dynamic_viscosity(temperature_c))
    mass = rho_f * 4.0 / 3.0 * np.pi * r**3 * rho * (1.0 + cm)
    b_rad = (b33 if radiation else 0.0) * rho_f * 2.0 / 3.0 * np.pi * (a_r * r) ** 3 * w
    delta = np.sqrt(2.0 * mu / (rho_f * w))  # Stokes layer thickness
    b_visc = 6.0 * np.pi * mu * r * (1.0 + r / delta) * (2.0 - x) / 2.0
    area = np.pi * r**2 * np.where(x < 1.0, 1.0, a_r**2)
    b_drag = 8.0 / (3.0 * np.pi) * 0.5 * rho_f * cd * area * u
    return scalar_or_array((b_rad + b_visc + b_drag) / (2.0 * mass * w))
