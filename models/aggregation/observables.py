"""Observables of a berry configuration: energy, g(r) with exact disc edge correction, clusters, psi_6.

Lengths in berry radii R; berries are discs of radius 1, so the area
fraction of N berries inside a boom of radius R_conf is N / R_conf^2.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from scipy.spatial import cKDTree


def area_fraction(n: int, boom_radius) -> float:
    """Fraction N pi 1^2 / (pi R_conf^2) = N / R_conf^2 of the boom's area covered by ``n`` berries."""
    return n / np.asarray(boom_radius, dtype=float) ** 2


def escaped(x, boom_radius: float) -> int:
    """Number of berries wholly outside the boom (|x_i| > R_conf + 1): berries the boom let through.

    The tanh boom's force B sqrt(Bo) sech^2(sqrt(Bo) (r + 1 - R_conf)) peaks
    where a berry's edge touches the boom line and is down to 1e-5 of that
    peak 2 R further out, where this counts a berry as out (a raft squeezed
    against the boom puts centres a little past R_conf - 1, not past
    R_conf + 1). A raft pressed harder than the boom can hold (a large raft
    shrunk fast: its drag grows with N) is pushed through it, and a berry
    past the boom stays out.
    """
    x = np.asarray(x, dtype=float).reshape(-1, 2)
    return int(np.count_nonzero(x[:, 0] ** 2 + x[:, 1] ** 2 > (float(boom_radius) + 1.0) ** 2))


def closest_distance(x) -> float:
    """Smallest centre distance between two berries (inf for fewer than two)."""
    x = np.asarray(x, dtype=float)
    if len(x) < 2:
        return float("inf")
    return float(cKDTree(x).query(x, 2)[0][:, 1].min())


def kinetic_energy(v) -> float:
    """sum_i |v_i|^2 / 2 (unit mass)."""
    return 0.5 * float(np.sum(np.asarray(v) ** 2))


def disc_overlap_area(r, d, R):
    """Area of a disc of radius ``r`` centred at distance ``d`` from the centre of a disc of radius ``R``,
    lying inside the latter (circle-circle intersection; broadcasts)."""
    r, d, R = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (r, d, R)))
    out = np.zeros(r.shape)
    inside = r + d <= R
    covers = r >= R + d
    part = ~inside & ~covers & (d < r + R)
    out[inside] = np.pi * r[inside] ** 2
    out[covers] = np.pi * R[covers] ** 2
    rp, dp, Rp = r[part], d[part], R[part]
    a1 = np.clip((dp**2 + rp**2 - Rp**2) / (2 * dp * rp), -1, 1)
    a2 = np.clip((dp**2 + Rp**2 - rp**2) / (2 * dp * Rp), -1, 1)
    k = (-dp + rp + Rp) * (dp + rp - Rp) * (dp - rp + Rp) * (dp + rp + Rp)
    out[part] = rp**2 * np.arccos(a1) + Rp**2 * np.arccos(a2) - 0.5 * np.sqrt(np.maximum(k, 0.0))
    return out


def pair_correlation(x, domain_radius: float, r_max: float, n_bins: int = 100):
    """Radial distribution g(r) of points in a disc, with the exact edge correction.

    g(r_k) = sum_i n_i(k) / (rho sum_i A_i(k)), where n_i(k) counts the
    partners of point i in the annulus k around it, A_i(k) is the area of
    that annulus inside the disc of radius ``domain_radius`` (from
    :func:`disc_overlap_area`, no approximation) and rho = (N - 1) / (pi
    domain_radius^2). An ideal gas (uniform points) gives g = 1 at every r.

    Parameters
    ----------
    x : ndarray, shape (N, 2)
        Positions (units of R), centred on the disc.
    domain_radius : float
        Radius of the disc the points live in (for berry centres in a boom,
        R_conf - 1).
    r_max : float
    n_bins : int

    Returns
    -------
    r : ndarray, shape (n_bins,)
        Bin centres.
    g : ndarray, shape (n_bins,)
    """
    x = np.asarray(x, dtype=float)
    n = len(x)
    edges = np.linspace(0.0, r_max, n_bins + 1)
    pairs = cKDTree(x).query_pairs(r_max, output_type="ndarray")
    dist = np.linalg.norm(x[pairs[:, 0]] - x[pairs[:, 1]], axis=1)
    counts = 2.0 * np.histogram(dist, edges)[0]
    d = np.linalg.norm(x, axis=1)[:, None]
    disc = disc_overlap_area(edges[None, :], d, domain_radius)
    area = np.sum(np.diff(disc, axis=1), axis=0)
    rho = (n - 1) / (np.pi * domain_radius**2)
    with np.errstate(invalid="ignore", divide="ignore"):
        g = counts / (rho * area)
    return 0.5 * (edges[1:] + edges[:-1]), g


@njit(cache=True)
def _union_find(n, pairs):
    """Cluster label of each point, 0..K-1 in order of first appearance, from the contact pairs."""
    parent = np.arange(n)
    for k in range(pairs.shape[0]):
        a, b = pairs[k, 0], pairs[k, 1]
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        while parent[b] != b:
            parent[b] = parent[parent[b]]
            b = parent[b]
        if a != b:
            parent[max(a, b)] = min(a, b)
    labels = np.empty(n, np.int64)
    k = 0
    for i in range(n):  # a root is its cluster's smallest index: met before the rest of its cluster
        a = i
        while parent[a] != a:
            a = parent[a]
        if a == i:
            labels[i] = k
            k += 1
        else:
            labels[i] = labels[a]
    return labels


def close_pairs(x, r: float) -> np.ndarray:
    """Pairs (i, j), i < j, of points closer than ``r`` (KD-tree), shape (P, 2)."""
    return cKDTree(x).query_pairs(r, output_type="ndarray").astype(np.int64).reshape(-1, 2)


def clusters(x, delta: float = 0.1, pairs=None):
    """Clusters of the contact network r_ij < 2 + delta (union-find).

    ``pairs``: the contact pairs if already known (as :func:`close_pairs`
    at 2 + delta gives them), else found here.

    Returns
    -------
    labels : ndarray of int, shape (N,)
        Cluster index of each berry, 0..K-1 in order of first appearance.
    sizes : ndarray of int, shape (K,)
        Number of berries in each cluster.
    """
    x = np.asarray(x, dtype=float)
    pairs = close_pairs(x, 2.0 + delta) if pairs is None else pairs
    labels = _union_find(len(x), pairs)
    return labels, np.bincount(labels)


def cluster_size_distribution(sizes):
    """(size s, number of clusters of size s) for the sizes present."""
    s, count = np.unique(np.asarray(sizes), return_counts=True)
    return s, count


@njit(cache=True)
def _bond_sums(x, pairs):
    """(sum_j exp(6 i theta_ij), n_i) per point over the bonds; exp(i theta) = (dx + i dy) / r, to the 6th power."""
    acc = np.zeros(x.shape[0], np.complex128)
    deg = np.zeros(x.shape[0], np.int64)
    for k in range(pairs.shape[0]):
        i, j = pairs[k, 0], pairs[k, 1]
        w = complex(x[j, 0] - x[i, 0], x[j, 1] - x[i, 1])
        w /= abs(w)
        w2 = w * w
        z = w2 * w2 * w2  # theta_ji = theta_ij + pi gives the same e^{6i theta}
        acc[i] += z
        acc[j] += z
        deg[i] += 1
        deg[j] += 1
    return acc, deg


def psi6(x, r_bond: float = 2.2, pairs=None):
    """Bond-orientational order psi_6.

    psi_6,i = (1 / n_i) sum_j exp(6 i theta_ij) over the n_i neighbours closer
    than ``r_bond`` (NaN for a berry without neighbours); the global order is
    |mean_i psi_6,i| over berries with neighbours (1 for a perfect triangular
    lattice, ~0 for a liquid). ``pairs``: the bonds if already known (as
    :func:`close_pairs` at ``r_bond`` gives them).

    Returns
    -------
    local : ndarray of complex, shape (N,)
    global_order : float
    """
    x = np.asarray(x, dtype=float)
    pairs = close_pairs(x, r_bond) if pairs is None else pairs
    acc, deg = _bond_sums(x, pairs)
    with np.errstate(invalid="ignore", divide="ignore"):
        local = np.where(deg > 0, acc / deg, np.nan)
    has = deg > 0
    return local, float(abs(local[has].mean())) if has.any() else float("nan")
