"""Photos beyond the analyses' memory budget are analysed downscaled by a whole factor (pipeline.core.downscale)."""

import json

import cv2
import numpy as np
import pytest
from PIL import Image

from pipeline.core import media
from pipeline.core.analysis import analyze
from pipeline.core.downscale import DOWNSCALED_NAME, downscaled_scene, photo_factor
from pipeline.core.errors import CranberryError
from pipeline.core.scene import load_scene
from pipeline.kinds.float.synth import FloatSpec, render_float


def test_pixel_values_follow_the_picture(tmp_path):
    folder = render_float(tmp_path / "s", FloatSpec(seed=1))
    text = (folder / "scene.yaml").read_text()
    text = text.replace("px_per_m: 6000.0", "reference: {a: [0, 10], b: [59, 10], length_m: 0.01}")
    (folder / "scene.yaml").write_text(text + "roi: [3, 4, 901, 399]\nwaterline: {a: [0, 229], b: [959, 231]}\n")
    scene = load_scene(folder)
    small = downscaled_scene(scene, 2, tmp_path / "small.png")
    assert small.px_per_m == pytest.approx(scene.px_per_m / 2)
    # pixel centres at integers: the centre of the 2 x 2 block of pixels 0 and 1 is 0 in the small picture
    assert small.reference_points == ((-0.25, 4.75), (29.25, 4.75))
    assert small.roi == (1, 2, 451, 200)  # pixel edges: the box still holds every pixel of the roi
    assert small.waterline == ((-0.25, 114.25), (479.25, 115.25))


@pytest.mark.slow
def test_a_photo_beyond_the_budget_is_measured_downscaled(tmp_path, monkeypatch):
    folder = render_float(tmp_path / "s", FloatSpec(seed=2))  # 960 x 400 = 384000 pixels
    full = analyze(folder, tmp_path / "full")
    monkeypatch.setattr(media, "MAX_IMAGE_PIXELS", 150_000)  # k = ceil(sqrt(384000 / 150000)) = 2
    assert photo_factor(load_scene(folder)) == 2
    half = analyze(folder, tmp_path / "half")
    assert any("analysed at 1/2 scale (480 x 200" in w for w in half["warnings"])
    small = cv2.imread(str(tmp_path / "half" / DOWNSCALED_NAME))
    assert small.shape == (200, 480, 3)
    truth = json.loads((folder / "truth.json").read_text())["berries"]
    assert len(half["berries"]) == len(full["berries"]) == len(truth)
    for h, f, t in zip(half["berries"], full["berries"], truth):
        assert h["x_px"] == pytest.approx((f["x_px"] + 0.5) / 2 - 0.5, abs=0.5)  # in the small picture's pixels
        assert h["radius_m"] == pytest.approx(f["radius_m"], abs=2 * h["radius_m_err"])
        assert abs(h["h_over_R"] - t["h_over_R"]) < 2 * h["h_over_R_err"]
        assert h["h_over_R_err"] > f["h_over_R_err"]  # fewer pixels, a larger error


def test_a_photo_too_large_even_to_downscale_is_one_line(tmp_path, monkeypatch):
    folder = render_float(tmp_path / "s", FloatSpec(seed=2))
    monkeypatch.setattr(media, "MAX_IMAGE_PIXELS", 100_000)
    monkeypatch.setattr("pipeline.core.downscale.MAX_PHOTO_PIXELS", 300_000)
    with pytest.raises(CranberryError, match=r"960 x 400 = 0 megapixels, more than the 0 MP read"):
        analyze(folder, tmp_path / "out")
    assert not (tmp_path / "out" / "measurement.json").exists()


def test_a_strip_of_a_photo_is_refused_before_it_is_decoded(tmp_path):
    """13 000 000 x 1 pixels (38 kB as PNG): downscaled by 2 to fit the budget, no row would be left."""
    folder = tmp_path / "s"
    folder.mkdir()
    Image.new("RGB", (13_000_000, 1), (200, 40, 40)).save(folder / "strip.png")  # beyond cv2.imwrite's width
    (folder / "scene.yaml").write_text("kind: pile\nmedia: strip.png\npx_per_m: 2000\n")
    with pytest.raises(CranberryError, match=r"13000000 x 1: .*\(1/2 scale\) it would be 6500000 x 0, too thin"):
        analyze(folder, tmp_path / "out")
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


@pytest.mark.slow
def test_the_pile_scene_downscaled_keeps_its_angle(tmp_path, monkeypatch):
    from pipeline.kinds.pile.synth import PileSpec, render_pile

    folder = render_pile(tmp_path / "p", PileSpec(seed=4, width=960, height=600, px_per_m=1650.0))
    full = analyze(folder, tmp_path / "full")
    monkeypatch.setattr(media, "MAX_IMAGE_PIXELS", 200_000)
    half = analyze(folder, tmp_path / "half")
    assert any("1/2 scale" in w for w in half["warnings"])
    assert abs(half["angle_deg"] - full["angle_deg"]) < 2 * np.hypot(half["angle_deg_err"], full["angle_deg_err"])
    assert half["height_m"] == pytest.approx(
        full["height_m"], abs=2 * np.hypot(half["height_m_err"], full["height_m_err"])
    )


def test_an_error_on_the_downscaled_photo_names_the_users_photo(cranberry, tmp_path, monkeypatch):
    cv2.imwrite(str(tmp_path / "IMG_7.png"), np.full((400, 960, 3), 128, np.uint8))  # no water, no berry
    (tmp_path / "scene.yaml").write_text("kind: float\nmedia: IMG_7.png\npx_per_m: 6000\n")
    monkeypatch.setattr(media, "MAX_IMAGE_PIXELS", 150_000)
    proc = cranberry("analyze", tmp_path, "--out", tmp_path / "out", "--quiet")
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1
    assert "IMG_7.png (analysed downscaled): no waterline found" in proc.stderr
    assert DOWNSCALED_NAME not in proc.stderr and not (tmp_path / "out" / DOWNSCALED_NAME).exists()
