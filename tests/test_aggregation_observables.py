"""Observables: exact edge-corrected g(r), clusters, psi_6, area fraction."""

import numpy as np
import pytest
from scipy.integrate import quad

from models.aggregation import (
    area_fraction,
    cluster_size_distribution,
    clusters,
    disc_overlap_area,
    escaped,
    pair_correlation,
    psi6,
)


def _arc_integral(r, d, R):
    """Area of the disc (radius r, centre at distance d) inside the disc R, as the integral over
    circles of radius rho of the fraction of each circle lying inside."""

    def inside(rho):
        if rho + d <= R:
            return 1.0
        if rho >= R + d:
            return 0.0
        return np.arccos(np.clip((d * d + rho * rho - R * R) / (2 * d * rho), -1, 1)) / np.pi

    return quad(lambda rho: 2 * np.pi * rho * inside(rho), 0, r, limit=200, points=[abs(R - d), R + d])[0]


@pytest.mark.parametrize("r,d", [(0.5, 0.0), (3.0, 8.5), (12.0, 3.0), (25.0, 4.0), (6.0, 9.9), (2.0, 13.0)])
def test_disc_overlap_area_matches_the_arc_integral(r, d):
    assert disc_overlap_area(r, d, 10.0) == pytest.approx(_arc_integral(r, d, 10.0), rel=1e-7, abs=1e-10)


def test_disc_overlap_area_matches_monte_carlo():
    rng = np.random.default_rng(0)
    p = rng.uniform(-7, 7, size=(400_000, 2))  # square around the small disc r=7 centred at (6, 0)
    hit = (np.hypot(p[:, 0], p[:, 1]) < 7) & (np.hypot(p[:, 0] + 6, p[:, 1]) < 10)
    mc = hit.mean() * 14**2
    assert disc_overlap_area(7.0, 6.0, 10.0) == pytest.approx(mc, rel=5e-3)


def test_ideal_gas_has_flat_g():
    rng = np.random.default_rng(1)
    n, R = 4000, 10.0
    rho, phi = R * np.sqrt(rng.uniform(size=n)), rng.uniform(0, 2 * np.pi, n)
    x = np.column_stack([rho * np.cos(phi), rho * np.sin(phi)])
    r, g = pair_correlation(x, R, 14.0, 14)
    assert np.all(np.abs(g - 1) < 0.03)  # edge-corrected out to 1.4 R
    # the uncorrected estimator (full annulus area) falls far below 1 there: the correction does the work
    naive = (
        g
        * (
            disc_overlap_area(r + 0.5, np.hypot(*x.T)[:, None], R)
            - disc_overlap_area(r - 0.5, np.hypot(*x.T)[:, None], R)
        ).mean(axis=0)
        / (2 * np.pi * r)
    )
    assert naive[-1] < 0.5


def test_g_of_a_lattice_peaks_at_the_spacing():
    i, j = np.meshgrid(np.arange(-20, 21), np.arange(-20, 21))
    x = np.column_stack([(i + 0.5 * (j % 2)).ravel() * 2.0, (j * np.sqrt(3) / 2).ravel() * 2.0])
    x = x[np.hypot(*x.T) < 30]
    r, g = pair_correlation(x, 30.0, 5.25, 25)  # bins 0.21 wide, edges clear of 2 and 2 sqrt(3)
    assert r[np.argmax(g)] == pytest.approx(2.0, abs=0.01)
    assert np.all(g[r < 1.8] == 0)


def test_clusters_of_a_hand_built_configuration():
    x = np.array(
        [
            [0, 0],
            [2.05, 0],
            [4.1, 0],  # a chain of three
            [20, 0],
            [22.15, 0],  # a pair 2.15 apart
            [-20, 5],
        ],
        dtype=float,
    )  # a loner
    labels, sizes = clusters(x, delta=0.1)
    assert list(sizes) == [3, 1, 1, 1]  # clusters numbered by their first berry
    assert labels[0] == labels[1] == labels[2] and len(set(labels[3:])) == 3
    labels, sizes = clusters(x, delta=0.2)
    assert sorted(sizes) == [1, 2, 3] and labels[3] == labels[4]
    s, count = cluster_size_distribution(sizes)
    assert list(s) == [1, 2, 3] and list(count) == [1, 1, 1]


def test_union_find_merges_through_long_chains():
    x = np.column_stack([np.arange(500) * 2.0, np.zeros(500)])[np.random.default_rng(3).permutation(500)]
    assert list(clusters(x)[1]) == [500]


def test_psi6_of_hexagonal_and_square_patches():
    i, j = np.meshgrid(np.arange(-5, 6), np.arange(-5, 6))
    hexa = np.column_stack([(i + 0.5 * (j % 2)).ravel() * 2.0, (j * np.sqrt(3) / 2).ravel() * 2.0])
    local, order = psi6(hexa)
    assert order == pytest.approx(1.0, abs=1e-12)
    assert np.allclose(np.abs(local), 1.0)
    square = np.column_stack([i.ravel() * 2.0, j.ravel() * 2.0])
    local, order = psi6(square)
    interior = (np.abs(i.ravel()) < 5) & (np.abs(j.ravel()) < 5)
    assert np.allclose(local[interior], 0.0, atol=1e-12)
    single = psi6(np.array([[0.0, 0.0]]))
    assert np.isnan(single[0][0]) and np.isnan(single[1])


def test_area_fraction():
    assert area_fraction(150, 15.0) == pytest.approx(150 / 225)


def test_escaped_counts_the_centres_outside_the_boom():
    x = np.array([[0.0, 0.0], [10.5, 0.0], [0.0, -11.5], [8.0, 8.0], [-11.0, 0.0]])
    assert escaped(x, 10.0) == 2  # |x| = 11.5 and 11.31; 10.5 and 11.0 (R_conf + 1) are not out
    assert escaped(np.empty((0, 2)), 10.0) == 0
