"""Forces and energies of the aggregation model: O(N) cut kernel and exact O(N^2) reference.

Implements the right-hand side of the paper's equation of motion,
F_i = -sum_j grad U_s(|x_i - x_j|) - grad U_conf(|x_i|), with the force-shifted
Morse pair potential U_s and the tanh boom of :mod:`.potentials` (dimensionless
units: lengths in R, forces in the paper's units where the drag coefficient
is 1). Per-berry energies hold half of each pair energy plus the boom energy,
so their sum is the total potential energy.

The O(N) kernel reads a half neighbour list (:mod:`.neighbors`): each pair
(i, j) is computed once and F_ij added to i, -F_ij to j (Newton's third
law), stripe colour by stripe colour, so the sums are formed in one fixed
order for any number of threads. Single-thread force pass at N = 1e5
(benchmarks/bench_aggregation.py --only kernel, shared 2-core Zen 3 under
load): 1.16-1.25x faster than the full list it replaced, ~100-120 million
pairs per second per core, against an arithmetic limit near 600 million
(the position gathers and reaction scatters cost as much as the arithmetic).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .neighbors import PAD, NeighborList, padded
from .potentials import Model

#: fast-math flags that keep NaN and inf semantics (the blow-up guards rely on them)
FASTMATH = {"contract", "arcp", "nsz", "afn", "reassoc"}


#: |z| up to which :func:`fast_exp` is accurate to 2e-13 relative (checked in the tests)
EXP_RANGE = 48.0
_INV_FACT = tuple(1.0 / math.factorial(k) for k in range(11))


@njit(inline="always", fastmath=FASTMATH, cache=True)
def fast_exp(z):
    """exp(z) as (T10(z / 256))^256, T10 the degree-10 Taylor polynomial.

    Branch-free and call-free, so the pair loop vectorises (numba has no
    vector libm); relative error < 2e-13 for |z| <= EXP_RANGE = 48, which
    covers every pair inside the cut (s (r_cut - 2) <= 48 is enforced by
    :class:`~.potentials.Model`) and overlaps down to r = 2 - 48 / sqrt(Bo).
    """
    w = z * (1.0 / 256.0)
    p = _INV_FACT[10]
    for k in range(9, -1, -1):
        p = p * w + _INV_FACT[k]
    for _ in range(8):
        p = p * p
    return p


@njit(inline="always", fastmath=FASTMATH, cache=True)
def _pair(r2, A, s, r_cut, f_shift, u_shift):
    """(dU_s/dr / r, U_s) of one pair at squared distance r2 < r_cut^2."""
    r = math.sqrt(r2)
    y = fast_exp(-s * (r - 2.0))
    du = 2.0 * A * s * y * (1.0 - y) - f_shift
    u = A * (1.0 - y) * (1.0 - y) - u_shift - (r - r_cut) * f_shift
    return du / r, u


@njit(inline="always", fastmath=FASTMATH, cache=True)
def _boom_radial(xi, yi, s, B, boom_radius):
    """dU_conf/dr / r of one berry at (xi, yi); 0 at the centre.

    dU_conf/dr = B s sech^2(u) = 4 B s e / (1 + e)^2 with e = exp(-2|u|),
    u = s (r + 1 - R_conf). Call-free (:func:`fast_exp`), so a loop over
    berries vectorises; e is taken as 0 below exp(-EXP_RANGE), a force error
    under 4 B s e^-48 ~ 1e-20 B s.
    """
    r = math.sqrt(xi * xi + yi * yi)
    z = -2.0 * abs(s * (r + 1.0 - boom_radius))
    e = fast_exp(z) if z > -EXP_RANGE else 0.0
    return B * s * 4.0 * e / ((1.0 + e) * (1.0 + e) * r) if r > 0.0 else 0.0


@njit(inline="always", fastmath=FASTMATH, cache=True)
def _boom_energy(xi, yi, s, B, boom_radius):
    """U_conf = B tanh(s (r + 1 - R_conf)) of one berry at (xi, yi)."""
    return B * math.tanh(s * (math.sqrt(xi * xi + yi * yi) + 1.0 - boom_radius))


#: berries per block of the boom passes (the boom forces of a block in one vectorised loop: one
#: scalar libm exp per berry cost ~15 % of the force pass)
BLOCK = 128


@njit(inline="always", fastmath=FASTMATH, cache=True)
def boom_forces(x, lo, hi, s, B, boom_radius, f):
    """f[lo:hi] = the boom force -grad U_conf on berries lo..hi-1."""
    for i in range(lo, hi):
        g = _boom_radial(x[i, 0], x[i, 1], s, B, boom_radius)
        f[i, 0] = -g * x[i, 0]
        f[i, 1] = -g * x[i, 1]


@njit(inline="always", fastmath=FASTMATH, cache=True)
def boom_init(x, lo, hi, s, B, boom_radius, f, e):
    """f[lo:hi] = the boom force on berries lo..hi-1 and, unless ``e`` is None, e[lo:hi] = their boom energy."""
    boom_forces(x, lo, hi, s, B, boom_radius, f)
    if e is not None:
        for i in range(lo, hi):
            e[i] = _boom_energy(x[i, 0], x[i, 1], s, B, boom_radius)


@njit(inline="always", fastmath=FASTMATH, cache=True)
def pair_forces_of(i, x, start, count, index, A, s, r_cut, f_shift, u_shift, f, e, bx, by, bu):
    """Add the pair forces (and half pair energies) of berry ``i``'s half list to ``i`` and its neighbours.

    Three loops: the separations into the buffers ``bx``, ``by`` (index
    traffic), the pair arithmetic on the buffers (contiguous, so LLVM can
    check that the writes back into them alias nothing and vectorises it),
    and the scatter of -F_ij onto the neighbours j (Newton's third law).
    """
    rc2 = r_cut * r_cut
    xi = x[i, 0]
    yi = x[i, 1]
    n = count[i]
    # a run of its own from 0: indices LLVM knows non-negative, so index loads are contiguous
    run = index[start[i] : start[i] + padded(n)]
    m = run.size
    for k in range(m):
        j = run[k]
        bx[k] = xi - x[j, 0]
        by[k] = yi - x[j, 1]
    fx = 0.0
    fy = 0.0
    ei = 0.0
    for k in range(m):  # whole vectors: the padding (i itself, r = 0) is masked
        dx = bx[k]
        dy = by[k]
        r2 = dx * dx + dy * dy
        g, u = _pair(r2, A, s, r_cut, f_shift, u_shift)
        inside = (r2 < rc2) & (k < n)  # selects, not branches: the loop vectorises
        gx = g * dx if inside else 0.0
        gy = g * dy if inside else 0.0
        fx -= gx
        fy -= gy
        bx[k] = gx
        by[k] = gy
        if e is not None:
            uk = 0.5 * u if inside else 0.0
            ei += uk
            bu[k] = uk
    f[i, 0] += fx
    f[i, 1] += fy
    for k in range(n):
        j = run[k]
        f[j, 0] += bx[k]
        f[j, 1] += by[k]
    if e is not None:
        e[i] += ei
        for k in range(n):
            e[run[k]] += bu[k]


@njit(parallel=True, fastmath=FASTMATH, cache=True)
def add_pair_forces(x, start, count, index, order, stripes, colours, A, s, r_cut, f_shift, u_shift, f, e):
    """Add all pair forces (and half pair energies into ``e`` unless None) of a half list to ``f``.

    The stripes of one colour write disjoint berries (see
    :mod:`.neighbors`) and run in parallel, the colours one after the other;
    each stripe's berries are taken in the list's order, so every sum is
    formed in the same order for any number of threads.
    """
    n_stripes = stripes.size - 1
    for c in range(colours):
        for q in prange((n_stripes - c + colours - 1) // colours):
            k = c + q * colours
            width = PAD
            for p in range(stripes[k], stripes[k + 1]):
                width = max(width, padded(count[order[p]]))
            bx = np.empty(width)
            by = np.empty(width)
            bu = np.empty(width if e is not None else 0)
            for p in range(stripes[k], stripes[k + 1]):
                pair_forces_of(order[p], x, start, count, index, A, s, r_cut, f_shift, u_shift, f, e, bx, by, bu)


@njit(parallel=True, fastmath=FASTMATH, cache=True)
def init_boom(x, s, B, boom_radius, f, e):
    """f = the boom force (e = the boom energy unless None) of every berry, in parallel blocks."""
    n = x.shape[0]
    for b in prange((n + BLOCK - 1) // BLOCK):
        boom_init(x, b * BLOCK, min((b + 1) * BLOCK, n), s, B, boom_radius, f, e)


def cut_forces(x, nl: NeighborList, A, s, r_cut, f_shift, u_shift, B, boom_radius, f, e):
    """Forces into ``f`` (and per-berry energies into ``e`` unless None) from the half list ``nl``.

    ``e`` None skips the energies (pruned at compile time: a run-time energy
    flag alone cost ~15 % of the force pass).
    """
    init_boom(x, s, B, boom_radius, f, e)
    add_pair_forces(
        x, nl.start, nl.count, nl.index, nl.order, nl.stripes, nl.colours, A, s, r_cut, f_shift, u_shift, f, e
    )


@njit(parallel=True, fastmath=FASTMATH, cache=True)
def _all_pairs(x, A, s, r_cut, f_shift, u_shift, B, boom_radius, f, e):
    rc2 = r_cut * r_cut
    n = x.shape[0]
    for i in prange(n):
        fx = 0.0
        fy = 0.0
        ei = 0.0
        for j in range(n):
            dx = x[i, 0] - x[j, 0]
            dy = x[i, 1] - x[j, 1]
            r2 = dx * dx + dy * dy
            if j != i and r2 < rc2:
                g, u = _pair(r2, A, s, r_cut, f_shift, u_shift)
                fx -= g * dx
                fy -= g * dy
                ei += 0.5 * u
        g = _boom_radial(x[i, 0], x[i, 1], s, B, boom_radius)
        f[i, 0] = fx - g * x[i, 0]
        f[i, 1] = fy - g * x[i, 1]
        e[i] = ei + _boom_energy(x[i, 0], x[i, 1], s, B, boom_radius)


def all_pairs_forces(x, model: Model, boom_radius: float, cut: bool = True):
    """Exact O(N^2) forces and per-berry energies (reference path for tests).

    Parameters
    ----------
    x : ndarray, shape (N, 2)
        Positions in units of R.
    model : Model
        Potential parameters.
    boom_radius : float
        R_conf, units of R.
    cut : bool
        True: the force-shifted cut potential (the same model as the O(N)
        kernel); False: the uncut Morse potential of the paper.

    Returns
    -------
    f : ndarray, shape (N, 2)
    e : ndarray, shape (N,)
    """
    x = np.ascontiguousarray(x, dtype=float)
    f = np.empty_like(x)
    e = np.empty(len(x))
    if cut:
        args = (model.r_cut, model.shift_force, model.shift_energy)
    else:
        args = (np.inf, 0.0, 0.0)
    _all_pairs(x, model.A, model.s, *args, model.B, float(boom_radius), f, e)
    return f, e


class ForceField:
    """The O(N) force of a model on a changing configuration, with its half neighbour list.

    Parameters
    ----------
    model : Model
        Potential parameters (and the cut).
    skin : float
        Verlet skin, units of R.
    cell_size : float, optional
        Cell edge for building the list (default r_cut + skin; see :class:`NeighborList`).
    """

    def __init__(self, model: Model, skin: float = 0.5, cell_size: float | None = None):
        self.model = model
        self.nlist = NeighborList(model.r_cut, skin, cell_size, half=True)
        self.args = (model.A, model.s, model.r_cut, model.shift_force, model.shift_energy, model.B)

    def compute(self, x, boom_radius, f=None, energy=False):
        """Forces (and per-berry energies if ``energy``) at ``x``, rebuilding the list if stale.

        Returns
        -------
        f : ndarray, shape (N, 2)
        e : ndarray, shape (N,) or None
        """
        x = np.ascontiguousarray(x, dtype=float)
        if not self.nlist.valid_for(x):
            self.nlist.build(x)
        f = np.empty_like(x) if f is None else f
        e = np.empty(len(x)) if energy else None
        cut_forces(x, self.nlist, *self.args, float(boom_radius), f, e)
        return f, e

    def energy(self, x, boom_radius) -> float:
        """Total potential energy sum_i<j U_s + sum_i U_conf at ``x``."""
        return float(np.sum(self.compute(x, boom_radius, energy=True)[1]))
