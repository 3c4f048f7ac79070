"""The rise berry's radius on its silhouette (pipeline.kinds.rise.edge) and the berry as its own ruler."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from pipeline.kinds.rise.edge import edge_radius
from pipeline.kinds.rise.fit import berry_scale_check


def _berry(
    radius: float,
    limb: float,
    blur_px: float = 0.0,
    streak_px: int = 0,
    size: int = 160,
    water: tuple = (205, 215, 220),
    board_at: float | None = None,
) -> np.ndarray:
    """A red disc on a pale background (``water``), 8x supersampled; its limb darkened to ``limb`` of the centre's
    brightness; ``board_at``: a white board left of the berry, from ``board_at`` radii of its centre outwards."""
    k = 8
    yy, xx = np.mgrid[0 : size * k, 0 : size * k]
    c = (size * k - 1) / 2
    rho = np.hypot(xx - c, yy - c) / (radius * k)
    inside = rho <= 1.0
    shade = 1.0 - (1.0 - limb) * np.clip(rho, 0, 1) ** 4  # dark towards the edge, as a lit sphere's limb
    img = np.empty((size * k, size * k, 3), np.float32)
    img[:] = water
    if board_at is not None:
        img[:, : int(round(c - board_at * radius * k))] = (240, 240, 240)
    img[inside] = np.array([150, 20, 35], np.float32)[None, :] * shade[inside, None]
    img = cv2.resize(img, (size, size), interpolation=cv2.INTER_AREA)
    if blur_px:
        img = cv2.GaussianBlur(img, (0, 0), blur_px)
    if streak_px:  # vertical motion blur
        img = cv2.blur(img, (1, streak_px))
    return img


@pytest.mark.parametrize("limb, blur, streak", [(1.0, 0.0, 0), (0.35, 0.0, 0), (0.35, 1.2, 0), (0.35, 0.8, 9)])
def test_edge_radius_does_not_depend_on_the_limb_or_vertical_blur(limb, blur, streak):
    r = 18.0
    img = _berry(r, limb, blur, streak)
    c = (img.shape[0] - 1) / 2
    # started from a moment radius 8 % low, as a shaded limb gives
    assert edge_radius(img, c + 0.4, c - 0.3, 0.92 * r) == pytest.approx(r, abs=0.25)


def test_edge_radius_is_not_pulled_out_to_a_board_beside_the_berry():
    """A white board 0.45 R beside a berry in blue-green water (the ChArUco board of the tilted preset): the water
    between lies less than half way from red to white, so a background taken on the board puts the edge there."""
    r = 14.0
    img = _berry(r, 0.6, 0.8, water=(70, 125, 150), board_at=1.45)
    c = (img.shape[0] - 1) / 2
    assert edge_radius(img, c, c, 0.95 * r) == pytest.approx(r, abs=0.25)


def test_edge_radius_refuses_what_it_cannot_measure():
    flat = np.full((100, 100, 3), 128, np.float32)  # no contrast on any ray
    assert np.isnan(edge_radius(flat, 50, 50, 10))
    assert np.isnan(edge_radius(flat, 50, 50, 1.0))  # too small to have an edge


def test_the_berry_as_its_own_ruler():
    # a ruler on the front glass: the measured radius 10 % small, beyond 2 sd of 3 % shape and its own 2.7 %
    fields, warnings = berry_scale_check(0.300, 0.001, measured=0.00675, measured_err=0.0002, caliper=0.0075)
    assert fields["scale_ratio_berry_over_given"] == pytest.approx(0.9)
    assert fields["scale_ratio_berry_over_given_err"] == pytest.approx(np.hypot(0.0002 / 0.0075, 0.03))
    assert fields["v_T_berry_scale_m_s"] == pytest.approx(0.300 / 0.9)
    assert len(warnings) == 1 and "not in the berry's plane" in warnings[0] and "optics" in warnings[0]
    # within the shape allowance: no warning, the same fields
    fields, warnings = berry_scale_check(0.300, 0.001, measured=0.0074, measured_err=0.0002, caliper=0.0075)
    assert not warnings and fields["v_T_berry_scale_m_s"] == pytest.approx(0.300 * 0.0075 / 0.0074)
