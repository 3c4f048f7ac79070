"""Forces and energies of the aggregation model: O(N) cut kernel and exact O(N^2) reference.

Implements the right-hand side of the paper's equation of motion,
F_i = -sum_j grad U_s(|x_i - x_j|) - grad U_conf(|x_i|), with the force-shifted
Morse pair potential U_s and the tanh boom of :mod:`.potentials` (dimensionless
units: lengths in R, forces in the paper's units where the drag coefficient
is 1). Per-berry energies hold half of each pair energy plus the boom energy,
so their sum is the total potential energy.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .neighbors import NeighborList, padded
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


#: berries per block of the force passes: the boom forces of a block are computed first in one
#: vectorised loop (one scalar libm exp per berry cost ~15 % of the force pass), then its pairs
BLOCK = 128


@njit(inline="always", fastmath=FASTMATH, cache=True)
def boom_forces(x, lo, hi, s, B, boom_radius, f):
    """f[lo:hi] = the boom force -grad U_conf on berries lo..hi-1."""
    for i in range(lo, hi):
        g = _boom_radial(x[i, 0], x[i, 1], s, B, boom_radius)
        f[i, 0] = -g * x[i, 0]
        f[i, 1] = -g * x[i, 1]


@njit(inline="always", fastmath=FASTMATH, cache=True)
def pair_force_on(i, x, start, count, index, A, s, r_cut, f_shift, u_shift, want_energy):
    """(F_x, F_y, half pair energy) on berry ``i`` from the berries of its neighbour list."""
    rc2 = r_cut * r_cut
    xi = x[i, 0]
    yi = x[i, 1]
    fx = 0.0
    fy = 0.0
    ei = 0.0
    n = count[i]
    # a run of its own from 0: indices LLVM knows non-negative, so index loads are contiguous
    # vector loads, not gathers (~1.5x faster force pass)
    run = index[start[i] : start[i] + padded(n)]
    for k in range(run.size):  # whole vectors: the padding is masked
        j = run[k]
        dx = xi - x[j, 0]
        dy = yi - x[j, 1]
        r2 = dx * dx + dy * dy
        g, u = _pair(r2, A, s, r_cut, f_shift, u_shift)
        inside = (r2 < rc2) & (k < n)  # selects, not branches: the loop vectorises
        fx -= g * dx if inside else 0.0
        fy -= g * dy if inside else 0.0
        if want_energy:
            ei += 0.5 * u if inside else 0.0
    return fx, fy, ei


@njit(parallel=True, fastmath=FASTMATH, cache=True)
def cut_forces(x, start, count, index, A, s, r_cut, f_shift, u_shift, B, boom_radius, f, e, v, kick):
    """Forces into ``f`` (and per-berry energies into ``e``) from a full neighbour list.

    ``e`` None skips the energies; if ``v`` is not None, also v += kick * f
    (the integrators' half-kick, fused to save a pass over the berries and a
    thread barrier). None arguments are pruned at compile time: a run-time
    energy flag alone cost ~15 % of the force pass.
    """
    n = x.shape[0]
    for b in prange((n + BLOCK - 1) // BLOCK):
        lo, hi = b * BLOCK, min((b + 1) * BLOCK, n)
        boom_forces(x, lo, hi, s, B, boom_radius, f)
        for i in range(lo, hi):
            fx, fy, ei = pair_force_on(i, x, start, count, index, A, s, r_cut, f_shift, u_shift, e is not None)
            fx += f[i, 0]
            fy += f[i, 1]
            f[i, 0] = fx
            f[i, 1] = fy
            if e is not None:
                e[i] = ei + _boom_energy(x[i, 0], x[i, 1], s, B, boom_radius)
            if v is not None:
                v[i, 0] += kick * fx
                v[i, 1] += kick * fy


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
    """The O(N) force of a model on a changing configuration, with its neighbour list.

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
        self.nlist = NeighborList(model.r_cut, skin, cell_size)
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
        nl = self.nlist
        cut_forces(x, nl.start, nl.count, nl.index, *self.args, float(boom_radius), f, e, None, 0.0)
        return f, e

    def energy(self, x, boom_radius) -> float:
        """Total potential energy sum_i<j U_s + sum_i U_conf at ``x``."""
        return float(np.sum(self.compute(x, boom_radius, energy=True)[1]))
