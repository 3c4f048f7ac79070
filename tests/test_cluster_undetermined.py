"""A cluster video the model cannot account for: berries measured, the model's parameters declared undetermined."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from pipeline.core.analysis import analyze
from pipeline.kinds.cluster.fit import LOWER, UPPER, undetermined
from tests.helpers import ROOT

DATA = ROOT / "tests" / "data"


def _fit(**values) -> dict:
    fit = {"A": 1.2, "A_err": 0.1, "bond": 12.0, "bond_err": 0.5, "tau_s": 0.4, "tau_s_err": 0.04}
    return {**fit, **values}


def test_a_parameter_at_its_bound_or_with_an_error_past_its_value_is_named():
    assert undetermined(_fit()) == []
    assert undetermined(_fit(A=LOWER[0] * (1 + 1e-6), A_err=5e3)) == [
        "the video does not determine the model: the fit ran into its bounds (A = 0.02 +- 5e+03 at its bound "
        "0.02); berries drifting together or barely moving show too little of the attraction the model fits"
    ]
    two = undetermined(_fit(tau_s=UPPER[2], tau_s_err=1e6, bond=1.1, bond_err=55.0))
    assert len(two) == 1
    assert "tau_s = 30 +- 1e+06 at its bound 30" in two[0]
    assert "bond = 1.1 +- 55 with an error larger than its value" in two[0]
    assert undetermined(_fit(A=1.07, A_err=1.98)) == [
        "the video barely determines the model: A = 1.07 +- 1.98, an error larger than its value"
    ]
    assert undetermined(_fit(bond=UPPER[1] * (1 - 2e-3))) == []  # near a bound, not at it, and well measured
    assert len(undetermined(_fit(A_err=float("nan")))) == 1  # an error that could not be computed


@pytest.mark.slow
def test_drifting_berries_are_measured_and_the_model_declared_undetermined(tmp_path):
    # POV-Ray top view (validation.povray_scenes.make_cluster, seed 22, camera 0.9 m): 25 berries in a torus
    # boom drifting together by 0.6 mm over 5 frames, no attraction. The detection is exact (count, boom within
    # 0.1 px, centres 0.25 px rms); the fit ran into its bounds (A 0.02 +- 5e3, bond 200 +- 2e7, tau 30 +- 6e6)
    # and said nothing
    folder = DATA / "cluster-rt-22"
    m = analyze(folder, tmp_path)
    truth = json.loads((folder / "truth.json").read_text())
    assert m["n_berries"] == truth["n_berries"]
    assert abs(m["boom_radius_px"] - truth["boom_radius_px"]) < 2.0 * m["boom_radius_px_err"]
    true_xy = pd.read_csv(folder / truth["positions_csv"])
    tracks = pd.read_csv(tmp_path / m["tracks_csv"])
    gaps = [
        np.hypot(*(true_xy[true_xy.frame == f][["x_px", "y_px"]].to_numpy() - xy).T).min()
        for f, g in tracks.groupby("frame")
        for xy in g[["x_px", "y_px"]].to_numpy()
    ]
    assert np.sqrt(np.mean(np.square(gaps))) < 0.5
    assert [w for w in m["warnings"] if w.startswith("the video does not determine the model")]
