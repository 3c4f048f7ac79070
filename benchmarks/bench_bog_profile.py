"""Time profile of the bog protocol (Fig. 5(b) scaled to N berries): CPU per phase, every 10 tau (results/bench/).

Runs the native engine's own pieces as ``cranberry simulate`` does (the same
:class:`models.aggregation.Dynamics`, observables every 2 tau) over the
protocol of ``bench_bog.py``, timing each phase in CPU seconds of this
process (``time.process_time``, all threads; on a shared machine CPU time
is steadier than wall time):

``steps``        :meth:`Dynamics.run` (force pass + integrator, list rebuilds included);
``builds``       the rebuilds inside it (:meth:`Dynamics.rebuild`: cell sort, rows put in cell order,
                 half-list fill);
``observables``  :func:`models.aggregation.measure` every 2 tau (energy pass, contact pairs, clusters, psi_6).

At the end of each 10 tau window the force pass, the kick-drift pass and
the fused pass the steps run (both in one sweep over the stripes) are timed
apart on the current state (median of ``--reps`` calls of the compiled
kernels on copies), with the listed pairs and the pairs inside the cut, so
``force_ns``, ``integrator_ns`` and ``fused_ns`` are per-call costs at that
moment (in cache: a lower bound of their share of ``steps_ns``), and
``steps - builds`` is their measured sum over the window.
Writes ``bog_profile_<N><tag>.csv`` (one row per window) and prints it.

``--coarse-until T`` first brings the bog to t = T with a step
``--coarse-factor`` (default 4) times the protocol's, untimed, and profiles
from there at the protocol's step: a mid-run state of a large bog without
its whole first part (at N = 1e5 the state at t = 50 reached at 4x the step
had 12535 clusters against 12539, largest 29613 against 29607, the same
11.0 listed pairs and 29.1 candidates per berry; the state is for timing,
not for physics).

    NUMBA_NUM_THREADS=1 nice -n 10 python benchmarks/bench_bog_profile.py --n 100000
    NUMBA_NUM_THREADS=1 nice -n 10 python benchmarks/bench_bog_profile.py --n 1000000 --coarse-until 50 --t-end 52 --window 1
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bench_bog import protocol  # noqa: E402

from models.aggregation import Boom, Dynamics, ForceField, Model, measure, place_berries  # noqa: E402
from models.aggregation.forces import add_pair_forces  # noqa: E402
from models.aggregation.integrators import _kick_drift, _pairs_kick_drift  # noqa: E402
from pipeline.simulation.figures import FIG5B  # noqa: E402

OUT = ROOT / "results" / "bench"


def _cpu(fn, reps: int) -> float:
    """Median CPU seconds of ``reps`` calls of ``fn``."""
    times = []
    for _ in range(reps):
        t0 = time.process_time()
        fn()
        times.append(time.process_time() - t0)
    return float(np.median(times))


def kernel_costs(dyn: Dynamics, reps: int) -> dict:
    """CPU seconds of one force pass, one kick-drift pass and one fused step pass (on copies of the current
    state), and the list's pair counts."""
    nl, ff, b = dyn.ff.nlist, dyn.ff, dyn.boom
    A, s, r_cut, f_shift, u_shift, B = ff.args
    lists = (nl.start, nl.count, nl.index)
    x, v, f = (a.copy() for a in (dyn.x, dyn.v, dyn.f))
    force_s = _cpu(lambda: add_pair_forces(x, *lists, nl.order, nl.stripes, nl.colours, *ff.args[:5], f, None), reps)
    dt = 1e-3  # the copies' own small steps
    integ_s = _cpu(lambda: _kick_drift(x, v, f, nl.x_ref, dt, dt, dyn.scheme, s, B, b.at(dyn.t)), reps)
    args = (*lists, nl.stripes, nl.colours, A, s, r_cut, f_shift, u_shift, dt, dyn.scheme, B, b.at(dyn.t))
    fused_s = _cpu(lambda: _pairs_kick_drift(x, v, f, nl.x_ref, *args), reps)
    listed = int(nl.count.sum())
    inside = len(nl.pairs_within(dyn.x, ff.model.r_cut))
    return {
        "force_s": force_s,
        "integrator_s": integ_s,
        "fused_s": fused_s,
        "listed_pairs": listed,
        "cut_pairs": inside,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=100_000, help="berries (default 1e5)")
    ap.add_argument("--t-end", type=float, default=FIG5B["shrink_time"], help="run t = 0..T (default 200 tau)")
    ap.add_argument("--window", type=float, default=10.0, help="profile window (tau, default 10)")
    ap.add_argument("--skin", type=float, default=0.5, help="Verlet skin (R, default 0.5 as cranberry simulate)")
    ap.add_argument("--reps", type=int, default=5, help="calls per kernel timing (median)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--coarse-until", type=float, default=0.0, help="reach t = T untimed at a coarser step first (tau)")
    ap.add_argument("--coarse-factor", type=float, default=4.0, help="the coarse step over the protocol's (default 4)")
    ap.add_argument("--tag", default="", help="suffix of the output file")
    args = ap.parse_args(argv)
    p = protocol(args.n)
    model = Model()
    boom = Boom(p["radius"], p["final"], FIG5B["shrink_time"])
    x0 = place_berries(args.n, p["radius"], seed=args.seed)
    ff = ForceField(model, skin=args.skin)
    dyn = Dynamics(x0, np.zeros_like(x0), ff, boom)
    from models.aggregation.observables import closest_distance

    dt0 = model.stable_dt(closest_distance(x0))
    total = max(1, math.ceil(args.t_end / dt0 - 1e-9))
    dt = args.t_end / total
    obs = max(1, round(FIG5B["shrink_time"] / 100 / dt))  # observables every 2 tau, in steps
    win = max(1, round(args.window / dt))
    done = round(args.coarse_until / dt)
    if done:
        coarse = round(args.coarse_until / (args.coarse_factor * dt))
        dyn.run(args.coarse_until / coarse, coarse)
        dyn.t = done * dt
        print(f"reached t={dyn.t:g} in {coarse} coarse steps (untimed)", flush=True)
    build_cpu = [0.0]
    rebuild = dyn.rebuild

    def timed_rebuild():
        t0 = time.process_time()
        rebuild()
        build_cpu[0] += time.process_time() - t0

    dyn.rebuild = timed_rebuild
    rows = []
    wall0 = time.perf_counter()
    row = measure(dyn.x, dyn.v, dyn.t, boom, model, forcefield=ff)  # compiled outside the windows
    while done < total:
        w_end = min(done + win, total)
        steps_cpu = obs_cpu = 0.0
        b0, builds0, build_cpu[0] = dyn.steps, ff.nlist.builds, 0.0
        while done < w_end:
            k = min(obs - done % obs, w_end - done)
            t0 = time.process_time()
            dyn.run(dt, k)
            steps_cpu += time.process_time() - t0
            done += k
            dyn.t = done * dt
            if done % obs == 0 or done == total:
                t0 = time.process_time()
                row = measure(dyn.x, dyn.v, dyn.t, boom, model, forcefield=ff)
                obs_cpu += time.process_time() - t0
        n_steps = dyn.steps - b0
        costs = kernel_costs(dyn, args.reps)
        per = 1e9 / (args.n * n_steps)
        r = {
            "t": dyn.t,
            "steps": n_steps,
            "builds": ff.nlist.builds - builds0,
            "steps_cpu_s": steps_cpu,
            "build_cpu_s": build_cpu[0],
            "obs_cpu_s": obs_cpu,
            "steps_ns": steps_cpu * per,
            "build_ns": build_cpu[0] * per,
            "obs_ns": obs_cpu * per,
            "force_ns": costs["force_s"] * 1e9 / args.n,
            "integrator_ns": costs["integrator_s"] * 1e9 / args.n,
            "fused_ns": costs["fused_s"] * 1e9 / args.n,
            "listed_per_berry": costs["listed_pairs"] / args.n,
            "cut_per_berry": costs["cut_pairs"] / args.n,
            "ns_per_listed_pair": costs["force_s"] * 1e9 / costs["listed_pairs"],
            "largest_cluster": row["largest_cluster"],
            "area_fraction": row["area_fraction"],
            "wall_s": time.perf_counter() - wall0,
        }
        rows.append(r)
        print(" ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in r.items()), flush=True)
    table = pd.DataFrame(rows)
    OUT.mkdir(parents=True, exist_ok=True)
    path = OUT / f"bog_profile_{args.n}{args.tag}.csv"
    table.to_csv(path, index=False)
    tot = table[["steps_cpu_s", "build_cpu_s", "obs_cpu_s"]].sum()
    print(tot.to_string(), f"\nsteps {table.steps.sum()}, builds {table.builds.sum()}; wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
