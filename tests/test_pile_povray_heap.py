"""The POV-Ray heap's geometry (validation/povray_scenes.make_pile), without rendering it.

The truth is the cone the berry tops touch; a side view sees only the
outline of the berries, so the outline of the exact berry geometry (no
renderer, no detector) must have the cone's slope on both flanks and never
cross the cone's silhouette. Seed 6: a heap whose left outline, before the
berries along the silhouette generators, was 1.0 deg less steep than the cone.
"""

from __future__ import annotations

import json
import math
import re
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]

pytestmark = pytest.mark.slow  # the heap's 200000 dart throws: about a minute


def _berry_points(pov: str, n: int = 24) -> np.ndarray:
    """Surface points (m) of the pov file's ellipsoidal berries (``berry``: scale, rotate y*yaw, translate)."""
    th, ph = np.meshgrid(np.linspace(0, np.pi, n), np.linspace(0, 2 * np.pi, 2 * n))
    unit = np.stack([np.sin(th) * np.cos(ph), np.cos(th), np.sin(th) * np.sin(ph)], -1).reshape(-1, 3)
    pts = []
    for m in re.finditer(r"scale <([^>]*)> rotate y\*([-0-9.]+) translate <([^>]*)>", pov):
        p = unit * np.array([float(x) for x in m.group(1).split(",")])
        yaw = math.radians(float(m.group(2)))
        x = p[:, 0] * math.cos(yaw) + p[:, 2] * math.sin(yaw)  # POV-Ray's rotate about y
        z = -p[:, 0] * math.sin(yaw) + p[:, 2] * math.cos(yaw)
        pts.append(np.stack([x, p[:, 1], z], -1) + np.array([float(v) for v in m.group(3).split(",")]))
    return np.concatenate(pts)


def _top_per_column(pix: np.ndarray) -> dict[int, float]:
    cols = np.round(pix[:, 0]).astype(int)
    order = np.lexsort((pix[:, 1], cols))
    uc, first = np.unique(cols[order], return_index=True)
    return dict(zip(uc.tolist(), pix[order][first][:, 1].tolist()))


@pytest.fixture(scope="module")
def heap(tmp_path_factory):
    sys.path.insert(0, str(ROOT))
    from validation import optics
    from validation import povray_scenes as ps

    seen = {}

    def fake_render(pov, cam, antialias):
        seen["cam"] = cam
        w, h = cam.render_size
        return np.zeros((h, w, 3), np.float32), 0.0

    mp = pytest.MonkeyPatch()
    mp.setattr(ps, "_render_still", fake_render)
    try:
        folder = ps.make_pile(tmp_path_factory.mktemp("heap") / "pile", seed=6, distance_m=0.7)
    finally:
        mp.undo()
    assert isinstance(seen["cam"], optics.Camera)
    return folder, seen["cam"]


@pytest.fixture(scope="module")
def outlines(heap):
    """(truth, cone silhouette top per column, berry outline top per column, camera) in undistorted pixels
    (projected once for both tests)."""
    folder, cam = heap
    truth = json.loads((folder / "truth.json").read_text())
    H, th = truth["spec"]["height_m"], math.radians(truth["angle_deg"])
    ss, pp = np.meshgrid(np.linspace(0, H / math.sin(th), 300), np.linspace(0, 2 * np.pi, 1440))
    cone = np.stack([ss * math.cos(th) * np.cos(pp), H - ss * math.sin(th), ss * math.cos(th) * np.sin(pp)], -1)
    cone_top = _top_per_column(cam.project(cone.reshape(-1, 3))[0])
    berry_top = _top_per_column(cam.project(_berry_points((folder / "pov" / "scene.pov").read_text()))[0])
    return truth, cone_top, berry_top, cam


def test_no_berry_sticks_out_of_the_true_cone(outlines):
    truth, cone_top, berry_top, _ = outlines
    r_px = truth["radius_m"] * truth["spec"]["f_px"] / truth["spec"]["camera_distance_m"]
    assert min(berry_top[c] - y for c, y in cone_top.items() if c in berry_top) > -0.05 * r_px


def test_berry_outline_has_the_true_cone_slope_on_both_flanks(outlines):
    from pipeline.kinds.pile.measure import measure_profile

    truth, _, berry_top, cam = outlines
    base_y = cam.project((0.0, 0.0, 0.0))[0][1]
    u = np.array(sorted(berry_top), float)
    h = base_y - np.array([berry_top[c] for c in sorted(berry_top)])
    m = measure_profile(u[h > 0.5], h[h > 0.5], 0.0)  # the exact outline: no inset
    for side in ("left", "right"):
        assert abs(m[side]["tangent"] - truth[f"image_{side}_deg_undistorted"]) < 0.5, side
