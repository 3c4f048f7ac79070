"""Cluster fit cost by stage: CPU, simulations and answers of the A, Bo, tau fit per scene (issue 15).

Renders (once, cached under results/bench/cluster_fit_scenes/) cluster scenes
of the given presets and seeds, tracks each once, simulates the (A, Bo) sweep
(:func:`pipeline.kinds.cluster.fit.sweep_landscape`) and then runs
:func:`~pipeline.kinds.cluster.fit.fit_parameters` (the two-stage least
squares and its error refits) once per combination of ``--refit-tol`` and
``--refit-dt-scale``, in this one process, so the rows of a scene compare them
on the same machine load. The values replace
:data:`~pipeline.kinds.cluster.fit.REFIT_TOL` and
:data:`~pipeline.kinds.cluster.fit.REFIT_DT_SCALE` for that run only
(defaults: the module's tolerance, and the refits' time step before and after
REFIT_DT_SCALE, 1 and the module's value). ``--serial-below`` values replace
:data:`~models.aggregation.serial.SERIAL_BELOW` (0: every run steps with
the parallel kernels), ``--sweep-dt-scale`` values
:data:`~pipeline.kinds.cluster.fit.SWEEP_DT_SCALE`, each pair with a sweep
of its own.

    nice -n 10 python benchmarks/bench_cluster_fit.py [--scenes default:1 default:2 shrink:3] \\
        [--refit-tol 1e-4] [--refit-dt-scale 1 3] [--serial-below 0 1000] [--sweep-dt-scale 1 3]

writes results/bench/cluster_fit.csv: scene, serial_below, sweep_dt_scale, refit_tol, refit_dt_scale, compile_cpu_s (the process's first
simulation: numba's compile, or the load of its cache), sweep_cpu_s, sweep_best (its best grid point), fit_cpu_s, fit_wall_s, simulations, the
stages of the fit (main: the two-stage least squares; x0: the first-frame refits; boom: the boom refits; each
<stage>_cpu_s and <stage>_sims; the rest of fit_cpu_s is the sandwich Jacobian and the run for the localisation
error), and per parameter its value, quoted error, error terms and the truth.
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from models.aggregation import serial as serial_kernels  # noqa: E402
from pipeline.core.analysis import track  # noqa: E402
from pipeline.core.scene import load_scene  # noqa: E402
from pipeline.kinds.cluster import fit as cluster_fit  # noqa: E402
from pipeline.kinds.cluster.measure import measure  # noqa: E402
from pipeline.kinds.cluster.synth import render_preset  # noqa: E402

OUT = ROOT / "results" / "bench"
#: the function that calls _Problem.solve -> the stage it belongs to
STAGES = {"fit_parameters": "main", "_x0_spread": "x0"}


class _StageClock:
    """Wraps _Problem.solve: CPU time and simulations of each stage (by its caller; boom refits pass REFIT_TOL)."""

    def __init__(self):
        self.solve = cluster_fit._Problem.solve
        self.totals = {}

    def __enter__(self):
        clock = self

        def solve(problem, start, tol=None):
            stage = STAGES.get(sys._getframe(1).f_code.co_name, "other")
            stage = "boom" if stage == "main" and tol is not None else stage
            sims, cpu = problem.tally["simulations"], time.process_time()
            out = clock.solve(problem, start, tol)
            spent = clock.totals.setdefault(stage, [0.0, 0])
            spent[0] += time.process_time() - cpu
            spent[1] += problem.tally["simulations"] - sims
            return out

        cluster_fit._Problem.solve = solve
        return self

    def __exit__(self, *exc):
        cluster_fit._Problem.solve = self.solve

    def row(self) -> dict:
        out = {}
        for stage in ("main", "x0", "boom"):
            cpu, sims = self.totals.get(stage, (0.0, 0))
            out.update({f"{stage}_cpu_s": round(cpu, 2), f"{stage}_sims": sims})
        return out


def bench_scene(
    preset: str,
    seed: int,
    tols: list[float],
    scales: list[float],
    serial_below: list[float],
    sweep_scales: list[float],
    compile_cpu: float,
) -> list[dict]:
    """One scene's rows, one per (serial threshold, sweep step, refit tolerance, refit step); a sweep per the first two.

    A fit whose sweep gave the same start as an earlier one of the same threshold is not run again (its row repeats
    that fit's numbers and times).
    """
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
    boom_err = cluster_fit.detection_fields(scene, m)["boom_radius_px_err"] / m.radius_px
    rows, fits = [], {}
    default = (
        cluster_fit.REFIT_TOL,
        cluster_fit.REFIT_DT_SCALE,
        cluster_fit.SWEEP_DT_SCALE,
        serial_kernels.SERIAL_BELOW,
    )
    for below, sweep_scale in itertools.product(serial_below, sweep_scales):
        serial_kernels.SERIAL_BELOW, cluster_fit.SWEEP_DT_SCALE = below, sweep_scale
        try:
            cpu = time.process_time()
            landscape = cluster_fit.sweep_landscape(setup, video, folder)  # no sweep/sweep.csv there: simulated here
            sweep_cpu = time.process_time() - cpu
            start = landscape.loc[landscape["cost"].idxmin()].to_dict()
            for tol, scale in itertools.product(tols, scales):
                cluster_fit.REFIT_TOL, cluster_fit.REFIT_DT_SCALE = tol, scale
                key = (below, tol, scale, *(start[k] for k in cluster_fit.PARAMETERS))
                if key not in fits:  # a sweep that starts the fit from the same point: the same fit (deterministic)
                    with _StageClock() as clock:
                        cpu, wall = time.process_time(), time.perf_counter()
                        fit = cluster_fit.fit_parameters(setup, video, start, boom_err=boom_err)
                        fits[key] = (fit, time.process_time() - cpu, time.perf_counter() - wall, clock.row())
                fit, fit_cpu, fit_wall, stages = fits[key]
                rows.append(
                    {
                        "scene": folder.name,
                        "n_berries": len(setup.x0),
                        "serial_below": below,
                        "sweep_dt_scale": sweep_scale,
                        "refit_tol": tol,
                        "refit_dt_scale": scale,
                        "compile_cpu_s": round(compile_cpu, 2),
                        "sweep_cpu_s": round(sweep_cpu, 2),
                        "sweep_best": f"A={start['A']:g} bond={start['bond']:g} tau_s={start['tau_s']:g}",
                        "fit_cpu_s": round(fit_cpu, 2),
                        "fit_wall_s": round(fit_wall, 2),
                        "simulations": fit["simulations"],
                        **stages,
                        **_answers(fit, truth),
                    }
                )
                print(pd.DataFrame(rows[-1:]).to_string(index=False), flush=True)
        finally:
            cluster_fit.REFIT_TOL, cluster_fit.REFIT_DT_SCALE, cluster_fit.SWEEP_DT_SCALE = default[:3]
            serial_kernels.SERIAL_BELOW = default[3]
    return rows


def _answers(fit: dict, truth: dict) -> dict:
    out = {}
    for k in cluster_fit.PARAMETERS:
        out.update({k: fit[k], f"{k}_err": fit[f"{k}_err"], f"{k}_truth": truth[k]})
        out.update({f"{k}_{part}_err": fit[f"{k}_{part}_err"] for part in ("stat", "horizon", "boom", "x0")})
    return out


def first_simulation_cpu() -> float:
    """CPU seconds of a tiny run: numba's compile of the kernels, or the load of its cache."""
    cpu = time.process_time()
    grid = np.stack(np.meshgrid(np.arange(3.0), np.arange(3.0)), axis=-1).reshape(-1, 2)
    setup = cluster_fit.SimSetup(2.5 * (grid - 1.0), np.arange(3) * 0.1, 6.0, None, None)
    cluster_fit.run_model(setup, 1.0, 10.0, 0.5)
    return time.process_time() - cpu


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenes", nargs="+", default=["default:1", "default:2", "shrink:3"])
    p.add_argument("--refit-tol", nargs="+", type=float, default=[cluster_fit.REFIT_TOL])
    p.add_argument("--refit-dt-scale", nargs="+", type=float, default=[1.0, cluster_fit.REFIT_DT_SCALE])
    p.add_argument(
        "--serial-below", nargs="+", type=float, default=[serial_kernels.SERIAL_BELOW], help="0: no serial stepping"
    )
    p.add_argument("--sweep-dt-scale", nargs="+", type=float, default=[cluster_fit.SWEEP_DT_SCALE])
    a = p.parse_args(argv)
    OUT.mkdir(parents=True, exist_ok=True)
    compile_cpu = first_simulation_cpu()
    rows = []
    for item in a.scenes:
        preset, seed = item.split(":")
        rows += bench_scene(
            preset, int(seed), a.refit_tol, a.refit_dt_scale, a.serial_below, a.sweep_dt_scale, compile_cpu
        )
        pd.DataFrame(rows).to_csv(OUT / "cluster_fit.csv", index=False)
    print(pd.DataFrame(rows).to_string(index=False))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
