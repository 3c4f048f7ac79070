"""A float scene's h/R error budget by source, berry by berry, against the truth of rendered scenes.

For each scene folder (synthetic or ray-traced, with its ``truth.json``) the first frame is measured
(:func:`pipeline.kinds.float.detect.measure_frame`) and each berry's h/R error is split into the terms of
:data:`pipeline.kinds.float.detect.BUDGET_TERMS` (each one's share of the variance, as an error: the
square roots add in quadrature to the frame's ``h_over_R_err``), printed beside the true error
(measured - truth, matched by x) and written to ``--csv``, with the level's offset at the berry
(``level_off_px``: the fitted waterline less truth.json's ``waterline_y_px_at_berry``, + = measured low; blank
where the truth has none) beside its quoted error (``level_err_px``). The camera height above the water (m) is
the ray-traced scene's (``spec.camera_height_m``; blank for the synthetic ones, level with the surface).

    python benchmarks/float_error_budget.py /work/floatrt-work/floor/float-rt-6000[0-3] [--csv out.csv]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pipeline.core.analysis import find_target  # noqa: E402
from pipeline.core.media import Media  # noqa: E402
from pipeline.core.scene import load_scene  # noqa: E402
from pipeline.kinds.float.detect import BUDGET_TERMS, capillary_length_px, measure_frame  # noqa: E402


def budget_rows(folder: Path) -> list[dict]:
    """One dict per berry fitted on the scene's first frame: truth, measurement, error terms."""
    scene = find_target(load_scene(folder))
    truth = json.loads((folder / "truth.json").read_text())
    img = next(iter(Media(scene.media, scene.frame_rate))).rgb().astype(np.float32)
    x0, y0, x1, y1 = scene.roi_box(img.shape[1], img.shape[0])
    ell_px = capillary_length_px(scene)
    line, fits, *_ = measure_frame(img[y0:y1, x0:x1], ell_px, scene.media)
    height = truth.get("spec", {}).get("camera_height_m", math.nan)
    rows = []
    for fit in fits:
        if isinstance(fit, str):
            continue
        t = min(truth["berries"], key=lambda b: abs(b["x_px"] - fit.x_px - x0))
        rows.append(
            {
                "scene": folder.name,
                "camera_height_m": height,
                "x_px": fit.x_px + x0,
                "R_px": fit.radius_px,
                "R_vert_px": fit.radius_vertical_px,
                "R_true_px": t["radius_px"],
                "arc_deg": fit.arc_deg,
                "rms_px": fit.rms_px,
                "band_px": line.surface_band_px,
                "level_off_px": float(line.y(fit.x_px)) + y0 - t.get("waterline_y_px_at_berry", math.nan),
                "level_err_px": fit.waterline_err_px,
                "h_over_R_true": t["h_over_R"],
                "h_over_R": fit.h_over_R,
                "err": fit.h_over_R_err,
                "z": (fit.h_over_R - t["h_over_R"]) / fit.h_over_R_err,
                **{k: math.sqrt(fit.terms.get(k, 0.0)) for k in BUDGET_TERMS},
            }
        )
    return rows


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("folders", nargs="+", type=Path)
    p.add_argument("--csv", type=Path)
    a = p.parse_args(argv)
    table = pd.DataFrame([r for f in a.folders for r in budget_rows(f)])
    with pd.option_context("display.width", 250, "display.max_columns", 40, "display.precision", 4):
        print(table.drop(columns=["x_px"]).to_string(index=False))
    if a.csv:
        table.to_csv(a.csv, index=False)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
