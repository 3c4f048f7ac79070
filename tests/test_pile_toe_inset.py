"""The toes' ends measured in the picture (POV-Ray heaps): the soft weight's half level lies about 1 px inside a
ray-traced toe's edge, twice the synthetic renderer's, the luma's half level at the outermost column marks it; and a
toe can be the red core's thin foot reaching past the berries, below half weight on the plate."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from pipeline.core.analysis import analyze

DATA = Path(__file__).parent / "data"


@pytest.mark.parametrize(
    "name",
    [
        "pile-rt-60000",  # berry toes: 1.4 px narrow with the fixed 2 x 0.52 px inset, error 0.55 px (z -2.6)
        "pile-rt-60001",  # the left toe a sliver: 2.8 px narrow, error 0.55 px (z -5.1)
        # check seeds, z +2.4 and -2.6 with the insets measured against each row's half weight: 50006's toes
        # measured 1.3 and 1.4 px out for 0.5 and 0.6; 50009's right toe the core's foot, below half weight past
        # the berry (rows 110-270 of the render, whose outline rows are unchanged)
        "pile-rt-50006",
        "pile-rt-50009",
    ],
)
def test_the_width_reaches_the_toes_edges_or_says_it_may_not(name, tmp_path):
    folder = DATA / name
    truth = json.loads((folder / "truth.json").read_text())
    m = analyze(folder, tmp_path / "out")
    assert abs(m["base_diameter_px"] - truth["base_diameter_px"]) < 2.0 * m["base_diameter_px_err"]
    assert m["base_diameter_px_err"] < 0.01 * truth["base_diameter_px"]  # a doubt of a few px, not of the heap


@pytest.mark.parametrize("name, media, foot", [("pile-rt-60001", "pile.jpg", -1), ("pile-rt-50009", "pile.png", +1)])
def test_a_core_foot_reaches_past_its_toe_and_a_berry_toe_has_none(name, media, foot):
    """60001's left toe is the core's foot, 2 rows thick at the mask's end; 50009's right foot is below half
    weight from the berry's end on (the mask ends 1.2 px inside the berry, the foot 3.1 px past the mask)."""
    import math

    import cv2

    from pipeline.kinds.pile.detect import _foot, segment

    rgb = cv2.cvtColor(cv2.imread(str(DATA / name / media)), cv2.COLOR_BGR2RGB)
    mask, weight, _ = segment(rgb, name)
    assert 1.5 < _foot(mask, weight, foot) < 5.0
    assert _foot(mask, weight, -foot) == -math.inf  # a berry


def test_detections_without_the_toe_inset_are_refused_in_one_line(tmp_path):
    """Detections tracked by an older version (no toe_inset_px): a one-line error naming the file, not a
    KeyError."""
    import pandas as pd

    from pipeline.core.detections import Detections
    from pipeline.core.errors import CranberryError
    from pipeline.core.scene import load_scene
    from pipeline.kinds.pile.fit import analyze as fit

    folder = DATA / "pile-rt-60000"
    table = pd.DataFrame({"frame": [0], "t_s": [0.0], "u_px": [0.0], "h_px": [1.0]})
    with pytest.raises(CranberryError, match="toe_inset_px.*track the scene again"):
        fit(load_scene(folder), Detections(table=table), tmp_path)
