"""An uncalibrated lens's radial distortion as a standard uncertainty of a rise read off a ruler.

The ray-traced rise clip (tests/data/rise-rt-5: barrel distortion k1 = 0.02, a ruler in the berry's plane) came
out v_T +0.5 % at z 1.1 and the density ratio z -1.9 with errors that knew nothing of the lens (and the
validation sample rise-s1-d060 v_T +0.85 % at z 2.2-3.0)."""

import json
import shutil

import numpy as np
import pytest

from pipeline.core.analysis import analyze
from pipeline.kinds.rise.distortion import radial_undistort
from tests.helpers import ROOT
from validation.optics import Camera

CLIP = ROOT / "tests" / "data" / "rise-rt-5"


def test_the_radial_term_is_the_validation_cameras_own():
    cam = Camera((0.0, 0.0, 0.0), 288, 480, f_px=1000.0, k1=0.02)
    seen = np.array([[0.0, 0.0], [143.5, 239.5], [280.0, 30.0], [10.0, 470.0]])
    assert np.allclose(radial_undistort(seen, 288, 480, 0.02), cam.undistort(seen), atol=1e-9)
    assert np.allclose(radial_undistort(cam.distort(seen), 288, 480, 0.02), seen, atol=1e-6)


@pytest.mark.slow
def test_a_ruler_read_off_an_uncalibrated_picture_carries_the_lens(tmp_path):
    m = analyze(CLIP, tmp_path)
    truth = json.loads((CLIP / "truth.json").read_text())
    lens = m["lens_distortion_rel"]
    assert lens["k1"] == 0.02
    assert -0.015 < lens["v_T"] < -0.003  # -0.70 %: the warp bends z(t), the model's v_T follows
    assert abs(lens["v_T_linear"]) < 0.003  # the paper's line over the terminal window barely moves
    assert m["v_T_m_s_err"] >= abs(lens["v_T"]) * m["v_T_m_s"]
    assert any("calibrate the lens" in w for w in m["warnings"])  # most of v_T's error: say what removes it
    for key in ("v_T_m_s", "v_T_linear_m_s", "tau_s_s", "density_ratio", "drag_coefficient"):
        assert abs(m[key] - truth[key]) < 2.0 * m[f"{key}_err"], key


def test_a_given_scale_carries_no_lens_term(tmp_path):
    folder = tmp_path / "given"
    folder.mkdir()
    text = (CLIP / "scene.yaml").read_text()
    text = text[: text.index("reference:")] + "px_per_m: 1170.0\n" + text[text.index("frame_rate:") :]
    (folder / "scene.yaml").write_text(text)
    shutil.copy(CLIP / "rise.mp4", folder / "rise.mp4")
    m = analyze(folder, tmp_path / "out")
    assert m["lens_distortion_rel"] is None
