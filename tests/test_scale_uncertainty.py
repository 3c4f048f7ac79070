"""The scale's own uncertainty (``scale_rel_err``: a reference's reading, ``optics``) in every length it makes.

Each length and speed in metres carries it once; a quantity in which it cancels (v_T on the berry's own
scale) or that is a ratio (h/R) does not; c_D ~ R / v_T^2 carries it as its formula does, not as if R and
v_T drew it apart. Detections are made once per scene and analysed with and without a scale error.
"""

from __future__ import annotations

import math
import shutil
from dataclasses import replace
from pathlib import Path

import pytest

from models import bobbing, rise
from pipeline.calibrate.yamledit import updated_text
from pipeline.core.analysis import track
from pipeline.core.errors import CranberryError
from pipeline.core.scene import Cranberry, load_scene
from pipeline.kinds.cluster.fit import detection_fields
from pipeline.kinds.cluster.measure import measure as cluster_measure
from pipeline.kinds.float.fit import analyze as float_analyze
from pipeline.kinds.rise.fit import ASSUMED_CD, ASSUMED_CD_ERR
from pipeline.kinds.rise.fit import analyze as rise_analyze

VIDEOS = Path(__file__).resolve().parents[1] / "videos"
REL = 0.04  # large against the errors of these clean scenes, so that the scale's share dominates


def _added(with_scale: float, without: float) -> float:
    """The relative error that ``with_scale`` adds to ``without`` in quadrature."""
    return math.sqrt(with_scale**2 - without**2)


def _rise_fields(scene, detections, tmp_path, rel):
    return rise_analyze(replace(scene, scale_rel_err=rel), replace(detections), tmp_path).fields


@pytest.fixture(scope="module")
def rise_tracked(tmp_path_factory):
    scene = load_scene(VIDEOS / "rise-120fps")
    return scene, track(scene, tmp_path_factory.mktemp("rise"))


def test_rise_lengths_and_speeds_carry_the_scale_once(rise_tracked, tmp_path):
    scene, detections = rise_tracked
    plain, scaled = (_rise_fields(scene, detections, tmp_path, rel) for rel in (0.0, REL))
    assert scaled["scale_rel_err"] == REL
    for key in ("radius_m", "v_T_m_s", "v_T_linear_m_s"):
        assert _added(scaled[key + "_err"], plain[key + "_err"]) == pytest.approx(REL * plain[key], rel=1e-6), key
    assert scaled["tau_s_s_err"] == pytest.approx(plain["tau_s_s_err"])  # seconds: no scale
    # rho = (k - 1/2) / (k + 1) of k = g tau_s / v_T, and c_D = 8 g R (1 - rho) / (3 v_T^2) with R and v_T on the
    # same scale: relative shares 1.5 k / (k + 1)^2 REL and REL / (k + 1) (R and v_T drawn apart gave 1.9 REL)
    k = 9.81 * plain["tau_s_s"] / plain["v_T_m_s"]
    assert _added(scaled["density_ratio_err"], plain["density_ratio_err"]) == pytest.approx(
        1.5 * k / (k + 1) ** 2 * REL, rel=0.1
    )
    assert _added(scaled["drag_coefficient_err"], plain["drag_coefficient_err"]) == pytest.approx(
        REL / (k + 1) * plain["drag_coefficient"], rel=0.3
    )


def test_a_caliper_radius_is_off_the_scale_and_v_T_on_the_berry_scale_has_none(rise_tracked, tmp_path):
    scene, detections = rise_tracked
    scene = replace(scene, cranberry=Cranberry(radius_m=0.0075))  # the truth's radius
    plain, scaled = (_rise_fields(scene, detections, tmp_path, rel) for rel in (0.0, REL))
    assert scaled["radius_m_err"] == plain["radius_m_err"] == 0.0
    measured = plain["radius_measured_m"]
    assert _added(scaled["radius_measured_m_err"], plain["radius_measured_m_err"]) == pytest.approx(REL * measured)
    # R_caliper / R_measured times v_T: the scale cancels
    assert scaled["v_T_berry_scale_m_s_err"] == pytest.approx(plain["v_T_berry_scale_m_s_err"])
    # c_D ~ R_caliper (1 - rho) / v_T^2: the scale through v_T only, (k + 2) / (k + 1) REL
    k = 9.81 * plain["tau_s_s"] / plain["v_T_m_s"]
    assert _added(scaled["drag_coefficient_err"], plain["drag_coefficient_err"]) == pytest.approx(
        (k + 2) / (k + 1) * REL * plain["drag_coefficient"], rel=0.1
    )


@pytest.mark.slow
def test_float_radius_carries_the_scale_and_h_over_R_does_not(tmp_path):
    scene = load_scene(VIDEOS / "float-photo")
    detections = track(scene, tmp_path)
    plain, scaled = (
        float_analyze(replace(scene, scale_rel_err=rel), replace(detections, warnings=[]), tmp_path).fields
        for rel in (0.0, REL)
    )
    assert scaled["scale_rel_err"] == REL and plain["berries"]
    for a, b in zip(plain["berries"], scaled["berries"]):
        assert _added(b["radius_m_err"], a["radius_m_err"]) == pytest.approx(REL * a["radius_m"])
        assert b["h_over_R_err"] == a["h_over_R_err"] and b["radius_px_err"] == a["radius_px_err"]


def test_cluster_boom_radius_in_metres_carries_the_scale(tmp_path):
    scene = load_scene(VIDEOS / "cluster-sample")
    detections = track(scene, tmp_path)
    plain, scaled = (
        detection_fields(s, cluster_measure(s, detections)) for s in (scene, replace(scene, scale_rel_err=REL))
    )
    assert scaled["scale_rel_err"] == REL
    assert _added(scaled["boom_radius_m_err"], plain["boom_radius_m_err"]) == pytest.approx(
        REL * plain["boom_radius_m"]
    )
    assert scaled["boom_radius_px_err"] == plain["boom_radius_px_err"]


def test_a_given_cluster_radius_puts_the_scale_into_the_lengths_in_R(tmp_path):
    """R in px is cranberry.radius_m px_per_m when given: g(r)'s peak in R carries the scale's error once and
    the area fraction N / r0^2 (r0 in R) twice; with the berries' own radius as R (pixels over pixels) none."""
    scene = load_scene(VIDEOS / "cluster-sample")
    assert scene.cranberry.radius_m is not None
    detections = track(scene, tmp_path)
    own = replace(scene, cranberry=replace(scene.cranberry, radius_m=None))
    for base, unit in ((scene, REL), (own, 0.0)):
        plain, scaled = (
            detection_fields(s, cluster_measure(s, detections)) for s in (base, replace(base, scale_rel_err=REL))
        )
        assert scaled["unit_rel_err"] == unit and plain["unit_rel_err"] == 0.0
        af, peak = plain["area_fraction"], plain["g_r_peak_r_over_R"]
        assert _added(scaled["area_fraction_err"], plain["area_fraction_err"]) == pytest.approx(
            2 * unit * af, abs=1e-12
        )
        assert _added(scaled["g_r_peak_r_over_R_err"], plain["g_r_peak_r_over_R_err"]) == pytest.approx(
            unit * peak, abs=1e-12
        )


def _float_scene(tmp_path, scale: str) -> Path:
    folder = tmp_path / "scene"
    folder.mkdir(parents=True)
    shutil.copy(VIDEOS / "float-photo" / "float.png", folder)
    (folder / "scene.yaml").write_text(f"kind: float\nmedia: float.png\n{scale}")
    return folder


def test_a_given_px_per_m_is_exact_unless_its_error_is_given(tmp_path):
    assert load_scene(_float_scene(tmp_path / "a", "px_per_m: 6000\n")).scale_rel_err == 0.0
    scene = load_scene(_float_scene(tmp_path / "b", "px_per_m: 6000\npx_per_m_err: 30\n"))
    assert scene.px_per_m == 6000.0 and scene.scale_rel_err == pytest.approx(0.005)
    for text, problem in (
        ("px_per_m_err: 30\nreference: {a: [0, 0], b: [0, 100], length_m: 0.01}\n", "beside px_per_m"),
        ("px_per_m: 6000\npx_per_m_err: -1\n", "must not be negative"),
        ("px_per_m: 6000\npx_per_m_err: 6000\n", "'px_per_m_err' = 6000 is outside"),
    ):
        folder = _float_scene(tmp_path / str(len(problem)), text)
        with pytest.raises(CranberryError, match=problem) as info:
            load_scene(folder)
        assert "scene.yaml" in str(info.value)


def test_a_ruler_marked_in_place_of_px_per_m_takes_its_error_away():
    text = "kind: float\nmedia: float.png\npx_per_m: 6000  # from the renderer\npx_per_m_err: 30\n"
    new = updated_text(text, {"reference": {"a": [0, 0], "b": [0, 100], "length_m": 0.01}})
    assert "px_per_m" not in new and "reference: {a: [0, 0], b: [0, 100], length_m: 0.01}" in new


@pytest.fixture(scope="module")
def terminal_tracked(tmp_path_factory):
    scene = load_scene(VIDEOS / "rise-terminal-start")
    return scene, track(scene, tmp_path_factory.mktemp("terminal"))


@pytest.mark.slow
def test_a_terminal_start_density_and_tau_carry_v_T_R_and_the_scale(terminal_tracked, tmp_path):
    """At the assumed c_D (terminal from the first frame), 1 - rho = 3 c_D v_T^2 / (8 g R) and tau_s =
    v_T (rho + 1/2) / ((1 - rho) g) carry v_T's and R's own errors besides c_D's spread, and the scale once
    (v_T and a measured R share it): rho by (1 - rho) REL, tau_s by |1 - c| REL, c = 3 / (2 rho + 1)."""
    scene, detections = terminal_tracked
    plain, scaled = (_rise_fields(scene, detections, tmp_path, rel) for rel in (0.0, REL))
    assert plain["sources"]["drag_coefficient"] == "assumed"
    v, r, rho, tau = plain["v_T_m_s"], plain["radius_m"], plain["density_ratio"], plain["tau_s_s"]
    cd, cd_err = ASSUMED_CD, ASSUMED_CD_ERR
    from_cd = abs(
        rise.density_ratio_from_terminal(v, r, cd - cd_err) - rise.density_ratio_from_terminal(v, r, cd + cd_err)
    )
    own = (1 - rho) * math.hypot(2 * plain["v_T_m_s_err"] / v, plain["radius_m_err"] / r)
    assert _added(plain["density_ratio_err"], from_cd / 2) == pytest.approx(own, rel=0.1)
    assert _added(scaled["density_ratio_err"], plain["density_ratio_err"]) == pytest.approx((1 - rho) * REL, rel=0.1)
    c = 3 / (2 * rho + 1)
    assert _added(scaled["tau_s_s_err"], plain["tau_s_s_err"]) == pytest.approx(abs(1 - c) * REL * tau, rel=0.1)


def test_the_bobbing_model_moves_R_and_rho_with_the_scale_together(rise_tracked, tmp_path):
    """f_0 of the bobbing model depends on R and rho; the scale moves both (R = R_px / px_per_m, and rho through
    v_T: rho = (k - 1/2) / (k + 1), k = g tau_s / v_T), so its share is |a + b| REL f_0 with a = d ln f_0 / d ln R
    and b = (d ln f_0 / d rho) (d rho / d ln v_T), not their quadrature sum."""
    scene, detections = rise_tracked
    plain, scaled = (_rise_fields(scene, detections, tmp_path, rel) for rel in (0.0, REL))
    r, rho, f0 = plain["radius_m"], plain["density_ratio"], plain["bob_model_natural_frequency_hz"]
    k = 9.81 * plain["tau_s_s"] / plain["v_T_m_s"]
    h = 1e-4
    a = (
        math.log(bobbing.natural_frequency(r * (1 + h), rho)) - math.log(bobbing.natural_frequency(r * (1 - h), rho))
    ) / (2 * h)
    b = (math.log(bobbing.natural_frequency(r, rho + h)) - math.log(bobbing.natural_frequency(r, rho - h))) / (2 * h)
    b *= -1.5 * k / (k + 1) ** 2
    share = _added(scaled["bob_model_natural_frequency_hz_err"], plain["bob_model_natural_frequency_hz_err"])
    assert share == pytest.approx(abs(a + b) * REL * f0, rel=0.1)


@pytest.mark.slow
def test_a_measured_contact_angle_carries_the_scale(tmp_path):
    """The meniscus beside a berry is fitted in capillary lengths in px (ell_m px_per_m): the scale's error
    moves the angle as re-tracking the scene at px_per_m (1 +- 1 %) does; an assumed angle does not move."""
    from pipeline.kinds.float.synth import FloatSpec, render_float

    spec = FloatSpec(
        seed=3, radii_m=(0.007, 0.006, 0.0065), h_over_R=(0.6, 0.8, 0.6), contact_angles_deg=(30.0, 55.0, 100.0)
    )
    scene = load_scene(render_float(tmp_path / "scene", spec))
    detections = track(scene, tmp_path / "t")
    plain, scaled = (
        float_analyze(replace(scene, scale_rel_err=rel), replace(detections, warnings=[]), tmp_path).fields["berries"]
        for rel in (0.0, REL)
    )
    stepped = []
    for k in (1.01, 0.99):
        s = replace(scene, px_per_m=scene.px_per_m * k)
        d = track(s, tmp_path / f"t{k}")
        stepped.append(
            [b["contact_angle_deg"] for b in float_analyze(s, replace(d, warnings=[]), tmp_path).fields["berries"]]
        )
    for a, b, up, down in zip(plain, scaled, *stepped):
        if a["contact_angle_source"] == "assumed":
            assert b["contact_angle_deg_err"] == a["contact_angle_deg_err"]
            continue
        slope = (up - down) / 0.02
        assert abs(slope) > 10.0  # the angle depends on the scale at all
        assert _added(b["contact_angle_deg_err"], a["contact_angle_deg_err"]) == pytest.approx(
            REL * abs(slope), rel=0.15
        )
