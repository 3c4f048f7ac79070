"""The pipeline on small POV-Ray renders of the validation set (validation/povray_scenes.py).

Only what the pipeline gets right today is asserted here (see
validation/README.md for the full table, failures included): the rise with
the ruler in the berry's plane (v_T within 2 %, its bobbing within 3 standard
errors) and the pile (angle within 2 degrees). The rise clip (82 frames, about
140 s of POV-Ray CPU) is rendered once into tests/data/rise-rt-5 and checked
here against what make_rise writes today; its first frame, the floats and the
pile are rendered at test time. The renders are skipped without POV-Ray.
"""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]

pytestmark = pytest.mark.slow
needs_povray = pytest.mark.skipif(shutil.which("povray") is None, reason="POV-Ray (povray) is not installed")

#: ``python -m validation.povray_scenes rise --seed 5 --out tests/data/rise-rt-5 --variant width=192 height=320
#: sub_frames=1 antialias=0.0`` (192x320 without motion blur); re-render it when
#: test_rise_clip_is_what_make_rise_writes fails
RISE_CLIP = ROOT / "tests" / "data" / "rise-rt-5"
RISE_SPEC = {"seed": 5, "width": 192, "height": 320, "sub_frames": 1, "antialias": 0.0}


def _analyze(folder: Path, out: Path) -> dict:
    from validation.measure import analyze

    m, error, _ = analyze(folder, out)
    assert m is not None, error
    return m


def _povray_scenes():
    sys.path.insert(0, str(ROOT))
    from validation import povray_scenes as ps

    return ps


@pytest.fixture(scope="module")
def rise_start(tmp_path_factory):
    """The rise clip's first frame rendered afresh (make_rise with ``n_frames=1``, :data:`RISE_SPEC`)."""
    pytest.importorskip("av")
    pytest.importorskip("cv2")
    return _povray_scenes().make_rise(tmp_path_factory.mktemp("povray") / "rise", n_frames=1, **RISE_SPEC)


@pytest.fixture(scope="module")
def pile(tmp_path_factory):
    pytest.importorskip("cv2")
    return _povray_scenes().make_pile(
        tmp_path_factory.mktemp("povray") / "pile", seed=5, width=480, height=300, antialias=0.0
    )


@pytest.fixture(scope="module")
def floats(tmp_path_factory):
    ps = _povray_scenes()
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


@needs_povray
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
    # the hanging rulers: left out (no warning), grey or beige beside the berries, their red ending far above
    # the water or their "cap" too tall
    reasons = ("something grey or beige", "not a berry: its red ends", "not a berry: its cap stands")
    assert any(any(r in w for r in reasons) for w in m["regions_left_out"])
    assert not any("not a berry" in w for w in m["warnings"])
    assert m["h_over_R_mean"] == pytest.approx(truth["h_over_R_mean"], abs=0.1)
    assert all(abs(e) < 0.03 and abs(z) < 3 for e, z in errors), errors


@needs_povray
def test_float_cranberries_in_the_papers_range(tmp_path):
    """Density ratio 0.6-0.9 (held-out seed 9): caps of 0.6-0.85 R whose arc above the wall's meniscus band is
    short; the submerged bottom gives R, so every berry is within 0.02 and its error covers the truth."""
    folder = _povray_scenes().make_float(
        tmp_path / "paper", seed=9, distance_m=0.7, dyed=False, density_ratio_range=(0.6, 0.9)
    )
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


@needs_povray
def test_float_camera_above_the_surface_is_honest(floats):
    """2 cm above the surface the level at the berries is uncertain: said so, and the errors cover the truth."""
    base, _, above = floats
    truth = json.loads((above / "truth.json").read_text())
    m = _analyze(above, base / "out-above")
    assert any("camera is above or below the surface" in w for w in m["warnings"])
    errors = _berry_errors(m, truth)
    assert errors and all(abs(z) < 3 for _, z in errors), errors


def test_rise_ruler_in_plane_gives_terminal_velocity(tmp_path):
    truth = json.loads((RISE_CLIP / "truth.json").read_text())
    m = _analyze(RISE_CLIP, tmp_path / "out-rise")
    assert m["v_T_m_s"] == pytest.approx(truth["v_T_m_s"], rel=0.02)
    assert m["tau_s_s"] == pytest.approx(truth["tau_s_s"], rel=0.10)
    # the berry bobs at the surface as models.bobbing says; seen through the water below the surface and
    # through the air above it, the track is distorted at the crests: the errors say so
    assert m["bob_note"] is None
    for key in ("bob_frequency_hz", "bob_damping_ratio"):
        assert abs(m[key] - truth[key]) < 3 * m[f"{key}_err"], key
    assert m["bob_frequency_hz_err"] < 0.05 * truth["bob_frequency_hz"]


def _leaves(x, path=""):
    """(path, value) of every number or string in a JSON document."""
    if isinstance(x, dict):
        return [leaf for k, v in x.items() for leaf in _leaves(v, f"{path}.{k}")]
    if isinstance(x, list):
        return [leaf for i, v in enumerate(x) for leaf in _leaves(v, f"{path}[{i}]")]
    return [(path, x)]


def test_rise_clip_is_what_make_rise_writes(tmp_path, monkeypatch):
    """tests/data/rise-rt-5 is make_rise's scene today: make_rise run with POV-Ray faked (black frames) writes
    the same POV-Ray scene text (every frame's berry position and spin), scene.yaml and truth.json (render
    times aside), so the POV-Ray render of that text is the clip."""
    pytest.importorskip("av")
    pytest.importorskip("cv2")
    ps = _povray_scenes()

    def black_frames(pov_text, workdir, size, frames=None, **_):
        monkeypatch.setattr(ps, "read_png", lambda _: np.zeros((size[1], size[0], 3), np.uint8))
        return [workdir / f"img{i:03d}.png" for i in range(frames or 1)]

    monkeypatch.setattr(ps, "povray", black_frames)
    folder = ps.make_rise(tmp_path / "rise", **RISE_SPEC)
    assert (folder / "pov" / "scene.pov").read_text() == (RISE_CLIP / "pov" / "scene.pov").read_text()
    assert (folder / "scene.yaml").read_text() == (RISE_CLIP / "scene.yaml").read_text()
    written, kept = (_leaves(json.loads((f / "truth.json").read_text())) for f in (folder, RISE_CLIP))
    assert [p for p, _ in written] == [p for p, _ in kept]
    for (path, a), (_, b) in zip(written, kept):
        if path not in (".spec.render_s", ".spec.total_s"):
            assert a == (pytest.approx(b, rel=1e-9, abs=1e-12) if isinstance(b, float) else b), path


@needs_povray
def test_rise_clip_first_frame_is_rendered_afresh(rise_start):
    """POV-Ray renders the clip's first frame today as it did (the codec's rounding aside: 9 x 9 px means
    within 12 levels), with the same truth and scene.yaml."""
    import av
    import cv2

    def first_frame(folder):
        with av.open(str(folder / "rise.mp4")) as c:
            return cv2.blur(next(c.decode(video=0)).to_ndarray(format="rgb24").astype(np.float32), (9, 9))

    assert (rise_start / "scene.yaml").read_text() == (RISE_CLIP / "scene.yaml").read_text()
    fresh, kept = (json.loads((f / "truth.json").read_text()) for f in (rise_start, RISE_CLIP))
    assert fresh["track_px"][0] == pytest.approx(kept["track_px"][0])
    assert np.abs(first_frame(rise_start) - first_frame(RISE_CLIP)).max() < 12


@needs_povray
def test_pile_angle_within_two_degrees(pile, tmp_path):
    truth = json.loads((pile / "truth.json").read_text())
    m = _analyze(pile, tmp_path / "out-pile")
    assert abs(m["angle_deg"] - truth["angle_deg"]) < 2.0


@needs_povray
def test_truth_reference_points_lie_on_rendered_ticks(rise_start):
    """The reference's tick points (projected through glass and water, then barrel-distorted) sit on dark ticks."""
    import av

    scene = __import__("yaml").safe_load((rise_start / "scene.yaml").read_text())
    with av.open(str(rise_start / "rise.mp4")) as c:
        frame = next(c.decode(video=0)).to_ndarray(format="gray").astype(float)
    for key in ("a", "b"):
        x, y = scene["reference"][key]
        col = frame[int(round(y)) - 6 : int(round(y)) + 7, int(round(x)) - 1 : int(round(x)) + 2].mean(axis=1)
        assert abs(int(np.argmin(col)) - 6) <= 1, (key, col.round())
