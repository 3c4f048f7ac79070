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
order for any number of threads. Berries are taken in groups of
:data:`GROUP`: their separations are gathered into one buffer, the pair
arithmetic runs over the whole buffer (one long vector loop, no remainder per
berry), then the reactions are scattered.

Precision: the force pass of the dynamics (no energies) rounds each pair
separation x_i - x_j (formed in float64) to float32, evaluates the pair
force in float32 (:func:`_pair_force32`, 8 lanes per AVX2 register, the
exp of :mod:`.exp32`) and accumulates the forces in float64. Its error
against the float64 pass is bounded by the rounding of the separations
times the stiffness (tested): 1.6e-5 at a largest force of 19.8 at N = 1e5
(benchmarks/bench_aggregation.py --only kernel). The pass with energies
(observables, tests) is float64 throughout.

Single-thread force pass at N = 1e5 (shared 2-core Zen 3, load 8-12,
alternated with the float64 per-berry pass it replaced): 159 -> 110 ns per
berry, 8.4 -> 5.8 ns per listed pair (119 -> 172 Mpairs/s per core), against
a ceiling of ~900 Mpairs/s for the float32 arithmetic alone: the gather of
the neighbours' positions and the scatter of the reactions are now ~80 % of
the pass.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange, types
from numba.extending import overload

from ._vectors import FASTMATH
from .exp32 import exp32
from .neighbors import NeighborList
from .potentials import Model
from .serial import for_size, serial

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


#: berries per group of the pair pass (~19 pairs each at the paper's density: buffers of a few kB, in L1)
GROUP = 32


@njit(inline="always", fastmath=FASTMATH, cache=True)
def _pair_force32(r2, A, s, f_shift):
    """dU_s/dr / r of one pair at squared distance ``r2`` (float32 arguments and arithmetic)."""
    one = np.float32(1.0)
    two = np.float32(2.0)
    r = np.sqrt(r2)
    y = exp32(s * (two - r))
    return (two * A * s * y * (one - y) - f_shift) / r


def row_of(order, p):
    """Row of the ``p``-th berry in the list's order: ``order[p]``, or ``p`` if ``order`` is None (rows in list order)."""
    return p if order is None else order[p]


@overload(row_of, jit_options={"cache": True})
def _row_of(order, p):
    """:func:`row_of` in compiled code (chosen from the type of ``order``: no index load for None)."""
    if isinstance(order, types.NoneType):
        return lambda order, p: p
    return lambda order, p: order[p]


@njit(inline="always", fastmath=FASTMATH, cache=True)
def _group_pair_forces(p0, p1, x, start, count, index, order, A, s, r_cut, f_shift, u_shift, f, e, bx, by, bu):
    """Add the pair forces (and half pair energies) of the half lists of berries ``order[p0:p1]`` (rows p0..p1-1
    if ``order`` is None).

    Three loops: the separations of all the group's pairs into the buffers
    ``bx``, ``by`` (index traffic; float32 buffers round them), the pair
    arithmetic over the buffers (contiguous, so it vectorises; float32
    without energies, float64 with), and the sums onto i and the scatter of
    -F_ij onto the neighbours j (Newton's third law), in float64.
    """
    q = 0
    for p in range(p0, p1):
        i = row_of(order, p)
        xi = x[i, 0]
        yi = x[i, 1]
        # a run of its own from 0: indices LLVM knows non-negative, so index loads are contiguous
        run = index[start[i] : start[i] + count[i]]
        cx = bx[q : q + run.size]  # views from 0 and unsigned j: no negative-index wrap-around checks
        cy = by[q : q + run.size]
        for k in range(run.size):
            j = run[k]
            cx[k] = xi - x[j, 0]
            cy[k] = yi - x[j, 1]
        q += run.size
    if e is None:
        rc2 = np.float32(r_cut * r_cut)
        A32, s32, fs32, zero = np.float32(A), np.float32(s), np.float32(f_shift), np.float32(0.0)
        for k in range(q):
            dx = bx[k]
            dy = by[k]
            r2 = dx * dx + dy * dy
            g = _pair_force32(r2, A32, s32, fs32)
            inside = r2 < rc2  # a select, not a branch: the loop vectorises
            bx[k] = g * dx if inside else zero
            by[k] = g * dy if inside else zero
    else:
        rc2 = r_cut * r_cut
        for k in range(q):
            dx = bx[k]
            dy = by[k]
            r2 = dx * dx + dy * dy
            g, u = _pair(r2, A, s, r_cut, f_shift, u_shift)
            inside = r2 < rc2
            bx[k] = g * dx if inside else 0.0
            by[k] = g * dy if inside else 0.0
            bu[k] = 0.5 * u if inside else 0.0
    q = 0
    for p in range(p0, p1):
        i = row_of(order, p)
        run = index[start[i] : start[i] + count[i]]
        cx = bx[q : q + run.size]
        cy = by[q : q + run.size]
        fx = 0.0
        fy = 0.0
        for k in range(run.size):
            j = run[k]
            gx = np.float64(cx[k])
            gy = np.float64(cy[k])
            fx -= gx
            fy -= gy
            f[j, 0] += gx
            f[j, 1] += gy
        f[i, 0] += fx
        f[i, 1] += fy
        if e is not None:
            ei = 0.0
            for k in range(run.size):
                ei += bu[q + k]
                e[run[k]] += bu[q + k]
            e[i] += ei
        q += run.size


def separation_buffer(width, e):
    """An empty buffer for ``width`` pair separations: float32 without energies (``e`` None), else float64."""
    return np.empty(width, np.float32 if e is None else np.float64)


@overload(separation_buffer, jit_options={"cache": True})
def _separation_buffer(width, e):
    """:func:`separation_buffer` in compiled code (the dtype chosen from the type of ``e``)."""
    if isinstance(e, types.NoneType):
        return lambda width, e: np.empty(width, np.float32)
    return lambda width, e: np.empty(width)


@njit(inline="always", fastmath=FASTMATH, cache=True)
def stripe_pair_forces(k, x, start, count, index, order, stripes, A, s, r_cut, f_shift, u_shift, f, e):
    """Add the pair forces (and half pair energies unless ``e`` is None) of the half lists of stripe ``k``
    (``order`` None: the rows are in the list's order).

    The stripe's berries are taken in the list's order, in groups of
    :data:`GROUP`; the forces land on stripe ``k`` and the stripes above it
    within the list's reach (see :mod:`.neighbors`).
    """
    width = 0
    for p0 in range(stripes[k], stripes[k + 1], GROUP):
        pairs = 0
        for p in range(p0, min(p0 + GROUP, stripes[k + 1])):
            pairs += count[row_of(order, p)]
        width = max(width, pairs)
    bx = separation_buffer(width, e)
    by = separation_buffer(width, e)
    bu = np.empty(width if e is not None else 0)
    for p0 in range(stripes[k], stripes[k + 1], GROUP):
        p1 = min(p0 + GROUP, stripes[k + 1])
        _group_pair_forces(p0, p1, x, start, count, index, order, A, s, r_cut, f_shift, u_shift, f, e, bx, by, bu)


@njit(parallel=True, fastmath=FASTMATH, cache=True)
def add_pair_forces(x, start, count, index, order, stripes, colours, A, s, r_cut, f_shift, u_shift, f, e):
    """Add all pair forces (and half pair energies into ``e`` unless None) of a half list to ``f``.

    The stripes of one colour write disjoint berries (see
    :mod:`.neighbors`) and run in parallel, the colours one after the other
    (:func:`stripe_pair_forces` each), so every sum is formed in the same
    order for any number of threads. Without energies the pair arithmetic is
    float32 (module docstring).
    """
    n_stripes = stripes.size - 1
    for c in range(colours):
        for q in prange((n_stripes - c + colours - 1) // colours):
            stripe_pair_forces(
                c + q * colours, x, start, count, index, order, stripes, A, s, r_cut, f_shift, u_shift, f, e
            )


@njit(parallel=True, fastmath=FASTMATH, cache=True)
def init_boom(x, s, B, boom_radius, f, e):
    """f = the boom force (e = the boom energy unless None) of every berry, in parallel blocks."""
    n = x.shape[0]
    for b in prange((n + BLOCK - 1) // BLOCK):
        boom_init(x, b * BLOCK, min((b + 1) * BLOCK, n), s, B, boom_radius, f, e)


#: the two kernels without OpenMP regions (:mod:`.serial`), for runs of few berries
add_pair_forces_serial = serial(add_pair_forces)
init_boom_serial = serial(init_boom)


def cut_forces(x, nl: NeighborList, A, s, r_cut, f_shift, u_shift, B, boom_radius, f, e):
    """Forces into ``f`` (and per-berry energies into ``e`` unless None) from the half list ``nl``.

    ``e`` None skips the energies (pruned at compile time: a run-time energy
    flag alone cost ~15 % of the force pass).
    """
    n = len(x)
    for_size(n, init_boom, init_boom_serial)(x, s, B, boom_radius, f, e)
    for_size(n, add_pair_forces, add_pair_forces_serial)(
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
