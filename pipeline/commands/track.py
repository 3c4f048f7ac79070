"""``cranberry track SCENE --out DIR``: per-frame detections (detections.csv/json)."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("scene", type=Path, help="scene folder (holds scene.yaml)")
    p.add_argument("--out", type=Path, required=True, help="output folder")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    from pipeline.core.analysis import track
    from pipeline.core.scene import load_scene

    args.out.mkdir(parents=True, exist_ok=True)
    det = track(load_scene(args.scene), args.out, progress=not args.quiet, frames=True)
    print(f"{args.out / 'detections.csv'}: {len(det.table)} rows in {det.runtime_s:.2f} s")
    return 0
