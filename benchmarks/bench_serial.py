"""Serial against parallel stepping by berry number: where :data:`~models.aggregation.serial.SERIAL_BELOW` lies.

For each N, berries placed at area fraction 0.5 in a boom shrinking to 0.8
of its radius, the same run is stepped by the serial build of the fused
step (:mod:`models.aggregation.serial`) and by the parallel one on the
threads a run of that size gets (:func:`~models.aggregation.integrators.threads_for`:
one below PARALLEL_MIN, all above), alternated ``--repeat`` times in this one
process; best CPU and wall time per step of each, and whether the final
positions are identical bit for bit.

    nice -n 10 python benchmarks/bench_serial.py [--sizes 60 300 1000 4000 8000] [--steps 2000] [--repeat 3]

writes results/bench/serial.csv (n, threads, serial/parallel cpu_us_per_step and wall_us_per_step, identical).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numba
import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from models.aggregation import Boom, ForceField, Model, integrators, place_berries  # noqa: E402
from models.aggregation import serial as serial_kernels  # noqa: E402

OUT = ROOT / "results" / "bench"
DT = 0.05  # tau: omega_max dt ~ 0.2 at A = 1, Bo = 10 (the fit's scale-1 step at touching berries)


def one_run(x0, radius, serial: bool, steps: int):
    """(cpu s, wall s, final positions) of ``steps`` steps after 10 warm-up steps."""
    old = serial_kernels.SERIAL_BELOW
    serial_kernels.SERIAL_BELOW = np.inf if serial else 0  # read at every kernel call: the whole run
    try:
        dyn = integrators.Dynamics(
            x0, np.zeros_like(x0), ForceField(Model(A=1.0, bond=10.0, B=10.0)), Boom(radius, 0.8 * radius, 50.0)
        )
        dyn.run(DT, 10)
        cpu, wall = time.process_time(), time.perf_counter()
        dyn.run(DT, steps)
    finally:
        serial_kernels.SERIAL_BELOW = old
    return time.process_time() - cpu, time.perf_counter() - wall, dyn.positions()


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sizes", type=int, nargs="+", default=[60, 300, 1000, 4000, 8000])
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--repeat", type=int, default=3)
    a = p.parse_args(argv)
    rows = []
    for n in a.sizes:
        radius = float(np.sqrt(n / 0.5))
        x0 = place_berries(n, radius, seed=1)
        best = {"serial": [np.inf, np.inf], "parallel": [np.inf, np.inf]}
        with integrators.threads_for(n):
            threads = numba.get_num_threads()
            for _ in range(a.repeat):
                final = {}
                for name in best:
                    cpu, wall, final[name] = one_run(x0, radius, name == "serial", a.steps)
                    best[name] = [min(best[name][0], cpu), min(best[name][1], wall)]
        row = {"n": n, "threads": threads, "steps": a.steps}
        for name, (cpu, wall) in best.items():
            row[f"{name}_cpu_us_per_step"] = round(1e6 * cpu / a.steps, 2)
            row[f"{name}_wall_us_per_step"] = round(1e6 * wall / a.steps, 2)
        row["identical"] = bool(np.array_equal(final["serial"], final["parallel"]))
        rows.append(row)
        print(pd.DataFrame([row]).to_string(index=False), flush=True)
    OUT.mkdir(parents=True, exist_ok=True)
    table = pd.DataFrame(rows)
    table.to_csv(OUT / "serial.csv", index=False)
    print(table.to_string(index=False))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
