"""HEIC/HEIF photos (a phone camera's default format): read upright, measured as the PNG, broken ones refused;
photos OpenCV cannot decode read through Pillow."""

import json

import numpy as np
import pytest
from PIL import Image

from pipeline.core.analysis import analyze
from pipeline.core.media import Media
from pipeline.kinds.float.synth import FloatSpec, render_float

pillow_heif = pytest.importorskip("pillow_heif")
pillow_heif.register_heif_opener()


def _as_heic(png, heic, exif=None, quality=90):
    kwargs = {"quality": quality} | ({"exif": exif} if exif is not None else {})
    Image.open(png).convert("RGB").save(heic, **kwargs)


@pytest.mark.slow
def test_a_heic_photo_is_measured_as_its_png(tmp_path):
    folder = render_float(tmp_path / "png", FloatSpec(seed=3))
    heic = tmp_path / "heic"
    heic.mkdir()
    _as_heic(folder / "float.png", heic / "IMG_0042.HEIC")
    text = (folder / "scene.yaml").read_text().replace("media: float.png", "media: IMG_0042.HEIC")
    assert "IMG_0042.HEIC" in text
    (heic / "scene.yaml").write_text(text)
    a, b = analyze(folder, tmp_path / "out-png"), analyze(heic, tmp_path / "out-heic")
    truth = json.loads((folder / "truth.json").read_text())["berries"]
    assert len(a["berries"]) == len(b["berries"]) == len(truth)
    for p, h, t in zip(a["berries"], b["berries"], truth):
        assert abs(h["h_over_R"] - p["h_over_R"]) < 0.5 * p["h_over_R_err"]  # the codec moves it little
        assert abs(h["h_over_R"] - t["h_over_R"]) < 2 * h["h_over_R_err"]


def test_a_portrait_heic_is_turned_upright_by_its_exif_orientation(tmp_path):
    stored = np.zeros((40, 80, 3), np.uint8)
    stored[:10, :20] = 255  # the stored picture's top-left corner
    exif = Image.Exif()
    exif[0x0112] = 6  # "rotate 90 deg clockwise to show": a phone held upright
    Image.fromarray(stored).save(tmp_path / "p.heic", exif=exif.tobytes(), quality=95)
    (frame,) = list(Media(tmp_path / "p.heic"))
    rgb = frame.rgb()
    assert rgb.shape == (80, 40, 3)
    assert rgb[:10, -10:].mean() > 200 and rgb[:10, :10].mean() < 50  # now top-right


@pytest.mark.parametrize("suffix", ["jpg", "png", "webp", "tiff", "heic"])
def test_every_photo_format_is_turned_upright(tmp_path, suffix):
    # a TIFF with an orientation tag: OpenCV 5.1 fails ("Internal imread issue", several lines on stderr)
    stored = np.zeros((40, 80, 3), np.uint8)
    stored[:10, :20] = 255
    exif = Image.Exif()
    exif[0x0112] = 6
    Image.fromarray(stored).save(tmp_path / f"p.{suffix}", exif=exif.tobytes())
    rgb = next(iter(Media(tmp_path / f"p.{suffix}"))).rgb()
    assert rgb.shape == (80, 40, 3) and rgb[:10, -10:].mean() > 200


@pytest.mark.parametrize("content", [b"", b"\x00\x00\x00\x18ftypheic\x00\x00\x00\x00mif1heic", b"not an image at all"])
def test_a_broken_heic_is_one_line_and_exit_2(cranberry, tmp_path, content):
    (tmp_path / "IMG.heic").write_bytes(content)
    (tmp_path / "scene.yaml").write_text("kind: float\nmedia: IMG.heic\npx_per_m: 6000\n")
    proc = cranberry("analyze", tmp_path, "--out", tmp_path / "out")
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1
    assert "IMG.heic" in proc.stderr and not (tmp_path / "out" / "measurement.json").exists()
