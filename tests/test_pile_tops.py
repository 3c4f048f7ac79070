"""Berry tops on a POV-Ray heap's flanks (floor seed 60016): berries behind, seen in the gaps between surface
berries, stand out of those gaps by 0.6-0.8 px, the surface tops by 1.8-11.7 px; counted as tops they halved
four spacings and the radius (8.5 +- 0.9 px for 15.7, z -8)."""

from __future__ import annotations

import json
from pathlib import Path

from pipeline.core.analysis import analyze

DATA = Path(__file__).parent / "data"


def test_a_berry_seen_in_a_gap_is_no_top(tmp_path):
    folder = DATA / "pile-rt-60016"
    truth = json.loads((folder / "truth.json").read_text())
    m = analyze(folder, tmp_path / "out")
    assert abs(m["radius_px"] - truth["radius_px"]) < 2.0 * m["radius_px_err"]
