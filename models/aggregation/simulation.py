"""The simulation driver: initial state, integration, observables along the run.

:func:`simulate` integrates the paper's dimensionless aggregation model
x_i'' + x_i' = -sum_j grad U(|x_i - x_j|) - grad U_conf(|x_i|) (lengths in R,
time in tau; :mod:`.potentials`) from given positions and returns a
:class:`SimulationResult`. No file I/O here: the CLI writes the files.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .forces import ForceField
from .integrators import SCHEMES, Dynamics, SimulationError, threads_for
from .observables import area_fraction, close_pairs, closest_distance, clusters, escaped, kinetic_energy, psi6
from .potentials import Boom, Model

#: integrator names accepted by :func:`simulate`
INTEGRATORS = (*SCHEMES, "adaptive")


@dataclass
class SimulationResult:
    """Outcome of :func:`simulate` (arrays in the berries' initial order).

    Attributes
    ----------
    positions, velocities : ndarray, shape (N, 2)
        Final state (R, R / tau).
    t : float
        Final time (tau).
    steps : int
        Accepted time steps.
    dt : float
        Fixed step, or the mean accepted step of the adaptive mode.
    wall_s : float
        Wall time of the integration (excluding observables).
    particle_steps_per_s : float
        N * steps / wall_s.
    energy_final : float
        Kinetic + potential energy at the end.
    series : dict of ndarray
        Observables at each observation time: ``t``, ``boom_radius``,
        ``area_fraction`` (of the berries inside the boom), ``escaped``
        (fraction outside it), ``kinetic``, ``potential``, ``energy``,
        ``n_clusters``, ``largest_cluster``, ``psi6``.
    snapshot_t, snapshots : ndarray
        Times and positions (K, N, 2) of the saved frames.
    cluster_sizes : ndarray
        Sizes of the clusters at the end.
    """

    positions: np.ndarray
    velocities: np.ndarray
    t: float
    steps: int
    dt: float
    wall_s: float
    particle_steps_per_s: float
    energy_final: float
    series: dict = field(default_factory=dict)
    snapshot_t: np.ndarray = None
    snapshots: np.ndarray = None
    cluster_sizes: np.ndarray = None
    neighbor_builds: int = 0
    rejected_steps: int = 0


def simulate(
    positions,
    t_end: float,
    boom: Boom,
    model: Model = Model(),
    dt: float | None = None,
    integrator: str = "exp-verlet",
    tol: float = 1e-6,
    skin: float = 0.5,
    cell_size: float | None = None,
    velocities=None,
    observe_every: float | None = None,
    save_every: float | None = None,
    cluster_delta: float = 0.1,
    energy_rtol: float = 1e-9,
    progress: Callable[[float], None] | None = None,
    max_steps: float = math.inf,
) -> SimulationResult:
    """Integrate the aggregation model from ``positions`` to time ``t_end``.

    Parameters
    ----------
    positions : array_like, shape (N, 2)
        Initial berry centres (R).
    t_end : float
        Duration (tau).
    boom : Boom
        Boom radius schedule.
    model : Model
        A, Bo, B and the cut's force tolerance.
    dt : float, optional
        Fixed time step (adjusted down so a whole number of steps ends at
        ``t_end``); default :meth:`Model.stable_dt` at the closest initial
        contact. For ``integrator="adaptive"`` the first trial step.
    integrator : {"exp-verlet", "baoab", "adaptive"}
        The adaptive mode is step-doubled exp-verlet with absolute tolerance ``tol``.
    tol : float
        Adaptive mode: RMS local error allowed per step in (x, v) (R, R / tau).
    skin, cell_size : float
        Neighbour list parameters (results independent of them to round-off).
    velocities : array_like, shape (N, 2), optional
        Initial velocities (default rest).
    observe_every : float, optional
        Time between observations (default t_end / 100; 0 or inf: start and end only).
    save_every : float, optional
        Time between saved snapshots (default: none but start and end).
    cluster_delta : float
        Contact distance 2 + delta for clusters.
    energy_rtol : float
        With the boom fixed, an energy rise above energy_rtol N (A + B)
        between observations raises :class:`SimulationError`.
    progress : callable, optional
        Called with the current time after each chunk of steps.
    max_steps : float
        Adaptive mode: the most step attempts (accepted and rejected) before the run is given up with
        :class:`SimulationError` (its step count is not known in advance, unlike a fixed step's t_end / dt).

    Raises
    ------
    SimulationError
        If the state goes non-finite or the energy rises with a fixed boom.
    ValueError
        For bad arguments.
    """
    x0 = np.array(positions, dtype=float, ndmin=2)
    if x0.ndim != 2 or x0.shape[1] != 2 or len(x0) == 0:
        raise ValueError(f"positions must have shape (N, 2), got {x0.shape}")
    if not np.isfinite(x0).all():
        raise ValueError("positions must be finite")
    if integrator not in INTEGRATORS:
        raise ValueError(f"integrator={integrator!r}: choose one of {INTEGRATORS}")
    if not (t_end >= 0 and math.isfinite(t_end)):
        raise ValueError(f"t_end={t_end} must be finite and non-negative")
    with threads_for(len(x0)):
        return _simulate(
            x0,
            t_end,
            boom,
            model,
            dt,
            integrator,
            tol,
            skin,
            cell_size,
            velocities,
            observe_every,
            save_every,
            cluster_delta,
            energy_rtol,
            progress,
            max_steps,
        )


def _simulate(
    x0,
    t_end,
    boom,
    model,
    dt,
    integrator,
    tol,
    skin,
    cell_size,
    velocities,
    observe_every,
    save_every,
    cluster_delta,
    energy_rtol,
    progress,
    max_steps,
) -> SimulationResult:
    n = len(x0)
    v0 = np.zeros_like(x0) if velocities is None else np.array(velocities, dtype=float)
    ff = ForceField(model, skin, cell_size)
    dyn = Dynamics(x0, v0, ff, boom, "exp-verlet" if integrator == "adaptive" else integrator)
    if dt is None:
        dt = model.stable_dt(closest_distance(x0))
    if not dt > 0:
        raise ValueError(f"dt={dt} must be positive")
    every = t_end / 100 if observe_every is None else observe_every
    if integrator == "adaptive":
        obs_times, save_times = _grid(t_end, every), _grid(t_end, save_every)
    else:  # a whole number of equal steps; events on step boundaries
        total = max(1, math.ceil(t_end / dt - 1e-9)) if t_end > 0 else 0
        dt = t_end / total if total else dt
        obs_times, save_times = (_grid(total, None if e is None else e / dt, dt) for e in (every, save_every))

    series = {k: [] for k in SERIES}
    snaps_t, snaps = [], []
    wall = 0.0
    energy_slack = energy_rtol * n * (model.A + model.B)

    def observe():  # on the dynamics' own (cell-sorted) rows and list: the observables do not depend on order
        row = measure(dyn.x, dyn.v, dyn.t, boom, model, cluster_delta, ff)
        if series["t"] and boom.fixed_after(series["t"][-1]) and row["energy"] > series["energy"][-1] + energy_slack:
            raise SimulationError(
                f"energy rose from {series['energy'][-1]:.10g} to {row['energy']:.10g} "
                f"between t={series['t'][-1]:.6g} and t={dyn.t:.6g} with a fixed boom "
                "(time step too large?)"
            )
        for k in SERIES:
            series[k].append(row[k])

    adaptive = _Adaptive(dyn, dt, tol, max_steps) if integrator == "adaptive" else None
    obs_times, save_times = set(obs_times), set(save_times)  # membership tests at every event
    rows = []  # the row order (ids) of each snapshot: frames are put in the initial order once, at the end
    for target in sorted(obs_times | save_times):
        t_start = time.perf_counter()
        if adaptive:
            adaptive.advance_to(target)
        else:
            dyn.run(dt, round((target - dyn.t) / dt))
            dyn.t = target  # remove the round-off of repeated additions
        wall += time.perf_counter() - t_start
        if target in obs_times:
            observe()
        if target in save_times:
            snaps_t.append(dyn.t)
            snaps.append(dyn.x.copy())
            rows.append(dyn.ids)  # a rebuild replaces ids (never edits it): kept without a copy
        if progress is not None:
            progress(dyn.t)
    if adaptive and dyn.steps:
        dt = t_end / dyn.steps
    return SimulationResult(
        positions=dyn.positions(),
        velocities=dyn.velocities(),
        t=dyn.t,
        steps=dyn.steps,
        dt=float(dt),
        wall_s=wall,
        particle_steps_per_s=n * dyn.steps / wall if wall > 0 else float("nan"),
        energy_final=series["energy"][-1],
        series={k: np.asarray(v) for k, v in series.items()},
        snapshot_t=np.asarray(snaps_t),
        snapshots=_in_initial_order(snaps, rows),
        cluster_sizes=clusters(dyn.positions(), cluster_delta)[1],
        neighbor_builds=ff.nlist.builds,
        rejected_steps=adaptive.rejected if adaptive else 0,
    )


class _Adaptive:
    """Step-doubling controller driving :meth:`Dynamics.try_step` to given times."""

    def __init__(self, dyn: Dynamics, h: float, tol: float, max_steps: float = math.inf):
        if not tol > 0:
            raise ValueError(f"tol={tol} must be positive")
        self.dyn, self.h, self.tol, self.rejected, self.max_steps = dyn, h, tol, 0, max_steps

    def advance_to(self, target: float) -> None:
        dyn = self.dyn
        while target - dyn.t > 1e-12 * max(1.0, target):
            h_try = min(self.h, target - dyn.t)
            ok, h_next = dyn.try_step(h_try, self.tol)
            self.rejected += not ok
            # a step shortened to hit ``target`` does not shrink the controller's step
            self.h = max(h_next, self.h) if ok and h_try < self.h else h_next
            if self.h < 1e-12:
                raise SimulationError(f"adaptive step fell below 1e-12 at t={dyn.t:.6g}")
            if dyn.steps + self.rejected >= self.max_steps:
                raise SimulationError(
                    f"the adaptive run took {self.max_steps:.3g} steps by t={dyn.t:.6g} of {target:.6g} and was stopped"
                )
        dyn.t = target


#: observables recorded along a run, in column order
SERIES = (
    "t",
    "boom_radius",
    "area_fraction",
    "escaped",
    "kinetic",
    "potential",
    "energy",
    "n_clusters",
    "largest_cluster",
    "psi6",
)


def measure(
    x, v, t, boom: Boom, model: Model, cluster_delta: float = 0.1, forcefield: ForceField | None = None
) -> dict:
    """The :data:`SERIES` observables of one state (positions x, velocities v at time t).

    Energies are the model's kinetic sum |v|^2 / 2 and force-shifted potential
    energy; clusters and psi_6 use the contact distance 2 + ``cluster_delta``.
    ``escaped`` is the fraction of berries outside the boom (:func:`.observables.escaped`) and
    ``area_fraction`` counts only those inside: a boom that leaks shows it in both.
    """
    ff = ForceField(model) if forcefield is None else forcefield
    x = np.ascontiguousarray(x, dtype=float)
    radius = float(boom.at(t))
    out = escaped(x, radius)
    kin = kinetic_energy(v)
    pot = ff.energy(x, radius)  # leaves ff's list valid at x
    contact = 2.0 + cluster_delta
    pairs = ff.nlist.pairs_within(x, contact) if contact <= ff.nlist.r_cut else close_pairs(x, contact)
    sizes = clusters(x, cluster_delta, pairs)[1]
    return {
        "t": float(t),
        "boom_radius": radius,
        "area_fraction": float(area_fraction(len(x) - out, radius)),
        "escaped": out / len(x),
        "kinetic": kin,
        "potential": pot,
        "energy": kin + pot,
        "n_clusters": len(sizes),
        "largest_cluster": int(sizes.max()),
        "psi6": psi6(x, contact, pairs)[1],
    }


def _in_initial_order(frames: list, rows: list) -> np.ndarray:
    """Frames of the dynamics' rows, shape (K, N, 2), with frame k's row j moved to berry ``rows[k][j]``."""
    x = np.asarray(frames)
    if not len(frames):
        return x
    out = np.empty_like(x)
    out[np.arange(len(x))[:, None], np.asarray(rows)] = x
    return out


def _grid(end, every, unit=None):
    """Event times 0, every, 2 every, ..., end (only 0 and end if ``every`` is None, 0 or inf).

    With ``unit`` (the fixed step), ``end`` and ``every`` count steps: event i
    falls on the whole step nearest i ``every`` (at least one step apart) and
    is returned as a time ``k * unit``; so 50 tau events of a 200 tau run are
    4 intervals, whatever the step, never a fifth one a step before the end.
    """
    if every is None or not (every > 0 and math.isfinite(every)):
        return sorted(float(m) * (1.0 if unit is None else unit) for m in {0, end})
    count = int(math.floor(end / every + 1e-9))
    if unit is None:
        marks = {*(i * every for i in range(count + 1)), end}
    else:
        marks = {*(round(i * max(1.0, every)) for i in range(min(count, end) + 1)), end}
    return sorted(float(m) * (1.0 if unit is None else unit) for m in marks)
