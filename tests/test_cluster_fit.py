"""The cluster fit's error refits (pipeline.kinds.cluster.fit): cheaper refits, the same fit."""

from __future__ import annotations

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
