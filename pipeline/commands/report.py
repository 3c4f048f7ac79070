"""``cranberry report [--results results] [--scenes videos] [--out results/report.html]``."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--results", type=Path, default=Path("results"), help="results folder (measurement.json per scene)")
    p.add_argument("--scenes", type=Path, default=Path("videos"), help="scene folders (for truth.json)")
    p.add_argument("--out", type=Path, help="HTML file to write (default: RESULTS/report.html)")


def run(args: argparse.Namespace) -> int:
    from pipeline.classroom.report import write_report

    out = write_report(args.results, args.scenes, args.out or args.results / "report.html")
    print(f"{out}: {out.stat().st_size / 1e6:.1f} MB")
    return 0
