"""``cranberry summary MEASUREMENT.json... --out summary.csv [--scenes videos]``."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "measurements", type=Path, nargs="*", help="measurement.json files (none: a summary of no scenes, its header)"
    )
    p.add_argument("--out", type=Path, required=True, help="summary CSV to write")
    p.add_argument(
        "--scenes", type=Path, default=Path("videos"), help="folder holding the scene folders (for truth.json)"
    )


def run(args: argparse.Namespace) -> int:
    from pipeline.core.atomic import write_csv
    from pipeline.core.summary import build_summary

    table = build_summary(args.measurements, args.scenes)
    write_csv(args.out, table)
    with_truth = table.dropna(subset=["truth"])
    print(
        f"{args.out}: {len(table)} rows from {len(args.measurements)} scenes"
        + (f", median |rel error| {with_truth['rel_error'].abs().median():.2%}" if len(with_truth) else "")
    )
    return 0
