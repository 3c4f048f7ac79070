"""A synthetic scene's truth.json that is not a JSON object never stops a summary, a report or a figure."""

from __future__ import annotations

import json

import pytest

from pipeline.core.errors import DataWarning
from pipeline.core.scene import read_truth
from pipeline.core.summary import build_summary


@pytest.mark.parametrize(
    "text, why",
    [("{", "unreadable (JSONDecodeError"), ("[1, 2]", "not a JSON object (got [1, 2])"), (b"\xff\xfe{", "unreadable")],
    ids=("truncated", "a list", "not UTF-8"),
)
def test_a_bad_truth_file_is_left_out_with_a_warning(tmp_path, text, why):
    path = tmp_path / "truth.json"
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    with pytest.warns(DataWarning, match=r"truth\.json: truth file ") as said:
        assert read_truth(path) == {}
    assert why in str(said[0].message)
    assert read_truth(tmp_path / "none.json") == {}  # a filmed scene has none: no warning


def test_the_summary_goes_on_without_a_scene_s_bad_truth(tmp_path):
    good = {"scene": "good", "kind": "pile", "angle_deg": 30.0, "angle_deg_err": 0.5}
    bad = {**good, "scene": "bad"}
    files = []
    for m in (good, bad):
        (tmp_path / "scenes" / m["scene"]).mkdir(parents=True)
        files.append(tmp_path / f"{m['scene']}.json")
        files[-1].write_text(json.dumps(m))
    (tmp_path / "scenes" / "good" / "truth.json").write_text(json.dumps({"angle_deg": 29.0}))
    (tmp_path / "scenes" / "bad" / "truth.json").write_text("{")
    with pytest.warns(DataWarning, match="bad/truth.json"):
        table = build_summary(files, tmp_path / "scenes")
    rows = table.set_index("scene")
    assert rows.loc["good", "error"] == pytest.approx(1.0)
    assert rows.loc["bad", "value"] == 30.0 and rows.loc["bad", "truth"] != rows.loc["bad", "truth"]  # NaN
