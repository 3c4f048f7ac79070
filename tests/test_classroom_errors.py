"""Bad classroom input: submissions, hidden truth, practice settings and notebooks.

Every case is a one-line error naming the file (exit status 2, no partial output), or, for a single bad
submission row, a per-row message naming file and line while the other rows are graded.
"""

from __future__ import annotations

import json
import math
import warnings

import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pipeline.classroom import feedback
from pipeline.core.errors import CranberryError

FINITE = st.floats(allow_nan=False, allow_infinity=False)


@pytest.fixture
def results(tmp_path):
    """A results folder with one pile measurement, and an empty scenes folder (no ``student:`` entries)."""
    folder = tmp_path / "results" / "heap"
    folder.mkdir(parents=True)
    m = {"kind": "pile", "scene": "heap", "runtime_s": 1.0, "angle_deg": 30.0, "angle_deg_err": 0.5}
    (folder / "measurement.json").write_text(json.dumps(m))
    (tmp_path / "videos").mkdir()
    return tmp_path / "results"


def grade(cranberry, tmp_path, results, text: str, name: str = "subs.csv"):
    """``cranberry grade`` of a submissions CSV holding ``text``, into ``tmp_path/g``."""
    subs = tmp_path / name
    subs.write_text(text, encoding="utf-8")
    out = tmp_path / "g"
    return cranberry("grade", subs, "--results", results, "--scenes", tmp_path / "videos", "--out", out)


def one_line_error(proc, *needles: str) -> str:
    """The single stderr line of a run that failed with exit status 2; it holds every one of ``needles``."""
    assert proc.returncode == 2, proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, proc.stderr
    for needle in needles:
        assert needle in lines[0], lines[0]
    return lines[0]


# --- submissions tables -------------------------------------------------------------------------


def test_a_column_named_twice_is_an_error_naming_file_and_column(cranberry, tmp_path, results):
    proc = grade(cranberry, tmp_path, results, "student,scene,quantity,value,student\nann,heap,angle_deg,30,bob\n")
    one_line_error(proc, "subs.csv", "line 1", "column 'student' appears 2 times")
    assert not (tmp_path / "g").exists()


@pytest.mark.parametrize("column", ["_file", "_line", "_error"])
def test_a_column_named_like_the_bookkeeping_is_ignored(cranberry, tmp_path, results, column):
    """A column of the file's own never collides with where a row came from (its file and line)."""
    text = f"student,scene,quantity,value,{column}\nann,heap,angle_deg,30.2,x\nann,heap,radius,1,y\n"
    proc = grade(cranberry, tmp_path, results, text)
    assert proc.returncode == 0, proc.stderr
    g = pd.read_csv(tmp_path / "g" / "grades.csv")
    assert g["status"].tolist() == ["graded", "error"] and g["pass"].tolist() == [True, False]
    assert g["message"][1].startswith("subs.csv line 3: unknown quantity 'radius'")


@pytest.mark.parametrize(
    "cells, needle",
    [
        ("1e308,", "value '1e308' is beyond any measurement's magnitude"),
        ("1.7e308,", "value '1.7e308' is beyond"),
        ("-1e308,", "value '-1e308' is beyond"),
        ("30,1e308", "uncertainty '1e308' is beyond"),
    ],
)
def test_a_value_no_measurement_can_have_is_not_graded(cranberry, tmp_path, results, cells, needle):
    text = f"student,scene,quantity,value,uncertainty\nbob,heap,angle_deg,30.1,\nann,heap,angle_deg,{cells}\n"
    proc = grade(cranberry, tmp_path, results, text)
    assert proc.returncode == 0, proc.stderr
    g = pd.read_csv(tmp_path / "g" / "grades.csv")
    assert g["status"].tolist() == ["graded", "error"] and g["pass"].tolist() == [True, False]
    assert g["message"][1].startswith(f"subs.csv line 3: {needle}")
    assert len(list((tmp_path / "g" / "feedback").glob("*.html"))) == 2


def test_a_failing_feedback_page_leaves_no_output(cranberry, tmp_path, results, monkeypatch):
    """The pages are made before anything is written: a failure leaves neither grades.csv nor feedback/."""

    def fail(path, rows):
        raise CranberryError("the plot failed", path)

    monkeypatch.setattr(feedback, "plot_rows", fail)
    proc = grade(cranberry, tmp_path, results, "student,scene,quantity,value\nann,heap,angle_deg,30\n")
    one_line_error(proc, "the plot failed")
    assert not (tmp_path / "g").exists()


@pytest.mark.slow
@settings(max_examples=300, deadline=None)
@given(ref=FINITE, half=st.floats(min_value=0, allow_infinity=False), value=FINITE, err=st.floats(min_value=0))
def test_the_feedback_axis_is_finite_and_wide_for_any_finite_numbers(ref, half, value, err):
    lo, hi = feedback.axis_range(ref, half, value, err)
    assert math.isfinite(hi - lo) and hi - lo > 0
    assert abs(hi - lo) >= 1e-9 * max(abs(lo), abs(hi))  # matplotlib can tell the limits apart


@pytest.mark.slow
def test_the_feedback_plot_draws_extreme_values_without_warning(tmp_path):
    big = 1.7976931348623157e308
    cases = [(30.0, 0.5, 1e308, 0.0), (30.0, None, -big, big), (-big, big, big, 1e-300), (0.0, 0.0, 5e-324, 0.0)]
    rows = pd.DataFrame(
        [
            {"scene": "s", "quantity": "q", "unit": "1", "reference": ref, "reference_err": ref_err}
            | {"value": value, "uncertainty": err, "tolerance_rel": 0.05, "pass": False}
            for ref, ref_err, value, err in cases
        ]
    )
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        png = feedback.plot_rows(tmp_path / "p.png", rows)
    assert png.stat().st_size > 0


# --- practice sets ------------------------------------------------------------------------------


def test_a_truncated_hidden_truth_is_an_error_naming_it(cranberry, tmp_path):
    hidden = tmp_path / "set" / "hidden"
    hidden.mkdir(parents=True)
    (hidden / "pile-ann.json").write_text('{"kind": "pile", "angle_deg": 31.2\n')
    subs = tmp_path / "subs.csv"
    subs.write_text("student,scene,quantity,value\nann,pile-ann,angle_deg,30\n")
    proc = cranberry("grade", subs, "--practice", tmp_path / "set")
    one_line_error(proc, "pile-ann.json: not valid JSON (")
    assert not (tmp_path / "set" / "grades").exists()


@pytest.mark.parametrize("text", ['{"kind": "pile", "secret": "s"', "[1, 2]"])
def test_a_broken_practice_settings_file_is_an_error_naming_it(cranberry, tmp_path, text):
    hidden = tmp_path / "set" / "hidden"
    hidden.mkdir(parents=True)
    (hidden / "practice.json").write_text(text)
    proc = cranberry("practice", "pile", "--students", "ann,bob", "--out", tmp_path / "set")
    one_line_error(proc, "practice.json: ", "not valid JSON (" if text.startswith("{") else "a JSON object")
    assert not (tmp_path / "set" / "scenes").exists()  # refused before rendering anything


@pytest.mark.slow
def test_practice_shows_its_progress_per_student_unless_quiet(cranberry, tmp_path):
    proc = cranberry("practice", "pile", "--students", "ann,bob", "--out", tmp_path / "a", "--secret", "s")
    assert proc.returncode == 0, proc.stderr
    assert "practice pile" in proc.stderr and "2/2" in proc.stderr and "student" in proc.stderr
    quiet = cranberry("practice", "pile", "--students", "ann,bob", "--out", tmp_path / "b", "--quiet")
    assert quiet.returncode == 0 and quiet.stderr == ""


# --- notebooks ----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "text, needle",
    [
        ('{"cells": "x"}', "no 'nbformat' key"),
        ("[]", "a notebook is a JSON object, got []"),
        ("{", "not valid JSON"),
        ('{"nbformat": 4, "nbformat_minor": 5, "metadata": {}, "cells": [5]}', "'cells' must be a list of cell"),
        ('{"nbformat": 4, "nbformat_minor": 5, "metadata": {}, "cells": [{"cell_type": 5}]}', "'cells' must be"),
        ('{"nbformat": 4, "nbformat_minor": 5, "cells": []}', "'metadata' is a required property"),
    ],
)
def test_a_file_that_is_no_notebook_is_an_error_naming_it(cranberry, tmp_path, text, needle):
    path = tmp_path / "bad.ipynb"
    path.write_text(text)
    proc = cranberry("exercise", path)
    one_line_error(proc, f"{path}: not a Jupyter notebook (", needle)
    assert not (tmp_path / "bad.student.ipynb").exists()
