"""models.floating against mpmath, linear and 2-D meniscus theory, exact identities and limits."""

import math

import mpmath as mp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.special import k0, k1

from models import floating

mp.mp.dps = 50
EPS = np.finfo(float).eps


def mp_cap(rho: float) -> mp.mpf:
    """The root in [0, 2] of x^3 - 3 x^2 + 4 (1 - rho) = 0, bracketed on the side it lies."""
    r = mp.mpf(rho)  # the float's exact value

    def f(x):
        return x**3 - 3 * x**2 + 4 * (1 - r)

    a, b = (mp.mpf(0), mp.mpf(1)) if f(1) <= 0 else (mp.mpf(1), mp.mpf(2))
    for _ in range(180):  # bisection: f changes sign once in [a, b], to 2^-180
        m = (a + b) / 2
        if (f(m) > 0) == (f(a) > 0):
            a = m
        else:
            b = m
    return (a + b) / 2


@pytest.mark.parametrize("rho", [1e-12, 1 - 1e-12, 1e-6, 0.5, 0.7, 1 - 1e-6])
def test_cap_height_extremes_match_mpmath(rho):
    ref = mp_cap(rho)
    x = floating.cap_height_ratio(rho)
    assert abs(mp.mpf(x) - ref) <= 4 * EPS * ref
    # the double-root ends: rho -> 1 gives sqrt(4 (1 - rho) / 3), rho -> 0 gives 2 - sqrt(4 rho / 3)
    if rho > 1 - 1e-9:
        assert x == pytest.approx(math.sqrt(4 * (1 - rho) / 3), rel=1e-5)
    if rho < 1e-9:
        assert 2 - x == pytest.approx(math.sqrt(4 * rho / 3), rel=1e-3)


@pytest.mark.slow
@settings(max_examples=200, deadline=None)
@given(st.floats(min_value=1e-15, max_value=1 - 1e-15))
def test_cap_height_random_points_match_mpmath(rho):
    ref = mp_cap(rho)
    assert abs(mp.mpf(floating.cap_height_ratio(rho)) - ref) <= 8 * EPS * ref


@settings(max_examples=100, deadline=None)
@given(st.floats(min_value=1e-3, max_value=2 - 1e-3))
def test_density_and_derivatives_match_mpmath(x):
    def rho(y):
        return 1 - (mp.mpf(3) / 4 * y**2 - mp.mpf(1) / 4 * y**3)

    assert floating.density_ratio_from_cap(x) == pytest.approx(float(rho(mp.mpf(x))), rel=4 * EPS, abs=4 * EPS)
    assert floating.density_ratio_derivative(x) == pytest.approx(float(mp.diff(rho, mp.mpf(x))), rel=1e-13)
    # inverse-function rule: d(h/R)/d rho = 1 / (d rho / d(h/R))
    r = floating.density_ratio_from_cap(x)
    if 1e-6 < r < 1 - 1e-6:
        assert floating.cap_height_derivative(r) * floating.density_ratio_derivative(
            floating.cap_height_ratio(r)
        ) == pytest.approx(1.0, rel=1e-9)


def test_round_trip_and_vectorised():
    rho = np.linspace(0.0, 1.0, 101)
    x = floating.cap_height_ratio(rho)
    assert x.shape == rho.shape and np.all(np.diff(x) < 0)
    np.testing.assert_allclose(floating.density_ratio_from_cap(x), rho, atol=4e-16)
    assert floating.cap_height_ratio(0.0) == pytest.approx(2.0) and floating.cap_height_ratio(1.0) == 0.0


def test_density_error_goes_through_the_cubic():
    # a small error: the linear step |f'| err
    assert floating.density_ratio_error(0.8, 1e-4) == pytest.approx(
        abs(floating.density_ratio_derivative(0.8)) * 1e-4, rel=1e-3
    )
    # POV-Ray float floor 60009 (camera 1 cm below): h/R 1.875 +- 0.336 for 1.223, h/R z +1.94; the
    # cubic is flat at 2, so the linear error (0.059) put the density's truth (0.336 for 0.012) at z -5.5
    x, err, truth = 1.875, 0.336, 1.223
    rho_err = floating.density_ratio_error(x, err)
    z = (floating.density_ratio_from_cap(x) - floating.density_ratio_from_cap(truth)) / rho_err
    assert abs(z) < 2.0
    # half the wider side of the image of h/R +- 2 errors, the ends clipped to [0, 2]; vectorised
    assert floating.density_ratio_error(2.0, 0.1) == pytest.approx(floating.density_ratio_from_cap(1.8) / 2)
    assert floating.density_ratio_error(0.0, 0.1) == pytest.approx((1.0 - floating.density_ratio_from_cap(0.2)) / 2)
    np.testing.assert_allclose(
        floating.density_ratio_error(np.array([0.5, 1.9]), np.array([0.0, 0.05])),
        [0.0, floating.density_ratio_from_cap(1.8) / 2 - floating.density_ratio_from_cap(1.9) / 2],
    )
    with pytest.raises(ValueError):
        floating.density_ratio_error(1.0, -0.1)


@pytest.mark.parametrize(
    "call",
    [
        lambda: floating.cap_height_ratio(1.2),
        lambda: floating.cap_height_ratio(-0.1),
        lambda: floating.density_ratio_from_cap(2.5),
        lambda: floating.cap_height_ratio_surface_tension(-0.007, 0.7, 90.0),
        lambda: floating.cap_height_ratio_surface_tension(0.007, 0.7, 180.0),
        lambda: floating.density_ratio_surface_tension(0.5, 0.007, 90.0, temperature_c=120.0),
        lambda: floating.meniscus_height(0.0, 0.3),
        lambda: floating.meniscus_height(1.0, 4.0),
    ],
)
def test_out_of_domain_raises_value_error(call):
    with pytest.raises(ValueError):
        call()


# -- meniscus ----------------------------------------------------------------


@pytest.mark.parametrize("rc", [0.2, 1.0, 5.0])
def test_small_slope_meniscus_is_linear_theory(rc):
    psi = 1e-3
    lin = -math.tan(psi) * k0(rc) / k1(rc)
    assert floating.meniscus_height(rc, psi) == pytest.approx(lin, rel=1e-5)
    assert floating.meniscus_height(rc, -psi) == pytest.approx(-lin, rel=1e-5)


@pytest.mark.parametrize("psi", [0.4, 1.2, 2.0, -1.0])
def test_wide_contact_line_approaches_the_two_dimensional_meniscus(psi):
    # a 2-D meniscus meeting a wall at inclination psi rises sqrt(2 (1 - cos psi)) l_c; axisymmetry adds O(1/r_c)
    two_d = -math.copysign(math.sqrt(2 * (1 - math.cos(psi))), psi)
    z = floating.meniscus_height(400.0, psi)
    assert z == pytest.approx(two_d, rel=3e-3)
    assert abs(floating.meniscus_height(40.0, psi) - two_d) > abs(z - two_d)


@pytest.mark.parametrize("rc, psi", [(0.5, 0.8), (2.0, -1.3), (1.0, 1.5)])
def test_meniscus_weight_is_carried_by_the_contact_line(rc, psi):
    # integrating the Laplace equation: 2 pi int_{r_c}^inf r z dr = -2 pi r_c sin(psi)  (lengths in l_c)
    r, z = floating.meniscus_profile(rc, psi, n=2401)
    assert r[0] == pytest.approx(rc, rel=1e-9)
    assert z[0] == pytest.approx(floating.meniscus_height(rc, psi), rel=1e-9)
    integral = np.trapezoid(r * z, r)
    assert integral == pytest.approx(-rc * math.sin(psi), rel=1e-4)


# -- force balance with surface tension --------------------------------------


@pytest.mark.parametrize("theta", [60.0, 90.0, 125.0])
def test_flat_meniscus_gives_the_cubic_at_any_bond_number(theta):
    alpha = math.pi - math.radians(theta)  # psi = 0: no meniscus, no vertical contact-line force
    for bond in (0.3, 6.6, 50.0):
        rho, hr, z_cl = floating.contact_line_balance(alpha, bond, theta)
        assert z_cl == 0.0
        assert hr == pytest.approx(1 + math.cos(alpha), abs=1e-14)
        assert rho == pytest.approx(floating.density_ratio_from_cap(hr), abs=1e-14)


def test_zero_surface_tension_reduces_to_the_cubic():
    alpha = 2.0
    theta = 70.0
    cubic_rho = floating.density_ratio_from_cap(1 + math.cos(alpha))
    dev = []
    for bond in (1e2, 1e4, 1e6):
        rho, hr, _ = floating.contact_line_balance(alpha, bond, theta)
        dev.append(abs(rho - cubic_rho))
        assert hr == pytest.approx(1 + math.cos(alpha), abs=3 / math.sqrt(bond))
    # the meniscus term falls off as Bo^(-1/2): a factor 10 per factor 100 in Bo
    assert 8.0 < dev[0] / dev[1] < 14.0
    assert dev[1] / dev[2] == pytest.approx(10.0, rel=0.05)
    assert dev[2] < 1e-3


@pytest.mark.slow
@settings(max_examples=12, deadline=None)
@given(st.floats(0.2, 0.95), st.floats(60.0, 120.0), st.floats(0.004, 0.010))
def test_surface_tension_round_trip(rho, theta, radius):
    x = floating.cap_height_ratio_surface_tension(radius, rho, theta)
    assert 0 < x < 2
    assert floating.density_ratio_surface_tension(x, radius, theta) == pytest.approx(rho, abs=1e-9)


@pytest.mark.slow
@settings(max_examples=8, deadline=None)
@given(st.floats(0.1, 0.9), st.floats(50.0, 130.0))
def test_upside_down_symmetry(rho, theta):
    # swapping water and air turns the berry over: (rho, theta) -> (1 - rho, 180 - theta), h/R -> 2 - h/R
    r = 0.007
    x = floating.cap_height_ratio_surface_tension(r, rho, theta)
    y = floating.cap_height_ratio_surface_tension(r, 1 - rho, 180 - theta)
    assert x + y == pytest.approx(2.0, abs=1e-9)


def test_real_cranberry_shift():
    # R = 7 mm at 20 degC: Bo about 6.6; the neutral contact angle keeps the equator floating at h/R = 1
    r = 0.007
    assert floating.bond_number(r) == pytest.approx(1000 * 9.81 * r**2 / 0.0728, rel=0.01)
    assert floating.cap_height_ratio_surface_tension(r, 0.5, 90.0) == pytest.approx(1.0, abs=1e-9)
    x_cubic = floating.cap_height_ratio(0.7)
    x_st = floating.cap_height_ratio_surface_tension(r, 0.7, 90.0)
    assert 0.03 < x_st - x_cubic < 0.08
    # a wetting skin (theta < 90) lets the raised meniscus pull the berry down, as the paper says
    assert floating.cap_height_ratio_surface_tension(r, 0.5, 60.0) < 1.0
    # warmer water: lower surface tension, closer to the cubic
    hot = floating.cap_height_ratio_surface_tension(r, 0.7, 90.0, temperature_c=80.0)
    assert x_cubic < hot < x_st


def test_raised_meniscus_is_the_mirror_of_the_depressed_branch():
    r, z, phi = floating.raised_meniscus(12.0, 1.0)
    assert r[0] == 12.0 and np.all(np.diff(r) < 0) and np.all(z > 0)
    assert phi[-1] == pytest.approx(1.0)
    # any point of the path is the contact line of a body there: meniscus_height(r, -phi) = z
    for i in (r.size // 2, 3 * r.size // 4, r.size - 1):
        assert floating.meniscus_height(r[i], -phi[i]) == pytest.approx(z[i], rel=1e-7)
    with pytest.raises(ValueError, match="max_inclination"):
        floating.raised_meniscus(12.0, 2.0)
