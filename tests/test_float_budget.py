"""The float h/R error follows the picture's evidence (issue 13, "honest numbers"): the outline's common shift
at the cap's top is as large as the circle fit's own residual scatter (it was a fixed 0.6 px, which made the
quoted errors of clean pictures 2-5 x their scatter: synthetic check h/R rms z 0.21), and it stays in full
however many frames are averaged."""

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
    capillary_length_px,
    detect,
    edge_shift_px,
    measure_frame,
)
from pipeline.kinds.float.measure import measure
from pipeline.kinds.float.synth import FloatSpec, render_float

#: three berries R 7 mm (42 px): short arcs above the meniscus (h/R 0.45, 0.8) and one past its equator (1.3)
BERRIES = {"radii_m": (0.007, 0.007, 0.007), "h_over_R": (0.45, 0.8, 1.3), "contact_angles_deg": (45.0,) * 3}
#: the synthetic coverage sets' dim and noisy pictures, more blurred
NOISY = {"gain": 0.45, "noise_sigma": 4.0, "uneven_light": 0.5, "blur_px": 1.2}


def _scene(tmp_path, **spec):
    folder = render_float(tmp_path / "scene", FloatSpec(**{"seed": 3, "noise_sigma": 1.0, **BERRIES, **spec}))
    return load_scene(folder)


def test_edge_shift_is_the_fits_scatter_with_a_floor():
    assert edge_shift_px(0.0) == pytest.approx(EDGE_SHIFT_MIN_PX)
    assert edge_shift_px(np.array([0.1, 0.3])) == pytest.approx(np.hypot(EDGE_SHIFT_RMS * np.array([0.1, 0.3]), 0.03))


def test_budget_terms_add_up_to_the_quoted_error(tmp_path):
    scene = _scene(tmp_path)
    img = cv2.imread(str(scene.media))[..., ::-1].astype(np.float32)
    _, fits, *_ = measure_frame(img, capillary_length_px(scene), scene.media)
    fits = [f for f in fits if not isinstance(f, str)]
    assert len(fits) == 3
    for fit in fits:
        assert set(fit.terms) <= set(BUDGET_TERMS)
        assert math.sqrt(sum(fit.terms.values())) == pytest.approx(fit.h_over_R_err, rel=1e-9)
        r = fit.radius_vertical_px if math.isfinite(fit.radius_vertical_px) else fit.radius_px
        assert fit.terms["edge_shift"] == pytest.approx((edge_shift_px(fit.rms_px) / r) ** 2)


def test_clean_picture_quotes_a_small_error_that_still_covers(tmp_path):
    # with the fixed 0.6 px the two short caps quoted 0.016-0.017 (0.7 px of h) for errors of 0.002
    scene = _scene(tmp_path)
    truth = scene.truth()["berries"]
    berries = measure(scene, detect(scene))
    assert len(berries) == 3
    for b, t in zip(berries, truth):
        assert b["h_over_R_err"] < 0.012, b
        assert abs(b["h_over_R"] - t["h_over_R"]) < 3.0 * b["h_over_R_err"], (b, t)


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
