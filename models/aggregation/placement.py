"""Dense random initial placement of N non-overlapping berries inside the boom.

Random sequential addition jams near area fraction 0.55, below the paper's
densities, so :func:`place_berries` instead scatters N centres uniformly in
the disc available to them (radius R_conf - 1, berry fully inside the boom)
and removes every overlap by minimising the soft-disc energy

    E = sum_{i<j} (2 a - r_ij)_+^2 / 2 + sum_i (|x_i| - (R_conf - a))_+^2 / 2,
    a = 1 + margin,

with FIRE (Bitzek et al., PRL 97, 170201, 2006) until no two slightly
inflated discs (radius a) overlap by more than ``margin``, i.e. every pair is
at least 2 apart and every berry lies inside the boom. This reaches area
fractions N / (R_conf - 1)^2 of about 0.85 (packing fraction of the centre
disc) in a few thousand FIRE iterations, O(N) each.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .neighbors import NeighborList, cell_order
from .potentials import HEX_PACKING


@njit(parallel=True, cache=True)
def _soft_forces(x, start, count, index, diameter, wall, f, overlap):
    """Harmonic overlap forces into ``f``; per-berry largest overlap into ``overlap``."""
    for i in prange(x.shape[0]):
        fx = 0.0
        fy = 0.0
        worst = 0.0
        for k in range(start[i], start[i] + count[i]):
            j = index[k]
            dx = x[i, 0] - x[j, 0]
            dy = x[i, 1] - x[j, 1]
            r = math.sqrt(dx * dx + dy * dy)
            if r < diameter:
                g = (diameter - r) / max(r, 1e-12)
                fx += g * dx
                fy += g * dy
                worst = max(worst, diameter - r)
        r = math.sqrt(x[i, 0] ** 2 + x[i, 1] ** 2)
        if r > wall:
            fx -= (r - wall) * x[i, 0] / r
            fy -= (r - wall) * x[i, 1] / r
            worst = max(worst, r - wall)
        f[i, 0] = fx
        f[i, 1] = fy
        overlap[i] = worst


#: from this many berries on, the random centres are numbered along a Z-order curve before the
#: relaxation (smaller placements keep the order they had, so seeded scenes do not change)
SORT_MIN = 20_000


def max_packable(boom_radius: float) -> float:
    """Upper bound pi/sqrt(12) R_conf^2 on the number of unit discs that fit in a disc of radius R_conf."""
    return HEX_PACKING * boom_radius**2


def place_berries(n: int, boom_radius: float, seed=None, margin: float = 1e-3, max_iter: int = 20000):
    """N random non-overlapping berry centres inside a boom of radius ``boom_radius``.

    Parameters
    ----------
    n : int
        Number of berries (radius 1).
    boom_radius : float
        R_conf in berry radii; centres end within R_conf - 1 of the origin.
    seed : int or numpy.random.Generator, optional
    margin : float
        Inflation of the discs during relaxation: the result has all pair
        distances >= 2 and all |x_i| <= R_conf - 1.
    max_iter : int
        FIRE iterations before giving up.

    Returns
    -------
    ndarray, shape (n, 2)

    Raises
    ------
    ValueError
        If ``n`` exceeds :func:`max_packable` or the relaxation cannot remove
        the overlaps (too dense to reach from random starts).
    """
    n = int(n)
    if n < 1:
        raise ValueError(f"n={n}: need at least one berry")
    if not boom_radius > 1.0:
        raise ValueError(f"boom radius {boom_radius} must exceed the berry radius 1")
    if n > max_packable(boom_radius):
        raise ValueError(
            f"{n} berries cannot fit in a boom of radius {boom_radius:g} "
            f"(at most pi/sqrt(12) R^2 = {max_packable(boom_radius):.0f})"
        )
    rng = np.random.default_rng(seed)
    a = 1.0 + margin
    wall = boom_radius - a
    rho = (boom_radius - 1.0) * np.sqrt(rng.uniform(size=n))
    phi = rng.uniform(0, 2 * np.pi, size=n)
    x = np.column_stack([rho * np.cos(phi), rho * np.sin(phi)])
    if n == 1:
        return x
    if n >= SORT_MIN:  # neighbours close in memory: ~2x faster relaxation at N = 1e5
        x = x[cell_order(x, 2.0)]
    x = _fire(x, a, wall, margin, max_iter)
    if x is None:
        raise ValueError(
            f"could not place {n} berries without overlap in a boom of radius {boom_radius:g} "
            f"(area fraction N/(R-1)^2 = {n / (boom_radius - 1) ** 2:.3f} too dense)"
        )
    return x


#: fixed chunks of the FIRE reductions (sums do not depend on the thread count)
_CHUNKS = 64


@njit(parallel=True, cache=True)
def _fire_sums(f, v):
    """Partial sums (F . V, |F|^2, |V|^2) of fixed chunks, shape (_CHUNKS, 3).

    Summed by the caller: inside a parallel function numba would split the
    final sum across threads, making it depend on their number.
    """
    n = f.shape[0]
    out = np.zeros((_CHUNKS, 3))
    for c in prange(_CHUNKS):
        p = ff = vv = 0.0
        for i in range(c * n // _CHUNKS, (c + 1) * n // _CHUNKS):
            for d in range(2):
                p += f[i, d] * v[i, d]
                ff += f[i, d] * f[i, d]
                vv += v[i, d] * v[i, d]
        out[c, 0], out[c, 1], out[c, 2] = p, ff, vv
    return out


@njit(parallel=True, cache=True)
def _fire_move(x, v, f, keep, mix, dt):
    """v <- keep v + mix F, then the Euler step v += dt F, x += dt v (in place)."""
    for i in prange(x.shape[0]):
        for d in range(2):
            vd = keep * v[i, d] + mix * f[i, d] + dt * f[i, d]
            v[i, d] = vd
            x[i, d] += dt * vd


def _fire(x, a, wall, margin, max_iter, dt_max=0.3):
    """FIRE minimisation of the soft-disc energy; None if overlaps remain after ``max_iter`` steps.

    Every pass over the berries is compiled: NumPy's multithreaded BLAS
    (vdot, norm) between numba's parallel kernels made both thread pools
    fight over the cores (~30x slower at N = 1e5 on two cores).
    """
    nl = NeighborList(2 * a, skin=0.6)
    v = np.zeros_like(x)
    f = np.empty_like(x)
    overlap = np.empty(len(x))
    dt, alpha, since_reset = 0.05, 0.1, 0

    def force():
        if not nl.valid_for(x):
            nl.build(x)
        _soft_forces(x, nl.start, nl.count, nl.index, 2 * a, wall, f, overlap)
        return overlap.max()

    worst = force()
    for _ in range(max_iter):
        if worst <= margin:
            return x
        power, f2, v2 = _fire_sums(f, v).sum(axis=0)
        if power > 0:
            keep, mix = 1 - alpha, alpha * math.sqrt(v2) / max(math.sqrt(f2), 1e-300)
            since_reset += 1
            if since_reset > 5:
                dt, alpha = min(1.1 * dt, dt_max), 0.99 * alpha
        else:
            keep, mix = 0.0, 0.0
            dt, alpha, since_reset = 0.5 * dt, 0.1, 0
        _fire_move(x, v, f, keep, mix, dt)
        worst = force()
    return x if worst <= margin else None
