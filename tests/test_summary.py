"""summary.csv rows: values, truth, scores, and where each value comes from."""

from __future__ import annotations

import math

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
