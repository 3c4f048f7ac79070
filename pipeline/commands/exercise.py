"""``cranberry exercise NOTEBOOK [--out PATH]``: the student version of a classroom notebook."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("notebook", type=Path, help="instructor notebook (.ipynb) with cells tagged 'solution'")
    p.add_argument("--out", type=Path, help="student notebook to write (default: NAME.student.ipynb beside it)")


def run(args: argparse.Namespace) -> int:
    from pipeline.classroom.exercise import write_student_version

    out, gaps = write_student_version(args.notebook, args.out)
    print(f"{out}: {gaps} solution cells emptied")
    return 0
