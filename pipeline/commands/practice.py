"""``cranberry practice KIND --students ROSTER --out DIR [--preset P] [--secret S] [--quiet]``: a practice set.

One synthetic scene per student (different parameters, seeded by the student
id and the instructor's secret) with the truth kept in ``DIR/hidden/``; grade
the returned submissions with ``cranberry grade SUBMISSIONS.csv --practice DIR``. A progress bar on
stderr counts the students rendered (``--quiet``: none).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from pipeline.kinds import KINDS


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("kind", choices=sorted(KINDS), help="scene kind")
    p.add_argument(
        "--students",
        required=True,
        help="a file with one student id per line (or a CSV with a 'student' column), or a comma-separated list of ids",
    )
    p.add_argument("--out", type=Path, required=True, help="practice-set folder to write")
    p.add_argument("--preset", default="default", help="render preset (see `cranberry render KIND --list`)")
    p.add_argument("--secret", help="instructor secret mixed into the seeds (default: kept from DIR, else random)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def read_students(spec: str) -> list[str]:
    """Student ids from a roster file (lines, or CSV with a ``student`` column) or a comma list."""
    from pipeline.core.errors import CranberryError

    path = Path(spec)
    if not path.is_file():
        if "," in spec or not spec.endswith((".csv", ".txt")):
            return [s for s in spec.split(",")]
        raise CranberryError("student roster does not exist", path)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        raise CranberryError(f"unreadable student roster ({exc})", path) from exc
    lines = text.splitlines()
    if lines and "student" in [c.strip().lower() for c in lines[0].split(",")]:
        return _student_column(text, path)
    return lines


def _student_column(text: str, path: Path) -> list[str]:
    """The ``student`` column of a roster CSV. Empty cells past the header's columns (a spreadsheet's trailing
    commas) are dropped; a row with values beyond them (an unquoted comma in a name) is a one-line error
    naming the file and line: a practice set must not leave a student out, nor shift one into another's id."""
    import csv
    import io

    from pipeline.core.errors import CranberryError

    reader = csv.reader(io.StringIO(text, newline=""), skipinitialspace=True)
    try:
        records = [(reader.line_num, row) for row in reader]
    except csv.Error as exc:
        raise CranberryError(f"unreadable student roster ({exc})", path) from exc
    header = [c.strip().lower() for c in records[0][1]]
    while header and not header[-1]:
        header.pop()
    column = header.index("student")
    students = []
    for line, cells in records[1:]:
        if any(c.strip() for c in cells[len(header) :]):
            raise CranberryError(
                f"line {line}: {len(cells)} cells for the {len(header)} columns of the header "
                "(a comma in a name? quote it)",
                path,
            )
        students.append(cells[column] if column < len(cells) else "")
    return students


def run(args: argparse.Namespace) -> int:
    from pipeline.classroom.practice import make_practice_set

    students = read_students(args.students)
    roster = make_practice_set(args.kind, students, args.out, args.preset, args.secret, progress=not args.quiet)
    print(
        f"{args.out}: {len(roster)} {args.kind} scenes in {args.out / 'scenes'}, "
        f"truth in {args.out / 'hidden'} (keep it), template {args.out / 'submission_template.csv'}"
    )
    return 0
