"""Does the boom hold the raft? Fig. 5(b)'s schedule scaled to N berries (results/bench/boom_leak.csv/.md).

The bog benchmark (bench_bog.py) scales the paper's Fig. 5(b) protocol to N
berries at the same area fraction: R0 = 40 sqrt(N / 300), R1 = R0 / 2, the
same t_shrink = 200 tau. The boom then moves sqrt(N / 300) times faster
(0.1 R/tau at 300, 5.8 R/tau at 1e6) and pushes a raft sqrt(N / 300) times
wider, so the viscous drag it must overcome per unit length of boom grows
like N, while the tanh boom's force is capped at B sqrt(Bo) per berry. Past
some N the raft is pushed through the boom. This runs the scaled protocol
for each N (berries placed by :func:`models.aggregation.place_berries`,
seed 1) and records the fraction of berries wholly outside the boom
(:func:`models.aggregation.escaped`) every 25 tau; ``--shrink-scale S``
multiplies t_shrink (and t_end) by S, to check that a slower boom holds a
raft the paper's speed loses.

    python benchmarks/bench_boom_leak.py                         # N = 300 ... 30000, ~6 min on 2 cores
    python benchmarks/bench_boom_leak.py --n 10000 --shrink-scale 3.33

Measured 2026-12-21 (``python benchmarks/bench_boom_leak.py``, 2 cores):
escaped at t = 200 0 (N = 300), 0 (3000), 0.0247 (1e4, first at t = 150),
0.286 (3e4, first at t = 100); the whole 1e6 run of bench_bog.py had 0.22,
0.42, 0.60, 0.74 of its berries' centres outside R_conf at t = 50-200 (its
trajectory, counted before ``escaped`` existed).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bench_aggregation import _markdown  # noqa: E402

from models.aggregation import Boom, Model, place_berries, simulate  # noqa: E402
from pipeline.simulation.figures import FIG5B  # noqa: E402

OUT = ROOT / "results" / "bench"


def leak_row(n: int, shrink_scale: float = 1.0, seed: int = 1) -> dict:
    """One scaled Fig. 5(b) run of ``n`` berries: escaped fraction every 25 tau (of the unscaled time)."""
    r0 = FIG5B["radius"] * np.sqrt(n / FIG5B["n"])
    r1 = r0 * FIG5B["final"] / FIG5B["radius"]
    t_shrink = FIG5B["shrink_time"] * shrink_scale
    x0 = place_berries(n, r0, seed=seed)
    start = time.perf_counter()
    boom = Boom(r0, r1, t_shrink)
    res = simulate(x0, t_shrink, boom, Model(), observe_every=t_shrink / 8)
    row = {
        "n": n,
        "shrink_scale": shrink_scale,
        "boom_speed_R_per_tau": boom.speed,
        "R0": r0,
        "R1": r1,
    }
    for t, e in zip(res.series["t"], res.series["escaped"]):
        row[f"escaped_t{round(t / shrink_scale):d}"] = e
    r = np.hypot(*res.positions.T)
    row.update(r_max_final=float(r.max()), steps=res.steps, wall_s=time.perf_counter() - start)
    return row


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, nargs="+", default=[300, 3000, 10000, 30000], help="raft sizes")
    p.add_argument("--shrink-scale", type=float, default=1.0, help="t_shrink = 200 S (the boom S times slower)")
    args = p.parse_args(argv)
    rows = []
    for n in args.n:
        rows.append(leak_row(n, args.shrink_scale))
        print(f"N = {n}: escaped at the end {rows[-1]['escaped_t200']:.4g} ({rows[-1]['wall_s']:.0f} s)", flush=True)
    table = pd.DataFrame(rows)
    OUT.mkdir(parents=True, exist_ok=True)
    table.to_csv(OUT / "boom_leak.csv", index=False)
    note = (
        "Fraction of the berries wholly outside the boom (|x| > R_conf + 1) along Fig. 5(b)'s schedule "
        "scaled to N berries (R0 = 40 sqrt(N / 300), R1 = R0 / 2, t_shrink = 200 S tau), B = 10, Bo = 10."
    )
    (OUT / "boom_leak.md").write_text(_markdown(table) + "\n\n" + note + "\n")
    print(OUT / "boom_leak.csv")
    return 0


if __name__ == "__main__":
    sys.exit(main())
