"""A short cap above a surface band that hides the berry's outline (issue 13, POV-Ray float seed 50000):
the band's own top edge is no outline, the submerged bottom is found without the cap's circle, and
h/R's error covers a poorly known R."""

import json
import math

import cv2
import numpy as np
import pytest

from pipeline.core.scene import load_scene
from pipeline.kinds.float.detect import LEVEL_BAND_MAX_L, capillary_length_px, convex_excess, measure_frame
from tests.helpers import ROOT

AIR, BAND, WATER = (200.0, 210.0, 215.0), (170.0, 195.0, 215.0), (150.0, 195.0, 220.0)
CAP, SUBMERGED = (150.0, 40.0, 50.0), (90.0, 35.0, 60.0)
LEVEL, BAND_PX, ELL_PX = 180.0, 15.0, 15.0


def _band_scene(
    radius: float, h_over_r: float, seed: int = 0, band_px: float = BAND_PX, others: tuple = ()
) -> np.ndarray:
    """RGB float32 image (360 x 640): air, a ``band_px`` band above the level in front of everything, water;
    one berry at x = 320 whose cap shows above the band and whose lower part shows through the water, and
    ``others`` (x, R, h/R) drawn alike."""
    h, w, k = 360, 640, 4  # drawn at 4x and shrunk: anti-aliased edges
    yy, xx = (np.mgrid[0 : h * k, 0 : w * k] + 0.5) / k - 0.5
    img = np.empty((h * k, w * k, 3))
    img[:] = AIR
    img[yy >= LEVEL] = WATER
    for x, r, hr in ((320.0, radius, h_over_r), *others):
        disc = (xx - x) ** 2 + (yy - (LEVEL + r * (1.0 - hr))) ** 2 <= r**2
        img[disc & (yy < LEVEL)] = CAP
        img[disc & (yy >= LEVEL)] = SUBMERGED
    img[(yy >= LEVEL - band_px) & (yy < LEVEL)] = BAND
    img = cv2.resize(img, (w, h), interpolation=cv2.INTER_AREA)
    img = cv2.GaussianBlur(img, (0, 0), 0.7)
    return (img + np.random.default_rng(seed).normal(0.0, 1.0, img.shape)).astype(np.float32)


@pytest.mark.parametrize("radius, h_over_r", [(30.0, 0.7), (38.0, 0.5)])
def test_short_cap_above_a_band(radius, h_over_r):
    _, fits, *_ = measure_frame(_band_scene(radius, h_over_r), ELL_PX, "band.png")
    (fit,) = [f for f in fits if not isinstance(f, str)]
    # the band's top edge beside the cap is not the berry's outline: it no longer flattens the circle
    # (R came out 2.8 x too large on the POV-Ray scene), and the bottom seen through the water gives R
    assert math.isfinite(fit.radius_vertical_px)
    assert fit.radius_vertical_px == pytest.approx(radius, abs=1.0)
    assert abs(fit.h_over_R - h_over_r) < 0.05
    assert abs(fit.h_over_R - h_over_r) < 3.0 * fit.h_over_R_err


def test_water_beside_a_berry_is_not_a_hidden_neighbour():
    # POV-Ray float check 50017: the water columns nearest a berry showed the submerged bodies of
    # neighbours whose caps the surface band hides (no red region above the level), so the "water" colour
    # beside it was theirs, its bottom was read at their bottom (225.5 px for 217) and h/R came out
    # 0.77 +- 0.02 for 0.86; the columns showing red below the level are no clean water
    # (here the bottom read 9 px low was refused as no outline and h/R came out 0.57 +- 0.09 for 0.70)
    hidden = ((240.0, 30.0, 0.4), (400.0, 30.0, 0.4))  # caps 12 px tall, inside the 15 px band
    _, fits, *_ = measure_frame(_band_scene(30.0, 0.7, others=hidden), ELL_PX, "band.png")
    (fit,) = [f for f in fits if not isinstance(f, str)]
    assert fit.radius_vertical_px == pytest.approx(30.0, abs=1.0)
    assert abs(fit.h_over_R - 0.7) < 0.05
    assert abs(fit.h_over_R - 0.7) < 3.0 * fit.h_over_R_err


def test_convex_excess():
    # a well-known R adds nothing; h/R over R +- sigma is wider above than the linear step
    assert convex_excess(20.0, 30.0, 0.0) == 0.0
    assert convex_excess(20.0, 30.0, 0.3) < 0.2 * 20.0 * 0.3 / 30.0**2
    h, r, s = 20.0, 80.0, 27.0
    lin = h * s / r**2
    total = math.hypot(lin, convex_excess(h, r, s))
    assert total == pytest.approx(h / (r - s) - h / r)
    # R's interval reaching h / 2 (h <= 2 R): the top end is h/R = 2
    assert math.hypot(h * 30.0 / 25.0**2, convex_excess(h, 25.0, 30.0)) == pytest.approx(2.0 - h / 25.0)


def test_band_taller_than_a_level_meniscus_makes_the_level_uncertain():
    # POV-Ray float seed 60001 (camera 1 cm below the water): a band of 1.36 capillary lengths, under the
    # sqrt(2) a wetting glass can raise, was taken for a level view and the level came out 2.9 px off with
    # an error of 0.00 px (h/R z +3.6); such a band may be either, so the level's error grows with it
    def level_err(band_px):
        line, fits, *_ = measure_frame(_band_scene(38.0, 0.9, band_px=band_px), ELL_PX, "band.png")
        (fit,) = [f for f in fits if not isinstance(f, str)]
        return line.surface_band_px, fit.waterline_err_px

    band, err = level_err(BAND_PX)  # a level camera's glass meniscus (1 capillary length)
    assert band < LEVEL_BAND_MAX_L * ELL_PX and err < 0.5
    band, err = level_err(20.0)
    assert LEVEL_BAND_MAX_L * ELL_PX < band < math.sqrt(2.0) * ELL_PX
    assert err > 3.0  # 0.25 of the band, 0.7 of the way from a level camera's band to sqrt(2) ell


def test_one_dry_looking_point_at_the_top_is_no_meniscus():
    # POV-Ray float floor 60013 (clear water, air and water 10 levels apart, JPEG): one outline point at the
    # top of each measurable cap had an outside unlike the column's air, and the meniscus band was taken up
    # to it (24 px), leaving no outline above it: no berry measured. The band rises from the level
    folder = ROOT / "tests" / "data" / "float-rt-60013"
    scene = load_scene(folder)
    img = cv2.cvtColor(cv2.imread(str(scene.media)), cv2.COLOR_BGR2RGB).astype(np.float32)
    _, fits, *_ = measure_frame(img, capillary_length_px(scene), folder)
    truth = json.loads((folder / "truth.json").read_text())["berries"]
    measured = [f for f in fits if not isinstance(f, str)]
    assert len(measured) == 2  # the middle berry's cap (h/R 0.39) hides in the 16 px band
    for fit in measured:
        (t,) = [b for b in truth if abs(b["x_px"] - fit.x_px) < b["radius_px"]]
        assert abs(fit.h_over_R - t["h_over_R"]) < 2.0 * fit.h_over_R_err
