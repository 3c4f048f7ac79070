"""``cranberry grade [SUBMISSIONS.csv ...] [--practice DIR] [--out DIR]``: grade students' values.

Without ``--practice`` the reference is each scene's ``RESULTS/<scene>/measurement.json``,
and the ``student:`` entries of the scenes' ``scene.yaml`` are graded too; with
``--practice DIR`` it is the hidden truth of a practice set (``cranberry practice``).
Writes ``OUT/grades.csv`` and one feedback page per student in ``OUT/feedback/``;
rows that cannot be graded are kept with a message (exit status 0). Nothing is written
until every row is graded and every page made: a failure leaves no partial output.
"""

from __future__ import annotations

import argparse
from pathlib import Path


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "submissions",
        type=Path,
        nargs="*",
        help="CSV files with columns student, scene, quantity, value[, uncertainty, unit]",
    )
    p.add_argument("--results", type=Path, default=Path("results"), help="results folder (measurements)")
    p.add_argument("--scenes", type=Path, default=Path("videos"), help="scene folders (their student: entries)")
    p.add_argument("--practice", type=Path, help="grade against this practice set's hidden truth")
    p.add_argument("--tolerances", type=Path, help="YAML of relative tolerances merged over the defaults")
    p.add_argument("--out", type=Path, help="output folder (default: RESULTS/grades, or PRACTICE/grades)")


def run(args: argparse.Namespace) -> int:
    import pandas as pd

    from pipeline.classroom.feedback import write_feedback
    from pipeline.classroom.grading import (
        grade_rows,
        measurement_reference,
        merged_tolerances,
        read_submissions,
        scene_student_rows,
    )
    from pipeline.core.atomic import write_csv
    from pipeline.core.errors import CranberryError
    from pipeline.kinds import KINDS

    tolerance = merged_tolerances(args.tolerances)
    frames = [read_submissions(path) for path in args.submissions]
    if args.practice is not None:
        from pipeline.classroom.practice import truth_reference

        reference, out, results = truth_reference(args.practice), args.out or args.practice / "grades", None
    else:
        frames.append(scene_student_rows(args.scenes))
        reference, out, results = measurement_reference(args.results), args.out or args.results / "grades", args.results
    rows = pd.concat(frames, ignore_index=True).fillna("") if frames else pd.DataFrame()
    if rows.empty:
        raise CranberryError("nothing to grade: no submission rows (and no student: entries in the scenes)")
    grades = grade_rows(rows, reference, lambda kind: KINDS[kind].quantities, tolerance)
    pages = write_feedback(grades, out / "feedback", results)  # first: grades.csv is there only when all is
    write_csv(out / "grades.csv", grades)
    errors = grades[grades["status"] == "error"]
    print(
        f"{out / 'grades.csv'}: {len(grades)} rows, {int(grades['pass'].sum())} pass, "
        f"{int((grades['status'] == 'graded').sum() - grades['pass'].sum())} fail, {len(errors)} not graded; "
        f"{len(pages)} feedback pages in {out / 'feedback'}"
    )
    for message in errors["message"]:
        print(f"  {message}")
    return 0
