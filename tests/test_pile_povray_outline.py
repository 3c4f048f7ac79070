"""The POV-Ray heap's outline truth (validation/povray_scenes.pile_outline_truth), without rendering."""

from __future__ import annotations

import pytest

from validation.optics import Camera
from validation.povray_scenes import pile_outline_truth


def test_outline_truth_of_spheres_seen_level_from_afar():
    """Two spheres (r 6 mm) in contact on the plate, seen level with the plate from 100 m at f 10^6 px (a
    pinhole, no barrel): 10^4 px per m, so 120 px high, 240 px toe to toe, their spacing 120 px (radius 60 px);
    an oblong berry turned along the view (yaw 90 deg) is as wide as a sphere, turned across it 5 % wider."""
    r, f, d = 0.006, 1.0e6, 100.0
    cam = Camera(location=(0.0, 0.0, -d), width=640, height=400, f_px=f)
    feet = [(-2 * r, 0.0, 0.0), (2 * r, 0.0, 0.0)]
    centres = [(-r, r, 0.0), (r, r, 0.0)]
    along_view = pile_outline_truth(cam, centres, [90.0, 90.0], r, 1.05, [range(2)], feet)
    assert along_view["height_px"] == pytest.approx(120.0, rel=1e-3)
    assert along_view["base_diameter_px"] == pytest.approx(240.0, rel=1e-3)
    assert along_view["radius_px"] == pytest.approx(60.0, rel=1e-6)
    across = pile_outline_truth(cam, centres, [0.0, 0.0], r, 1.05, [range(2)], feet)
    assert across["base_diameter_px"] == pytest.approx(120.0 + 2 * 1.05 * 60.0, rel=1e-3)
    assert across["height_px"] == pytest.approx(120.0, rel=1e-3)
