"""Scenes from an independent renderer (tests/foreign_scenes.py): other light, noise, codecs and phone quirks.

Each case names what it stresses; the measurement must land near the truth
and within a few of its own quoted standard uncertainties.
"""

import json

import pytest

from pipeline.core.analysis import analyze
from pipeline.core.errors import CranberryError
from tests.foreign_scenes import Encoding, Look, RiseScene, random_float, render_float, render_rise

pytestmark = pytest.mark.slow

RISE_CASES = {
    # the berry comes to rest partly above the top edge of the picture (cut by it)
    "rest-cut-by-top": RiseScene(
        seed=1,
        width=320,
        height=576,
        fps=30.0,
        px_per_m=3000.0,
        radius_m=0.007,
        density_ratio=0.8,
        rest_y_px=10.0,
        look=Look(
            background="white", berry_rgb=(190.0, 25.0, 45.0), light_gradient=0.5, vignette=0.4, white_balance=0.1
        ),
        enc=Encoding(codec="h264", pix_fmt="yuvj420p", crf=28, time_base=600),
    ),
    # a long video whose rest at the surface is a small fraction of it (0.15 s of 2.3 s)
    "short-rest-hevc-10bit-portrait": RiseScene(
        seed=2,
        width=288,
        height=512,
        fps=60000 / 1001,
        px_per_m=1300.0,
        radius_m=0.006,
        density_ratio=0.88,
        rest_y_px=40.0,
        after_rest_s=0.15,
        look=Look(background="dark", berry_rgb=(85.0, 12.0, 25.0), photons_per_level=1.5, white_balance=-0.1),
        enc=Encoding(codec="hevc", pix_fmt="yuv420p10le", crf=28, time_base=1000, rotation_deg=90),
    ),
    # a small berry (R = 6 px) on a white backdrop, VP9, salt-and-pepper pixels, exposure flicker
    "small-vp9": RiseScene(
        seed=3,
        width=320,
        height=576,
        fps=50.0,
        px_per_m=1000.0,
        radius_m=0.006,
        density_ratio=0.7,
        rest_y_px=60.0,
        look=Look(background="white", berry_rgb=(215.0, 95.0, 115.0), salt_pepper=0.002, flicker=0.05),
        enc=Encoding(codec="vp9", crf=30),
    ),
}


@pytest.fixture(scope="module")
def rise_results(tmp_path_factory):
    root = tmp_path_factory.mktemp("foreign-rise")
    out = {}
    for name, spec in RISE_CASES.items():
        folder = render_rise(root / name, spec)
        try:  # a failing scene fails its own tests, not the others'
            out[name] = (analyze(folder, root / f"{name}-out"), json.loads((folder / "truth.json").read_text()))
        except CranberryError as exc:
            out[name] = exc
    return out


def _result(results, case):
    if isinstance(results[case], Exception):
        raise results[case]
    return results[case]


@pytest.mark.parametrize("case", list(RISE_CASES))
def test_rise_terminal_velocity(rise_results, case):
    m, truth = _result(rise_results, case)
    assert m["v_T_m_s"] == pytest.approx(truth["v_T_m_s"], rel=0.02)
    assert abs(m["v_T_m_s"] - truth["v_T_m_s"]) < max(4 * m["v_T_m_s_err"], 0.003 * truth["v_T_m_s"])


@pytest.mark.parametrize("case", list(RISE_CASES))
def test_rise_transient_time(rise_results, case):
    m, truth = _result(rise_results, case)
    assert m["tau_s_source"] == "fit"
    assert m["tau_s_s"] == pytest.approx(truth["tau_s_s"], rel=0.25)
    assert abs(m["tau_s_s"] - truth["tau_s_s"]) < 4 * m["tau_s_s_err"]


#: foreign float scenes (``random_float(seed)``) that failed before the waterline steps were measured above
#: each column's noise floor and the air/water colours of the berries' columns interpolated from clean ones
FLOAT_CASES = {
    3: "white backdrop, maroon R 9 px, JPEG: waterline 27 px low (h/R off by 2.9)",
    8: "dark backdrop, MJPEG portrait, R 7/9 px: waterline 137-144 px low (h/R off by 19-26)",
    10: "white backdrop, pink berries, portrait JPEG: waterline 33-82 px low (h/R off by 0.9-3.3), "
    "one berry unmeasured",
    16: "dark backdrop and water (about 10 levels apart), three large berries: 'no waterline found'",
}
FLOAT_TOLERANCE = 0.05
#: foreign float scenes where not every berry is measured yet, but each one measured must be right
FLOAT_PARTIAL_CASES = {
    21: "white backdrop, pink berries, low-bitrate H.264 (1.4 Mb/s): waterline 14-15 px low (h/R off by 0.4-0.8) "
    "before a waterline step had to persist past a thin line (one berry of four still unmeasured)",
}


@pytest.fixture(scope="module")
def float_results(tmp_path_factory):
    root = tmp_path_factory.mktemp("foreign-float")
    out = {}
    for seed in list(FLOAT_CASES) + list(FLOAT_PARTIAL_CASES):
        folder = render_float(root / f"float-{seed}", random_float(seed))
        try:
            out[seed] = (analyze(folder, root / f"float-{seed}-out"), json.loads((folder / "truth.json").read_text()))
        except CranberryError as exc:
            out[seed] = exc
    return out


@pytest.mark.parametrize("seed", list(FLOAT_CASES), ids=[f"seed{s}" for s in FLOAT_CASES])
def test_float_cap_height(float_results, seed):
    m, truth = _result(float_results, seed)
    assert len(m["berries"]) == len(truth["berries"]), m["warnings"]
    for b, t in zip(m["berries"], truth["berries"]):  # both left to right
        assert b["x_px"] == pytest.approx(t["x_px"], abs=2.0)
        err = b["h_over_R"] - t["h_over_R"]
        assert abs(err) < FLOAT_TOLERANCE, (b, t)
        assert abs(err) < 3 * b["h_over_R_err"], (b, t)


@pytest.mark.parametrize("seed", list(FLOAT_PARTIAL_CASES), ids=[f"seed{s}" for s in FLOAT_PARTIAL_CASES])
def test_float_cap_height_of_measured_berries(float_results, seed):
    m, truth = _result(float_results, seed)
    assert len(m["berries"]) >= len(truth["berries"]) - 1, m["warnings"]
    for b in m["berries"]:
        t = min(truth["berries"], key=lambda t: abs(t["x_px"] - b["x_px"]))
        assert b["x_px"] == pytest.approx(t["x_px"], abs=2.0)
        err = b["h_over_R"] - t["h_over_R"]
        assert abs(err) < FLOAT_TOLERANCE, (b, t)
        assert abs(err) < 3 * b["h_over_R_err"], (b, t)
