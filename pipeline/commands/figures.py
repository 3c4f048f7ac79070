"""``cranberry figures KIND [--out DIR] [--results DIR]``: regenerate the paper's figures.

``cranberry figures aggregation --raft RUN_DIR`` draws instead the extra raft
figure (fig5b_raft.png) from a ``cranberry simulate`` folder's saved positions
(e.g. the million-berry bog of benchmarks/bench_bog.py).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from pipeline.kinds import KINDS


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("kind", choices=sorted(KINDS) + ["aggregation"], help="which paper section")
    p.add_argument("--out", type=Path, default=Path("results/figures"), help="output folder")
    p.add_argument(
        "--measurements",
        type=Path,
        nargs="*",
        default=[],
        help="measurement.json files to overlay on the model curves (the tracks and pictures they name are read "
        "from beside them)",
    )
    p.add_argument(
        "--scenes",
        type=Path,
        metavar="DIR",
        help="the scene folders: a synthetic scene's truth.json (DIR/<scene>/truth.json) is drawn beside its "
        "measurement where the figure has a place for it (Fig. 5's fitted A and Bo)",
    )
    p.add_argument(
        "--raft",
        type=Path,
        metavar="RUN_DIR",
        help="aggregation: only the raft figure, from this `cranberry simulate` folder (run.json, trajectory.npz)",
    )


def read_measurement(path: Path, inputs: tuple[str, ...] = (), kind: str | None = None) -> dict:
    """``path``'s measurement.json, with the files it names under the keys ``inputs`` in its ``files`` entry.

    Files are read only for a measurement of ``kind`` (any when None).
    Each such file lies beside measurement.json: a ``.csv`` is read as a
    DataFrame, a ``.png``/``.jpg`` as an RGB array (H x W x 3, uint8). A key
    the measurement does not have is skipped; an unreadable file is a
    :class:`~pipeline.core.errors.CranberryError` naming it.
    """
    from pipeline.core.errors import CranberryError
    from pipeline.core.summary import read_measurement as read_json

    m = read_json(path)
    files = {}
    for key in inputs if kind in (None, m.get("kind")) else ():
        if isinstance(m.get(key), str):
            file = path.parent / m[key]
            try:
                files[key] = _read_file(file)
            except (OSError, ValueError) as exc:
                raise CranberryError(f"unreadable {key} named by {path.name} ({exc})", file) from exc
    return {**m, "files": files}


def _read_file(file: Path):
    """A CSV as a DataFrame, an image as an RGB uint8 array."""
    if file.suffix.lower() == ".csv":
        import pandas as pd

        return pd.read_csv(file)
    import numpy as np
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(file) as im:
            return np.asarray(im.convert("RGB"))
    except UnidentifiedImageError as exc:
        raise ValueError("not an image") from exc


def run(args: argparse.Namespace) -> int:
    from pipeline.core.atomic import write_outputs
    from pipeline.core.errors import CranberryError
    from pipeline.core.scene import read_truth

    args.out.mkdir(parents=True, exist_ok=True)
    if args.raft is not None:
        from pipeline.simulation.figures import RAFT_FIGURE, raft_figure_from_run

        if args.kind != "aggregation":
            raise CranberryError("--raft draws an aggregation run: use `cranberry figures aggregation --raft DIR`")
        for name in ("run.json", "trajectory.npz"):
            if not (args.raft / name).is_file():
                raise CranberryError(f"no {name}: not a `cranberry simulate` output folder", args.raft)
        paths = [raft_figure_from_run(args.raft, args.out / RAFT_FIGURE)]
    elif args.kind == "aggregation":
        from pipeline.simulation.figures import make_aggregation_figures

        paths = make_aggregation_figures(args.out)
    else:
        kind = KINDS[args.kind]
        measurements = [read_measurement(path, kind.figure_inputs, args.kind) for path in args.measurements]
        measurements = [m for m in measurements if m.get("kind") == args.kind]
        if args.scenes is not None:
            measurements = [
                {**m, "truth": read_truth(args.scenes / str(m.get("scene", "")) / "truth.json")} for m in measurements
            ]
        paths = write_outputs(args.out, kind.stages().figures(measurements))
    for path in paths:
        print(path)
    return 0
