"""Error against run time of the time step on Fig. 5(b)'s protocol (results/bench/bog_dt.csv/.md).

The default step of ``cranberry simulate`` (:meth:`models.aggregation.Model.stable_dt`,
omega_max dt = 0.2) is set by the stiffest mode the model can reach: a jammed
triangular packing squeezed by the boom's largest force (contact stiffness
255.8 at B = Bo = 10, against 20 at the Morse minimum), a factor 10 inside
velocity Verlet's stability limit. This benchmark asks what a coarser step
costs the observables a bog run reports, for the protocol of
:func:`bench_bog.protocol` (Fig. 5(b) scaled to N berries at the paper's area
fraction, the boom halving its radius over t = 0-200 tau):

for each seed (one placement each) and each step factor S (dt = S x the
default), the :data:`models.aggregation.SERIES` observables every 10 tau; the
reference is the finest factor given. For an observable q the bias of
factor S is the mean over seeds of q_S(t) - q_ref(t) (the same placement),
averaged over the run's rows and over its late, jammed part, with its
standard error over the seeds (:func:`compare`), beside the scatter of q
between runs at one time (what one bog run carries anyway).

    python benchmarks/bench_bog_dt.py [--n 3000] [--seeds 1 2 3 4] [--scales 0.5 1 2 2.5 3 4]

A chaotic many-body run does not converge trajectory by trajectory (two
steps put the same placement on different, equally likely histories), so
only the observables' statistics are compared.

Measured 2026-12-21 on the 2-core machine, one invocation each:

- ``python benchmarks/bench_bog_dt.py --n 30000 --seeds 1 2 3 --scales 1 2.5 3
  --name bog_dt_30000`` (the regime of the 1e6 bog: the boom leaks, 17 % of
  the berries outside at t = 150-200), against the default step, bias over
  the run (late, t = 150-200) with its standard error, of the reference's
  mean: at 2.5x, clusters per berry +0.00003 +- 0.00008 (late +0.00006 +-
  0.00026, of 0.037), largest cluster per berry +0.002 +- 0.003 (+0.007 +-
  0.010, of 0.71), escaped +0.0014 +- 0.0007 (+0.0037 +- 0.0022, of 0.168),
  psi6 -0.0004 +- 0.0005 (-0.0039 +- 0.0003, of 0.029), potential per berry
  +0.013 +- 0.010 (+0.06 +- 0.04, of -7.61), kinetic -0.0017 +- 0.0010
  (-0.0040 +- 0.0010, of 0.246); at 3x every bias within 1.3 of its
  standard error (psi6 late +0.003 +- 0.003, kinetic -0.0012 +- 0.0011).
  Everything within 2 % of its value and under half of one run's scatter
  between seeds, except psi6 late at 2.5x (a bond order near 0.03
  throughout, its three-seed standard error not to be trusted: 3x has the
  other sign). Run time per seed 99.8, 41.7 and 36.0 s (0.42x and 0.36x).
- ``python benchmarks/bench_bog_dt.py --n 3000 --seeds 1 2 3 4 --scales 0.5 1
  2.5 3 4`` (nobody escapes; the reference half the default step): at 1x,
  2.5x and 3x every bias within 2.1 standard errors and under 1 % of its
  value over the run (late: clusters per berry +0.00012 +- 0.00006 at 1x,
  of 0.0149); at 4x the late clusters +0.00032 +- 0.00007 (+2 %) and
  largest cluster -0.0033 +- 0.0008 per berry (of 0.90): the step where a
  bias begins to show. Run time per seed 22.1, 11.1, 4.7, 4.1, 3.4 s (at
  this size the lists' rebuilds and the observables set a floor).

A whole 1e6 run at 2.5x the step and a 1.5 R skin (bench_bog.py) ended
with 155918 clusters, largest 6847, 73.9 % outside, against 155551, 6833
and 74 % (centres outside) of the default step's whole run.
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
from bench_bog import protocol  # noqa: E402

from models.aggregation import Boom, Model, closest_distance, place_berries, simulate  # noqa: E402
from pipeline.simulation.figures import FIG5B  # noqa: E402

OUT = ROOT / "results" / "bench"
#: observables compared, each per berry where it is a count or an energy (so that sizes compare)
QUANTITIES = ("n_clusters", "largest_cluster", "escaped", "psi6", "potential", "kinetic")
#: time between the compared rows (tau)
EVERY = 10.0


def run(n: int, seed: int, scale: float, model: Model) -> tuple[pd.DataFrame, dict]:
    """One run of the protocol; its observables (counts and energies per berry) and its cost."""
    p = protocol(n)
    x0 = place_berries(n, p["radius"], seed=seed)
    dt = scale * model.stable_dt(closest_distance(x0))
    boom = Boom(p["radius"], p["final"], FIG5B["shrink_time"])
    start = time.perf_counter()
    res = simulate(x0, FIG5B["shrink_time"], boom, model, dt=dt, observe_every=EVERY)
    wall = time.perf_counter() - start
    obs = pd.DataFrame({k: res.series[k] for k in ("t", *QUANTITIES)})
    for k in ("n_clusters", "largest_cluster", "potential", "kinetic"):
        obs[k] = obs[k] / n
    return obs, {"n": n, "seed": seed, "scale": scale, "dt": res.dt, "steps": res.steps, "wall_s": wall}


#: the late window (tau): the raft jammed against the boom, where the stiff contacts are
LATE = (150.0, 200.0)


def compare(series: dict, ref_scale: float) -> pd.DataFrame:
    """Per step factor and observable: its bias against the reference step, over the run and late in it.

    The bias is the mean over seeds of the time-averaged q_S(t) - q_ref(t)
    (t > 0, and t in :data:`LATE`), with its standard error from the
    seeds' scatter; ``one_run_scatter`` is the standard deviation of q
    between seeds at one time, pooled over times and steps (what a single
    run carries anyway), ``ref_mean`` and ``ref_late_mean`` the reference's mean of q over the run and late.
    """
    scales = sorted({s for _, s in series})
    seeds = sorted({seed for seed, _ in series})
    cols = list(QUANTITIES)
    t = series[seeds[0], ref_scale]["t"].to_numpy()
    late, run = (t >= LATE[0] - 1e-6) & (t <= LATE[1] + 1e-6), t > 0
    cube = {sc: np.stack([series[seed, sc][cols].to_numpy() for seed in seeds]) for sc in scales}  # (seed, t, q)
    scatter = np.sqrt(np.mean([c[:, run].var(axis=0, ddof=1).mean(axis=0) for c in cube.values()], axis=0))
    rows = []
    for sc in scales:
        if sc == ref_scale:
            continue
        diff = cube[sc] - cube[ref_scale]
        for q, name in enumerate(cols):
            row = {"scale": sc, "quantity": name}
            for label, mask in (("run", run), ("late", late)):
                d = diff[:, mask, q].mean(axis=1)
                row[f"bias_{label}"] = float(d.mean())
                row[f"se_{label}"] = float(d.std(ddof=1) / np.sqrt(len(d)))
            row["one_run_scatter"] = float(scatter[q])
            row["ref_mean"] = float(cube[ref_scale][:, run, q].mean())
            row["ref_late_mean"] = float(cube[ref_scale][:, late, q].mean())
            rows.append(row)
    return pd.DataFrame(rows)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=3000, help="berries (default 3000)")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4], help="placements (default 1-4)")
    ap.add_argument(
        "--scales",
        type=float,
        nargs="+",
        default=[0.5, 1.0, 2.0, 2.5, 3.0, 4.0],
        help="dt / default dt; the smallest is the reference",
    )
    ap.add_argument("--name", default="bog_dt", help="results/bench/NAME.csv/.md (default bog_dt)")
    args = ap.parse_args(argv)
    model = Model()
    simulate([[-1.5, 0.0], [1.5, 0.0]], 0.05, Boom(6.0), model, observe_every=0)  # compile outside the timings
    series, costs = {}, []
    for seed in args.seeds:
        for scale in args.scales:
            series[seed, scale], cost = run(args.n, seed, scale, model)
            costs.append(cost)
            print(f"seed {seed} dt x{scale:g}: {cost['steps']} steps, {cost['wall_s']:.1f} s", flush=True)
    table = compare(series, min(args.scales))
    time_cost = pd.DataFrame(costs).groupby("scale")[["dt", "steps", "wall_s"]].mean().reset_index()
    OUT.mkdir(parents=True, exist_ok=True)
    table.to_csv(OUT / f"{args.name}.csv", index=False)
    pd.concat(series, names=["seed", "scale", "row"]).to_csv(OUT / f"{args.name}_series.csv")
    note = (
        f"Fig. 5(b) protocol at N = {args.n}, seeds {args.seeds}, rows every {EVERY:g} tau; bias = mean over seeds "
        f"of q(dt) - q(reference dt x{min(args.scales):g}) at the same placement, averaged over t > 0 (run) and "
        f"t = {LATE[0]:g}-{LATE[1]:g} (late), se its standard error; counts and energies per berry; "
        "one_run_scatter = standard deviation of q between seeds at one time (pooled)."
    )
    (OUT / f"{args.name}.md").write_text(_markdown(table) + "\n\n" + _markdown(time_cost) + "\n\n" + note + "\n")
    print(table.to_string(index=False))
    print(time_cost.to_string(index=False))
    return 0


if __name__ == "__main__":
    sys.exit(main())
