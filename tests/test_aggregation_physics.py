"""Physics of the aggregation engine against independent high-precision solutions."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from models.aggregation import Boom, Model, SimulationError, boom_derivative, morse_derivative, place_berries, simulate


def _pair_ode(model, boom_radius, r0, t_end):
    """Separation r(t) of two berries at +-r/2 from the centre, at rest: the 1-D reduction of the model,
    r'' = -r' - 2 U_s'(r) - 2 U_conf'(r / 2), solved at rtol 1e-12."""

    def rhs(t, y):
        r, v = y
        du = morse_derivative(r, model.A, model.bond) - model.shift_force if r < model.r_cut else 0.0
        return [v, -v - 2 * du - 2 * boom_derivative(r / 2, boom_radius, model.B, model.bond)]

    sol = solve_ivp(rhs, (0, t_end), [r0, 0.0], method="DOP853", rtol=1e-12, atol=1e-14)
    return sol.y[0, -1]


def _pair_separation(model, r0, t_end, **kw):
    x0 = np.array([[-r0 / 2, 0.0], [r0 / 2, 0.0]])
    res = simulate(x0, t_end, Boom(15.0), model, observe_every=0, **kw)
    return res.positions[1, 0] - res.positions[0, 0], res


@pytest.mark.parametrize("integrator", ["exp-verlet", "baoab"])
def test_two_berries_follow_the_1d_ode_at_second_order(integrator):
    model = Model()
    exact = _pair_ode(model, 15.0, 3.0, 4.0)
    errors = [abs(_pair_separation(model, 3.0, 4.0, dt=dt, integrator=integrator)[0] - exact) for dt in (4e-3, 2e-3)]
    assert errors[1] < 1e-5
    assert 3.3 < errors[0] / errors[1] < 4.7  # second order


def test_two_berries_relax_to_contact():
    model = Model()
    r, res = _pair_separation(model, 3.0, 30.0)
    # equilibrium of the force-shifted potential: U'(r) = U'(r_cut), within 1e-7 of contact
    assert abs(r - 2.0) < 1e-6
    assert abs(r - _pair_ode(model, 15.0, 3.0, 30.0)) < 1e-7


def test_adaptive_mode_meets_its_tolerance():
    model = Model()
    exact = _pair_ode(model, 15.0, 3.0, 4.0)
    r, res = _pair_separation(model, 3.0, 4.0, integrator="adaptive", tol=1e-9)
    assert abs(r - exact) < 1e-6
    loose, res_loose = _pair_separation(model, 3.0, 4.0, integrator="adaptive", tol=1e-5)
    assert res_loose.steps < res.steps / 5
    assert abs(loose - exact) < 1e-3


def test_one_berry_thrown_at_the_boom_matches_the_1d_ode_and_stays_inside():
    model, radius, v0, t_end = Model(), 10.0, 12.0, 6.0

    def rhs(t, y):
        return [y[1], -y[1] - boom_derivative(y[0], radius, model.B, model.bond)]

    hit = solve_ivp(rhs, (0, t_end), [0.0, v0], method="DOP853", rtol=1e-12, atol=1e-14, dense_output=True)
    res = simulate([[0.0, 0.0]], t_end, Boom(radius), model, dt=1e-3, velocities=[[v0, 0.0]], save_every=0.01)
    r = res.snapshots[:, 0, 0]
    assert abs(res.positions[0, 0] - hit.y[0, -1]) < 1e-5
    assert np.max(np.abs(r - hit.sol(res.snapshot_t)[0])) < 1e-5
    assert radius - 1.5 < r.max() < radius - 1.0  # it reached the boom, which stopped it inside
    assert r[-1] < r.max() - 1.0  # and sent it back


@pytest.mark.slow
@pytest.mark.parametrize("bond", [0.1, 1.0, 100.0, 1000.0])
def test_pair_relaxes_for_any_bond_number(bond):
    model = Model(bond=bond)
    t_end = 60.0 if bond < 1 else 15.0
    r0 = 2.0 + 1.5 / np.sqrt(bond)
    r, res = _pair_separation(model, r0, t_end)
    # at rest near contact (for small Bo the long-ranged boom squeezes the pair slightly)
    assert abs(r - _pair_ode(model, 15.0, r0, t_end)) < 1e-5
    assert abs(r - 2.0) < 0.02
    assert np.all(np.diff(res.series["energy"]) <= 1e-12)


@pytest.mark.parametrize("A", [10.0, 100.0])
def test_deep_wells_stay_stable(A):
    model = Model(A=A)
    x0 = place_berries(40, 10.0, seed=3)
    res = simulate(x0, 3.0, Boom(10.0), model, observe_every=0.05)
    assert np.all(np.diff(res.series["energy"]) <= 1e-9 * 40 * (A + model.B))
    d = np.linalg.norm(res.positions[:, None] - res.positions[None], axis=2) + 10 * np.eye(40)
    assert d.min() > 1.8


def test_strong_boom_keeps_everyone_inside():
    model = Model(B=1000.0)
    x0 = place_berries(60, 12.0, seed=4)
    res = simulate(x0, 3.0, Boom(12.0), model, observe_every=0.1)
    assert np.linalg.norm(res.positions, axis=1).max() < 12.0 - 1.0 + 0.05
    assert np.all(np.diff(res.series["energy"]) <= 1e-9 * 60 * (model.A + model.B))


def test_shrinking_boom_jams_without_blowing_up():
    n, rf = 100, 10.0  # pi/sqrt(12) * 10^2 = 90.7 < 100: squeezed past close packing
    x0 = place_berries(n, 14.0, seed=5)
    res = simulate(x0, 30.0, Boom(14.0, rf, 20.0), Model(), observe_every=0.5)
    x = res.positions
    assert np.isfinite(x).all()
    d = np.linalg.norm(x[:, None] - x[None], axis=2) + 10 * np.eye(n)
    assert 1.5 < d.min() < 2.0  # compressed, but no overlap explosion
    assert np.linalg.norm(x, axis=1).max() < rf + 0.5  # the soft boom holds them near R_conf - 1
    assert res.series["largest_cluster"][-1] == n and np.all(res.series["escaped"] == 0)
    late = res.series["t"] > 20.0  # boom fixed again: energy must not rise
    assert np.all(np.diff(res.series["energy"][late]) <= 1e-9 * n * 11)


def test_a_boom_faster_than_its_force_can_push_lets_the_berries_through():
    """Damped berries move at most as fast as the boom's peak force B sqrt(Bo) = 31.6 pushes them: a boom
    shrinking at 30 R/tau overtakes most of a raft, and the observables say so instead of N / R_conf^2."""
    n = 60
    res = simulate(place_berries(n, 15.0, seed=2), 0.6, Boom(15.0, 6.0, 0.3), Model(), observe_every=0.05)
    outside = np.hypot(*res.positions.T) > 7.0
    assert outside.mean() > 0.5 and res.series["escaped"][-1] == pytest.approx(outside.mean())
    assert res.series["area_fraction"][-1] == pytest.approx((n - outside.sum()) / 6.0**2)
    assert res.series["escaped"][0] == 0 and np.all(np.diff(res.series["escaped"]) >= 0)  # out for good


def test_the_boom_drag_ratio_of_the_scaled_schedule():
    """P = N v / (pi R0 B sqrt(Bo)) on Fig. 5(b)'s schedule scaled to N (bench_boom_leak.py's runs)."""
    from models.aggregation import LEAK_RATIO, boom_drag_ratio

    def p(n, slower=1.0):
        r0 = 40.0 * np.sqrt(n / 300)
        return boom_drag_ratio(n, Boom(r0, r0 / 2, 200.0 * slower), Model())

    assert p(300) == pytest.approx(0.1 * 300 / (np.pi * 40 * 10 * np.sqrt(10)))  # 0.0075
    assert p(3000) < p(10000, slower=3.33) < LEAK_RATIO < p(10000) < p(30000)  # held | leaked
    assert p(1e6) == pytest.approx(25.16, abs=0.01)
    assert boom_drag_ratio(1000, Boom(40.0), Model()) == 0.0  # a fixed boom pushes nobody


@pytest.mark.slow
def test_the_paper_boom_holds_its_raft_to_the_end():
    """Fig. 5(b): 300 berries, R_conf 40 -> 20 over t = 0-200: nobody escapes (at 3e4 berries on the same
    schedule, scaled, 29 % do: benchmarks/bench_boom_leak.py)."""
    res = simulate(place_berries(300, 40.0, seed=1), 200.0, Boom(40.0, 20.0, 200.0), Model(), observe_every=10.0)
    assert np.all(res.series["escaped"] == 0) and np.hypot(*res.positions.T).max() < 20.0 - 1.0 + 0.5
    assert res.series["area_fraction"][-1] == pytest.approx(300 / 20.0**2)


def test_frames_fall_on_the_nearest_steps_and_never_twice_at_the_end():
    """Saves every 0.25 of a 1.0 run at a step that does not divide it (dt 1/34, 8.5 steps per save): five
    frames at 0, 0.25, ..., 1.0 within half a step, not a sixth one a step before the end."""
    res = simulate(place_berries(5, 6.0, seed=1), 1.0, Boom(6.0), Model(), dt=0.03, save_every=0.25, observe_every=0.1)
    assert len(res.snapshot_t) == 5
    assert np.abs(res.snapshot_t - np.linspace(0, 1, 5)).max() <= 0.5 / 34 + 1e-12
    assert len(res.series["t"]) == 11 and res.series["t"][-1] == 1.0


def test_single_berry_at_the_centre_stays_put():
    model = Model()
    res = simulate([[0.0, 0.0]], 5.0, Boom(15.0), model)
    assert np.all(res.positions == 0.0)
    assert res.energy_final == pytest.approx(model.B * np.tanh(model.s * (1 - 15.0)), rel=1e-14)


def test_energy_never_rises_with_a_fixed_boom():
    x0 = place_berries(80, 12.0, seed=6)
    res = simulate(x0, 5.0, Boom(12.0), Model(), observe_every=0.01)
    assert np.all(np.diff(res.series["energy"]) <= 1e-10 * 80 * 11)
    assert res.series["energy"][-1] < res.series["energy"][0] - 10  # and it really relaxed


def test_unstable_step_raises_instead_of_returning_garbage():
    x0 = place_berries(50, 10.0, seed=7)
    with pytest.raises(SimulationError):
        simulate(x0, 20.0, Boom(10.0), Model(), dt=0.5)
