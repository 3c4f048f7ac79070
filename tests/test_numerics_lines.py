"""The shared line fits of pipeline._shared.numerics against NumPy's least squares and known outliers."""

import numpy as np
import pytest

from pipeline._shared.numerics import huber_line, line_errors, robust_sigma, theil_sen_line, weighted_line


def _noisy_line(n=40, seed=1):
    rng = np.random.default_rng(seed)
    x = np.linspace(-5.0, 15.0, n)
    return x, 2.0 + 0.3 * x + rng.normal(0.0, 0.5, n)


def test_weighted_line_matches_polyfit_and_its_covariance():
    x, y = _noisy_line()
    w = np.linspace(0.5, 2.0, x.size)
    # np.polyfit weights multiply the residuals: sqrt of the least-squares weights; cov is (slope, intercept)
    coef, cov = np.polyfit(x, y, 1, w=np.sqrt(w), cov=True)
    line = weighted_line(x, y, w)
    assert (line.slope, line.intercept) == pytest.approx(tuple(coef), rel=1e-12)
    assert line.cov == pytest.approx(cov[::-1, ::-1], rel=1e-10)
    assert line.slope_err == pytest.approx(np.sqrt(cov[0, 0]), rel=1e-10)
    assert line.residuals == pytest.approx(y - (coef[1] + coef[0] * x))


def test_zero_weights_leave_points_out_and_the_floor_bounds_the_scale():
    x, y = _noisy_line()
    keep = np.arange(x.size) % 3 != 0
    y_bad = np.where(keep, y, 50.0)
    line, sub = weighted_line(x, y_bad, keep.astype(float)), weighted_line(x[keep], y[keep])
    assert (line.slope, line.intercept) == pytest.approx((sub.slope, sub.intercept), rel=1e-12)
    assert line.cov == pytest.approx(sub.cov, rel=1e-10)
    exact = line_errors(x, 1.0 + 2.0 * x, 1.0, 2.0, floor=0.25)
    assert exact.slope_err == pytest.approx(0.25 / np.sqrt(np.sum((x - x.mean()) ** 2)))


def test_huber_and_theil_sen_resist_outliers():
    x, y = _noisy_line()
    y[[3, 17, 30]] += 25.0
    for line in (huber_line(x, y), theil_sen_line(x, y, pad=0.5)):
        assert line.slope == pytest.approx(0.3, abs=0.05) and line.intercept == pytest.approx(2.0, abs=0.5)
    cut = theil_sen_line(x, y, pad=0.5)
    assert set(np.flatnonzero(cut.weights == 0)) == {3, 17, 30}
    with pytest.raises(ValueError):
        huber_line(x[:3], y[:3])


def test_robust_sigma_about_zero():
    x = np.random.default_rng(2).normal(0.3, 1.0, 201)
    assert robust_sigma(x, center=0.0) == pytest.approx(1.4826 * np.median(np.abs(x)), rel=1e-5)
    assert robust_sigma(x) == pytest.approx(1.4826 * np.median(np.abs(x - np.median(x))), rel=1e-5)
