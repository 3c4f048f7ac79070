"""The float scene's mean h/R (issue 13, POV-Ray float check scenes: rms z 6.1): its error counts the
level, common to all berries, once, and the coverage benchmark compares it with the true mean of the
berries it is over."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from pipeline.kinds.float.fit import mean_h_over_R
from tests.helpers import ROOT
from tests.test_coverage import _bench

#: POV-Ray check scene 50006: the berry with h/R 0.36 shows no cap above the surface band; the mean of the one
#: measured (1.19) was scored against the scene's mean over both (0.78): z 17
TRUTH_50006 = {
    "h_over_R_mean": 0.7765,
    "berries": [
        {"x_px": 223.0, "radius_px": 35.0, "h_over_R": 0.363},
        {"x_px": 414.0, "radius_px": 33.0, "h_over_R": 1.19},
    ],
}
MEASURED_50006 = {
    "h_over_R_mean": 1.192,
    "h_over_R_mean_err": 0.024,
    "berries": [{"x_px": 414.5, "h_over_R": 1.192, "h_over_R_err": 0.024, "in_h_over_R_mean": True}],
}


def test_mean_counts_the_level_once():
    hr, err = np.array([0.6, 0.8, 1.0, 0.7]), np.full(4, 0.05)
    # independent errors average down by sqrt(n)
    assert mean_h_over_R(hr, err, np.zeros(4)) == pytest.approx((0.775, 0.025))
    # an error that is all the level's (the same waterline for every berry) does not
    assert mean_h_over_R(hr, err, err)[1] == pytest.approx(0.05)
    # a part of it: the level's linearly, the rest in quadrature
    level = np.array([0.03, 0.03, 0.04, 0.04])
    own2 = np.sum(err**2 - level**2) / 16
    assert mean_h_over_R(hr, err, level)[1] == pytest.approx(np.sqrt(own2 + 0.035**2))


def test_coverage_compares_the_mean_with_its_berries():
    rows = {q: (t, v, e) for q, t, v, e in _bench().quantity_rows("float", MEASURED_50006, TRUTH_50006)}
    assert rows["h_over_R_mean"] == pytest.approx((1.19, 1.192, 0.024))


def test_validation_compares_the_mean_with_its_berries(tmp_path):
    # benchmarks/bench_validation.py scored the mean against the scene's mean over all berries, as the
    # coverage benchmark did before
    spec = importlib.util.spec_from_file_location("bench_validation", ROOT / "benchmarks" / "bench_validation.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    rows = module.rows_for("s", "float", MEASURED_50006, TRUTH_50006, Path(tmp_path), Path(tmp_path), "held-out")
    (mean,) = [r for r in rows if r["quantity"] == "h_over_R_mean"]
    assert mean["truth"] == pytest.approx(1.19) and mean["z"] == pytest.approx(0.002 / 0.024)
