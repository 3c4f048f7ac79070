"""``cranberry calibrate-lens CLIP --board 9x6 --square-m 0.025 --out phone.yaml``: the phone's lens file.

Film a printed checkerboard held still in 10-20 poses (tilted, near the picture's edges and corners)
at the resolution the scenes are filmed with; a scene's ``camera: phone.yaml`` then corrects its
points for the lens (docs/scenes.md, :mod:`pipeline._shared.lens`).
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path

#: frames searched for the board, spread over the clip
MAX_FRAMES = 60
#: most inner corners along a side of the board (OpenCV needs at least 3)
MAX_CORNERS = 100


def _board(text: str) -> tuple[int, int]:
    m = re.fullmatch(r"(\d{1,4})x(\d{1,4})", text)
    if not m or not all(3 <= int(n) <= MAX_CORNERS for n in m.groups()):
        raise argparse.ArgumentTypeError(
            f"--board must be COLSxROWS inner corners, 3-{MAX_CORNERS} each, e.g. 9x6, got {text[:40]!r}"
        )
    return int(m[1]), int(m[2])


def _positive(text: str) -> float:
    try:
        x = float(text)
    except ValueError:
        x = float("nan")
    if not 1e-4 <= x < 10:  # below 0.1 mm OpenCV's calibration fails (1e-300: cv2.error)
        raise argparse.ArgumentTypeError(f"--square-m must be a side in metres (0.0001-10), got {text!r}")
    return x


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("clip", type=Path, help="video (or image) of the checkerboard in several poses")
    p.add_argument("--board", type=_board, required=True, help="inner corners across x down, e.g. 9x6")
    p.add_argument("--square-m", type=_positive, required=True, help="side of one square (m)")
    p.add_argument("--out", type=Path, required=True, help="lens file to write (.yaml)")


def run(args: argparse.Namespace) -> int:
    from pipeline._shared.lens import calibrate, grey_frames, lens_from_mapping
    from pipeline.core.errors import CranberryError

    if args.out.suffix.lower() not in (".yaml", ".yml"):
        raise CranberryError("the lens file must end in .yaml", args.out)
    lens = calibrate(grey_frames(args.clip, None, MAX_FRAMES), *args.board, args.square_m, args.clip)
    try:  # never write a lens file that a scene would refuse: the loader's own checks
        lens_from_mapping(lens.facts(), args.clip)
    except CranberryError as exc:
        raise CranberryError(
            f"the clip does not determine the lens ({str(exc).split(': ', 1)[-1]}): film the board in more "
            "poses, tilted and across the picture",
            args.clip,
        ) from None
    lens.save(args.out)
    print(
        f"{args.out}: {lens.width}x{lens.height}, f {lens.fx:.1f} px, k1 {lens.dist[0]:+.4f}, "
        f"rms {lens.rms_px:.3f} px over {lens.views} views"
    )
    return 0
