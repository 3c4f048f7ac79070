"""Pure helpers of the cluster pipeline: circle fits (from _shared.numerics), the boom's ramp, g(r), the fit's cost."""

from __future__ import annotations

import numpy as np
import pytest

from models.aggregation import place_berries
from pipeline._shared.numerics import circle_fit, robust_circle_fit
from pipeline.kinds.cluster.fit import interpolate, robust_square
from pipeline.kinds.cluster.measure import boom_schedule, first_peak, g_of_r
from pipeline.kinds.cluster.synth import ideal_pair_cdf


def test_geometric_circle_fit_is_exact_on_an_arc():
    # a short arc: the algebraic (Kasa) fit alone is biased here; the geometric one is exact
    t = np.linspace(0.2, 1.1, 40)
    x, y = 3.0 + 50.0 * np.cos(t), -7.0 + 50.0 * np.sin(t)
    assert circle_fit(x, y)[:3] == pytest.approx((3.0, -7.0, 50.0), abs=1e-8)


def test_robust_circle_fit_ignores_outliers():
    rng = np.random.default_rng(1)
    t = np.linspace(0, 2 * np.pi, 180, endpoint=False)
    r = 120.0 + rng.normal(0, 0.2, t.size)
    r[::9] -= 15.0  # berries pressed against the ring on 20 rays
    circle, keep = robust_circle_fit(400 + r * np.cos(t), 300 + r * np.sin(t))
    assert circle[:3] == pytest.approx((400.0, 300.0, 120.0), abs=0.1)
    assert not keep[::9].any()


def test_boom_schedule_finds_the_ramp_and_a_fixed_boom():
    t = np.linspace(0, 3, 31)
    r = 20.0 + (15.0 - 20.0) * np.minimum(t / 2.0, 1.0)
    r0, r1, ts, scatter = boom_schedule(t, r)
    assert (r0, r1) == pytest.approx((20.0, 15.0), abs=0.05)
    assert ts == pytest.approx(2.0, abs=0.1)
    r0, r1, ts, _ = boom_schedule(t, 20.0 + 0.01 * np.sin(7 * t))
    assert r1 is None and ts is None and r0 == pytest.approx(20.0, abs=0.01)


def test_first_peak_of_a_sampled_parabola():
    r = np.arange(0.05, 6, 0.1)
    g = np.clip(5.0 - 40.0 * (r - 2.03) ** 2, 0, None) + 1.0
    assert first_peak(r, g) == pytest.approx(2.03, abs=1e-9)


def test_g_of_r_of_uniform_points_is_one_within_its_errors():
    rng = np.random.default_rng(3)
    frames = []
    for _ in range(12):  # uniform points in a disc of radius 14
        rr = 14.0 * np.sqrt(rng.random(400))
        phi = rng.uniform(0, 2 * np.pi, 400)
        frames.append(np.column_stack([rr * np.cos(phi), rr * np.sin(phi)]))
    r, g, g_err, _, _ = g_of_r(frames, np.full(12, 14.0), r_max=6.0, n_bins=12)
    assert np.all(np.abs(g[2:] - 1.0) < 4 * g_err[2:] + 0.02)


@pytest.mark.slow
def test_g_of_r_bootstrap_error_covers_frame_to_frame_scatter():
    frames = [place_berries(120, 13.0, seed=s) for s in range(10)]
    r, g, g_err, peak, peak_err = g_of_r(frames, np.full(10, 12.0))
    per = np.array([g_of_r([f], np.array([12.0]), n_boot=1)[1] for f in frames])
    expected = per.std(axis=0, ddof=1) / np.sqrt(len(frames))
    busy = expected > 0.05
    assert np.median(g_err[busy] / expected[busy]) == pytest.approx(1.0, abs=0.35)


def test_interpolation_and_robust_loss():
    t = np.array([0.0, 1.0, 2.0])
    x = np.array([[[0.0, 0.0]], [[1.0, 2.0]], [[3.0, 2.0]]])
    assert interpolate(t, x, np.array([0.5, 1.5]))[:, 0].tolist() == [[0.5, 1.0], [2.0, 2.0]]
    d2 = np.array([1e-6, 0.01, 4.0])
    rho = robust_square(d2)
    assert rho[0] == pytest.approx(1e-6, rel=1e-3)  # quadratic for small distances
    assert rho[2] == pytest.approx(2 * 0.1 * 2.0, rel=0.05)  # linear (2 f d) for a lost berry


def test_ideal_pair_cdf_of_uniform_points_in_a_disc():
    # the synthetic truth's g(r) normalisation, independent of the measurement's edge correction
    rng = np.random.default_rng(0)
    a, n = 3.0, 200_000
    rad, ang = a * np.sqrt(rng.random((n, 2))), 2 * np.pi * rng.random((n, 2))
    d = np.hypot(*(rad[:, 0] * f(ang[:, 0]) - rad[:, 1] * f(ang[:, 1]) for f in (np.cos, np.sin)))
    r = np.array([0.3, 1.0, 2.0, 3.0, 4.5, 6.0, 7.0])
    want = ideal_pair_cdf(r, a)
    assert np.all(np.abs((d[:, None] <= r).mean(axis=0) - want) <= 4 * np.sqrt(want * (1 - want) / n) + 1e-12)
