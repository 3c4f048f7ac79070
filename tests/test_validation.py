"""The pipeline on small POV-Ray renders of the validation set (validation/povray_scenes.py).

Only what the pipeline gets right today is asserted here (see
validation/README.md for the full table, failures included): the rise with
the ruler in the berry's plane (v_T within 2 %, its bobbing within 3 standard
errors) and the pile (angle within 2 degrees). Skipped without POV-Ray.
"""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(shutil.which("povray") is None, reason="POV-Ray (povray) is not installed"),
]


def _analyze(folder: Path, out: Path) -> dict:
    from validation.measure import analyze

    m, error, _ = analyze(folder, out)
    assert m is not None, error
    return m


@pytest.fixture(scope="module")
def scenes(tmp_path_factory):
    pytest.importorskip("av")
    pytest.importorskip("cv2")
    sys.path.insert(0, str(ROOT))
    from validation import povray_scenes as ps

    base = tmp_path_factory.mktemp("povray")
    rise = ps.make_rise(base / "rise", seed=5, width=192, height=320, sub_frames=1, antialias=0.0)
    pile = ps.make_pile(base / "pile", seed=5, width=480, height=300, antialias=0.0)
    return base, rise, pile


@pytest.fixture(scope="module")
def floats(tmp_path_factory):
    sys.path.insert(0, str(ROOT))
    from validation import povray_scenes as ps

    base = tmp_path_factory.mktemp("povray-float")
    level = ps.make_float(base / "level", seed=6, camera_height_m=0.001)
    above = ps.make_float(base / "above", seed=6, camera_height_m=0.02)
    return base, level, above


def _berry_errors(m: dict, truth: dict) -> list[tuple[float, float]]:
    """(h/R error, its z) of each measured berry matched to a true one within 10 px."""
    out = []
    for b in m["berries"]:
        t = min(truth["berries"], key=lambda t: abs(t["x_px"] - b["x_px"]))
        if abs(t["x_px"] - b["x_px"]) < 10:
            out.append((b["h_over_R"] - t["h_over_R"], (b["h_over_R"] - t["h_over_R"]) / b["h_over_R_err"]))
    return out


def test_float_level_camera_through_the_glass(floats):
    """Camera level with the surface, meniscus on the glass, oblong berries: each berry within 0.03, |z| < 3.

    Seed 6's berry at x = 158 px beside the hanging ruler is measured (the air above it, not the ruler's
    columns, says what air looks like there); the hanging rulers are not listed as berries.
    """
    base, level, _ = floats
    truth = json.loads((level / "truth.json").read_text())
    m = _analyze(level, base / "out-level")
    errors = _berry_errors(m, truth)
    assert len(errors) == len(truth["berries"]) == len(m["berries"]), m["warnings"]
    assert any("not a berry: its cap stands" in w for w in m["regions_left_out"])  # the rulers: no warning
    assert not any("not a berry" in w for w in m["warnings"])
    assert m["h_over_R_mean"] == pytest.approx(truth["h_over_R_mean"], abs=0.1)
    assert all(abs(e) < 0.03 and abs(z) < 3 for e, z in errors), errors


def test_float_cranberries_in_the_papers_range(tmp_path):
    """Density ratio 0.6-0.9 (held-out seed 9): caps of 0.6-0.85 R whose arc above the wall's meniscus band is
    short; the submerged bottom gives R, so every berry is within 0.02 and its error covers the truth."""
    sys.path.insert(0, str(ROOT))
    from validation import povray_scenes as ps

    folder = ps.make_float(tmp_path / "paper", seed=9, distance_m=0.7, dyed=False, density_ratio_range=(0.6, 0.9))
    truth = json.loads((folder / "truth.json").read_text())
    m = _analyze(folder, tmp_path / "out")
    errors = _berry_errors(m, truth)
    assert len(errors) == len(truth["berries"]) == 4, m["warnings"]
    assert all(abs(e) < 0.02 and abs(z) < 2 for e, z in errors), errors
    # radius_m is the R h/R is in: the vertical semi-axis where it is used (the cap's circle of these 5 %
    # oblong berries, on a short arc, is 4-36 % larger), within 3 % of the true one (1-2 % in pixels, ~1 % scale)
    vertical = [b for b in m["berries"] if b["radius_vertical_px"] is not None]
    assert vertical
    for b in vertical:
        t = min(truth["berries"], key=lambda t: abs(t["x_px"] - b["x_px"]))
        assert b["radius_vertical_px_err"] > 0
        assert abs(b["radius_m"] - t["radius_m"]) < 0.03 * t["radius_m"], (b, t)


def test_float_camera_above_the_surface_is_honest(floats):
    """2 cm above the surface the level at the berries is uncertain: said so, and the errors cover the truth."""
    base, _, above = floats
    truth = json.loads((above / "truth.json").read_text())
    m = _analyze(above, base / "out-above")
    assert any("camera is above or below the surface" in w for w in m["warnings"])
    errors = _berry_errors(m, truth)
    assert errors and all(abs(z) < 3 for _, z in errors), errors


def test_rise_ruler_in_plane_gives_terminal_velocity(scenes):
    base, rise, _ = scenes
    truth = json.loads((rise / "truth.json").read_text())
    m = _analyze(rise, base / "out-rise")
    assert m["v_T_m_s"] == pytest.approx(truth["v_T_m_s"], rel=0.02)
    assert m["tau_s_s"] == pytest.approx(truth["tau_s_s"], rel=0.10)
    # the berry bobs at the surface as models.bobbing says; seen through the water below the surface and
    # through the air above it, the track is distorted at the crests: the errors say so
    assert m["bob_note"] is None
    for key in ("bob_frequency_hz", "bob_damping_ratio"):
        assert abs(m[key] - truth[key]) < 3 * m[f"{key}_err"], key
    assert m["bob_frequency_hz_err"] < 0.05 * truth["bob_frequency_hz"]


def test_pile_angle_within_two_degrees(scenes):
    base, _, pile = scenes
    truth = json.loads((pile / "truth.json").read_text())
    m = _analyze(pile, base / "out-pile")
    assert abs(m["angle_deg"] - truth["angle_deg"]) < 2.0


def test_truth_reference_points_lie_on_rendered_ticks(scenes):
    """The reference's tick points (projected through glass and water, then barrel-distorted) sit on dark ticks."""
    import av
    import numpy as np

    _, rise, _ = scenes
    scene = __import__("yaml").safe_load((rise / "scene.yaml").read_text())
    with av.open(str(rise / "rise.mp4")) as c:
        frame = next(c.decode(video=0)).to_ndarray(format="gray").astype(float)
    for key in ("a", "b"):
        x, y = scene["reference"][key]
        col = frame[int(round(y)) - 6 : int(round(y)) + 7, int(round(x)) - 1 : int(round(x)) + 2].mean(axis=1)
        assert abs(int(np.argmin(col)) - 6) <= 1, (key, col.round())
