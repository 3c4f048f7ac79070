"""Cluster fit cost: CPU and wall time, simulations and answers of the A, Bo, tau fit per scene (issue 15).

Renders (once, cached under results/bench/cluster_fit_scenes/) cluster scenes
of the given presets and seeds, tracks each once, simulates the (A, Bo) sweep
(:func:`pipeline.kinds.cluster.fit.sweep_landscape`) and then runs
:func:`~pipeline.kinds.cluster.fit.fit_parameters` (the two-stage least
squares and its error refits) once per refit tolerance of ``--refit-tol``, in
this one process, so the rows of a scene compare them on the same machine
load. The value replaces :data:`~pipeline.kinds.cluster.fit.REFIT_TOL` for
that run only (default: the main fit's 1e-8, which the refits had before, and
the module's own value).

    nice -n 10 python benchmarks/bench_cluster_fit.py [--scenes default:1 default:2 shrink:3] [--refit-tol 1e-8 1e-4]

writes results/bench/cluster_fit.csv: scene, refit_tol, sweep_cpu_s, fit_cpu_s, fit_wall_s,
simulations, and per parameter its value, quoted error and the truth.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pipeline.core.analysis import track  # noqa: E402
from pipeline.core.scene import load_scene  # noqa: E402
from pipeline.kinds.cluster import fit as cluster_fit  # noqa: E402
from pipeline.kinds.cluster.measure import measure  # noqa: E402
from pipeline.kinds.cluster.synth import render_preset  # noqa: E402

OUT = ROOT / "results" / "bench"


def bench_scene(preset: str, seed: int, tols: list[float]) -> list[dict]:
    """One scene's rows, one per refit tolerance."""
    folder = OUT / "cluster_fit_scenes" / f"{preset}-{seed}"
    if not (folder / "truth.json").is_file():
        render_preset(folder, seed=seed, preset=preset)
    scene = load_scene(folder)
    truth = json.loads((folder / "truth.json").read_text())
    with tempfile.TemporaryDirectory() as tmp:
        detections = track(scene, Path(tmp))
    m = measure(scene, detections)
    setup = cluster_fit.setup_from(scene, detections)
    video = cluster_fit.video_positions(m, setup)
    cpu = time.process_time()
    landscape = cluster_fit.sweep_landscape(setup, video, folder)  # no sweep/sweep.csv there: simulated here
    sweep_cpu = time.process_time() - cpu
    start = landscape.loc[landscape["cost"].idxmin()].to_dict()
    boom_err = cluster_fit.detection_fields(scene, m)["boom_radius_px_err"] / m.radius_px
    rows, default = [], cluster_fit.REFIT_TOL
    for tol in tols:
        cluster_fit.REFIT_TOL = tol
        try:
            cpu, wall = time.process_time(), time.perf_counter()
            fit = cluster_fit.fit_parameters(setup, video, start, boom_err=boom_err)
            row = {
                "scene": folder.name,
                "refit_tol": tol,
                "sweep_cpu_s": round(sweep_cpu, 2),
                "fit_cpu_s": round(time.process_time() - cpu, 2),
                "fit_wall_s": round(time.perf_counter() - wall, 2),
                "simulations": fit["simulations"],
            }
        finally:
            cluster_fit.REFIT_TOL = default
        for k in cluster_fit.PARAMETERS:
            row.update({k: fit[k], f"{k}_err": fit[f"{k}_err"], f"{k}_truth": truth[k]})
        rows.append(row)
        print(pd.DataFrame([row]).to_string(index=False), flush=True)
    return rows


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenes", nargs="+", default=["default:1", "default:2", "shrink:3"])
    p.add_argument("--refit-tol", nargs="+", type=float, default=[cluster_fit.SOLVER["xtol"], cluster_fit.REFIT_TOL])
    a = p.parse_args(argv)
    OUT.mkdir(parents=True, exist_ok=True)
    rows = []
    for item in a.scenes:
        preset, seed = item.split(":")
        rows += bench_scene(preset, int(seed), a.refit_tol)
        pd.DataFrame(rows).to_csv(OUT / "cluster_fit.csv", index=False)
    print(pd.DataFrame(rows).to_string(index=False))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
