"""The pipeline on small POV-Ray renders of the validation set (validation/povray_scenes.py).

Only what the pipeline gets right today is asserted here (see
validation/README.md for the full table, failures included): the rise with
the ruler in the berry's plane (v_T within 2 %) and the pile (angle within
2 degrees). Skipped without POV-Ray.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(shutil.which("povray") is None, reason="POV-Ray (povray) is not installed"),
]


def _analyze(folder: Path, out: Path) -> dict:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.run(
        [sys.executable, "-m", "pipeline.cli", "analyze", str(folder), "--out", str(out)],
        capture_output=True,
        text=True,
        env=env,
        cwd=ROOT,
    )
    assert proc.returncode == 0, proc.stderr[-500:]
    return json.loads((out / "measurement.json").read_text())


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


def test_rise_ruler_in_plane_gives_terminal_velocity(scenes):
    base, rise, _ = scenes
    truth = json.loads((rise / "truth.json").read_text())
    m = _analyze(rise, base / "out-rise")
    assert m["v_T_m_s"] == pytest.approx(truth["v_T_m_s"], rel=0.02)
    assert m["tau_s_s"] == pytest.approx(truth["tau_s_s"], rel=0.10)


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
