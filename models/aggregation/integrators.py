"""Time integrators for x'' = -x' + F(x, t) that integrate the drag exactly.

Both schemes split the flow into a *kick* (v' = F(x, t), x fixed) and a
*damped drift* (x' = v, v' = -v), each solved exactly, composed
symmetrically (Strang), so they are second order, conformal symplectic
(phase-space area contracts by exactly exp(-dt) per step, as in the true
flow) and their stability limit omega dt < 2 does not depend on the drag:

``exp-verlet``  kick(dt/2) . damped-drift(dt) . kick(dt/2), where the damped
                drift is x += (1 - e^{-dt}) v, v *= e^{-dt};
``baoab``       kick(dt/2) . drift(dt/2) . damp(dt) . drift(dt/2) . kick(dt/2),
                the noise-free BAOAB splitting of Leimkuhler & Matthews (2013).

:class:`Dynamics` runs either at fixed dt in compiled chunks, or adaptively
with step doubling: one step of h against two of h/2, local error estimate
|x_h - x_{h/2}| / 3 (Richardson, order 2), the fine solution kept, step
controller h *= clip(0.9 err^{-1/3}, 0.2, 2).
"""

from __future__ import annotations

import contextlib
import math

import numba
import numpy as np
from numba import njit, prange

from .forces import (
    BLOCK,
    FASTMATH,
    ForceField,
    add_pair_forces,
    add_pair_forces_serial,
    boom_forces,
    stripe_pair_forces,
)
from .potentials import Boom
from .serial import for_size, serial

#: integrator name -> kernel code
SCHEMES = {"exp-verlet": 0, "baoab": 1}
_CHUNKS = 64


#: below this many berries one thread beats two: thread start-up and barrier waits dominate the
#: work (by 10x and more on a loaded machine); results do not depend on the thread count
PARALLEL_MIN = 4096


@contextlib.contextmanager
def threads_for(n: int):
    """Run the enclosed kernels on one thread when ``n`` < :data:`PARALLEL_MIN`, else unchanged."""
    if n >= PARALLEL_MIN:
        yield
        return
    old = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        yield
    finally:
        numba.set_num_threads(old)


#: a position beyond this (units of R; a boom is at most 1e6 R) is a blown-up state, before its square overflows
MAX_COORD = 1e12


class SimulationError(RuntimeError):
    """The integration went non-finite or gained energy: the state is not trustworthy."""


@njit(inline="always", fastmath=FASTMATH, cache=True)
def _drift(x, y, vx, vy, dt, c, one_minus_c, scheme):
    """Exact damped drift of one berry: exp-verlet (A O together) or baoab (A, O, A)."""
    if scheme == 0:
        return x + one_minus_c * vx, y + one_minus_c * vy, c * vx, c * vy
    x += 0.5 * dt * vx
    y += 0.5 * dt * vy
    vx *= c
    vy *= c
    return x + 0.5 * dt * vx, y + 0.5 * dt * vy, vx, vy


@njit(inline="always", cache=True)
def _displacement2(x, y, x_ref, i):
    d2 = (x - x_ref[i, 0]) ** 2 + (y - x_ref[i, 1]) ** 2
    return np.inf if d2 != d2 else d2


@njit(inline="always", fastmath=FASTMATH, cache=True)
def _kick_drift_block(x, v, f, x_ref, lo, hi, kick, dt, scheme, s, B, radius):
    """Berries lo..hi-1: v += kick f, damped drift of ``x`` in place, then f = the boom force at the new
    positions (boom radius ``radius``), where the next step's pair forces are added.

    Returns their max squared displacement from ``x_ref``. Loops of their
    own (not fused into the pair loop), so they vectorise.
    """
    c, one_minus_c = math.exp(-dt), -math.expm1(-dt)
    m = 0.0
    for i in range(lo, hi):
        px, py, vx, vy = _drift(
            x[i, 0], x[i, 1], v[i, 0] + kick * f[i, 0], v[i, 1] + kick * f[i, 1], dt, c, one_minus_c, scheme
        )
        x[i, 0], x[i, 1], v[i, 0], v[i, 1] = px, py, vx, vy
        m = max(m, _displacement2(px, py, x_ref, i))
    boom_forces(x, lo, hi, s, B, radius, f)
    return m


@njit(inline="always", fastmath=FASTMATH, cache=True)
def _kick_drift_rows(x, v, f, x_ref, lo, hi, kick, dt, scheme, s, B, radius):
    """:func:`_kick_drift_block` in place over rows lo..hi-1, block by block; their max squared displacement."""
    m = 0.0
    for b in range(lo, hi, BLOCK):
        m = max(m, _kick_drift_block(x, v, f, x_ref, b, min(b + BLOCK, hi), kick, dt, scheme, s, B, radius))
    return m


@njit(parallel=True, fastmath=FASTMATH, cache=True)
def _kick_drift(x, v, f, x_ref, kick, dt, scheme, s, B, radius):
    """v += kick f, damped drift of x in place, f = boom force there; returns the max squared displacement."""
    n = x.shape[0]
    out = np.zeros(_CHUNKS)
    for ch in prange(_CHUNKS):
        out[ch] = _kick_drift_rows(
            x, v, f, x_ref, ch * n // _CHUNKS, (ch + 1) * n // _CHUNKS, kick, dt, scheme, s, B, radius
        )
    return out.max()


@njit(parallel=True, fastmath=FASTMATH, cache=True)
def _pairs_kick_drift(
    x, v, f, x_ref, start, count, index, stripes, colours, A, s, r_cut, f_shift, u_shift, dt, scheme, B, radius
):
    """:func:`~.forces.add_pair_forces` then :func:`_kick_drift` with a whole kick ``dt`` (this step's second
    half-kick and the next step's first), fused stripe by stripe; the max squared displacement.

    The rows must be in the list's order (``order`` the identity, as
    :class:`Dynamics` keeps them). A stripe receives pair forces only from
    itself and the ``colours - 1`` stripes below it (:mod:`.neighbors`),
    and only those read its positions, so once stripe k of the last colour
    has added its pairs, stripes k .. k + colours - 1 are complete (the
    others among them are of earlier colours): the same thread kicks and
    drifts them at once, while their rows are still in its cache, instead of
    in a second pass over all berries (the stripes below the first stripe of
    the last colour go with it). Same arithmetic and order as the two passes:
    the same positions bit for bit, for any number of threads.
    """
    n_stripes = stripes.size - 1
    last = colours - 1
    out = np.zeros(n_stripes + 1)
    for c in range(colours):
        for q in prange((n_stripes - c + colours - 1) // colours):
            k = c + q * colours
            stripe_pair_forces(k, x, start, count, index, None, stripes, A, s, r_cut, f_shift, u_shift, f, None)
            if c == last:
                lo = 0 if k == last else k
                hi = stripes[min(k + colours, n_stripes)]
                out[k] = _kick_drift_rows(x, v, f, x_ref, stripes[lo], hi, dt, dt, scheme, s, B, radius)
    if n_stripes < colours:  # no stripe of the last colour: one pass over all rows
        out[n_stripes] = _kick_drift_rows(x, v, f, x_ref, 0, x.shape[0], dt, dt, scheme, s, B, radius)
    return out.max()


@njit(parallel=True, fastmath=FASTMATH, cache=True)
def _kick(v, f, kick):
    """v += kick f (the last half-kick of a run)."""
    for i in prange(v.shape[0]):
        v[i, 0] += kick * f[i, 0]
        v[i, 1] += kick * f[i, 1]


@njit(cache=True)
def _advance(
    x,
    v,
    f,
    x_ref,
    start,
    count,
    index,
    stripes,
    colours,
    A,
    s,
    r_cut,
    f_shift,
    u_shift,
    B,
    r0,
    r1,
    t_shrink,
    t,
    dt,
    nsteps,
    lim2,
    scheme,
):
    """Up to ``nsteps`` steps in place; the state ends in ``x``, ``v``, ``f`` (rows in the list's order).

    Per step: the pair forces of the half list (float32 pair arithmetic,
    float64 sums; :mod:`.forces`) added to ``f`` (which holds the boom force
    at ``x``), fused with the pass of both half-kicks and the drift, which
    also puts the boom force at the new positions into ``f`` for the next
    step (:func:`_pairs_kick_drift`). Returns (steps completed, stale):
    ``stale`` means the berries drifted beyond the list's range in the next
    step, which still needs its forces (``f`` is left partial) and second half-kick.
    """
    if nsteps == 0:
        return 0, False
    m = _kick_drift(x, v, f, x_ref, 0.5 * dt, dt, scheme, s, B, _boom_at(r0, r1, t_shrink, t + dt))
    done, stale = nsteps, False
    for k in range(nsteps):
        if not m <= lim2:
            done, stale = k, True
            break
        if k == nsteps - 1:
            add_pair_forces(x, start, count, index, None, stripes, colours, A, s, r_cut, f_shift, u_shift, f, None)
            _kick(v, f, 0.5 * dt)
        else:
            radius = _boom_at(r0, r1, t_shrink, t + (k + 2) * dt)
            lists = (start, count, index, stripes, colours)
            m = _pairs_kick_drift(x, v, f, x_ref, *lists, A, s, r_cut, f_shift, u_shift, dt, scheme, B, radius)
    return done, stale


@njit(inline="always", cache=True)
def _boom_at(r0, r1, t_shrink, t):
    """The boom radius R_conf(t) of :class:`~.potentials.Boom` (r0 -> r1 linearly over t_shrink)."""
    return r0 + (r1 - r0) * min(t / t_shrink, 1.0)


class Dynamics:
    """State (x, v, F, t) of N berries under the model, advanced by the schemes above.

    Rows are sorted into the list's cell order at each rebuild (memory
    locality, and the fused step integrates the rows of each stripe);
    ``ids[k]`` is the original index of row k and :meth:`positions` returns
    the original order.

    Parameters
    ----------
    x, v : ndarray, shape (N, 2)
        Initial positions (R) and velocities (R / tau).
    forcefield : ForceField
    boom : Boom
    scheme : {"exp-verlet", "baoab"}
    """

    def __init__(self, x, v, forcefield: ForceField, boom: Boom, scheme="exp-verlet", t0=0.0):
        if scheme not in SCHEMES:
            raise ValueError(f"scheme={scheme!r}: choose one of {sorted(SCHEMES)}")
        self.x = np.array(x, dtype=float, order="C")
        self.v = np.array(v, dtype=float, order="C")
        self.ids = np.arange(len(self.x))
        self.ff, self.boom, self.scheme = forcefield, boom, SCHEMES[scheme]
        self._advance = for_size(len(self.x), _advance, _advance_serial)
        self.t = float(t0)
        self.steps = 0
        self.f = None
        self._check_finite()
        self.rebuild()
        self.f = self.ff.compute(self.x, self.boom.at(self.t))[0]

    # -- state ---------------------------------------------------------------
    def _check_finite(self):
        # a sum is finite exactly when every entry is (or it overflows, at |x| ~ 1e308: no sane state); min and
        # max are NaN with any NaN and allocate nothing; a position past MAX_COORD is no sane state either (the
        # observables square it). Runs after every chunk of steps (at each snapshot)
        inside = self.x.size == 0 or -MAX_COORD < self.x.min() and self.x.max() < MAX_COORD
        if not (math.isfinite(float(self.v.sum())) and inside):
            raise SimulationError(
                f"state became non-finite at t={self.t:.6g} after {self.steps} steps "
                "(time step too large for the stiffness?)"
            )

    def rebuild(self):
        """Rebuild the neighbour list at the current positions (sorting rows into its cell order first)."""
        p = self.ff.nlist.cell_sort(self.x)
        # np.take: ~4x faster than fancy indexing x[p] of (N, 2) rows at N = 1e6
        self.x, self.v, self.ids = (np.take(a, p, axis=0) for a in (self.x, self.v, self.ids))
        if self.f is not None:
            self.f = np.take(self.f, p, axis=0)
        self.ff.nlist.build(self.x, presorted=True)

    def positions(self) -> np.ndarray:
        """Positions in the original order of the berries."""
        out = np.empty_like(self.x)
        out[self.ids] = self.x
        return out

    def velocities(self) -> np.ndarray:
        """Velocities in the original order of the berries."""
        out = np.empty_like(self.v)
        out[self.ids] = self.v
        return out

    # -- fixed step ----------------------------------------------------------
    def run(self, dt: float, nsteps: int) -> None:
        """Advance ``nsteps`` steps of size ``dt`` (compiled; rebuilding the list as needed)."""
        nl, ff, b = self.ff.nlist, self.ff, self.boom
        lim2 = (nl.skin / 2) ** 2
        while nsteps > 0:
            done, stale = self._advance(
                self.x,
                self.v,
                self.f,
                nl.x_ref,
                nl.start,
                nl.count,
                nl.index,
                nl.stripes,
                nl.colours,
                *ff.args,
                b.radius,
                b.r1,
                b.t_shrink,
                self.t,
                dt,
                nsteps,
                lim2,
                self.scheme,
            )
            self.t += done * dt
            self.steps += done
            nsteps -= done
            if stale:
                self._check_finite()
                self.rebuild()
                self.t += dt
                ff.compute(self.x, b.at(self.t), f=self.f)
                self.v += 0.5 * dt * self.f
                self.steps += 1
                nsteps -= 1
        self._check_finite()

    # -- adaptive step doubling ------------------------------------------------
    def try_step(self, h: float, tol: float):
        """One error-controlled step attempt of size ``h``.

        Returns
        -------
        accepted : bool
        h_next : float
            Suggested next step.
        """
        nl = self.ff.nlist
        if nl.displacement2(self.x) > (nl.skin / 4) ** 2:
            self._check_finite()
            self.rebuild()
        saved = (self.x.copy(), self.v.copy(), self.f.copy(), self.t, self.steps)

        def restore():
            self.x[:], self.v[:], self.f[:] = saved[:3]
            self.t, self.steps = saved[3], saved[4]

        ok = self._trial(h, 1)
        coarse = (self.x.copy(), self.v.copy())
        restore()
        ok = ok and self._trial(0.5 * h, 2)
        if not ok:
            restore()
            return False, 0.5 * h
        err = math.sqrt(np.mean((self.x - coarse[0]) ** 2 + (self.v - coarse[1]) ** 2)) / 3.0 / tol
        if not math.isfinite(err):
            restore()
            return False, 0.2 * h
        h_next = h * min(2.0, max(0.2, 0.9 * err ** (-1.0 / 3.0) if err > 0 else 2.0))
        if err > 1.0:
            restore()
            return False, h_next
        self.steps = saved[4] + 1
        return True, h_next

    def _trial(self, dt, nsteps) -> bool:
        nl, ff, b = self.ff.nlist, self.ff, self.boom
        done, stale = self._advance(
            self.x,
            self.v,
            self.f,
            nl.x_ref,
            nl.start,
            nl.count,
            nl.index,
            nl.stripes,
            nl.colours,
            *ff.args,
            b.radius,
            b.r1,
            b.t_shrink,
            self.t,
            dt,
            nsteps,
            (nl.skin / 2) ** 2,
            self.scheme,
        )
        self.t += done * dt
        return not stale


# at the end: a serial build takes its globals as they are when it is made
#: :func:`_advance` without OpenMP regions (:mod:`.serial`): the same positions bit for bit
_advance_serial = serial(
    _advance,
    _kick_drift=serial(_kick_drift),
    _kick=serial(_kick),
    add_pair_forces=add_pair_forces_serial,
    _pairs_kick_drift=serial(_pairs_kick_drift),
)
