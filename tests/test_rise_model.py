"""models.rise against closed forms, asymptotics and mpmath references."""

import math

import mpmath as mp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from models import rise

mp.mp.dps = 50


def mp_rise_time(depth, radius, rho, cd=0.4, g=9.81):
    v_t = mp.sqrt(8 * g * radius * (1 - rho) / (3 * cd))
    tau = v_t * (rho + mp.mpf(1) / 2) / ((1 - rho) * g)
    return tau * mp.acosh(mp.exp(depth / (v_t * tau)))


def test_paper_numbers_fig2():
    # Fig. 2(c,d): R = 0.5-1.0 cm, rho = 0.7, c_D = 0.4
    radius = np.array([0.005, 0.01])
    v_t = rise.terminal_velocity(radius, 0.7)
    tau = rise.transient_time(radius, 0.7)
    assert np.all((v_t > 0.30) & (v_t < 0.45))
    assert np.all((tau > 0.10) & (tau < 0.20))
    t_r = rise.rise_time(0.5, radius, 0.7)
    assert np.all((t_r > 1.0) & (t_r < 2.0))


def test_trajectory_solves_the_ode():
    r, rho, cd = 0.007, 0.8, 0.45
    t = np.linspace(0.0, 1.0, 201)
    v = rise.velocity(t, r, rho, cd)
    z = rise.height(t, r, rho, cd)
    v_t, tau = rise.terminal_velocity(r, rho, cd), rise.transient_time(r, rho, cd)
    dvdt = v_t / tau / np.cosh(t / tau) ** 2
    f = rise.forces(r, rho, v, dvdt, cd, fluid_density=1000.0)
    mass = rho * 1000.0 * 4 / 3 * np.pi * r**3
    # Newton: rho_c V dv/dt = F_g + F_B + F_D + F_A
    np.testing.assert_allclose(f["F_g"] + f["F_B"] + f["F_D"] + f["F_A"], mass * dvdt, rtol=0, atol=1e-12 * mass * 9.81)
    np.testing.assert_allclose(np.gradient(z, t, edge_order=2), v, atol=1e-4)


def test_rise_time_inverts_height():
    r, rho = 0.006, 0.65
    for t in (1e-6, 0.01, 0.3, 5.0, 300.0):
        depth = rise.height(t, r, rho)
        assert rise.rise_time(depth, r, rho) == pytest.approx(t, rel=1e-9)


@pytest.mark.parametrize(
    "depth,radius,rho",
    [
        (1e4, 1e-6, 0.5),  # deep water, tiny berry: exp() would overflow
        (1e6, 1e-7, 0.999999),
        (1e-12, 0.01, 0.5),  # shallow: arccosh(exp(x)) ~ sqrt(2x)
        (0.5, 0.007, 1e-9),  # nearly weightless berry
        (0.5, 0.007, 1 - 1e-12),  # nearly neutral
        (0.5, 1.0, 0.7),  # huge berry
    ],
)
def test_rise_time_extremes_against_mpmath(depth, radius, rho):
    got = rise.rise_time(depth, radius, rho)
    want = mp_rise_time(mp.mpf(depth), mp.mpf(radius), mp.mpf(rho))
    assert math.isfinite(got)
    assert got == pytest.approx(float(want), rel=1e-12)


@settings(max_examples=200, deadline=None)
@given(depth=st.floats(1e-9, 1e5), radius=st.floats(1e-6, 1.0), rho=st.floats(1e-6, 1 - 1e-6))
def test_rise_time_random_against_mpmath(depth, radius, rho):
    want = float(mp_rise_time(mp.mpf(depth), mp.mpf(radius), mp.mpf(rho)))
    assert rise.rise_time(depth, radius, rho) == pytest.approx(want, rel=1e-11)


def test_rise_time_asymptotes():
    r, rho = 0.007, 0.7
    v_t, tau = rise.terminal_velocity(r, rho), rise.transient_time(r, rho)
    deep = 1e5
    assert rise.rise_time(deep, r, rho) == pytest.approx(deep / v_t + tau * math.log(2), rel=1e-14)
    shallow = 1e-10
    assert rise.rise_time(shallow, r, rho) == pytest.approx(math.sqrt(2 * shallow * tau / v_t), rel=1e-6)


def test_log_cosh_no_overflow():
    assert rise.log_cosh(1e6) == pytest.approx(1e6 - math.log(2))
    assert rise.log_cosh(1e-8) == pytest.approx(0.5e-16, rel=1e-6)


@pytest.mark.parametrize("bad", [1.0, 1.2, 0.0, -0.1, float("nan")])
def test_density_ratio_out_of_domain_is_a_clear_error(bad):
    with pytest.raises(ValueError, match="density_ratio"):
        rise.terminal_velocity(0.007, bad)


def test_negative_radius_and_depth():
    with pytest.raises(ValueError, match="radius_m"):
        rise.transient_time(-0.01, 0.7)
    with pytest.raises(ValueError, match="depth_m"):
        rise.rise_time(-1.0, 0.007, 0.7)


def test_broadcasting():
    out = rise.terminal_velocity(np.array([[0.005], [0.01]]), np.array([0.6, 0.7, 0.8]))
    assert out.shape == (2, 3)


def test_inversions_round_trip():
    r, rho, cd = 0.008, 0.72, 0.47
    v_t, tau = rise.terminal_velocity(r, rho, cd), rise.transient_time(r, rho, cd)
    assert rise.density_ratio_from_rise(v_t, tau) == pytest.approx(rho, rel=1e-13)
    assert rise.drag_coefficient_from_rise(v_t, r, rho) == pytest.approx(cd, rel=1e-13)
    assert rise.density_ratio_from_terminal(v_t, r, cd) == pytest.approx(rho, rel=1e-13)


def test_ode_with_constant_drag_matches_tanh():
    t = np.linspace(0, 2, 41)
    sol = rise.solve_rise(0.007, 0.75, t, drag="constant", rtol=1e-10, atol=1e-13)
    np.testing.assert_allclose(sol.z_m, rise.height(t, 0.007, 0.75), atol=1e-9)
    np.testing.assert_allclose(sol.v_m_s, rise.velocity(t, 0.007, 0.75), atol=1e-9)


def test_ode_with_morrison_drag_reaches_its_own_terminal_velocity():
    from models import water

    r, rho = 0.007, 0.75
    sol = rise.solve_rise(r, rho, np.linspace(0, 3, 61))
    v_end = sol.v_m_s[-1]
    re = 2 * r * v_end / water.kinematic_viscosity(20.0)
    cd = rise.drag_coefficient_sphere(re)
    # at terminal velocity drag balances net buoyancy with the local c_D(Re)
    assert v_end == pytest.approx(rise.terminal_velocity(r, rho, cd), rel=1e-5)
    assert 0.3 < cd < 0.5  # cranberries sit on the Newton plateau (Re ~ 5e3)


def test_morrison_correlation_limits():
    # Stokes limit and the Newton plateau
    assert rise.drag_coefficient_sphere(1e-4) == pytest.approx(24 / 1e-4, rel=1e-3)
    assert 0.35 < rise.drag_coefficient_sphere(1e4) < 0.5
    assert rise.drag_coefficient_sphere(1e-300) > 1e300 or math.isinf(rise.drag_coefficient_sphere(1e-300))
