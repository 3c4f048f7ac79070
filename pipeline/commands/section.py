"""``cranberry section [--results results] [--scenes videos]``: finish a section whatever failed.

Rebuilds ``summary.csv`` and ``report.html`` from the scenes that have a current measurement, lists every
scene that has none with its one-line reason and log, and exits 1 when any scene failed (0 otherwise).
The Snakefile runs it when a run ends in an error, so a broken scene never leaves the section's summary
and report stale.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--results", type=Path, default=Path("results"), help="results folder")
    p.add_argument("--scenes", type=Path, default=Path("videos"), help="folder holding the scene folders")


def run(args: argparse.Namespace) -> int:
    from pipeline.classroom.report import write_report
    from pipeline.core.atomic import write_csv
    from pipeline.core.section import section_state
    from pipeline.core.summary import build_summary

    current, failed = section_state(args.results, args.scenes)
    write_csv(args.results / "summary.csv", build_summary(current, args.scenes))
    write_report(args.results, args.scenes, args.results / "report.html")
    print(
        f"{args.results / 'summary.csv'} and {args.results / 'report.html'}: {len(current)} scenes measured, "
        f"{len(failed)} without a measurement"
    )
    for name, why in failed.items():
        print(f"cranberry section: {name}: {why}", file=sys.stderr)
    return 1 if failed else 0
