"""The pipeline on the POV-Ray validation set (issue 12, "Real optics").

Renders (or reuses, when ``truth.json`` and the media are already there) the
scenes of :data:`SCENES` under ``validation/renders/`` (git-ignored), runs
``cranberry analyze`` on each and writes ``results/bench/validation.csv``:

    scene, quantity, truth, measured, quoted_err, z, runtime_s, split, note

one row per measured quantity (float: one row per berry ``h_over_R[i]``,
matched to the truth by x; cluster: ``position_rms_px`` of the matched
centres, truth 0); a failed analysis is one row ``analysis`` with
``measured`` empty and the pipeline's one-line error in ``note``.
``z = (measured - truth) / quoted_err``.

Split: seed 1 of every kind was looked at while the generator was written
(``dev``), and so is each scene in ``TUNED`` (a pipeline constant was set on
it); nothing else in ``pipeline/`` was tuned on these scenes. The rest are
``held-out``.

    python benchmarks/bench_validation.py [--only rise float] [--rerender]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))  # for bench_coverage's scoring of the float mean

from bench_coverage import float_mean_truth  # noqa: E402

from validation import povray_scenes as ps  # noqa: E402
from validation.measure import analyze  # noqa: E402

RENDERS = ROOT / "validation" / "renders"
OUT_CSV = ROOT / "results" / "bench" / "validation.csv"

#: float berries drawn in the paper's range of cranberries
PAPER_FLOAT = {"camera_height_m": 0.001, "density_ratio_range": (0.6, 0.9)}
#: scenes a pipeline constant was set on (beyond seed 1 of every kind): the "dev" split
TUNED = {"float-s5-paper-clear"}

#: (scene name, kind, seed, generator keyword arguments); "<name>@glass" derives the ruler-on-glass
#: twin of a rendered rise/float scene (same media, scene.yaml reads the ruler taped on the front glass)
SCENES = [
    ("rise-s1-d060", "rise", 1, {"distance_m": 0.6}),
    ("rise-s2-d100-dyed", "rise", 2, {"distance_m": 1.0, "dyed": True}),
    ("float-s1-level", "float", 1, {"camera_height_m": 0.001}),
    ("float-s2-above", "float", 2, {"camera_height_m": 0.02}),
    ("float-s3-below", "float", 3, {"camera_height_m": -0.01}),
    ("float-s4-level-clear", "float", 4, {"camera_height_m": 0.001, "dyed": False, "distance_m": 0.7}),
    # berries in the paper's cranberry range (density ratio 0.6-0.9: caps 0.4-0.8 R, short arcs above the
    # wall's meniscus band); the float detector's EDGE_SYST_PX was set on seeds 4-6 of these (seed 5: dev)
    ("float-s5-paper-clear", "float", 5, {**PAPER_FLOAT, "dyed": False, "distance_m": 0.7}),
    ("float-s9-paper-clear", "float", 9, {**PAPER_FLOAT, "dyed": False, "distance_m": 0.7}),
    ("float-s10-paper-clear", "float", 10, {**PAPER_FLOAT, "dyed": False, "distance_m": 0.7}),
    ("pile-s1-d080", "pile", 1, {"distance_m": 0.8}),
    ("pile-s2-d060", "pile", 2, {"distance_m": 0.6}),
    ("pile-s3-d130", "pile", 3, {"distance_m": 1.3}),
    ("cluster-s1-h070", "cluster", 1, {"camera_height_m": 0.7}),
    ("cluster-s2-h110", "cluster", 2, {"camera_height_m": 1.1}),
    # a ChArUco board in the berry's plane, the camera turned 15 deg (towards -x), pitched 6 deg down, rolled
    # 3 deg; no anti-aliasing (a rise at 480 x 600 takes 10-30 min on 2 busy cores)
    (
        "rise-s5-d080-tilt-charuco",
        "rise",
        5,
        {
            "distance_m": 0.8,
            "board_square_m": 0.015,
            "yaw_deg": -15.0,
            "pitch_deg": 6.0,
            "roll_deg": 3.0,
            "width": 480,
            "height": 600,
            "sub_frames": 1,
            "rise_m": 0.15,
            "antialias": 0.0,
        },
    ),
]
#: rendered only with --extra (a rise takes 6-14 min on 2 busy cores; not run for the table in validation/README.md)
EXTRA = [("rise-s3-d045", "rise", 3, {"distance_m": 0.45})]
GLASS_TWINS = [
    "rise-s1-d060",
    "rise-s2-d100-dyed",
    "rise-s3-d045",
    "float-s1-level",
    "float-s2-above",
    "rise-s5-d080-tilt-charuco",
]
#: scenes with a "<name>-lens" twin whose scene.yaml names a lens file calibrated on a checkerboard clip
#: (``lens-<name>``, this seed) filmed by the same camera: ``cranberry calibrate-lens``
LENS_TWINS = {"rise-s1-d060": 12, "rise-s2-d100-dyed": 13, "rise-s5-d080-tilt-charuco": 11}

RISE_Q = ("v_T_m_s", "tau_s_s", "radius_m", "v_T_linear_m_s", "density_ratio")
PILE_Q = ("angle_deg", "left_deg", "right_deg")


def render(name, kind, seed, kwargs, rerender=False) -> tuple[Path, float | None]:
    folder = RENDERS / name
    if not rerender and (folder / "truth.json").is_file():
        return folder, None
    t = time.perf_counter()
    ps.MAKERS[kind](folder, seed, **kwargs)
    return folder, time.perf_counter() - t


def lens_file(name: str, seed: int, folder: Path) -> Path:
    """The lens file of scene ``name``'s camera: its checkerboard clip rendered (once) and calibrated."""
    spec = json.loads((folder / "truth.json").read_text())["spec"]
    clip = RENDERS / f"lens-{name}"
    if not (clip / "truth.json").is_file():
        cam = {k: spec[k] for k in ("width", "height", "f_px", "k1")}
        ps.make_lens_clip(clip, seed, **cam)
    board = json.loads((clip / "truth.json").read_text())["board"]
    out = clip / "phone.yaml"
    cmd = [sys.executable, "-m", "pipeline.cli", "calibrate-lens", str(clip / "lens.mp4")]
    cmd += ["--board", f"{board['cols']}x{board['rows']}", "--square-m", repr(board["square_m"]), "--out", str(out)]
    subprocess.run(cmd, check=True, cwd=ROOT, env=dict(os.environ, PYTHONPATH=str(ROOT)))
    return out


def _row(scene, q, truth, measured, err, runtime, split, note=""):
    z = (
        (measured - truth) / err
        if (err and err > 0 and truth is not None and measured is not None and math.isfinite(measured))
        else math.nan
    )
    return {
        "scene": scene,
        "quantity": q,
        "truth": truth,
        "measured": measured,
        "quoted_err": err,
        "z": z,
        "runtime_s": runtime,
        "split": split,
        "note": note,
    }


def rows_for(scene: str, kind: str, m: dict, truth: dict, folder: Path, out: Path, split: str) -> list[dict]:
    rt = m.get("runtime_s")
    rows = []
    warn = "; ".join(m.get("warnings", []))[:300]
    if kind == "rise":
        for q in RISE_Q:
            if q in m and q in truth:
                rows.append(_row(scene, q, truth[q], m[q], m.get(f"{q}_err"), rt, split))
        if "target" in m.get("plane", {}):  # a printed target in the berry's plane: no ruler ratio to report
            return rows
        rows.append(
            _row(
                scene,
                "scale_ratio(plane/ref)",
                1.0,
                truth["scale_ratio_plane_over_reference"],
                None,
                rt,
                split,
                "optics: px/m at the berry path over the reference's px/m",
            )
        )
    elif kind == "pile":
        for q in PILE_Q:
            rows.append(_row(scene, q, truth[q], m.get(q), m.get(f"{q}_err"), rt, split))
        img = 0.5 * (truth["image_left_deg"] + truth["image_right_deg"])
        rows.append(
            _row(
                scene,
                "angle_deg(vs image silhouette)",
                img,
                m.get("angle_deg"),
                m.get("angle_deg_err"),
                rt,
                split,
                "truth = the tangent cone's silhouette angle in the delivered picture",
            )
        )
    elif kind == "float":
        tb = truth["berries"]
        for i, b in enumerate(tb):
            cand = [mb for mb in m.get("berries", []) if abs(mb["x_px"] - b["x_px"]) < b["radius_px"]]
            if cand:
                mb = cand[0]
                rows.append(_row(scene, f"h_over_R[{i}]", b["h_over_R"], mb["h_over_R"], mb["h_over_R_err"], rt, split))
            else:
                rows.append(_row(scene, f"h_over_R[{i}]", b["h_over_R"], None, None, rt, split, "berry not measured"))
        # the mean over the berries it is over (in_h_over_R_mean), against the truth mean of the same berries
        meas = [b for b in m.get("berries", []) if b.get("in_h_over_R_mean")]
        rows.append(
            _row(
                scene,
                "h_over_R_mean",
                float_mean_truth(m, truth),
                m.get("h_over_R_mean"),
                m.get("h_over_R_mean_err"),
                rt,
                split,
                f"over {len(meas)} of {len(tb)} berries (truth: their mean); {warn}",
            )
        )
    elif kind == "cluster":
        rows.append(_row(scene, "n_berries", truth["n_berries"], m.get("n_berries"), m.get("n_berries_err"), rt, split))
        rows.append(
            _row(
                scene,
                "boom_radius_px",
                truth["boom_radius_px"],
                m.get("boom_radius_px"),
                m.get("boom_radius_px_err"),
                rt,
                split,
            )
        )
        tp = pd.read_csv(folder / truth["positions_csv"])
        tr = pd.read_csv(out / m["tracks_csv"])
        d = []
        for f, g in tr.groupby("frame"):
            t = tp[tp["frame"] == f][["x_px", "y_px"]].to_numpy()
            for x, y in g[["x_px", "y_px"]].to_numpy():
                dd = np.hypot(t[:, 0] - x, t[:, 1] - y)
                if dd.min() < truth["radius_px"]:
                    d.append(dd.min())
        rms = float(np.sqrt(np.mean(np.square(d)))) if d else math.nan
        rows.append(
            _row(
                scene,
                "position_rms_px",
                0.0,
                rms,
                None,
                rt,
                split,
                f"{len(d)} detections matched within R of a true centre, over {tp['frame'].nunique()} frames",
            )
        )
    return rows


def main(argv=None) -> pd.DataFrame:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--only", nargs="*", help="kinds to run (default: all)")
    ap.add_argument("--rerender", action="store_true")
    ap.add_argument("--extra", action="store_true", help="also the scenes of EXTRA")
    a = ap.parse_args(argv)
    rows = []
    todo = [s for s in SCENES + (EXTRA if a.extra else []) if not a.only or s[1] in a.only]
    for name, kind, seed, kwargs in todo:
        folder, rs = render(name, kind, seed, kwargs, a.rerender)
        if rs is not None:
            print(f"rendered {name} in {rs:.1f} s", flush=True)
        targets = [(name, folder)]
        if name in GLASS_TWINS:
            twin = RENDERS / f"{name}-glassruler"
            ps.with_reference(folder, twin, "glass")
            targets.append((twin.name, twin))
        if name in LENS_TWINS:
            twin = ps.with_camera(folder, RENDERS / f"{name}-lens", lens_file(name, LENS_TWINS[name], folder))
            targets.append((twin.name, twin))
        for scene, f in targets:
            split = "dev" if seed == 1 or name in TUNED else "held-out"
            truth = json.loads((f / "truth.json").read_text())
            out = ROOT / "results" / "validation" / scene
            m, err, wall = analyze(f, out)
            if m is None:
                rows.append(_row(scene, "analysis", None, None, None, round(wall, 2), split, err))
            else:
                rows.extend(rows_for(scene, kind, m, truth, f, out, split))
            print(f"analyzed {scene}: {'ok' if m else err}", flush=True)
    df = pd.DataFrame(
        rows, columns=["scene", "quantity", "truth", "measured", "quoted_err", "z", "runtime_s", "split", "note"]
    )
    OUT_CSV.parent.mkdir(parents=True, exist_ok=True)
    if a.only and OUT_CSV.is_file():  # keep the other kinds' rows
        old = pd.read_csv(OUT_CSV)
        old = old[~old["scene"].str.split("-").str[0].isin(a.only)]
        df = pd.concat([old, df], ignore_index=True)
    df.to_csv(OUT_CSV, index=False)
    with pd.option_context("display.width", 200, "display.max_rows", 500, "display.max_colwidth", 70):
        print(df.drop(columns=["note"]).to_string(index=False, float_format=lambda x: f"{x:.5g}"))
        failed = df[df["quantity"] == "analysis"]
        for _, r in failed.iterrows():
            print(f"FAILED {r['scene']}: {r['note']}")
    print(f"wrote {OUT_CSV}")
    return df


if __name__ == "__main__":
    main()
