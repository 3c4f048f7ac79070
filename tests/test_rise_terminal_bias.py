"""A clip that starts at 97 % of v_T: the line over it runs 0.3 % low, and v_T's error says so (issue 13:
coverage seed 20065, z -3.6 before)."""

import json
import math

import pytest

from pipeline.core.analysis import analyze
from pipeline.kinds.rise.synth import RiseSpec, render_rise


@pytest.mark.slow
def test_the_end_of_a_transient_before_the_clip_is_in_v_T_error(tmp_path):
    spec = RiseSpec(seed=5, fps=240.0, radius_m=0.0074, density_ratio=0.78, release_s=-0.42, noise_sigma=1.5)
    folder = render_rise(tmp_path / "scene", spec)
    truth = json.loads((folder / "truth.json").read_text())
    assert 0.96 < math.tanh(0.42 / truth["tau_s_s"]) < 0.98  # the first frame at ~97 % of v_T
    m = analyze(folder, tmp_path / "out")
    assert m["tau_s_source"] == "model"  # taken as terminal from the first frame
    low = (truth["v_T_m_s"] - m["v_T_m_s"]) / truth["v_T_m_s"]
    assert 0.001 < low < 0.006  # the line averages the transient's end
    assert abs(m["v_T_m_s"] - truth["v_T_m_s"]) < 2 * m["v_T_m_s_err"]
