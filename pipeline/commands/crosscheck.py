"""``cranberry crosscheck [--results results] [--scenes videos] [--pair RISE FLOAT[:BERRY]]...``.

Compares the density ratio of each berry seen in both a rise and a float
scene (same ``cranberry.id``, or paired with ``--pair``) and writes the
discrepancies, in units of the combined uncertainty, to ``results/crosscheck.csv``.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--results", type=Path, default=Path("results"), help="folder of <scene>/measurement.json")
    p.add_argument("--scenes", type=Path, default=Path("videos"), help="folder of the scene folders (for cranberry.id)")
    p.add_argument("--out", type=Path, help="CSV to write (default: RESULTS/crosscheck.csv)")
    p.add_argument(
        "--pair",
        nargs=2,
        action="append",
        default=[],
        metavar=("RISE", "FLOAT[:BERRY]"),
        help="also compare these two scenes (BERRY: 1-based, left to right; default: nearest radius)",
    )


def run(args: argparse.Namespace) -> int:
    from pipeline.classroom.crosscheck import Pair, crosscheck
    from pipeline.core.atomic import write_csv
    from pipeline.core.errors import CranberryError

    extra = []
    for rise, floating in args.pair:
        name, _, berry = floating.partition(":")
        if berry and not berry.isdigit():
            raise CranberryError(f"--pair: berry number must be a positive integer, got {berry!r}")
        extra.append(Pair(rise, name, int(berry) if berry else None))
    table = crosscheck(args.results, args.scenes, extra)
    out = args.out or args.results / "crosscheck.csv"
    write_csv(out, table)
    print(f"{out}: {len(table)} rise/float pairs")
    for row in table.itertuples():
        print(
            f"  {row.rise_scene} vs {row.float_scene} berry {row.berry}: rho {_f(row.density_ratio_rise)} (rise), "
            f"{_f(row.density_ratio_float)} from h/R ({_f(row.discrepancy_sigma, '+.1f')} sigma), "
            f"{_f(row.density_ratio_float_surface_tension)} with surface tension "
            f"({_f(row.discrepancy_surface_tension_sigma, '+.1f')} sigma)"
        )
    return 0


def _f(x, spec: str = ".3f") -> str:
    return "n/a" if x is None or math.isnan(x) else format(x, spec)
