"""Scale through a tank wall: models.optics against Snell's law, and the scene.yaml ``optics`` key."""

from __future__ import annotations

import math

import numpy as np
import pytest

from models import optics
from pipeline.core.errors import CranberryError
from pipeline.core.scene import load_scene


def test_paraxial_apparent_distance_is_the_small_angle_limit_of_snell():
    d_app = optics.apparent_distance(0.6, 0.005, 0.05)
    assert d_app == pytest.approx(0.6 + 0.005 / 1.5 + 0.05 / 1.333, rel=1e-15)
    for a in (1e-6, 1e-4):
        assert optics.exact_lateral_scale(0.6, 0.005, 0.05, a) == pytest.approx(d_app, rel=1e-8)
    # away from the axis the water term shrinks by (n^2 - 1) a^2 / (2 n^2) of itself, as the docstring says
    a = math.radians(10)
    water = optics.exact_lateral_scale(0.6, 0.0, 0.05, a) - 0.6
    n = 1.333
    assert water / (0.05 / n) - 1 == pytest.approx(-(n * n - 1) * a * a / (2 * n * n), rel=0.03)


def test_plane_scale_ratio_of_a_ruler_on_the_front_glass():
    ratio = optics.plane_scale_ratio(0.6, 0.005, 0.05)
    assert ratio == pytest.approx(0.6 / (0.6 + 0.005 / 1.5 + 0.05 / 1.333), rel=1e-14)
    assert 0.93 < ratio < 0.94  # the ~6 % a ruler on the glass is off
    # a ruler in the berries' plane needs no correction; one deeper than the berries a ratio above 1
    assert optics.plane_scale_ratio(0.6, 0.005, 0.05, ruler_depth_m=0.05) == pytest.approx(1.0, abs=1e-15)
    assert optics.plane_scale_ratio(0.6, 0.005, 0.05, ruler_depth_m=0.1) > 1
    # no wall and no water: a plain pinhole ratio
    assert optics.plane_scale_ratio(1.0, 0.0, 0.0) == 1.0
    np.testing.assert_allclose(
        optics.plane_scale_ratio(np.array([0.4, 1.3]), 0.005, 0.05),
        [optics.plane_scale_ratio(0.4, 0.005, 0.05), optics.plane_scale_ratio(1.3, 0.005, 0.05)],
    )


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"camera_to_glass_m": 0.0}, "camera_to_glass_m"),
        ({"glass_thickness_m": -1e-3}, "glass_m"),
        ({"berry_depth_m": math.nan}, "water_m"),
    ],
)
def test_out_of_domain_is_a_value_error_naming_the_argument(kwargs, name):
    args = {"camera_to_glass_m": 0.6, "glass_thickness_m": 0.005, "berry_depth_m": 0.05, **kwargs}
    with pytest.raises(ValueError, match=name):
        optics.plane_scale_ratio(**args)


def _scene(tmp_path, extra: str):
    folder = tmp_path / "s"
    folder.mkdir(parents=True)
    (folder / "clip.mp4").write_bytes(b"")
    (folder / "scene.yaml").write_text(
        "kind: rise\nmedia: clip.mp4\nreference: {a: [100, 50], b: [100, 1050], length_m: 0.5}\n" + extra
    )
    return folder


def test_scene_scale_moves_to_the_berries_plane(tmp_path):
    plain = load_scene(_scene(tmp_path / "a", ""))
    assert plain.px_per_m == 2000.0 and plain.scale_correction == 1.0
    assert plain.scale_rel_err == pytest.approx(math.sqrt(2) * 0.5 / 1000)
    corrected = load_scene(
        _scene(tmp_path / "b", "optics: {camera_to_glass_m: 0.6, glass_thickness_m: 0.005, berry_depth_m: 0.05}\n")
    )
    assert corrected.px_per_m == pytest.approx(2000.0 * optics.plane_scale_ratio(0.6, 0.005, 0.05), rel=1e-14)
    # the +-5 mm tape-measure distances dominate the 0.07 % reading error
    assert 0.003 < corrected.scale_rel_err < 0.01
    exact = load_scene(
        _scene(
            tmp_path / "c",
            "optics: {camera_to_glass_m: 0.6, berry_depth_m: 0.05, ruler_depth_m: 0.05, distance_err_m: 0}\n",
        )
    )
    assert exact.scale_correction == pytest.approx(1.0, abs=1e-15)
    assert exact.scale_rel_err == pytest.approx(plain.scale_rel_err)


@pytest.mark.parametrize(
    "text, match",
    [
        ("optics: {camera_to_glass_m: 0.6}\n", "optics' lacks berry_depth_m"),
        ("optics: {camera_to_glass_m: 0.6, berry_depth_m: -0.01}\n", "must not be negative"),
        ("optics: {camera_to_glass_m: -1, berry_depth_m: 0.01}\n", "camera_to_glass_m"),
        ("optics: {camera_to_glass_m: 0.6, berry_depth_m: 0.01, lens: wide}\n", "unknown key 'optics.lens'"),
        ("optics: [0.6, 0.05]\n", "optics"),
        (
            "optics: {camera_to_glass_m: 1.0e-300, berry_depth_m: 0.05}\n",
            "camera_to_glass_m. = 1e-300 is outside",
        ),  # 6e300 m berries
        ("optics: {camera_to_glass_m: 0.6, berry_depth_m: 999.9}\n", "berry_depth_m"),
        (
            "optics: {camera_to_glass_m: 0.02, berry_depth_m: 0.05, distance_err_m: 0.5}\n",
            "leaves the scale uncertain by",
        ),
    ],
)
def test_bad_optics_is_a_one_line_error(tmp_path, text, match):
    with pytest.raises(CranberryError, match=match) as info:
        load_scene(_scene(tmp_path, text))
    assert "\n" not in str(info.value) and "scene.yaml" in str(info.value)
