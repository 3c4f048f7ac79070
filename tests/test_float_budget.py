"""A float berry's h/R error kept by source and following the picture's evidence (issue 13, "honest numbers").

The terms of ``BerryFit.terms`` (:data:`pipeline.kinds.float.detect.BUDGET_TERMS`, printed by
``benchmarks/float_error_budget.py``) add up to the quoted variance. The outline's common shift at the cap's
top is as large as the circle fit's own residual scatter (it was a fixed 0.6 px, and measure.py added a
0.25 px floor, which made the quoted errors of clean pictures 2-5 x their scatter) and stays in full however
many frames are averaged; the level carries the edge error common to its clean columns, through the fitted
slope at a berry far from them (a level extrapolated from a short span of columns was quoted at 0.04 px where it
was 0.8 px off)."""

import json
import math

import cv2
import numpy as np
import pandas as pd
import pytest

from pipeline.core.detections import Detections
from pipeline.core.scene import load_scene
from pipeline.kinds.float.detect import (
    BUDGET_TERMS,
    EDGE_SHIFT_MIN_PX,
    EDGE_SHIFT_RMS,
    Waterline,
    capillary_length_px,
    detect,
    edge_shift_px,
    level_edge_px,
    measure_frame,
)
from pipeline.kinds.float.measure import measure
from pipeline.kinds.float.synth import FloatSpec, render_float
from tests.helpers import ROOT

#: three berries R 7 mm (42 px): short arcs above the meniscus (h/R 0.45, 0.8) and one past its equator (1.3)
BERRIES = {"radii_m": (0.007, 0.007, 0.007), "h_over_R": (0.45, 0.8, 1.3), "contact_angles_deg": (45.0,) * 3}
#: the synthetic coverage sets' dim and noisy pictures, more blurred
NOISY = {"gain": 0.45, "noise_sigma": 4.0, "uneven_light": 0.5, "blur_px": 1.2}


def _scene(tmp_path, **spec):
    folder = render_float(tmp_path / "scene", FloatSpec(**{"seed": 3, "noise_sigma": 1.0, **BERRIES, **spec}))
    return load_scene(folder)


def _image(scene):
    return cv2.cvtColor(cv2.imread(str(scene.media)), cv2.COLOR_BGR2RGB).astype(np.float32)


def test_edge_shift_is_the_fits_scatter_with_a_floor():
    assert edge_shift_px(0.0) == pytest.approx(EDGE_SHIFT_MIN_PX)
    rms = np.array([0.1, 0.3])
    assert edge_shift_px(rms) == pytest.approx(np.hypot(EDGE_SHIFT_RMS * rms, EDGE_SHIFT_MIN_PX))


def test_level_edge_error_grows_with_the_band_and_the_lever_from_the_clean_columns():
    assert level_edge_px(15.0) > 3.0 * level_edge_px(0.0)
    assert level_edge_px(-0.1) == level_edge_px(0.0)
    line = Waterline(100.0, 0.0, np.zeros((2, 2)), 50, np.zeros((1, 3)), np.zeros((1, 3)), 10.0, 300.0, 20.0)
    assert line.err(300.0) == pytest.approx(level_edge_px(10.0))
    assert line.err(360.0) == pytest.approx(level_edge_px(10.0) * math.sqrt(10.0))
    assert line.err(240.0) == pytest.approx(line.err(360.0))


def test_budget_terms_add_up_to_the_quoted_error(tmp_path):
    scene = _scene(tmp_path)
    _, fits, *_ = measure_frame(_image(scene), capillary_length_px(scene), scene.media)
    fits = [f for f in fits if not isinstance(f, str)]
    assert len(fits) == 3
    for fit in fits:
        assert set(fit.terms) <= set(BUDGET_TERMS)
        assert all(v >= 0 for v in fit.terms.values())
        assert math.sqrt(sum(fit.terms.values())) == pytest.approx(fit.h_over_R_err, rel=1e-9)
        r = fit.radius_vertical_px if math.isfinite(fit.radius_vertical_px) else fit.radius_px
        assert fit.terms["edge_shift"] == pytest.approx((edge_shift_px(fit.rms_px) / r) ** 2)
        assert fit.waterline_err_px >= level_edge_px(0.0)


def test_clean_picture_quotes_a_small_error_that_still_covers(tmp_path):
    # with the fixed 0.6 px and the 0.25 px floor the two short caps quoted 0.016-0.017 (0.7 px of h) for
    # errors of 0.002
    scene = _scene(tmp_path)
    truth = scene.truth()["berries"]
    berries = measure(scene, detect(scene))
    assert len(berries) == 3
    for b, t in zip(berries, truth):
        assert b["h_over_R_err"] < 0.012, b
        assert abs(b["h_over_R"] - t["h_over_R"]) < 3.0 * b["h_over_R_err"], (b, t)


@pytest.mark.slow
def test_noisy_blurred_picture_quotes_more_and_covers(tmp_path):
    clean_scene = _scene(tmp_path / "clean")
    clean = measure(clean_scene, detect(clean_scene))
    scene = _scene(tmp_path / "noisy", **NOISY)
    noisy = measure(scene, detect(scene))
    for c, n, t in zip(clean, noisy, scene.truth()["berries"]):
        assert n["rms_px"] > 2.0 * c["rms_px"]
        assert n["h_over_R_err"] > c["h_over_R_err"]
        assert abs(n["h_over_R"] - t["h_over_R"]) < 2.0 * n["h_over_R_err"], (n, t)


def test_edge_shift_is_not_averaged_away_over_frames(tmp_path):
    # 30 frames of the same berry: the fits' own errors average down by sqrt(30), the outline's common
    # shift at the top (the same in every frame) does not
    n, r, rms = 30, 40.0, 0.2
    table = pd.DataFrame(
        {
            "frame": np.arange(n),
            "berry": 0,
            "x_px": 100.0,
            "y_px": 200.0,
            "radius_px": r,
            "radius_err_px": 0.1,
            "h_over_R": 0.8 + 1e-4 * np.sin(np.arange(n)),
            "h_over_R_err": math.hypot(0.01, edge_shift_px(rms) / r),
            "waterline_y_px": 210.0,
            "waterline_err_px": 0.0,
            "waterline_slope": 0.0,
            "n_points": 100,
            "arc_deg": 120.0,
            "band_px": 2.0,
            "rms_px": rms,
            "cut_by_edge": False,
            "thin_cap": False,
        }
    )
    scene = _scene(tmp_path)
    (b,) = measure(scene, Detections(table=table, warnings=[], meta={}))
    assert b["h_over_R_err"] == pytest.approx(math.hypot(0.01 / math.sqrt(n), edge_shift_px(rms) / r))


def test_level_extrapolated_from_a_short_span_quotes_its_slope():
    # POV-Ray float floor 60015 (camera level, clear water, JPEG): the berries' meniscus reach leaves 75 clean
    # columns (280-354), along which the band's lower edge rises by 0.2 px; the line through them, extended
    # to the berry at x = 451, puts the level there 0.8 px low, quoted at 0.04 px (h/R z 1.5 with the fixed
    # edge terms, 3.6 with an edge shift from the fit's scatter)
    folder = ROOT / "tests" / "data" / "float-rt-60015"
    scene = load_scene(folder)
    line, fits, *_ = measure_frame(_image(scene), capillary_length_px(scene), folder)
    truth = json.loads((folder / "truth.json").read_text())["berries"]
    fits = [f for f in fits if not isinstance(f, str)]
    assert len(fits) == 2
    for fit, t in zip(fits, truth):
        off = line.y(t["x_px"]) - t["waterline_y_px_at_berry"]
        assert abs(off) < 2.0 * fit.waterline_err_px, (off, fit.waterline_err_px)
    far = max(fits, key=lambda f: abs(f.x_px - line.x_mean))
    assert far.waterline_err_px > 4.0 * level_edge_px(line.surface_band_px)
