"""A heap on a plate seen from above (POV-Ray heaps, camera 1.7-2.8 cm above the plate at 0.7 m): the plate's
edge beside the heap is its far rim, above the heap's foot; the height is measured from between the two."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from pipeline.core.analysis import analyze

DATA = Path(__file__).parent / "data"


@pytest.mark.parametrize(
    "name",
    [
        "pile-rt-50006",  # the far rim found beside the heap: the height was 3.9 px (3.7 %) low, error 0.3 px
        "pile-rt-50014",  # the far rim 15 px above the heap's lowest pixels: no edge was found, the base line
        # through the front toes, the height 6.4 px high with an error of 0.7 px
    ],
)
def test_the_height_stands_on_the_foot_between_the_far_rim_and_the_front_toes(name, tmp_path):
    folder = DATA / name
    truth = json.loads((folder / "truth.json").read_text())
    m = analyze(folder, tmp_path / "out")
    assert abs(m["height_px"] - truth["height_px"]) < 2.0 * m["height_px_err"]
    # the foot's doubt is part of the error, not all of it hidden in it: a few per cent of the height at most
    assert m["height_px_err"] < 0.05 * truth["height_px"]
    assert not any("no plate edge" in w for w in m.get("warnings", []))


def test_a_line_through_two_edges_is_no_plate_edge(tmp_path):
    """pile-rt-60016: beside the heap's left the strongest step is the plate's far rim (dark table band above,
    light plate below), beside its right the band's top (light wall above, dark band below), 7 px higher; the
    line through both was the plate's edge, turned by 0.87 deg (roll error 0.016 deg): the flanks came out
    0.9 and 1.0 deg off, z -4.0 and +5.4. Steps of one sign give the rim on both sides."""
    folder = DATA / "pile-rt-60016"
    truth = json.loads((folder / "truth.json").read_text())
    m = analyze(folder, tmp_path / "out")
    assert abs(m["roll_deg"] - truth["roll_deg"]) < 2.0 * m["roll_deg_err"]
    for side in ("left_deg", "right_deg"):
        assert abs(m[side] - truth[side]) < 2.0 * m[f"{side}_err"], side


def test_the_plate_front_rim_below_the_toes_is_no_base_line(tmp_path):
    """pile-rt-50311 (camera 4.2 cm above the plate at 0.61 m): in the first window the strongest step beside
    the heap was the plate's front rim (its light top face above the darker side), 15-17 px below both toes'
    lowest pixels and 7 px below the heap's front foot; it was taken for the edge the heap stands on and the
    height came out 146.1 +- 0.5 px for 127.7 (z +36). The far rim, an ellipse curving away from the heap, holds
    a line only near the heap."""
    folder = DATA / "pile-rt-50311"
    truth = json.loads((folder / "truth.json").read_text())
    m = analyze(folder, tmp_path / "out")
    assert abs(m["height_px"] - truth["height_px"]) < 2.0 * m["height_px_err"]
    assert m["height_px_err"] < 0.08 * truth["height_px"]
    assert abs(m["roll_deg"] - truth["roll_deg"]) < 2.0 * m["roll_deg_err"]
    assert not any("no plate edge" in w for w in m.get("warnings", []))
