"""Pile and cluster scenes of another renderer (tests/foreign_pile_cluster.py), analysed end to end.

Seeds chosen for what once broke the analysis: a reddish wood table behind
the heap, toe berries touching the heap at a point only, a portrait
H.264 video whose wall and slate table form two background levels, a
15 deg heap only 1.4 berry diameters high (no flank fit before the tangent
line through the berry tops), a plate edge hard to find (an MJPEG video on
a slate table whose edge shows in chroma only, and in two of six frames a
narrow-window search took a block row for it: roll 0.0 deg against 2.2; a
low-quality JPEG on slate whose chroma edge snaps to the block rows and
whose luma edge is weak per column: no edge found, roll 0.4 deg off), and
a small HEVC cluster scene with a white boom on dark blue water.
"""

import json

import pytest

from pipeline.core.analysis import analyze
from tests.foreign_pile_cluster import random_cluster, random_pile, render_cluster, render_pile

pytestmark = pytest.mark.slow


@pytest.mark.parametrize("seed", [12, 16, 19, 2])
def test_foreign_pile_angle(seed, tmp_path):
    spec = random_pile(seed)
    if seed == 19:
        spec.n_frames = 3  # a still heap: three frames are enough, and fast
    folder = render_pile(tmp_path / "scene", spec)
    truth = json.loads((folder / "truth.json").read_text())
    m = analyze(folder, tmp_path / "out")
    # the tangent to the berry tops: within 0.5 deg (the mean-line fit read ~1 deg low) and 3 sd
    assert abs(m["angle_deg"] - truth["angle_deg"]) < 0.5
    assert abs(m["angle_deg"] - truth["angle_deg"]) < 3 * m["angle_deg_err"]
    for side in ("left_deg", "right_deg"):
        assert abs(m[side] - truth[side]) < 1.0
    assert abs(m["roll_deg"] - truth["roll_deg"]) < 0.5
    assert m["radius_px"] == pytest.approx(spec.radius_px, rel=0.25)


@pytest.mark.parametrize("seed", [1, 4])
def test_foreign_pile_roll(seed, tmp_path):
    """The camera roll from the plate edge on both sides of the heap, within 0.1 deg, and flanks within 3 sd."""
    spec = random_pile(seed)
    folder = render_pile(tmp_path / "scene", spec)
    truth = json.loads((folder / "truth.json").read_text())
    m = analyze(folder, tmp_path / "out")
    assert m["plate_edge_found"]
    assert abs(m["roll_deg"] - truth["roll_deg"]) < 0.1
    assert abs(m["roll_deg"] - truth["roll_deg"]) < 3 * m["roll_deg_err"] + 0.01
    for side in ("left_deg", "right_deg"):
        assert abs(m[side] - truth[side]) < 1.0
        assert abs(m[side] - truth[side]) < 3 * m[f"{side}_err"]
        assert m[f"{side}_err"] >= m[f"{side}_roll_err"]  # the roll's error is in the flank's
    assert abs(m["angle_deg"] - truth["angle_deg"]) < 3 * m["angle_deg_err"]


def test_foreign_pile_low_heap(tmp_path):
    """Seed 22: R = 22 px, H = 62 px; one to three tops per flank still give a line, with an honest error.

    Frame to frame the left flank swings by several degrees here (one top
    left between the exclusions: the envelope fallback), so only the
    3 sd honesty is asserted, not closeness.
    """
    spec = random_pile(22)
    spec.n_frames = 3
    folder = render_pile(tmp_path / "scene", spec)
    truth = json.loads((folder / "truth.json").read_text())
    m = analyze(folder, tmp_path / "out")
    assert abs(m["angle_deg"] - truth["angle_deg"]) < 3 * m["angle_deg_err"]
    # the supporting line of so few berries is degrees off: the plate edge is searched in a window
    # widened by its slope error, and found
    assert m["plate_edge_found"]
    assert abs(m["roll_deg"] - truth["roll_deg"]) < 0.1


def test_foreign_cluster(tmp_path):
    spec = random_cluster(0)
    folder = render_cluster(tmp_path / "scene", spec)
    truth = json.loads((folder / "truth.json").read_text())
    m = analyze(folder, tmp_path / "out")
    assert m["n_berries"] == truth["n_berries"]
    dr = m["boom_radius_px"] - truth["boom_radius_px"]
    assert abs(dr) < 1.0 and abs(dr) < 3 * m["boom_radius_px_err"]
    assert m["boom_center_px"] == pytest.approx(truth["boom_center_px"], abs=0.5)
    dp = m["g_r_peak_r_over_R"] - truth["g_r_peak_r_over_R"]
    assert abs(dp) < 0.05
    assert m["A"] == pytest.approx(truth["A"], rel=0.15)
    assert m["bond"] == pytest.approx(truth["bond"], rel=0.15)


def test_foreign_cluster_errors_honest(tmp_path):
    """Seed 6 (MJPEG, 30 berries at area fraction 0.44): A and tau were 10.7 and 17.1 sd off.

    The boom's inner edge is read ~0.5 px outside the truth here (within its
    0.5 px systematic error), and the raft pressed against the boom moves A
    and tau by far more than the berries' scatter does; the first frame's
    0.005 R localisation error, carried through the collisions, adds as much
    again. Both are now in the quoted errors (refits with the boom moved by
    its error and from perturbed first-frame centres).
    """
    spec = random_cluster(6)
    folder = render_cluster(tmp_path / "scene", spec)
    truth = json.loads((folder / "truth.json").read_text())
    m = analyze(folder, tmp_path / "out")
    for key in ("A", "bond", "tau_s"):
        assert abs(m[key] - truth[key]) < 3 * m[f"{key}_err"], key
        assert m[f"{key}_err"] < 0.25 * truth[key], key  # honest, not vacuous
        for part in ("stat", "horizon", "boom", "x0"):
            assert m[f"{key}_{part}_err"] >= 0.0
