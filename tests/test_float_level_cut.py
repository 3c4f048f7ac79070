"""The level at a float berry checked against where the surface cuts the berry seen through the water.

With the camera below the surface the submerged berry's straight top is the level at the berry itself (total
internal reflection hides what lies above it); the front waterline found lies 2-5 px lower there (issue 13:
ray-traced cameras 1 cm below had h/R errors of 0.11-0.14 from a quarter of the surface band). A phone's
look (``benchmarks/bench_phone_look.py``: tone curve, warm white balance, vignetting, noise, denoising,
sharpening, JPEG 70) hid the lower edge of a camera-above band in ray-traced scene 50013: the band's top was
taken for the level, h/R = 0.853 +- 0.014 for a true 1.200 (z -24.5)."""

import json

import numpy as np
import pytest

from pipeline.core.analysis import analyze
from pipeline.kinds.float.detect import _redness_map, grey_region, submerged_top
from tests.helpers import ROOT

DATA = ROOT / "tests" / "data"
RED, BAND, WATER = (170.0, 40.0, 50.0), (150.0, 200.0, 230.0), (190.0, 215.0, 225.0)
CLEAN = np.r_[np.ones(15, bool), np.zeros(50, bool), np.ones(15, bool)]  # the columns beside the berry (20-59)


def _cut_berry(top_edge: float | None, h: int = 100, w: int = 80) -> np.ndarray:
    """RGB picture: a red cap (rows 10-39) above a band without red (40 on), the berry's red body below
    ``top_edge`` (rows, continuous; the pixel rows it crosses are partly covered), or none."""
    img = np.empty((h, w, 3), np.float32)
    img[:] = WATER
    img[:40, :] = BAND
    img[10:40, 20:60] = RED
    if top_edge is not None:
        rows = np.arange(h, dtype=np.float32)
        cover = np.clip(rows + 0.5 - top_edge, 0.0, 1.0)[:, None]  # of each pixel row [i - 0.5, i + 0.5]
        body = cover * np.array(RED) + (1 - cover) * np.array(BAND)
        img[40:, 20:60] = body[40:, None, :]
    return img


@pytest.mark.parametrize("edge", [52.0, 55.3, 58.7])
def test_the_straight_top_of_the_submerged_berry_is_found_to_a_fraction_of_a_pixel(edge):
    top = submerged_top(_redness_map(_cut_berry(edge)), cx=40.0, half_width=20.0, y_from=40.0, y_to=90.0, clean=CLEAN)
    assert top == pytest.approx(edge, abs=0.3)


def test_without_a_band_between_cap_and_body_no_top_is_claimed():
    img = _cut_berry(None)
    img[40:, 20:60] = RED  # the berry red from the cap down: nothing cuts it
    assert submerged_top(_redness_map(img), cx=40.0, half_width=20.0, y_from=40.0, y_to=90.0, clean=CLEAN) is None
    assert (
        submerged_top(_redness_map(_cut_berry(None)), cx=40.0, half_width=20.0, y_from=40.0, y_to=90.0, clean=CLEAN)
        is None
    )


def test_a_shaded_berry_seen_through_the_water_is_no_band_above_a_cut():
    # a synthetic berry's submerged part dim at the top and redder below (no band in front of it): the dim
    # rows are the berry, unlike the water beside it, so no cut (one was found 32 px under the level of
    # synthetic scene 20054, and its h/R came 0.78 -> 1.48)
    img = _cut_berry(45.0)
    img[40:60, 20:60] = (110.0, 60.0, 70.0)  # dim red-brown
    assert submerged_top(_redness_map(img), cx=40.0, half_width=20.0, y_from=40.0, y_to=90.0, clean=CLEAN) is None


def _check(folder, out):
    m = analyze(folder, out)
    truth = json.loads((folder / "truth.json").read_text())["berries"]
    pairs = [(b, min(truth, key=lambda t: abs(t["x_px"] - b["x_px"]))) for b in m["berries"]]
    return m, pairs


@pytest.mark.slow
def test_a_camera_below_the_surface_gets_the_level_where_the_surface_cuts_each_berry(tmp_path):
    m, pairs = _check(DATA / "float-rt-60008", tmp_path)  # POV-Ray, camera 1 cm below the surface, 4 berries
    assert len(pairs) == 4
    for b, t in pairs:
        assert abs(b["waterline_y_px"] - t["waterline_y_px_at_berry"]) < 2.0  # the waterline found: 3.0-3.8 px low
        assert b["h_over_R_err"] < 0.06  # 0.11-0.14 from a quarter of the 22 px band before
        assert abs(b["h_over_R"] - t["h_over_R"]) < 2.0 * b["h_over_R_err"]
    assert sum("the camera is below the surface" in w for w in m["warnings"]) == 4


@pytest.mark.slow
def test_a_band_whose_lower_edge_is_missed_leaves_the_level_at_the_cut_with_the_band_as_its_doubt(tmp_path):
    m, pairs = _check(DATA / "float-rt-50013-phone", tmp_path)
    assert pairs
    for b, t in pairs:
        assert abs(b["h_over_R"] - t["h_over_R"]) < 2.0 * b["h_over_R_err"]
    assert any("camera above the surface?" in w for w in m["warnings"])


def test_a_region_pale_and_grey_beside_the_reddest_is_no_berry():
    assert grey_region(5.0, -3.0, 37.0, -0.003, 0.36) is not None  # a beige ruler: pale, and no redder than green
    assert grey_region(5.0, -3.0, 37.0, 0.046, 0.36) is None  # a cap a few pixels tall: pale, but red
    assert grey_region(22.7, -3.0, 37.0, 0.0, 0.36) is None  # a small shaded cap: 64 % of the way
    assert grey_region(5.0, -3.0, 5.0, 0.0, 0.0) is None  # the reddest region itself


@pytest.mark.slow
def test_a_beige_ruler_at_the_waterline_is_no_berry(tmp_path):
    # ray-traced 50017: two beige rulers are 89 % of the red regions' pixels and pull their threshold down to
    # themselves; the left ruler's lower end, at the waterline, was measured as a fourth berry (x = 34 px, h/R
    # 0.39 +- 0.20, a poor fit)
    m, pairs = _check(DATA / "float-rt-50017", tmp_path)
    assert [round(b["x_px"] / 10) for b, _ in pairs] == [15, 28, 51]
    assert sum("something grey or beige" in r for r in m["regions_left_out"]) >= 1
    for b, t in pairs:
        assert abs(b["h_over_R"] - t["h_over_R"]) < 2.0 * b["h_over_R_err"]


@pytest.mark.slow
def test_beige_rulers_a_warm_balance_hides_from_the_red_threshold_are_no_clean_water_columns(tmp_path):
    # ray-traced 50005 (camera level) through the phone's look: the warm balance raised the air's redness and
    # the hanging rulers (9.6-10.4 against the air's 3.2) were no red regions, so their columns were the
    # waterline's clean columns, the rulers' lower ends doubled the band there (31 px against the glass
    # meniscus's 15.5) and the camera was taken for one off level: h/R +- 0.20-0.21 for values within 0.02
    m, pairs = _check(DATA / "float-rt-50005-look", tmp_path)
    assert len(pairs) == 2
    assert not any("the water surface is seen as a band" in w for w in m["warnings"])
    for b, t in pairs:
        assert b["h_over_R_err"] < 0.03
        assert abs(b["h_over_R"] - t["h_over_R"]) < 2.0 * b["h_over_R_err"]


@pytest.mark.slow
def test_something_red_high_above_the_water_is_no_berry(tmp_path):
    # the phone's look (warm white balance) turned ray-traced scene 50000's beige ruler red enough: a fifth
    # "berry" at x = 598 px, h/R = 14.8 +- 7.4 (a short arc: the whole-sphere test could not refuse it)
    m, pairs = _check(DATA / "float-rt-50000-look", tmp_path)
    assert m["n_berries"] == 4
    assert any("red ends" in r for r in m["regions_left_out"])
    for b, t in pairs:
        assert abs(b["h_over_R"] - t["h_over_R"]) < 2.0 * b["h_over_R_err"]


@pytest.mark.slow
def test_every_berry_under_a_missed_band_is_measured_within_its_errors(tmp_path):
    # ray-traced 50004 (camera 2 cm above) through the phone's look: the waterline found is the band's top;
    # the berries' cuts lie 14-15 px lower. The berry at x = 501 px gave h/R 0.342 +- 0.081 for a true 0.621
    # (z -3.4), its level 10 px high with a 2.7 px error
    m, pairs = _check(DATA / "float-rt-50004-look", tmp_path)
    assert len(pairs) == 4
    for b, t in pairs:
        assert abs(b["h_over_R"] - t["h_over_R"]) < 2.0 * b["h_over_R_err"]
    assert sum("px below the waterline found" in w for w in m["warnings"]) == 4


@pytest.mark.slow
def test_a_berry_without_a_cut_of_its_own_takes_the_shift_the_other_berries_show(tmp_path):
    # ray-traced 60016 (camera 2 cm above) sharpened: the waterline found is the band's top; only the berry at
    # x = 175 px is measured, and its own cut is not seen; the other berry (x = 391 px, not measured) shows it
    # 12.8 px lower. Before: h/R 0.314 +- 0.079 for a true 0.521 (z -2.6), its level 7.6 px high
    m, pairs = _check(DATA / "float-rt-60016-sharp", tmp_path)
    ((b, t),) = pairs
    assert abs(b["h_over_R"] - t["h_over_R"]) < 2.0 * b["h_over_R_err"]
    assert any("where the surface cuts the berries" in w for w in m["warnings"])


@pytest.mark.slow
def test_where_air_and_water_look_alike_the_cap_is_not_taken_for_a_meniscus(tmp_path):
    # ray-traced 50016 (camera level, clear water before a cream backdrop: air and water 8 levels apart)
    # through the phone's look: every outline point of the berry at x = 422 px seemed wet (its outside nearer
    # the water's colour than the air's, sampled 20 px higher), and no berry was measured
    m, pairs = _check(DATA / "float-rt-50016-look", tmp_path)
    assert [round(b["x_px"] / 10) for b, _ in pairs] == [42]  # the other berry's cap hides behind the band
    ((b, t),) = pairs
    assert b["h_over_R_err"] < 0.03
    assert abs(b["h_over_R"] - t["h_over_R"]) < 2.0 * b["h_over_R_err"]
