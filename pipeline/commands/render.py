"""``cranberry render KIND --out DIR [--seed S] [--preset NAME]``: a synthetic scene with truth.

``cranberry render KIND --list`` prints the presets of KIND, one per line with what each varies.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from pipeline.kinds import KINDS


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("kind", choices=sorted(KINDS), help="scene kind")
    p.add_argument("--out", type=Path, help="scene folder to write (required unless --list)")
    p.add_argument("--seed", type=int, default=0, help="random seed, a non-negative integer (deterministic output)")
    p.add_argument("--preset", default="default", help="named variant (see --list)")
    p.add_argument("--list", action="store_true", help="list the presets of KIND, one line each, and exit")


def run(args: argparse.Namespace) -> int:
    from pipeline.core.errors import CranberryError

    stages = KINDS[args.kind].stages()
    presets = stages.presets
    if args.list:
        width = max(map(len, presets))
        print("\n".join(f"{name:<{width}}  {note}" for name, note in presets.items()))
        return 0
    if args.out is None:
        raise CranberryError("--out is required (the scene folder to write), unless --list")
    if args.preset not in presets:
        raise CranberryError(f"unknown preset {args.preset!r} for {args.kind} (known: {', '.join(presets)})")
    if args.seed < 0:  # numpy's seeding would fail with a traceback naming no option
        raise CranberryError(f"--seed {args.seed} must be a non-negative integer")
    folder = stages.render(args.out, args.seed, args.preset)
    print(f"{folder}: synthetic {args.kind} scene ({args.preset}, seed {args.seed})")
    return 0
