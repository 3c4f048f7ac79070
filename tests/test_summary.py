"""summary.csv rows: values, truth, scores, and where each value comes from."""

from __future__ import annotations

import json
import math

import pytest

from pipeline.core.summary import COLUMNS, summary_rows

RISE = {
    "kind": "rise",
    "scene": "s",
    "runtime_s": 1.0,
    "v_T_m_s": 0.30,
    "v_T_m_s_err": 0.001,
    "tau_s_s": 0.20,
    "tau_s_s_err": 0.01,
    "drag_coefficient": 0.4,
    "drag_coefficient_err": 0.1,
    "sources": {"tau_s_s": "model", "drag_coefficient": "assumed"},
}


def test_only_measured_values_are_scored():
    rows = {r["quantity"]: r for r in summary_rows(RISE, {"v_T_m_s": 0.301, "tau_s_s": 0.25, "drag_coefficient": 0.4})}
    assert list(rows["v_T_m_s"]) == COLUMNS
    assert rows["v_T_m_s"]["source"] == "measured" and math.isclose(rows["v_T_m_s"]["z_score"], -1.0)
    for q, source in (("tau_s_s", "model"), ("drag_coefficient", "assumed")):
        assert rows[q]["source"] == source and rows[q]["truth"] == {"tau_s_s": 0.25, "drag_coefficient": 0.4}[q]
        assert all(math.isnan(rows[q][k]) for k in ("error", "rel_error", "z_score"))  # an assumption is no score


@pytest.mark.parametrize(
    "edit, needle",
    [
        ({"scene": 5}, "'scene' must be the scene's name, a non-empty string (got 5)"),
        ({"scene": None}, "'scene' must be the scene's name, a non-empty string (missing)"),
        ({"kind": ["rise"]}, "'kind' must be the scene kind, a non-empty string (got [\"rise\"])"),
        ({"kind": "raft"}, "scene kind 'raft' is not supported yet"),
        ({"sources": "measured"}, "'sources' must map quantities"),
        ([RISE], "a measurement must be a JSON object, got [{"),
    ],
)
def test_a_hand_edited_measurement_is_an_error_naming_it(cranberry, tmp_path, edit, needle):
    """A measurement.json whose scene, kind or sources is not what the pipeline writes: one line, no summary."""
    m = edit if isinstance(edit, list) else {k: v for k, v in (RISE | edit).items() if v is not None}
    path = tmp_path / "s" / "measurement.json"
    path.parent.mkdir()
    path.write_text(json.dumps(m))
    (tmp_path / "videos" / "s").mkdir(parents=True)
    proc = cranberry("summary", path, "--out", tmp_path / "summary.csv", "--scenes", tmp_path / "videos")
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and f"{path}: {needle}" in lines[0], proc.stderr
    assert not (tmp_path / "summary.csv").exists()
