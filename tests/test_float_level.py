"""The undisturbed level in clear water behind a lossy codec, behind berries whose caps the surface band
hides, and where air and water look alike (issue 13, POV-Ray float scenes)."""

import json
import warnings

import cv2
import numpy as np
import pytest

from pipeline.core.scene import load_scene
from pipeline.kinds.float.detect import _column_edges, camera_off_level, capillary_length_px, measure_frame
from tests.helpers import ROOT
from tests.test_float_band import ELL_PX, _band_scene


@pytest.mark.parametrize("name", ["float-rt-60015", "float-rt-50100"])
def test_codec_blocks_in_clear_water_are_not_the_water_end(name):
    # clear water 6-8 levels from the backdrop, JPEG: the codec's blocks of the water's colour differ by
    # 3 levels (0.4 of air - water), and their edges, 1-30 px below the surface, were read as the water's
    # start; the level then tilted through them (60015: 9 deg, no waterline; 50100: 1.8 deg, the level
    # 4 px low at a berry measured h/R 0.69 +- 0.03 for 0.58)
    folder = ROOT / "tests" / "data" / name
    scene = load_scene(folder)
    img = cv2.cvtColor(cv2.imread(str(scene.media)), cv2.COLOR_BGR2RGB).astype(np.float32)
    line, *_ = measure_frame(img, capillary_length_px(scene), folder)
    for berry in json.loads((folder / "truth.json").read_text())["berries"]:
        assert abs(line.y(berry["x_px"]) - berry["waterline_y_px_at_berry"]) < 1.0


def test_hidden_caps_leave_the_waterline_fit():
    # POV-Ray float floor 60010 (camera 2 cm above, clear water): a berry whose cap the 26 px surface band
    # hides has no red region above the level, so its columns were taken for clean water; its top seen
    # through the water ended the "water" there, the band measured 13 px (a level camera's) and the level,
    # 3.3 px off, came with an error of 0.05-0.3 px (h/R z +2.6)
    band_px = 25.0
    hidden = tuple((x, 30.0, 0.3) for x in (80.0, 160.0, 240.0, 400.0, 480.0, 560.0))  # caps 9 px tall
    line, fits, *_ = measure_frame(_band_scene(34.0, 0.9, band_px=band_px, others=hidden), ELL_PX, "band.png")
    assert line.surface_band_px == pytest.approx(band_px, abs=2.0)
    assert camera_off_level(line, ELL_PX)
    (fit,) = [f for f in fits if not isinstance(f, str)]
    assert fit.waterline_err_px > 3.0


def test_air_and_water_alike_in_some_columns():
    # POV-Ray float check 50106: where the air and water colours of a column are equal the distances to
    # them were divided by zero (RuntimeWarning, NaN); such a column has no edge
    h, w, level = 90, 40, 45.0
    yy = np.arange(h)[:, None, None] + np.zeros((1, w, 1))
    air, water = np.array([200.0, 210.0, 215.0]), np.array([150.0, 195.0, 220.0])
    frac = np.clip(yy - level + 0.5, 0.0, 1.0)
    img = (air + frac * (water - air)).astype(np.float32)
    air_c, water_c = np.tile(air, (w, 1)), np.tile(water, (w, 1))
    water_c[:10] = air  # these columns: no contrast
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        edges, _, _ = _column_edges(img, air_c, water_c, slice(0, 20), slice(70, None))
    assert np.isnan(edges[:10]).all()
    assert np.allclose(edges[12:], level, atol=0.05)  # the 5-column smoothing along the surface reaches 2 over
