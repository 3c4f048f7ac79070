"""The cluster fit's error refits (pipeline.kinds.cluster.fit): cheaper refits, the same fit."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from pipeline.kinds.cluster import fit as cluster_fit


def _model_video(truth: dict, noise: float, seed: int):
    """A 12-berry raft's first frame, its model run at 10 frames/s, and the 'video': the run plus noise (R)."""
    rng = np.random.default_rng(seed)
    grid = np.stack(np.meshgrid(np.arange(4.0), np.arange(3.0)), axis=-1).reshape(-1, 2)
    x0 = 2.6 * (grid - grid.mean(axis=0)) + rng.normal(0.0, 0.2, grid.shape)
    setup = cluster_fit.SimSetup(x0, np.arange(12) * 0.1, 7.0, None, None)
    run = cluster_fit.run_model(setup, truth["A"], truth["bond"], truth["tau_s"])
    sim = cluster_fit.interpolate(run.snapshot_t, run.snapshots, setup.t_s / truth["tau_s"])
    return setup, sim + rng.normal(0.0, noise, sim.shape)


@pytest.mark.slow  # two whole fits with their refits: 100 s on the busy 2-core machine
def test_refits_stop_at_their_own_tolerance_and_leave_the_fit_alone(monkeypatch):
    truth = {"A": 1.2, "bond": 12.0, "tau_s": 0.4}
    setup, video = _model_video(truth, 0.005, 1)
    start = {"A": 1.0, "bond": 10.0, "tau_s": 0.45}
    fit = cluster_fit.fit_parameters(setup, video, start, boom_err=0.03)
    monkeypatch.setattr(cluster_fit, "REFIT_TOL", cluster_fit.SOLVER["xtol"])
    tight = cluster_fit.fit_parameters(setup, video, start, boom_err=0.03)
    for key in cluster_fit.PARAMETERS:
        assert fit[key] == tight[key]  # the fit itself runs at SOLVER's tolerance either way
        assert abs(fit[key] - truth[key]) < 3 * fit[f"{key}_err"]
    assert fit["simulations"] < tight["simulations"]


def test_error_refits_simulate_at_the_coarse_step_and_the_fit_at_its_own(monkeypatch):
    """The two stages of the fit and the boom refits run at the fit's time step; the first-frame refits at
    REFIT_DT_SCALE times it, which moves a run by little next to the spread those refits measure."""
    truth = {"A": 1.2, "bond": 12.0, "tau_s": 0.4}
    setup, video = _model_video(truth, 0.005, 1)
    steps = []

    def solve(problem, start, tol=None):  # no optimisation: only which setups are solved, and how
        steps.append((problem.setup.dt_scale, tol))
        return {"cost": 0.0, **{k: float(start[k]) for k in cluster_fit.PARAMETERS}}

    monkeypatch.setattr(cluster_fit._Problem, "solve", solve)
    cluster_fit.fit_parameters(setup, video, truth, boom_err=0.03)
    main, x0, boom = steps[:2], steps[2:-2], steps[-2:]
    assert main == [(1.0, None)] * 2 and boom == [(1.0, cluster_fit.REFIT_TOL)] * 2
    assert x0 == [(cluster_fit.REFIT_DT_SCALE, cluster_fit.REFIT_TOL)] * (2 * cluster_fit.X0_REFITS)
    assert cluster_fit.REFIT_DT_SCALE > 1

    p = [truth[k] for k in cluster_fit.PARAMETERS]
    fine = cluster_fit.run_model(setup, *p)
    coarse = cluster_fit.run_model(replace(setup, dt_scale=cluster_fit.REFIT_DT_SCALE), *p)
    assert coarse.dt == pytest.approx(cluster_fit.REFIT_DT_SCALE * fine.dt, rel=0.02)
    moved = np.hypot(*(coarse.snapshots[-1] - fine.snapshots[-1]).T)  # R, after 11 frames (2.75 tau)
    assert np.median(moved) < 2e-3  # a collision may move one berry by a few 0.01 R


def test_a_given_radius_carries_the_scale_into_A_bond_and_tau(monkeypatch):
    """With cranberry.radius_m the unit R in px is radius_m px_per_m: the scale's error e divides every length
    in R by 1 + e (centres, boom, video alike). Two whole-video refits with the lengths divided by 1 +- e give
    ``<key>_scale_err``, in ``<key>_err``; without e (the berries' own radius as R) there are none."""
    truth = {"A": 1.2, "bond": 12.0, "tau_s": 0.4}
    setup, video = _model_video(truth, 0.005, 1)
    solved = []

    def solve(problem, start, tol=None):  # no optimisation: answers that follow the lengths' dilation
        q = problem.setup.r0 / setup.r0
        solved.append(
            (
                q,
                float(np.nanmedian(problem.video / video[: len(problem.video)])),
                float(np.median(problem.setup.x0 / setup.x0)),
            )
        )
        return {"cost": 0.0, "A": truth["A"] * q, "bond": truth["bond"] * q**2, "tau_s": truth["tau_s"] / q}

    monkeypatch.setattr(cluster_fit._Problem, "solve", solve)
    monkeypatch.setattr(cluster_fit, "X0_REFITS", 0)
    plain = cluster_fit.fit_parameters(setup, video, truth, boom_err=0.0)
    assert all(plain[f"{k}_scale_err"] == 0.0 for k in cluster_fit.PARAMETERS) and len(solved) == 2
    e = 0.02
    fit = cluster_fit.fit_parameters(setup, video, truth, boom_err=0.0, unit_rel_err=e)
    for q, video_q, x0_q in solved[-2:]:
        assert video_q == pytest.approx(q) and x0_q == pytest.approx(q)
    assert sorted(q for q, _, _ in solved[-2:]) == pytest.approx([1 / (1 + e), 1 / (1 - e)])
    half = 0.5 * (1 / (1 - e) - 1 / (1 + e))  # about e
    assert fit["A_scale_err"] == pytest.approx(truth["A"] * half)
    assert fit["tau_s_scale_err"] == pytest.approx(0.5 * truth["tau_s"] * 2 * e)
    for k in cluster_fit.PARAMETERS:
        assert fit[f"{k}_err"] == pytest.approx(math.hypot(plain[f"{k}_err"], fit[f"{k}_scale_err"]))


@pytest.mark.parametrize("scale", [None, 3.0])
def test_snakemake_sweep_point_is_the_in_memory_one(cranberry, tmp_path, monkeypatch, scale):
    """A sweep point run by ``cranberry simulate`` from the track step's sim/args.txt and sim/init.csv (the
    Snakemake sweep) is the in-memory sweep's run bit for bit, both at SWEEP_DT_SCALE times the fit's step
    (the module's, and a coarser one)."""
    from pipeline.core.atomic import write_csv

    if scale is not None:
        monkeypatch.setattr(cluster_fit, "SWEEP_DT_SCALE", scale)
    setup, _ = _model_video({"A": 1.2, "bond": 12.0, "tau_s": 0.4}, 0.0, 1)
    files = cluster_fit.setup_outputs(setup)
    write_csv(tmp_path / "init.csv", files["sim/init.csv"])
    (tmp_path / "args.txt").write_text(files["sim/args.txt"])
    assert f"--dt-scale {cluster_fit.SWEEP_DT_SCALE!r}" in files["sim/args.txt"]
    opts = ("--options-file", "args.txt", "--init", "init.csv", "--A", "1.2", "--bond", "12.0", "--out", "point")
    proc = cranberry("simulate", *opts, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    t_end, every = setup.sweep_run()
    mine = cluster_fit.run_model(replace(setup, dt_scale=cluster_fit.SWEEP_DT_SCALE), 1.2, 12.0, 1.0, t_end, every)
    with np.load(tmp_path / "point" / "trajectory.npz") as z:
        np.testing.assert_array_equal(z["t"], mine.snapshot_t)
        np.testing.assert_array_equal(z["x"], mine.snapshots)
