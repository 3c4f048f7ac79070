"""``cranberry analyze SCENE [--out DIR]``: one scene folder to measurement.json."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("scene", type=Path, help="scene folder (holds scene.yaml)")
    p.add_argument("--out", type=Path, help="output folder (default: results/<scene-name>)")
    p.add_argument("--detections", type=Path, help="reuse a detections.csv from `cranberry track`")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    from pipeline.core.analysis import analyze

    out = args.out or Path("results") / args.scene.resolve().name
    m = analyze(args.scene, out, args.detections, progress=not args.quiet)
    print(
        f"{out / 'measurement.json'}: {m['kind']} scene {m['scene']} in {m['runtime_s']:.2f} s, "
        f"{len(m['warnings'])} warning(s)"
    )
    return 0
