"""Cluster scenes: the video against the aggregation model, and the fit of A, Bo and tau.

The model (:mod:`models.aggregation`) is integrated forward from the
video's own first frame: the berries' centres there (units of R, origin at
the boom's centre), at rest, inside the boom measured in the video (its
radius in R, and its linear shrink when the video shows one). Video time
maps to model time as t = (t_s - t_s,0) / tau.

The distance between video and simulation is the mean squared distance
between each berry's tracked centre and its simulated centre over all
frames,

    C(A, Bo, tau) = < rho(|x_video,i(t_k) - x_sim,i((t_k - t_0) / tau; A, Bo)|^2) >_{i,k}   (R^2),

with the soft-L1 loss rho(d^2) = 2 f^2 (sqrt(1 + d^2 / f^2) - 1), f = 0.1 R
(quadratic for small distances, linear for a berry lost or misplaced in
a frame, so that one such frame does not pull the fit). C uses the tracks'
identities; the simulated g(r) and cluster
statistics are compared with the video's side by side. The fit has two
steps:

1. a sweep over a grid of (A, Bo), one simulation per point run to
   (t_end - t_0) / tau_min with dense snapshots (at :data:`SWEEP_DT_SCALE`
   times the fit's time step), so that C can be evaluated
   for every tau of :data:`TAU_GRID_S` by interpolation in time; the
   landscape is min over tau of C. The sweep's simulations come from the
   Snakemake jobs of ``rules/cluster.smk`` (``cranberry simulate`` into
   ``<out>/sweep/<point>/``, from the setup ``<out>/sim/init.csv``,
   ``<out>/sim/args.txt`` that the track stage writes), whose grid is
   config/config.yaml's and is read from their table ``<out>/sweep/sweep.csv``;
   without that table (a standalone ``cranberry analyze``) the grid
   :data:`DEFAULT_SWEEP_A` x :data:`DEFAULT_SWEEP_BOND` is simulated here.
   With a shrinking boom the shrink time in model units depends on tau; the
   sweep then uses tau at the middle of the grid, and step 2 is exact.
2. robust least squares (scipy.optimize.least_squares with the same soft-L1 loss
   on the residual vector x_video - x_sim, a new simulation per
   evaluation) from the best grid point, first on the first third of the
   video (there the cost has one basin around the grid point; over the
   whole video small errors of the first frame's centres grow as the
   berries collide, and the cost has local minima), then on all of it.
   The statistical errors come from the cluster-robust (sandwich)
   covariance with the berries as clusters (:func:`_clustered_errors`):
   a berry's residuals in successive frames are strongly correlated,
   berries are close to independent. Three systematic errors are added in
   quadrature (each kept in ``fit.json`` and ``measurement.json`` as
   ``<key>_stat_err``, ``_horizon_err``, ``_boom_err``, ``_x0_err``; a fourth,
   ``_scale_err``, where a given ``cranberry.radius_m`` puts the scale's error
   into the unit R: :func:`fit_parameters`):
   half the difference between the two stages' values (how much the answer
   depends on the horizon); half the difference of whole-video refits with
   the boom's radius moved by +- its uncertainty (below; a raft pressed
   against the boom makes A and tau very sensitive to it); and the spread
   of :data:`X0_REFITS` repeats of the two stages from first-frame centres
   perturbed by their localisation error, read off the residuals one frame
   later (those errors are common to all berries' residuals once berries
   collide, so the berry-clustered covariance misses them). The refits
   stop at the looser tolerance :data:`REFIT_TOL`, the fit itself at
   :data:`SOLVER`'s; the first-frame refits simulate with a time step
   :data:`REFIT_DT_SCALE` times the fit's (their error is the spread of the
   refits, in which the coarser step's common shift of the minimum cancels). On the foreign
   renderer's scenes (``tests/foreign_pile_cluster.py``, seeds 0-9) the
   boom term is the largest: its edge is read 0.4-0.7 px outside the truth
   (within its error), and on seed 3 the fit with the true radius gives
   A = 1.89 against 1.41 with the measured one (truth 1.78): the old
   errors missed it by 4.6-17 sd.

The boom radius is the ramp fit's r0 (:func:`~pipeline.kinds.cluster.measure.boom_schedule`);
its uncertainty is sqrt(s^2 / K + s_edge^2), s the per-frame scatter about the
fit over K frames and s_edge = :data:`BOOM_EDGE_SYST_PX` the systematic
uncertainty of where the ring's edge lies, which no number of frames averages
away; the area fraction N / r0^2 carries 2 r0_err / r0 of it.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.spatial import cKDTree

from models.aggregation import Boom, Model, SimulationError, closest_distance, simulate
from pipeline._shared.annotate import ANNOTATED
from pipeline._shared.numerics import robust_sigma
from pipeline.core.detections import Detections
from pipeline.core.errors import CranberryError
from pipeline.core.kind import Analysis
from pipeline.core.media import Media
from pipeline.core.scene import Scene
from pipeline.kinds.cluster import SIM_DIR, SWEEP_DIR
from pipeline.kinds.cluster.annotate import annotated_video
from pipeline.kinds.cluster.measure import (
    ClusterMeasurement,
    boom_schedule,
    frame_observables,
    g_of_r,
    given_boom,
    measure,
    model_radius_px,
    model_radius_rel_err,
)

#: the (A, Bo) grid of a fit without a Snakemake sweep (no ``sweep/sweep.csv``); config/config.yaml's
#: ``cluster: sweep:`` holds the same values, so both ways of running give the same numbers
DEFAULT_SWEEP_A = tuple(float(a) for a in np.geomspace(0.3, 3.0, 5).round(4))
DEFAULT_SWEEP_BOND = tuple(float(b) for b in np.geomspace(3.0, 30.0, 5).round(4))
TAU_GRID_S = tuple(float(t) for t in np.geomspace(0.1, 3.0, 41))
#: longest model time a fit simulates (tau): a video of up to 1000 s at the shortest tau
MAX_MODEL_TIME = 1e4
BOOM_B = 10.0  # boom strength (model default; not fitted)
SNAPSHOTS_PER_FRAME = 2  # sweep snapshots per frame interval at the largest tau
SHORT_FRACTION = 1 / 3  # of the frames, for the first stage of the least squares
X0_REFITS = 6  # refits from perturbed first-frame centres (the first frame's error)
ROBUST_SCALE = 0.1  # R: distances beyond this (a lost or misplaced berry) count linearly
#: px: systematic uncertainty of the boom's inner edge, the same in every frame and on every ray (where an
#: anti-aliased, shaded or outlined tube edge lies between its two colours; 0.1-0.4 px on the project's
#: renderings, up to 0.7 px on outlined rings), added in quadrature to the frames' statistical error. It is
#: not read off the data: the detector's two edge estimators on the same rays (steepest point, two-level
#: crossing) differ by 0.25-0.35 px both on this project's renders (radius within 0.1 px of the truth) and on
#: tests/foreign_pile_cluster.py's outlined tubes (seeds 0, 3, 6: 0.46-0.68 px outside it), and a common shift
#: of the edge leaves no scatter about the circle, so neither tells a clean edge from an offset one
BOOM_EDGE_SYST_PX = 0.5


@dataclass
class SimSetup:
    """What the simulation needs from the video (model units R, times in video seconds)."""

    x0: np.ndarray  # (N, 2) first-frame centres, R
    t_s: np.ndarray  # frame times relative to the first frame, s
    r0: float  # boom radius at the first frame, R
    r1: float | None  # final radius of a shrinking boom, R
    shrink_s: float | None  # shrink duration, s
    dt_scale: float = 1.0  # time step of the runs in units of Model.stable_dt at the first frame's closest pair

    def boom(self, tau: float) -> Boom:
        if self.r1 is None:
            return Boom(self.r0)
        return Boom(self.r0, self.r1, self.shrink_s / tau)

    def sweep_tau(self) -> float:
        """tau of the sweep's simulations when the boom shrinks (geometric middle of the grid)."""
        return math.sqrt(TAU_GRID_S[0] * TAU_GRID_S[-1])

    def sweep_run(self) -> tuple[float, float]:
        """(t_end, save_every) of a sweep simulation in model time."""
        if self.r1 is None:
            t_end = self.t_s[-1] / TAU_GRID_S[0]
            every = float(np.min(np.diff(self.t_s))) / TAU_GRID_S[-1] / SNAPSHOTS_PER_FRAME
        else:
            tau = self.sweep_tau()
            t_end, every = self.t_s[-1] / tau, float(np.min(np.diff(self.t_s))) / tau / SNAPSHOTS_PER_FRAME
        return float(t_end), float(every)


def setup_from(scene: Scene, detections: Detections) -> SimSetup:
    """First-frame centres and boom schedule in model units, from the detections (and scene.yaml's boom radius)."""
    table = given_boom(scene, detections)
    radius_px = model_radius_px(scene, table)
    boom = table.groupby("frame", sort=True).first()
    first = table[table["frame"] == boom.index[0]]
    x0 = np.column_stack(
        [(first["x_px"] - first["boom_cx_px"]) / radius_px, (first["y_px"] - first["boom_cy_px"]) / radius_px]
    )
    t = boom["t_s"].to_numpy() - float(boom["t_s"].iloc[0])
    if t.size < 3:
        raise CranberryError("fewer than 3 frames: no dynamics to compare with the model", scene.media)
    if not t[-1] / TAU_GRID_S[0] <= MAX_MODEL_TIME:  # the sweep simulates the video at the shortest tau
        raise CranberryError(
            f"the video spans {t[-1]:.3g} s, {t[-1] / TAU_GRID_S[0]:.3g} model times at the shortest tau "
            f"{TAU_GRID_S[0]:g} s: more than the {MAX_MODEL_TIME:g} the fit simulates (check frame_rate)",
            scene.yaml_path if scene.frame_rate is not None else scene.media,
        )
    r0, r1, ts, _ = boom_schedule(t, boom["boom_r_px"].to_numpy() / radius_px)
    return SimSetup(x0, t, r0, r1, ts)


def setup_outputs(setup: SimSetup) -> dict:
    """The sweep runs' start, as track-step outputs: ``sim/init.csv`` (x, y in R) and ``sim/args.txt``.

    ``args.txt`` holds the ``cranberry simulate`` options of a sweep run
    other than ``--init`` (the rule passes ``sim/init.csv``) and the point's
    ``--A``/``--bond``.
    """
    t_end, every = setup.sweep_run()
    args = [
        f"--boom-radius {setup.r0!r}",
        f"--t-end {t_end!r}",
        f"--save-every {every!r}",
        f"--B {BOOM_B!r}",
        f"--dt-scale {SWEEP_DT_SCALE!r}",
        "--observe-every 0",
        "--quiet",
    ]
    if setup.r1 is not None:
        args.append(f"--boom-final {setup.r1!r} --shrink-time {setup.shrink_s / setup.sweep_tau()!r}")
    return {
        f"{SIM_DIR}/init.csv": pd.DataFrame(setup.x0, columns=["x", "y"]),
        f"{SIM_DIR}/args.txt": " ".join(args) + "\n",
    }


def video_positions(m: ClusterMeasurement, setup: SimSetup) -> np.ndarray:
    """(frames, N, 2) tracked centres (R) of the first-frame berries, NaN where a track is missing."""
    frames = np.sort(m.tracks["frame"].unique())
    first = m.tracks[m.tracks["frame"] == frames[0]]
    _, idx = cKDTree(first[["x_R", "y_R"]].to_numpy()).query(setup.x0)
    ids = first["particle"].to_numpy()[idx]
    wide = m.tracks[m.tracks["particle"].isin(ids)].pivot_table(
        index="frame", columns="particle", values=["x_R", "y_R"]
    )
    wide = wide.reindex(frames)
    return np.stack([wide["x_R"][ids].to_numpy(), wide["y_R"][ids].to_numpy()], axis=2)


def interpolate(sim_t: np.ndarray, sim_x: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Snapshots (K, N, 2) at times ``sim_t`` linearly interpolated to times ``t`` (clipped to the run)."""
    t = np.clip(t, sim_t[0], sim_t[-1])
    j = np.clip(np.searchsorted(sim_t, t, side="right") - 1, 0, len(sim_t) - 2)
    w = ((t - sim_t[j]) / np.maximum(sim_t[j + 1] - sim_t[j], 1e-300))[:, None, None]
    return (1 - w) * sim_x[j] + w * sim_x[j + 1]


def robust_square(d2: np.ndarray) -> np.ndarray:
    """Soft-L1 loss 2 f^2 (sqrt(1 + d^2 / f^2) - 1) of squared distances d^2 (R^2): d^2 for d << f, ~2 f d beyond."""
    return 2.0 * ROBUST_SCALE**2 * (np.sqrt(1.0 + d2 / ROBUST_SCALE**2) - 1.0)


def trajectory_cost(sim_t: np.ndarray, sim_x: np.ndarray, video: np.ndarray, t_s: np.ndarray, tau: float) -> float:
    """C of the module docstring for one simulation and one tau (R^2)."""
    d = interpolate(sim_t, sim_x, t_s / tau) - video
    return float(np.nanmean(robust_square(np.sum(d * d, axis=2))))


def run_model(
    setup: SimSetup, A: float, bond: float, tau: float, t_end: float | None = None, every: float | None = None
):
    """Simulate the setup (model time ``t_end``, snapshots every ``every``; default: the video's frames).

    The time step is ``setup.dt_scale`` times :meth:`~models.aggregation.Model.stable_dt` at the first
    frame's closest pair (omega_max dt = 0.2 at scale 1, the stability limit is 2).
    """
    t_end = setup.t_s[-1] / tau if t_end is None else t_end
    every = float(np.min(np.diff(setup.t_s))) / tau if every is None else every
    model = Model(A=A, bond=bond, B=BOOM_B)
    return simulate(
        setup.x0,
        t_end=t_end,
        boom=setup.boom(tau),
        model=model,
        dt=setup.dt_scale * model.stable_dt(closest_distance(setup.x0)),
        save_every=every,
        observe_every=0,
    )


def sweep_grid(out_dir: Path) -> list[tuple[float, float, Path | None]]:
    """The sweep's (A, Bo, trajectory file) points, in grid order.

    The rows (``point``, ``A``, ``bond``) of ``<out>/sweep/sweep.csv`` when
    the Snakemake sweep collected it, with ``<out>/sweep/<point>/trajectory.npz``;
    else :data:`DEFAULT_SWEEP_A` x :data:`DEFAULT_SWEEP_BOND` with no file
    (simulated here).
    """
    table = Path(out_dir) / SWEEP_DIR / "sweep.csv"
    if not table.is_file():
        return [(a, b, None) for a in DEFAULT_SWEEP_A for b in DEFAULT_SWEEP_BOND]
    with open(table, newline="") as f:  # float() of the text: A, bond exactly as the runs had them
        return [
            (float(row["A"]), float(row["bond"]), table.parent / row["point"] / "trajectory.npz")
            for row in csv.DictReader(f)
        ]


def sweep_landscape(setup: SimSetup, video: np.ndarray, out_dir: Path, bar=None) -> pd.DataFrame:
    """Cost of every (A, Bo) point of :func:`sweep_grid`, minimised over tau: columns A, bond, tau_s, cost.

    A point's trajectory is read from its file when there is one, else it is simulated here (in
    memory: ``out_dir`` is only read); ``bar`` (a tqdm bar, or None) counts the points.
    """
    rows = []
    t_end, every = setup.sweep_run()
    taus = np.array(TAU_GRID_S) if setup.r1 is None else np.array([setup.sweep_tau()])
    for a, b, path in sweep_grid(out_dir):
        if path is not None and path.is_file():
            with np.load(path) as z:
                sim_t, sim_x = z["t"], z["x"]
        else:
            try:
                res = run_model(replace(setup, dt_scale=SWEEP_DT_SCALE), a, b, 1.0, t_end, every)
            except SimulationError:
                rows.append({"A": a, "bond": b, "tau_s": np.nan, "cost": np.inf})
                continue
            sim_t, sim_x = res.snapshot_t, res.snapshots
        costs = [trajectory_cost(sim_t, sim_x, video, setup.t_s, tau) for tau in taus]
        k = int(np.argmin(costs))
        rows.append({"A": a, "bond": b, "tau_s": float(taus[k]), "cost": float(costs[k])})
        if bar is not None:
            bar.update()
    return pd.DataFrame(rows)


def fit_parameters(
    setup: SimSetup, video: np.ndarray, start: dict, boom_err: float = 0.0, unit_rel_err: float = 0.0, bar=None
) -> dict:
    """Robust least-squares A, Bo, tau from ``start`` (step 2 of the module docstring), in two stages.

    First on the first third of the frames (at least 5), where the
    simulated and the filmed trajectories have not yet drifted apart and the
    cost has a single basin around the grid point, then on all frames from
    that result.

    ``boom_err`` (R) is the uncertainty of the boom's radius (mostly the
    systematic one of where its inner edge lies): the whole-video fit is
    repeated with the boom (both radii of a shrinking one) larger and smaller
    by it, and half the difference of those two answers is the boom's
    systematic error of each parameter (``<key>_boom_err``), added in
    quadrature. The model's berries are pressed against the boom in a dense
    raft, so A and tau move by a lot per R of boom radius (e.g. dA / dr0 ~ -10
    per R on a 53-berry raft at area fraction 0.52): a 0.5 px edge error moves
    A by more than the berries' scatter does.

    ``unit_rel_err`` is the relative error of the unit R in pixels (the scale's, when scene.yaml gives
    ``cranberry.radius_m``: :func:`~pipeline.kinds.cluster.measure.model_radius_rel_err`). R_px
    (1 + e) divides every length in R, the first frame's centres, the boom's radii and the video's
    centres, by 1 + e: the same raft with its berries closer to contact or further from it, which the
    model reads as another A and Bo, and whose speeds in R/s change too, so tau_s in s moves as well
    although no length enters its unit (with the berries' own radius as R no length's scale enters at all).
    The whole-video fit is repeated with the lengths divided by 1 +- e, and half the difference of the
    answers is ``<key>_scale_err``, added in quadrature.

    ``simulations`` in the answer counts the model runs of the whole fit; ``bar`` (a tqdm bar, or None)
    is moved on by each.
    """
    m = max(5, int(round(SHORT_FRACTION * len(setup.t_s))))
    tally = {"simulations": 0, "bar": bar}
    full_problem = _Problem(setup, video, tally)
    if m >= len(setup.t_s):
        short = None
        fit = full_problem.solve(start)
    else:
        short = _Problem(replace(setup, t_s=setup.t_s[:m]), video[:m], tally).solve(start)
        fit = full_problem.solve(short)
    best = np.array([fit[k] for k in PARAMETERS])
    stat_err = _clustered_errors(full_problem.residual, best, full_problem.berry)
    x0_sd, x0_refits = _x0_spread(setup, video, start if short is None else short, fit, m, tally)
    r1 = setup.r1

    def boom_moved(sign):  # both radii of a shrinking boom larger (+) or smaller (-) by boom_err
        return replace(setup, r0=setup.r0 + sign * boom_err, r1=None if r1 is None else r1 + sign * boom_err), video

    def lengths_divided(sign):  # every length in R divided by 1 +- unit_rel_err
        q = 1.0 / (1.0 + sign * unit_rel_err)
        return replace(setup, x0=setup.x0 * q, r0=setup.r0 * q, r1=None if r1 is None else r1 * q), video * q

    boom = _refit_spread(fit, tally, boom_err, boom_moved)
    unit = _refit_spread(fit, tally, unit_rel_err, lengths_divided)
    for key, stat in zip(PARAMETERS, stat_err):
        stat = float(stat)
        horizon = 0.0 if short is None else 0.5 * abs(fit[key] - short[key])
        fit[f"{key}_stat_err"] = stat
        fit[f"{key}_horizon_err"] = horizon
        fit[f"{key}_boom_err"] = boom[key]
        fit[f"{key}_x0_err"] = x0_refits.get(key, 0.0)
        fit[f"{key}_scale_err"] = unit[key]
        fit[f"{key}_err"] = math.sqrt(
            stat**2 + horizon**2 + boom[key] ** 2 + fit[f"{key}_x0_err"] ** 2 + unit[key] ** 2
        )
    fit["boom_radius_err_R"] = float(boom_err)
    fit["unit_rel_err"] = float(unit_rel_err)
    fit["x0_localisation_R"] = float(x0_sd)
    fit["simulations"] = tally["simulations"]
    return fit


def _refit_spread(fit: dict, tally: dict, err: float, changed) -> dict:
    """Half the difference of the whole-video refits from ``fit`` at ``changed(+1)`` and ``changed(-1)``, by parameter.

    ``changed(sign)`` returns the (setup, video) with the input moved by +- ``err``; no refit (zeros) when
    ``err`` is 0.
    """
    if not err > 0:
        return dict.fromkeys(PARAMETERS, 0.0)
    plus, minus = (_Problem(*changed(sign), tally).solve(fit, REFIT_TOL) for sign in (1.0, -1.0))
    return {key: 0.5 * abs(plus[key] - minus[key]) for key in PARAMETERS}


def _x0_spread(setup: SimSetup, video: np.ndarray, start: dict, fit: dict, m: int, tally: dict) -> tuple[float, dict]:
    """The first frame's localisation error (R) and the spread of A, Bo, tau it causes.

    The simulation starts from the measured first-frame centres, whose
    errors grow as berries collide (the dynamics of a raft is chaotic) and
    are common to every berry's residuals, which the berry-clustered
    covariance cannot see. The localisation error per coordinate is read off
    the fit's residuals one frame later, where the model has barely moved
    the berries: r = (first-frame error carried one frame) - (that frame's
    error), so sigma = 1.4826 MAD(r) / sqrt(2) (:func:`robust_sigma`; a
    common shift of all centres does not count). The whole two-stage
    estimator is repeated :data:`X0_REFITS` times (from the first stage's
    answer, which is close: few evaluations) from first-frame centres displaced by
    N(0, sigma^2) per coordinate (fixed seed), and the standard deviation
    of the answers is the error of each parameter from the first frame.
    ``tally`` counts the simulations.
    """
    if X0_REFITS < 2 or len(setup.t_s) < 2:
        return 0.0, {}
    try:
        res = run_model(setup, fit["A"], fit["bond"], fit["tau_s"])
    except SimulationError:
        return 0.0, {}
    sim = interpolate(res.snapshot_t, res.snapshots, setup.t_s[1:2] / fit["tau_s"])[0]
    r = (sim - video[1]).ravel()
    r = r[np.isfinite(r)]
    if r.size < 4:
        return 0.0, {}
    sigma = robust_sigma(r) / math.sqrt(2.0)
    if not sigma > 0:
        return 0.0, {}
    rng = np.random.default_rng(0)
    values = {k: [] for k in PARAMETERS}
    for _ in range(X0_REFITS):
        moved = replace(setup, x0=setup.x0 + rng.normal(0.0, sigma, setup.x0.shape), dt_scale=REFIT_DT_SCALE)
        one = start
        if m < len(setup.t_s):
            one = _Problem(replace(moved, t_s=setup.t_s[:m]), video[:m], tally).solve(start, REFIT_TOL)
        one = _Problem(moved, video, tally).solve(one, REFIT_TOL)
        for k in values:
            values[k].append(one[k])
    return sigma, {k: float(np.std(v, ddof=1)) for k, v in values.items()}


#: the fitted parameters (``tau_s`` in s), and their bounds in the least squares
PARAMETERS = ("A", "bond", "tau_s")
LOWER, UPPER = (0.02, 0.5, 0.01), (50.0, 200.0, 30.0)
#: a fitted value within this relative distance of a bound (:data:`LOWER`, :data:`UPPER`) has run into it
AT_BOUND_REL = 1e-3


def undetermined(fit: dict) -> list[str]:
    """A warning (or none) naming the fitted parameters the video does not determine.

    A parameter that ran into a bound of the least squares (within
    :data:`AT_BOUND_REL` of it) is not measured: the model's best account
    of motion it cannot produce (berries drifting together, or barely
    moving) sits at the edge of the box it was allowed. One whose standard
    error exceeds its value is barely measured. The values and errors stay
    in measurement.json as they are; the warning says what they are worth.
    """
    at_bound, barely = [], []
    for k, lo, hi in zip(PARAMETERS, LOWER, UPPER):
        value, err = fit[k], fit[f"{k}_err"]
        bound = lo if abs(value - lo) <= AT_BOUND_REL * lo else hi if abs(hi - value) <= AT_BOUND_REL * hi else None
        if bound is not None:
            at_bound.append(f"{k} = {value:.4g} +- {err:.3g} at its bound {bound:g}")
        elif not err < abs(value):
            barely.append(f"{k} = {value:.4g} +- {err:.3g}")
    if at_bound:
        rest = f"; {' and '.join(barely)} with {_larger(barely)}" if barely else ""
        return [
            f"the video does not determine the model: the fit ran into its bounds ({', '.join(at_bound)}){rest}; "
            "berries drifting together or barely moving show too little of the attraction the model fits"
        ]
    if barely:
        return [f"the video barely determines the model: {' and '.join(barely)}, {_larger(barely)}"]
    return []


def _larger(items: list) -> str:
    """The warning's closing words for one or several barely determined parameters."""
    return "an error larger than its value" if len(items) == 1 else "errors larger than their values"


#: scipy.optimize.least_squares settings of every fit: trust-region reflective with 2-point differences of
#: relative step 1e-3, tolerances 1e-8 (what lmfit's "least_squares" method passed on before this module
#: called SciPy directly)
SOLVER = {"method": "trf", "diff_step": 1e-3, "ftol": 1e-8, "xtol": 1e-8, "gtol": 1e-8, "max_nfev": 16000}
#: ftol = xtol = gtol of the error refits (boom moved, first frame perturbed): a refit stops once a step
#: changes the cost or |p| by less than 1e-4 of itself, far below the spread it is there to measure (0.5-20 %
#: of each parameter). At SOLVER's 1e-8 those refits wandered for up to 400 simulations each over the chaotic
#: cost's ripples, 80-90 % of the fit's simulations (benchmarks/bench_cluster_fit.py)
REFIT_TOL = 1e-4
#: time step of the first-frame refits in units of the fit's (:attr:`SimSetup.dt_scale`): omega_max dt = 0.6,
#: a factor 3 inside the exp-verlet limit of 2. The coarser step moves the cost's minimum by a common shift,
#: which cancels in the refits' spread; their simulations cost a third (benchmarks/bench_cluster_fit.py).
#: The boom refits stay at the fit's step: at 3x it their half difference came out up to 75 % smaller (A:
#: -26 % on the default preset's seed 1, -74 % on videos/cluster-sample), where at the fit's step it agrees
#: within 2 % between refit tolerances 1e-8 and 1e-4 (seed 1)
REFIT_DT_SCALE = 3.0
#: time step of the sweep's runs in units of the fit's (``cranberry simulate --dt-scale`` in ``sim/args.txt``,
#: :attr:`SimSetup.dt_scale` in memory); the sweep only picks the grid point the least squares starts from. Kept
#: at 1: at 3 (in-memory sweep CPU 1.6-2x less) the bench scenes default-1, default-2, shrink-3 kept their best
#: (A, Bo, tau) grid point, but videos/cluster-sample's best tau moved from 0.329 to 0.358 s (at 2 too, not at 1.5;
#: cost 0.019 -> 0.046: the chaotic run drifts at the coarser step), and its fit from there gave
#: A = 1.4238 +- 0.0371 against 1.4256 +- 0.0512 (fresh-clone snakemake runs); a Snakemake sweep job is mostly
#: start-up and kernel loading (2.3 s CPU, 0.25 s of it stepping at 3)
SWEEP_DT_SCALE = 1.0


class _Problem:
    """The residuals of one setup against the video: r(p) = x_sim(p) - x_video over the tracked centres.

    p = (A, Bo, tau_s); a simulation that fails gives residuals 1e3. ``berry`` is the berry of each
    residual, in residual order; ``tally["simulations"]`` counts the model runs.
    """

    def __init__(self, setup: SimSetup, video: np.ndarray, tally: dict):
        self.setup, self.video, self.tally = setup, video, tally
        self.ok = np.isfinite(video[..., 0])
        self.berry = np.repeat(np.nonzero(self.ok)[1], 2)

    def residual(self, p) -> np.ndarray:
        self.tally["simulations"] += 1
        if self.tally.get("bar") is not None:
            self.tally["bar"].update()
        try:
            res = run_model(self.setup, float(p[0]), float(p[1]), float(p[2]))
        except SimulationError:
            return np.full(self.berry.size, 1e3)
        sim = interpolate(res.snapshot_t, res.snapshots, self.setup.t_s / float(p[2]))
        return (sim - self.video)[self.ok].ravel()

    def solve(self, start: dict, tol: float | None = None) -> dict:
        """Robust least squares (soft-L1, scale :data:`ROBUST_SCALE`) from ``start``: cost, A, bond, tau_s.

        ``tol`` replaces :data:`SOLVER`'s ftol, xtol and gtol (the refits' :data:`REFIT_TOL`).
        """
        from scipy.optimize import least_squares

        x = np.clip([float(start[k]) for k in PARAMETERS], LOWER, UPPER)
        settings = SOLVER if tol is None else {**SOLVER, "ftol": tol, "xtol": tol, "gtol": tol}
        out = least_squares(
            self.residual,
            x,
            jac="2-point",
            bounds=(LOWER, UPPER),
            loss="soft_l1",
            f_scale=ROBUST_SCALE,
            **settings,
        )
        return {
            "cost": float(np.mean(robust_square(np.sum(out.fun.reshape(-1, 2) ** 2, axis=1)))),
            **{k: float(v) for k, v in zip(PARAMETERS, out.x)},
        }


def _clustered_errors(residual, best: np.ndarray, cluster: np.ndarray, rel_step: float = 1e-3) -> np.ndarray:
    """Standard errors from the cluster-robust (sandwich) covariance, clusters = berries.

    Cov = (J^T J)^-1 [sum_i (J_i^T r_i)(J_i^T r_i)^T] (J^T J)^-1 K / (K - p),
    with J the forward-difference Jacobian of the residuals r at ``best``
    and J_i, r_i the rows of berry i (K berries, p parameters): a berry's
    residuals in successive frames are correlated, berries are nearly
    independent samples.
    """
    r0 = residual(best)
    jac = np.empty((r0.size, best.size))
    for k in range(best.size):
        step = rel_step * best[k]
        x = best.copy()
        x[k] += step
        jac[:, k] = (residual(x) - r0) / step
    bread = np.linalg.pinv(jac.T @ jac)
    ids, inv = np.unique(cluster, return_inverse=True)
    score = np.zeros((ids.size, best.size))
    np.add.at(score, inv, jac * r0[:, None])
    k = ids.size
    cov = bread @ (score.T @ score) @ bread * k / max(k - best.size, 1)
    return np.sqrt(np.clip(np.diag(cov), 0.0, None))


def simulated_observables(
    setup: SimSetup, fit: dict, window: np.ndarray
) -> tuple[pd.DataFrame, pd.DataFrame, np.ndarray]:
    """The best-fit run at the video's frame times: observables per frame, g(r) over ``window`` frames, snapshots."""
    res = run_model(setup, fit["A"], fit["bond"], fit["tau_s"])
    x = interpolate(res.snapshot_t, res.snapshots, setup.t_s / fit["tau_s"])
    boom = setup.boom(fit["tau_s"])
    radii = np.asarray(boom.at(setup.t_s / fit["tau_s"]), float)
    rows = [
        {"t_s": float(t), "boom_radius_R": float(r), **frame_observables(xk, float(r))}
        for t, r, xk in zip(setup.t_s, radii, x)
    ]
    r, g, g_err, peak, peak_err = g_of_r([x[k] for k in window], radii[window] - 1.0)
    return pd.DataFrame(rows), pd.DataFrame({"r_over_R": r, "g": g, "g_err": g_err}), x


def frame_images(scene: Scene, frames) -> dict[int, np.ndarray]:
    """RGB images of the media's frames with the given indices (streamed; stops after the last one)."""
    wanted, out = set(int(f) for f in frames), {}
    for frame in Media(scene.media, scene.frame_rate):
        if frame.index in wanted:
            out[frame.index] = frame.rgb().copy()
        if len(out) == len(wanted):
            break
    return out


def analyze(scene: Scene, detections: Detections, results_dir: Path, progress: bool = False) -> Analysis:
    """Measure the video, fit A, Bo and tau, and return the measurement fields and the files to write.

    ``results_dir`` is only read: the Snakemake sweep's trajectories
    (:func:`sweep_landscape`); without them the sweep is simulated here, in
    memory. The outputs are the tables tracks, g_r, series, cluster_sizes,
    cost_landscape, sim_series, sim_g_r (CSV), ``fit.json``, the three
    figures of :mod:`pipeline.kinds.cluster.figures` (as callables) and the
    annotated video (:mod:`pipeline.kinds.cluster.annotate`). ``progress``: a bar on stderr counting the
    model runs of the sweep and the fit (10-150 s on two cores).
    """
    from tqdm import tqdm

    from pipeline.kinds.cluster import figures

    m = measure(scene, detections)
    setup = setup_from(scene, detections)
    video = video_positions(m, setup)
    detected = detection_fields(scene, m)
    with tqdm(desc=f"fit {scene.name}", unit=" model runs", disable=not progress) as bar:
        landscape = sweep_landscape(setup, video, Path(results_dir), bar)
        best = landscape.loc[landscape["cost"].idxmin()].to_dict()
        fit = fit_parameters(
            setup,
            video,
            best,
            boom_err=detected["boom_radius_px_err"] / m.radius_px,
            unit_rel_err=model_radius_rel_err(scene),
            bar=bar,
        )
    window = np.arange(len(setup.t_s))
    sim_series, sim_g, sim_x = simulated_observables(setup, fit, window)
    frames = np.sort(m.tracks["frame"].unique())
    images = frame_images(scene, frames[figures.snapshot_columns(m)])
    truth = scene.truth() or {}
    truth = truth if "A" in truth else None  # a synthetic scene's A and bond, marked on the landscape
    outputs = {
        "tracks.csv": m.tracks,
        "g_r.csv": m.g_r,
        "series.csv": m.series,
        "cluster_sizes.csv": m.sizes_final,
        "cost_landscape.csv": landscape,
        "sim_series.csv": sim_series,
        "sim_g_r.csv": sim_g,
        "fit.json": fit,
        "cluster_frames.png": lambda: figures.plot_frames(images, m, setup, sim_x, scene.name),
        "cluster_comparison.png": lambda: figures.plot_comparison(m, sim_series, sim_g, fit, scene.name),
        "cluster_cost_landscape.png": lambda: figures.plot_landscape(landscape, fit, scene.name, truth).figure,
        ANNOTATED: annotated_video(scene, m, sim_x, video),
    }

    counts = m.series["n_berries"].to_numpy()
    if len(counts) and counts.min() != counts.max():
        detections.warnings.append(f"the number of berries varies between frames ({counts.min()}-{counts.max()})")
    detections.warnings.extend(undetermined(fit))
    out = {
        **detected,
        "tracks_csv": "tracks.csv",
        "g_r_csv": "g_r.csv",
        "series_csv": "series.csv",
        "psi6_final": float(m.series["psi6"].iloc[-1]),
        "n_clusters_final": int(m.series["n_clusters"].iloc[-1]),
        "largest_cluster_final": int(m.series["largest_cluster"].iloc[-1]),
        "A": fit["A"],
        "A_err": fit["A_err"],
        "bond": fit["bond"],
        "bond_err": fit["bond_err"],
        "tau_s": fit["tau_s"],
        "tau_s_err": fit["tau_s_err"],
        **{
            f"{k}_{part}_err": fit[f"{k}_{part}_err"]
            for k in ("A", "bond", "tau_s")
            for part in ("stat", "horizon", "boom", "x0", "scale")
        },
        "x0_localisation_R": fit["x0_localisation_R"],
        "fit_cost_R2": fit["cost"],
        "figures": [name for name in outputs if name.endswith(".png")],
    }
    return Analysis(fields=out, outputs=outputs)


def detection_fields(scene: Scene, m: ClusterMeasurement) -> dict:
    """The measurement's fields read off the video alone (no model fit): berries, boom, g(r), area fraction.

    n_berries is the median count over the frames (error: their standard deviation); the boom's
    radius and error as in the module docstring (px; in m with the scale's ``scale_rel_err`` too); g(r)'s first peak (r / R) with its error.
    With a given ``cranberry.radius_m`` the unit R carries the scale's error (``unit_rel_err``:
    :func:`~pipeline.kinds.cluster.measure.model_radius_rel_err`), and so do the lengths in R: the peak's
    r / R by that relative error, the area fraction N / r0^2 (r0 in R) by twice it.
    """
    boom = m.boom
    n_frames = len(boom)
    counts = m.series["n_berries"].to_numpy()
    centre_sd = boom[["cx_px", "cy_px"]].std(ddof=1).fillna(0.0).to_numpy()
    r0, r1, ts, scatter = boom_schedule(boom["t_s"].to_numpy(), boom["r_px"].to_numpy())
    r_stat = scatter / math.sqrt(n_frames)
    r_err = math.hypot(r_stat, BOOM_EDGE_SYST_PX)
    unit = model_radius_rel_err(scene)
    area = float(m.series["area_fraction"].iloc[0])
    out = {
        "n_berries": int(np.median(counts)),
        "n_berries_err": float(np.std(counts)),
        "boom_center_px": [float(boom["cx_px"].mean()), float(boom["cy_px"].mean())],
        "boom_center_px_err": [float(v / math.sqrt(n_frames)) for v in centre_sd],
        "boom_radius_px": float(r0),
        "boom_radius_px_err": float(r_err),
        "boom_radius_px_stat_err": float(r_stat),
        "boom_radius_px_syst_err": BOOM_EDGE_SYST_PX,
        "boom_radius_m": float(r0 / scene.px_per_m),
        "boom_radius_m_err": math.hypot(r_err, r0 * scene.scale_rel_err) / scene.px_per_m,  # the scale's too
        "scale_rel_err": scene.scale_rel_err,
        "radius_px": float(m.radius_px),
        "g_r": {k: [float(v) for v in m.g_r[k]] for k in ("r_over_R", "g", "g_err")},
        "g_r_peak_r_over_R": m.peak,
        "g_r_peak_r_over_R_err": math.hypot(m.peak_err, m.peak * unit),
        "unit_rel_err": unit,
        "area_fraction": area,
        "area_fraction_err": area * 2 * math.hypot(r_err / max(r0, 1e-9), unit),
    }
    if r1 is not None:
        out.update(boom_final_radius_px=float(r1), boom_shrink_time_s=float(ts))
    return out
