"""Forces and energies of the aggregation model: O(N) cut kernel and exact O(N^2) reference.

Implements the right-hand side of the paper's equation of motion,
F_i = -sum_j grad U_s(|x_i - x_j|) - grad U_conf(|x_i|), with the force-shifted
Morse pair potential U_s and the tanh boom of :mod:`.potentials` (dimensionless
units: lengths in R, forces in the paper's units where the drag coefficient
is 1). Per-berry energies hold half of each pair energy plus the boom energy,
so their sum is the total potential energy.

The O(N) kernel reads a cluster half list (:mod:`.neighbors`): each pair
(i, j) is computed once and F_ij added to i, -F_ij to j (Newton's third
law), stripe colour by stripe colour, so the sums are formed in one fixed
order for any number of threads. For each cluster of up to
:data:`~.neighbors.LANES` berries the positions of its listed berries are
gathered once into a buffer; each of the cluster's berries then runs one
contiguous vector loop over the whole (padded) buffer, keeping its own sum
and adding the reactions into a second buffer, which is scattered once per
cluster: one gather and one scatter per listed berry and cluster, not per
pair.

Precision: the force pass of the dynamics (no energies) forms the
positions relative to a point of the cluster in float64, rounds them to
float32, and takes the separations, the pair force (:func:`_pair_force32`,
8 lanes per AVX2 register, the exp of :mod:`.exp32`) and the partial sums
over one cluster's list in float32; the partial sums are added to float64
forces. Its error against the float64 pass stays within the rounding bound
of the separations times the stiffness plus a few ulp of each pair force
(tested). The pass with energies (observables, tests) is float64
throughout.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange, types
from numba.extending import overload

from ._vectors import FASTMATH
from .exp32 import exp32
from .neighbors import LANES, NeighborList
from .potentials import Model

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
def _pair_force32(r2, A, s, f_shift):
    """dU_s/dr / r of one pair at squared distance ``r2`` (float32 arguments and arithmetic)."""
    one = np.float32(1.0)
    two = np.float32(2.0)
    r = np.sqrt(r2)
    y = exp32(s * (two - r))
    return (two * A * s * y * (one - y) - f_shift) / r


#: the buffers of a cluster's list are padded to whole multiples of this many entries (no scalar remainders)
PAD = LANES
#: a padding entry's coordinates relative to the cluster (R): beyond any cut, so its pair force is masked out
FAR = 1e6


@njit(inline="always", fastmath=FASTMATH, cache=True)
def _lane_pairs32(xi, yi, cx, cy, qx, qy, lane, A32, s32, rc2, fs32):
    """Float32 pair forces of one berry at (xi, yi) against the buffers' entries (views from 0, which LLVM knows
    non-negative: no wrap-around selects) but the first ``lane``. Adds the reactions into ``qx``, ``qy``;
    returns the berry's (fx, fy)."""
    zero = np.float32(0.0)
    fx, fy = zero, zero
    for k in range(cx.size):
        dx = xi - cx[k]
        dy = yi - cy[k]
        r2 = dx * dx + dy * dy
        g = _pair_force32(r2, A32, s32, fs32)
        inside = (r2 < rc2) & (k >= lane)  # selects, not branches: the loop vectorises
        gx = g * dx if inside else zero
        gy = g * dy if inside else zero
        fx -= gx
        fy -= gy
        qx[k] += gx
        qy[k] += gy
    return fx, fy


@njit(inline="always", fastmath=FASTMATH, cache=True)
def _cluster_pair_forces(c, x, clusters, start, count, index, A, s, r_cut, f_shift, u_shift, f, e, bx, by, rx, ry, ru):
    """Add the pair forces (and half pair energies) of cluster ``c``'s list (rows of ``x`` in the list's order).

    Three loops: the positions of the listed berries relative to a point
    ``(x0, y0)`` of the cluster into the buffers ``bx``, ``by`` (the only index
    traffic: once per cluster, not once per pair), padded with far entries
    to a multiple of :data:`PAD`; the cluster's berries one after the other
    against the whole buffer (contiguous loops, so they vectorise), the
    berry's own sum kept and each listed berry's reaction (Newton's third
    law) summed over the cluster into ``rx``, ``ry``; then the scatter of the
    reactions. Berry ``lane`` of the cluster takes the entries from ``lane``
    on: the first entries are the cluster's own later berries (fewer than
    :data:`PAD`; :mod:`.neighbors`), so each pair is taken once. Without
    energies the buffers, the separations, the arithmetic and these partial
    sums are float32 (all of one width: 8 lanes on AVX2), added to the
    float64 forces; with energies all is float64.
    """
    p0, p1 = clusters[c], clusters[c + 1]
    x0 = 0.5 * (x[p0, 0] + x[p1 - 1, 0])  # lanes run by x within a cell: near the cluster's middle
    y0 = 0.5 * (x[p0, 1] + x[p1 - 1, 1])
    run = index[start[c] : start[c] + count[c]]
    width = max(PAD, (run.size + PAD - 1) // PAD * PAD)
    for k in range(run.size):
        j = run[k]
        bx[k] = x[j, 0] - x0  # rounded to float32 without energies
        by[k] = x[j, 1] - y0
    for k in range(run.size, width):
        bx[k] = FAR
        by[k] = FAR
    for k in range(width):
        rx[k] = 0.0
        ry[k] = 0.0
        if e is not None:
            ru[k] = 0.0
    for lane in range(p1 - p0):
        i = p0 + lane
        if e is None:
            A32, s32, fs32 = np.float32(A), np.float32(s), np.float32(f_shift)
            rc2 = np.float32(r_cut * r_cut)
            xi, yi = np.float32(x[i, 0] - x0), np.float32(x[i, 1] - y0)
            # the first PAD entries (the cluster's own among them) masked by lane, then the rest unmasked
            fx, fy = _lane_pairs32(xi, yi, bx[:PAD], by[:PAD], rx[:PAD], ry[:PAD], lane, A32, s32, rc2, fs32)
            gx, gy = _lane_pairs32(
                xi, yi, bx[PAD:width], by[PAD:width], rx[PAD:width], ry[PAD:width], 0, A32, s32, rc2, fs32
            )
            fx += gx
            fy += gy
        else:
            rc2 = r_cut * r_cut
            xi, yi = x[i, 0] - x0, x[i, 1] - y0
            fx, fy, ei = 0.0, 0.0, 0.0
            for k in range(lane, run.size):
                dx = xi - bx[k]
                dy = yi - by[k]
                r2 = dx * dx + dy * dy
                g, u = _pair(r2, A, s, r_cut, f_shift, u_shift)
                inside = r2 < rc2
                gx = g * dx if inside else 0.0
                gy = g * dy if inside else 0.0
                hu = 0.5 * u if inside else 0.0
                fx -= gx
                fy -= gy
                ei += hu
                rx[k] += gx
                ry[k] += gy
                ru[k] += hu
            e[i] += ei
        f[i, 0] += np.float64(fx)
        f[i, 1] += np.float64(fy)
    for k in range(run.size):
        j = run[k]
        f[j, 0] += np.float64(rx[k])
        f[j, 1] += np.float64(ry[k])
        if e is not None:
            e[j] += ru[k]


def separation_buffer(width, e):
    """An empty buffer for ``width`` pair separations or sums: float32 without energies (``e`` None), else float64."""
    return np.empty(width, np.float32 if e is None else np.float64)


@overload(separation_buffer, jit_options={"cache": True})
def _separation_buffer(width, e):
    """:func:`separation_buffer` in compiled code (the dtype chosen from the type of ``e``)."""
    if isinstance(e, types.NoneType):
        return lambda width, e: np.empty(width, np.float32)
    return lambda width, e: np.empty(width)


@njit(parallel=True, fastmath=FASTMATH, cache=True)
def add_pair_forces(x, start, count, index, clusters, stripes, colours, A, s, r_cut, f_shift, u_shift, f, e):
    """Add all pair forces (and half pair energies into ``e`` unless None) of a cluster half list to ``f``.

    ``x``, ``f`` and ``e`` have their rows in the list's order (its
    ``presorted`` build). The stripes of one colour write disjoint berries
    (see :mod:`.neighbors`) and run in parallel, the colours one after the
    other; each stripe's clusters are taken in order, so every sum is formed
    in the same order for any number of threads. Without energies the pair
    arithmetic is float32 (module docstring).
    """
    n_stripes = stripes.size - 1
    for c in range(colours):
        for q in prange((n_stripes - c + colours - 1) // colours):
            k = c + q * colours
            width = PAD
            for cl in range(stripes[k], stripes[k + 1]):
                width = max(width, (count[cl] + PAD - 1) // PAD * PAD)
            bx = separation_buffer(width, e)
            by = separation_buffer(width, e)
            rx = separation_buffer(width, e)
            ry = separation_buffer(width, e)
            ru = np.empty(width if e is not None else 0)
            for cl in range(stripes[k], stripes[k + 1]):
                _cluster_pair_forces(
                    cl, x, clusters, start, count, index, A, s, r_cut, f_shift, u_shift, f, e, bx, by, rx, ry, ru
                )


@njit(parallel=True, fastmath=FASTMATH, cache=True)
def init_boom(x, s, B, boom_radius, f, e):
    """f = the boom force (e = the boom energy unless None) of every berry, in parallel blocks."""
    n = x.shape[0]
    for b in prange((n + BLOCK - 1) // BLOCK):
        boom_init(x, b * BLOCK, min((b + 1) * BLOCK, n), s, B, boom_radius, f, e)


def cut_forces(x, nl: NeighborList, A, s, r_cut, f_shift, u_shift, B, boom_radius, f, e):
    """Forces into ``f`` (and per-berry energies into ``e`` unless None) from the half list ``nl``.

    ``e`` None skips the energies (pruned at compile time: a run-time energy
    flag alone cost ~15 % of the force pass). Rows of ``x`` in any order:
    where the list was not built on rows in its own order, they are permuted
    into it and the results back.
    """
    if nl.presorted:
        _sorted_cut_forces(x, nl, A, s, r_cut, f_shift, u_shift, B, boom_radius, f, e)
        return
    rows = np.take(x, nl.order, axis=0)
    f_rows, e_rows = np.empty_like(rows), None if e is None else np.empty(len(rows))
    _sorted_cut_forces(rows, nl, A, s, r_cut, f_shift, u_shift, B, boom_radius, f_rows, e_rows)
    f[nl.order] = f_rows
    if e is not None:
        e[nl.order] = e_rows


def _sorted_cut_forces(x, nl, A, s, r_cut, f_shift, u_shift, B, boom_radius, f, e):
    """:func:`cut_forces` on rows in the list's order."""
    init_boom(x, s, B, boom_radius, f, e)
    add_pair_forces(
        x, nl.start, nl.count, nl.index, nl.clusters, nl.stripes, nl.colours, A, s, r_cut, f_shift, u_shift, f, e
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
