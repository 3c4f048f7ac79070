"""``cranberry figures KIND [--out DIR] [--results DIR]``: regenerate the paper's figures."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from pipeline.kinds import KINDS


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("kind", choices=sorted(KINDS) + ["aggregation"], help="which paper section")
    p.add_argument("--out", type=Path, default=Path("results/figures"), help="output folder")
    p.add_argument(
        "--measurements", type=Path, nargs="*", default=[], help="measurement.json files to overlay on the model curves"
    )


def run(args: argparse.Namespace) -> int:
    from pipeline.core.atomic import write_outputs
    from pipeline.core.errors import CranberryError

    args.out.mkdir(parents=True, exist_ok=True)
    if args.kind == "aggregation":
        from pipeline.simulation.figures import make_aggregation_figures

        paths = make_aggregation_figures(args.out)
    else:
        measurements = []
        for path in args.measurements:
            try:
                m = json.loads(path.read_text())
            except (OSError, ValueError) as exc:
                raise CranberryError(f"unreadable measurement ({exc})", path) from exc
            if m.get("kind") == args.kind:
                measurements.append(m)
        paths = write_outputs(args.out, KINDS[args.kind].stages().figures(measurements))
    for path in paths:
        print(path)
    return 0
