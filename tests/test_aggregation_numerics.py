"""Numerics of the engine: cut-off, neighbour lists, threads, placement, exp kernel."""

import numba
import numpy as np
import pytest
from numba import njit

from models.aggregation import (
    Boom,
    Dynamics,
    ForceField,
    Model,
    NeighborList,
    all_pairs_forces,
    cutoff_radius,
    morse_derivative,
    place_berries,
    simulate,
    tail_force_bound,
)
from models.aggregation.exp32 import EXP32_RTOL, exp32
from models.aggregation.forces import EXP_RANGE, fast_exp


@pytest.fixture(scope="module")
def packed():
    return place_berries(150, 15.0, seed=11)


def test_cutoff_force_equals_tolerance():
    for A, bond, tol in [(1, 10, 1e-6), (100, 1000, 1e-8), (1, 0.1, 1e-4)]:
        rc = cutoff_radius(A, bond, tol)
        assert morse_derivative(rc, A, bond) == pytest.approx(tol, rel=1e-9)
        assert rc > 2 + np.log(2) / np.sqrt(bond)  # beyond the inflection point
    with pytest.raises(ValueError):
        cutoff_radius(1, 10, 10.0)


def test_cut_kernel_equals_exact_all_pairs_path(packed):
    model = Model()
    f, e = ForceField(model).compute(packed, 15.0, energy=True)
    f_ref, e_ref = all_pairs_forces(packed, model, 15.0, cut=True)
    assert np.max(np.abs(f - f_ref)) < 1e-12
    assert np.max(np.abs(e - e_ref)) < 1e-12


def test_cut_error_against_uncut_morse_is_within_the_documented_bound(packed):
    model = Model(force_tol=1e-5)
    f, _ = ForceField(model).compute(packed, 15.0)
    f_true, _ = all_pairs_forces(packed, model, 15.0, cut=False)
    d = np.linalg.norm(packed[:, None] - packed[None], axis=2)
    inside = (d < model.r_cut).sum(axis=1) - 1
    bound = model.force_tol * inside + tail_force_bound(model.A, model.bond, model.r_cut, 150 / (np.pi * 14**2))
    err = np.linalg.norm(f - f_true, axis=1)
    assert np.all(err <= bound)
    assert err.max() > 0.1 * model.force_tol  # the bound is not vacuous


def test_list_independent_of_cell_size_and_threads(packed):
    model, boom = Model(), Boom(15.0)
    runs = {}
    for threads, cell in [(2, None), (1, None), (2, 3.0), (1, 23.0)]:
        numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
        try:  # Dynamics directly: simulate() would run 150 berries on one thread anyway
            dyn = Dynamics(packed, np.zeros_like(packed), ForceField(model, cell_size=cell), boom)
            dyn.run(0.005, 200)
            runs[threads, cell] = dyn.positions()
        finally:
            numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    ref = runs[2, None]
    assert np.array_equal(runs[1, None], ref)  # thread count: bit for bit
    for key, x in runs.items():
        assert np.max(np.abs(x - ref)) < 1e-11, key  # cell size: round-off
    assert np.max(np.abs(ref - packed)) > 0.01  # the berries did move


def test_many_stripes_are_bit_identical_across_threads():
    """2000 berries, a shrinking boom, moving berries: several stripes of each colour run on each thread."""
    model, boom = Model(), Boom(55.0, 45.0, 2.0)
    x0 = place_berries(2000, 55.0, seed=5)
    v0 = np.random.default_rng(5).normal(0.0, 2.0, x0.shape)
    runs = {}
    for threads in (1, 2):
        numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
        try:
            for cell in (None, 3.0):  # 2 and 4 colours
                dyn = Dynamics(x0, v0, ForceField(model, cell_size=cell), boom)
                dyn.run(0.004, 150)
                f, e = dyn.ff.compute(dyn.x, boom.at(dyn.t), energy=True)
                runs[threads, cell] = (dyn.positions(), dyn.velocities(), f, e, dyn.ff.nlist)
        finally:
            numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    for cell in (None, 3.0):
        for a, b in zip(runs[1, cell][:4], runs[2, cell][:4]):
            assert np.array_equal(a, b)
        nl = runs[2, cell][4]
        assert nl.builds > 2 and len(nl.stripes) - 1 >= 4 * nl.colours  # rebuilt; many stripes per colour
    assert runs[2, 3.0][4].colours == 4


@pytest.mark.parametrize("n, cell", [(2000, None), (2000, 4.5), (2000, 3.0), (12, 3.0)])
def test_fused_step_equals_the_force_pass_then_the_kick_drift(n, cell):
    """The fused pass (pairs, then each completed stripe kicked and drifted at once) against the two passes
    it replaces, bit for bit: every row moved once, after all its pair forces (2, 3, 4 colours; a grid of fewer
    stripes than colours)."""
    from models.aggregation.forces import add_pair_forces
    from models.aggregation.integrators import _kick_drift, _pairs_kick_drift

    model, radius = Model(), float(np.sqrt(n / 0.6))
    x0 = place_berries(n, radius, seed=4)
    v0 = np.random.default_rng(4).normal(0.0, 1.0, x0.shape)
    dyn = Dynamics(x0, v0, ForceField(model, cell_size=cell), Boom(radius))
    nl, (A, s, r_cut, f_shift, u_shift, B) = dyn.ff.nlist, dyn.ff.args
    assert np.array_equal(nl.order, np.arange(n))  # the rows in the list's order, as the fused pass needs
    dt = 0.01
    lists, pair = (nl.start, nl.count, nl.index), (A, s, r_cut, f_shift, u_shift)
    two = [a.copy() for a in (dyn.x, dyn.v, dyn.f)]
    add_pair_forces(two[0], *lists, nl.order, nl.stripes, nl.colours, *pair, two[2], None)
    m2 = _kick_drift(*two, nl.x_ref, dt, dt, dyn.scheme, s, B, radius)
    one = [a.copy() for a in (dyn.x, dyn.v, dyn.f)]
    m1 = _pairs_kick_drift(*one, nl.x_ref, *lists, nl.stripes, nl.colours, *pair, dt, dyn.scheme, B, radius)
    for a, b in zip(one, two):
        assert np.array_equal(a, b)
    assert m1 == m2 > 0
    assert (len(nl.stripes) - 1 < nl.colours) == (n == 12)


def test_half_list_holds_each_close_pair_once():
    from scipy.spatial import cKDTree

    x = place_berries(600, 30.0, seed=7) + np.random.default_rng(7).normal(0.0, 0.3, (600, 2))
    for cell in (None, 2.0):
        nl = NeighborList(5.0, skin=0.5, cell_size=cell, half=True)
        nl.build(x)
        listed = [
            (min(i, j), max(i, j)) for i in range(len(x)) for j in nl.index[nl.start[i] : nl.start[i] + nl.count[i]]
        ]
        assert len(listed) == len(set(listed))  # each pair once
        assert set(listed) == set(map(tuple, cKDTree(x).query_pairs(5.5, output_type="ndarray")))
        assert np.all(np.diff(nl.stripes) >= 0) and nl.stripes[-1] == len(x)
        xs = x[nl.cell_sort(x)]  # rows in the list's order: the kept binning gives the list a fresh one gives
        nl.build(xs, presorted=True)
        fresh = NeighborList(5.0, skin=0.5, cell_size=cell, half=True)
        fresh.build(xs)
        assert np.array_equal(fresh.order, np.arange(len(x)))
        for key in ("start", "count", "order", "stripes"):
            assert np.array_equal(getattr(nl, key), getattr(fresh, key)), key
        for i in range(len(x)):  # the runs (slots past a chunk's last run are never read)
            run = slice(nl.start[i], nl.start[i] + nl.count[i])
            assert np.array_equal(nl.index[run], fresh.index[run])


def test_skin_changes_only_round_off(packed):
    a = simulate(packed, 1.0, Boom(15.0), Model(), dt=0.005, skin=0.3, observe_every=0)
    b = simulate(packed, 1.0, Boom(15.0), Model(), dt=0.005, skin=1.5, observe_every=0)
    assert a.neighbor_builds > b.neighbor_builds
    assert np.max(np.abs(a.positions - b.positions)) < 1e-11


def test_contact_pairs_from_the_list_equal_the_kd_tree_and_observables_agree(packed):
    from models.aggregation.observables import close_pairs
    from models.aggregation.simulation import measure

    model, boom = Model(), Boom(15.0)
    dyn = Dynamics(packed, np.zeros_like(packed), ForceField(model), boom)
    dyn.run(0.005, 300)  # moved, list built on the cell-sorted rows
    nl = dyn.ff.nlist
    got = nl.pairs_within(dyn.x, 2.1)
    want = close_pairs(dyn.x, 2.1)
    assert len(got) > 100
    assert sorted(map(tuple, got)) == sorted(map(tuple, want))
    with pytest.raises(ValueError, match="beyond"):
        nl.pairs_within(dyn.x, model.r_cut + 1.0)
    with pytest.raises(ValueError, match="stale"):
        nl.pairs_within(dyn.x + 1.0, 2.1)
    # the same state in the berries' original order, with a fresh list: same observables
    a = measure(dyn.x, dyn.v, dyn.t, boom, model, 0.1, dyn.ff)
    b = measure(dyn.positions(), dyn.velocities(), dyn.t, boom, model, 0.1)
    for key in a:
        assert a[key] == pytest.approx(b[key], rel=1e-12, abs=1e-12), key


def test_fast_exp_accuracy():
    z = np.linspace(-EXP_RANGE, EXP_RANGE, 200001)
    got = njit(lambda z: np.array([fast_exp(v) for v in z]))(z)
    assert np.max(np.abs(got / np.exp(z) - 1)) < 2e-13


def test_exp32_accuracy():
    z = np.linspace(-EXP_RANGE, EXP_RANGE, 400001).astype(np.float32)
    got = njit(lambda z: np.array([exp32(v) for v in z]))(z)
    assert got.dtype == np.float32
    rel = np.abs(got / np.exp(z.astype(float)) - 1)
    assert rel.max() < EXP32_RTOL
    assert rel.max() > EXP32_RTOL / 10  # float32 rounding: the bound is not vacuous


def test_float32_force_pass_error_is_within_its_rounding_bound(packed):
    """The dynamics' float32 pair pass against the float64 pass (the one with energies) and the exact path.

    Per pair: the separation rounded to float32 (relative 2^-24, times the
    largest stiffness) and the float32 arithmetic (a few ulp of the pair force,
    at most ~A sqrt(Bo)); per berry, summed over its neighbours in the cut.
    """
    model = Model()
    for x in (packed, 0.97 * packed):  # relaxed and squeezed (overlaps up to the boom's reach)
        f32, _ = ForceField(model).compute(x, 15.0)
        f64, _ = ForceField(model).compute(x, 15.0, energy=True)
        f_ref, _ = all_pairs_forces(x, model, 15.0, cut=True)
        d = np.linalg.norm(x[:, None] - x[None], axis=2)
        inside = (d < model.r_cut).sum(axis=1) - 1
        per_pair = model.contact_stiffness(d[d > 0].min()) * model.r_cut * 2.0**-24 + 8 * 2.0**-24 * model.A * model.s
        err = np.linalg.norm(f32 - f64, axis=1)
        assert np.max(np.abs(f64 - f_ref)) < 1e-12
        assert np.all(err <= inside * per_pair)
        assert err.max() > 1e-3 * (inside * per_pair).max()  # float32 rounding, not float64


def test_model_rejects_a_cut_beyond_the_exp_range():
    with pytest.raises(ValueError, match="force_tol"):
        Model(A=100, bond=1000, force_tol=1e-30)


def test_stable_dt_shrinks_with_stiffness():
    assert Model(bond=1000).stable_dt() < Model().stable_dt() / 5
    assert Model(A=100).stable_dt() < Model().stable_dt()
    assert Model().stable_dt(r_min=1.5) < Model().stable_dt()


@pytest.mark.parametrize(
    "n,radius", [(1, 3.0), (150, 15.0), (122, 13.0), pytest.param(1330, 40.0, marks=pytest.mark.slow)]
)
def test_placement_is_dense_and_overlap_free(n, radius):
    # 122 / 12^2 = 0.85 and 1330 / 39^2 = 0.87 of the disc available to centres
    x = place_berries(n, radius, seed=2)
    assert x.shape == (n, 2)
    assert np.linalg.norm(x, axis=1).max() <= radius - 1.0
    if n > 1:
        from scipy.spatial import cKDTree

        assert cKDTree(x).query(x, 2)[0][:, 1].min() >= 2.0


@pytest.mark.slow
def test_large_placement_is_overlap_free_and_independent_of_threads():
    from scipy.spatial import cKDTree

    from models.aggregation.placement import SORT_MIN

    radius = np.sqrt(SORT_MIN / 0.8) + 1.0
    runs = []
    for threads in (1, 2):
        numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
        try:
            runs.append(place_berries(SORT_MIN, radius, seed=4))
        finally:
            numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    x = runs[0]
    assert np.array_equal(runs[1], x)
    assert np.linalg.norm(x, axis=1).max() <= radius - 1.0
    assert cKDTree(x).query(x, 2)[0][:, 1].min() >= 2.0
    assert np.median(np.linalg.norm(np.diff(x, axis=0), axis=1)) < 10.0  # numbered along a Z-order curve


def test_placement_is_reproducible_and_seeded():
    assert np.array_equal(place_berries(30, 8.0, seed=1), place_berries(30, 8.0, seed=1))
    assert not np.array_equal(place_berries(30, 8.0, seed=1), place_berries(30, 8.0, seed=2))


def test_placement_refuses_impossible_counts():
    with pytest.raises(ValueError, match="cannot fit"):
        place_berries(205, 15.0)  # pi/sqrt(12) 15^2 = 204
    with pytest.raises(ValueError, match="could not place"):
        place_berries(200, 15.0, max_iter=2000)  # below the bound, above reachable densities


def test_radix_argsort_is_numpys_stable_argsort():
    from models.aggregation.neighbors import stable_argsort

    rng = np.random.default_rng(5)
    for keys in (
        rng.integers(0, 50, 3000),
        rng.integers(0, 2**44, 3000),
        np.zeros(7, np.int64),
        np.array([], np.int64),
    ):
        keys = keys.astype(np.int64)
        assert np.array_equal(stable_argsort(keys), np.argsort(keys, kind="stable"))
