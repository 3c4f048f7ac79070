"""A whole bog: the paper's Fig. 5(b) protocol at N = 1e6 berries, native and LAMMPS (results/bench/bog*).

The protocol of Fig. 5(b) (:data:`pipeline.simulation.figures.FIG5B`: 300
berries, boom radius halving from 40 R to 20 R linearly over t = 0-200 tau)
scaled to N berries at the same area fraction, R0 = 40 sqrt(N / 300) and
R1 = R0 / 2 (2309.4 and 1154.7 R at N = 1e6). The berries are placed once
(:func:`models.aggregation.place_berries`, timed apart); both engines start
from those positions through ``cranberry simulate --init`` with the same
arguments (the native engine with its
tqdm progress bar and ETA on stderr) and write the same outputs as at N = 300
(``observables.csv`` every 2 tau, ``final.csv``, ``trajectory.npz``,
``run.json``) into ``results/bench/bog/<engine>/``, one engine after the
other in one run. ``bog_timing.csv/.md`` holds the wall times and the
native/LAMMPS ratio; ``bog_raft.png`` is the million-berry raft drawn from
the native run's saved positions (:func:`pipeline.simulation.figures.raft_figure`).

    python benchmarks/bench_bog.py                       # the full t = 0-200 run, both engines
    python benchmarks/bench_bog.py --window 2            # t = 0-2 of the same protocol, extrapolated
    python benchmarks/bench_bog.py --dt-scale 2.5 --lammps-window 10   # native whole, LAMMPS t = 0-10 extrapolated

``--window T`` runs the first T tau of the same schedule (the boom shrinks at
the same rate) and extrapolates each wall time linearly to t = 200; the table
says so (column ``extrapolated``). A linear extrapolation from the start of
the run is an estimate, not a bound either way: later the raft is denser
(4x the area fraction at t = 200, more neighbours per berry) but moves less
(the first tau rebuilds the lists every ~6 steps as the berries rush together).

Measured 2026-12-20, ``nice -n 10 python benchmarks/bench_bog.py --window 2
--engines native`` on the shared 2-core Zen 3 (load average 23-39 from
other jobs), main then the half list, one after the other: 402 steps, 68
list builds, the same observables (462877 clusters, largest 48); loop
581.6 s -> 175.5 s of wall time (extrapolated full run 16.2 h -> 4.9 h under
that load), but 100.7 s -> 85.0 s of CPU (user, whole benchmark process,
placement included), so most of the wall-time gain is the load falling.
A wider skin barely changes the CPU time at this density (N = 1e5, t = 0-1:
2.9, 3.1, 3.2, 3.7 s at skin 0.5, 1, 2, 3 R with 18, 9, 5, 3 builds).

Measured 2026-12-20 with the float32 force pass, ``nice -n 10 python
benchmarks/bench_bog.py --window 1`` (both engines, one after the other;
load average 17-19 from other jobs): 201 steps, 28 list builds (native), the
same observables to round-off (529578 and 529536 clusters, largest 34, area
fraction 0.1884); loop 46.9 s native against 106.0 s LAMMPS (2 MPI ranks),
2.26x; extrapolated linearly to t = 0-200: 2.6 h native, 5.9 h LAMMPS under
that load, not the 20 minutes wanted. CPU time at N = 1e5 (300 steps of the
throughput benchmark's raft, OMP_WAIT_POLICY=passive): 151 ns per
berry-step in the steps (the force pass ~100-110 of it), 174 with the 16
list builds (~220 ns per berry each); 40200 steps at 1e6 at that rate on two
perfectly shared cores would be ~58 min (an estimate, not a measurement).

Measured 2026-12-21, where the time goes over the whole protocol at N = 1e5
(``NUMBA_NUM_THREADS=1 nice -n 10 python benchmarks/bench_bog_profile.py
--n 100000``, main before the fused step, CPU time of the one thread, load
average 14-25; results/bench/bog_profile_100000.csv): per berry-step,
t = 10-50 104-118 ns (force pass 69-111 of it, list builds 7-8, kick-drift
13-20, observables 0.9), t = 50-200 123-154 ns (force pass 88-132, builds
11-14, kick-drift 12-22, observables 0.9-1.2); the lists are rebuilt every
13-17 steps all along (the berries at the boom move with it), the listed
pairs per berry rise from 5.7 to 12.5 (t = 70) and fall back to 10.3. In
all 40149 steps: 552 s of CPU stepping (builds 45 s of it; the first window
also compiled) and 4.2 s of observables. The mean over t = 10-200 (135 ns)
is 1.27x the t = 10-20 window's, so a linear extrapolation from the first
tau underestimates the run. The force pass is ~78 % of a step (105 of 135 ns on average): 7.4 and
13.0 ns per listed pair (134 and 77 Mpairs/s per core) on a dense raft and
on the bog at t = 1, against 1.3-1.4 ns (734-775 Mpairs/s) for its float32
arithmetic alone over the same pairs (bench_aggregation's
``_arithmetic_only``): the gathers, scatters and per-berry loops bound it.

The same day, the pair forces and the kick-drift fused stripe by stripe
(:func:`models.aggregation.integrators._pairs_kick_drift`, the same
positions bit for bit), ``nice -n 10 python benchmarks/bench_bog.py
--window 1 --engines native``, this version then main, one after the other
(load average 15-18 and 12-16 at their ends): the same observables (529578
clusters, largest 34, area fraction 0.188441); CPU of the ``cranberry
simulate`` process (``process_cpu_s``: start-up, reading the 1e6 positions,
201 steps, observables, writes) 38.4 s against 54.9 s (0.70x); loop wall time
95 s against 252 s under the load (not comparable). No whole 1e6 run was
measured: with main's quiet 11.8 s for t = 0-1 (2354 s linear), the
profile's 1.27 and the 0.70x, the whole run would be
~50 min on main and ~35 min with the fused step on a quiet machine, an
estimate, still ~1.8x off the 20 minutes wanted.

Measured later on 2026-12-21 at N = 1e6 itself, one thread, CPU time (load
average 11-20 from other jobs). ``NUMBA_NUM_THREADS=1 nice -n 10 python
benchmarks/bench_bog_profile.py --n 1000000 --t-end 2 --window 1``: 88.6 and
104.8 ns per berry-step at t = 0-1 and 1-2, with 27 and 40 list rebuilds in
their 201 steps (every 5-7 steps; at 1e5 every 11-16: the berries at the
boom move with it, 5.8 R / tau here). A rebuild costs ~134 ns per berry
(cell sort 29, rows put in cell order 24, the list build 81 of which the
half-list fill 74; each piece timed apart on the placed bog), so rebuilds
are a fifth to a quarter of a step at 1e6 against ~10 % at 1e5 (t = 50-52,
the profile's rebuild column). Mid-run: the bog brought to t = 50 at 4x the
step (by a scratch script doing what ``bench_bog_profile.py --coarse-until
50`` does; at 1e5 the state so made matched the fine run's) has 5.66 listed
pairs per berry where the 1e5 bog at t = 50 has 11.1: the boom's compaction
has not reached the interior of the larger bog (187522 clusters, largest
5709, mean |v| 0.10, against 12539, 29607 and 0.34 for 1e5 berries), so the
1e5 profile's densification does not carry over to 1e6 by t = 50; a step
there costs 86.3-86.9 ns per berry (two windows of 201 steps from that
state, 35 rebuilds each, the same scratch script), against 108-118 for 1e5
berries at t = 50-52 (``--n 100000 --coarse-until 50 --t-end 52 --window
1``). Estimate of the whole run (40200 steps): 87-105 ns per berry-step as
far as measured and up to the 1e5 raft's 123-154 once the 1e6 raft is as
dense, 3500-5000 s of one core's CPU. On two cores: main's quiet 11.8 s for
t = 0-1 times the fused step's 0.70x is 41 ns of wall time per berry-step,
about half of the one thread's 88.6 here, so ~30-40 min on a quiet machine
(an estimate; the t > 52 part not measured at 1e6), still ~1.5-2x off the 20
minutes.

The whole run, measured 2026-12-21 04:19-04:55 on the quiet machine
(nothing else running; ``python benchmarks/bench_bog.py --engines native``
at 273b232): 40149 steps, loop 2052.7 s, ``cranberry simulate`` process
2108.7 s = 35.1 min of wall time and 3612 s of CPU (19.6e6 particle-steps/s,
~90 ns of CPU per berry-step as the windows said). Not the 20 minutes. And
the raft it simulates is not the paper's: its saved frames show the berries
still spread to r = 2308 R while the boom shrinks to 1155 R, 22, 42, 60 and
74 % of their centres outside it at t = 50, 100, 150, 200 (counted from
trajectory.npz; later versions record ``escaped`` in observables.csv and
``escaped_final`` here, and ``cranberry simulate`` warns). The scaled
schedule moves the boom sqrt(N / 300) times faster against a raft
sqrt(N / 300) times wider, so the drag the boom must beat grows like N,
while its force is capped at B sqrt(Bo) per berry: bench_boom_leak.py
measures 0 escaped at N = 300 and 3000, 0.025 at 1e4, 0.29 at 3e4 at
t = 200. The timing stands as a measure of the engine on 1e6 berries; the
physics of Fig. 5(b) at 1e6 needs a boom sqrt(N / 300) times slower (same
speed, t_shrink ~ 11500 tau) or a stronger one (B ~ N, a stiffer step).

The whole run again, 2026-12-21 14:40-15:00 on the quiet machine, with the
step 2.5x the default and a 1.5 R skin (``python benchmarks/bench_bog.py
--dt-scale 2.5 --skin 1.5 --lammps-window 10``; what the step costs the
observables: bench_bog_dt.py): native 16060 steps, 2330 list builds, loop
934.2 s, process 970.9 s = 16.2 min of wall time, 1690 s of CPU; final
155918 clusters (155551 at the default step above), largest 6847 (6833),
73.9 % of the berries wholly outside the boom. LAMMPS on the same step,
skin and placement, t = 0-10 (803 steps): loop 141.6 s (5.67e6
particle-steps/s), 2833 s extrapolated linearly, 3.0x the native run's; at
t = 10 both have 243214 / 243120 clusters and 2.829 / 2.828 % outside. The
skin was chosen on t = 0-4 windows at 2.5x the step (``--window 4 --engines
native --dt-scale 2.5 --skin S``, one after the other): loop 30.3, 24.5,
19.8, 18.0 s at 0.5, 1.0, 1.5, 2.0 R (the boom's berries move 0.07 R a
step, so a 0.5 R skin is rebuilt every ~3 steps); 1.5 R rather than 2: 2 R
gained 10 % on this sparse start, and a denser raft later pays for every
listed pair (2 R was not run over the whole protocol). A first whole run at a 0.5 R
skin, stopped at t = 28 (3:28), went at 7.4 s per tau (~25 min in all).

What did not help, each measured on states of this protocol (N = 1e5
unless said, one thread, CPU time; scratch prototypes, not kept):

- a wider skin: 1.0 R against 0.5 alternated in one invocation on the same
  state at N = 1e6, two windows each: 0.92x at t = 0-0.5 (9 -> 5 rebuilds
  per 101 steps), 0.97x at t = 50-51 (35 -> 19 rebuilds per 201 steps, 11 %
  more listed pairs; 78.0 and 90.2 against 86.9 and 86.3 ns per berry-step,
  within the noise): the rebuilds saved are paid back in pairs;
- x-sorted stripes swept with contiguous windows of candidates (no
  per-pair index: each berry's partners in a stripe are one contiguous run
  of rows), 2-4 stripes per list range: 0.36-0.55x of the force pass at
  t = 1 and t = 50 (7-16 candidates per berry over 3-5 windows, a few
  berries each: their loop overhead dominates);
- one flat gather per group (the berry of each listed pair stored with it):
  1.04-1.56x (median ~1.15) at t = 1-10, 0.82-1.07x at t = 50; and with a
  flat scatter and segmented per-berry sums as well: 0.68-1.3x, no gain;
- the half-list fill on presorted rows split into a pass of distances and
  a compaction (the same lists): 0.64-1.02x at N = 1e5 and 1e6, t = 50.

Ablations of the force pass at t = 50 (11.0 listed pairs per berry;
95-115 ns per berry in all): without the scatter onto the neighbours
81-94 ns, without the pair arithmetic 80-92, without the gather of their
positions 93-105, without all three 54-60. About half of the pass is its
loop structure (index loads, the buffers, per-berry loops). Cluster-pair
tiles (a tile pair's coordinates loaded once, no per-pair index) would
remove it but compute masked pairs: at this cut-off (6.95 R, 3.5
diameters) compact 4-berry clusters would keep ~30 % of a tile's 16 pairs
(an estimate, not tried), ~5 ns of float32 arithmetic per pair kept
against 7-8 ns per listed pair now, so no sure 2x either.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bench_aggregation import _markdown  # noqa: E402

from models.aggregation import place_berries  # noqa: E402
from pipeline.simulation.figures import FIG5B  # noqa: E402

OUT = ROOT / "results" / "bench"


def protocol(n: int) -> dict:
    """Boom schedule of Fig. 5(b) for ``n`` berries at the paper's area fraction (R0 = 40 sqrt(n / 300))."""
    r0 = FIG5B["radius"] * np.sqrt(n / FIG5B["n"])
    return {"n": n, "radius": float(r0), "final": float(r0 * FIG5B["final"] / FIG5B["radius"])}


def simulate_args(
    p: dict, t_end: float, init: Path, save_every: float, skin: float = 0.5, dt_scale: float = 1.0
) -> list[str]:
    """``cranberry simulate`` arguments of the protocol ``p`` from the positions in ``init``, run to ``t_end``.

    Observables every 2 tau (t_shrink / 100, as at N = 300); ``skin`` the Verlet skin of both engines (R);
    ``dt_scale`` times the default step (``--dt-scale``, both engines).
    """
    shrink = FIG5B["shrink_time"]
    return [
        *("--init", str(init), "--boom-radius", repr(p["radius"]), "--boom-final", repr(p["final"])),
        *("--shrink-time", repr(shrink), "--t-end", repr(t_end)),
        *("--observe-every", repr(shrink / 100), "--save-every", repr(save_every), "--max-work", "1e12"),
        *("--skin", repr(skin), "--dt-scale", repr(dt_scale)),
    ]


def run_engine(engine: str, args: list[str], out: Path, mpirun: int) -> dict:
    """Run ``cranberry simulate`` for one engine (progress on this terminal); its run.json, process wall time
    and CPU time (user + system of the process and its children, e.g. MPI ranks: steadier than wall time on a
    shared machine)."""
    cmd = [sys.executable, "-m", "pipeline.cli", "simulate", *args, "--out", str(out), "--engine", engine]
    if engine == "lammps":
        cmd += ["--mpirun", str(mpirun)]
    env = {**os.environ, "PYTHONPATH": str(ROOT), "OMP_WAIT_POLICY": "passive"}
    print("$", " ".join(cmd), file=sys.stderr, flush=True)
    start, cpu = time.perf_counter(), _children_cpu_s()
    subprocess.run(cmd, env=env, check=True)
    info = json.loads((out / "run.json").read_text())
    info["process_s"] = time.perf_counter() - start
    info["process_cpu_s"] = _children_cpu_s() - cpu
    return info


def _children_cpu_s() -> float:
    """User + system CPU seconds of this process's waited-for children so far."""
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1_000_000, help="berries (default 1e6)")
    ap.add_argument("--window", type=float, help="run t = 0..WINDOW only and extrapolate to t = 200 (tau)")
    ap.add_argument("--engines", default="native,lammps", help="comma-separated: native, lammps")
    ap.add_argument("--mpirun", type=int, default=2, help="LAMMPS MPI ranks (default 2, the cores of the native run)")
    ap.add_argument("--seed", type=int, default=1, help="seed of the placement (placed once, both engines start there)")
    ap.add_argument(
        "--skin", type=float, default=0.5, help="Verlet skin of both engines (R, default 0.5 as cranberry simulate)"
    )
    ap.add_argument(
        "--dt-scale",
        type=float,
        default=1.0,
        help="time step of both engines in units of the default (cranberry simulate --dt-scale; "
        "bench_bog_dt.py measures what it costs the observables)",
    )
    ap.add_argument(
        "--lammps-window",
        type=float,
        help="LAMMPS runs t = 0..T only (extrapolated linearly to the full run) while native runs --window or all",
    )
    args = ap.parse_args(argv)
    t_full = FIG5B["shrink_time"]
    t_end = t_full if args.window is None else min(args.window, t_full)
    windows = {e: t_end for e in args.engines.split(",")}
    if args.lammps_window is not None and "lammps" in windows:
        windows["lammps"] = min(args.lammps_window, t_full)
    p = protocol(args.n)
    start = time.perf_counter()
    x0 = place_berries(args.n, p["radius"], seed=args.seed)
    placement_s = time.perf_counter() - start
    print(f"placed {args.n} berries in {placement_s:.1f} s", file=sys.stderr, flush=True)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        init = Path(tmp) / "init.csv"
        pd.DataFrame({"x": x0[:, 0], "y": x0[:, 1]}).to_csv(init, index=False, float_format="%.17g")
        infos = {}
        for engine, t_run in windows.items():
            save_every = t_run if t_run < t_full else 50.0
            sim = simulate_args(p, t_run, init, save_every=save_every, skin=args.skin, dt_scale=args.dt_scale)
            infos[engine] = run_engine(engine, sim, OUT / "bog" / engine, args.mpirun)
    for engine, info in infos.items():
        scale = t_full / windows[engine]
        rows.append(
            {
                "engine": engine,
                "n": args.n,
                "t_run": windows[engine],
                "steps": info["steps"],
                "dt": info["dt"],
                "skin": args.skin,
                "dt_scale": args.dt_scale,
                "placement_s": placement_s,
                "loop_s": info["wall_s"],
                "process_s": info["process_s"],
                "process_cpu_s": info["process_cpu_s"],
                "particle_steps_per_s": info["particle_steps_per_s"],
                "full_run_loop_s": info["wall_s"] * scale,
                "full_run_process_s": info["process_s"] + info["wall_s"] * (scale - 1),
                "extrapolated": scale != 1.0,
                "n_clusters_final": info["n_clusters_final"],
                "largest_cluster_final": info["largest_cluster_final"],
                "area_fraction_final": info["area_fraction_final"],
                "escaped_final": info["escaped_final"],
            }
        )
        print(pd.Series(rows[-1]).to_string(), flush=True)
    table = pd.DataFrame(rows)
    if {"native", "lammps"} <= set(table.engine):
        by = table.set_index("engine")
        # over the same simulated time: the loops' full-run figures (one of them extrapolated if windows differ)
        table["native_speed_over_lammps_loop"] = (
            by.loc["lammps", "full_run_loop_s"] / by.loc["native", "full_run_loop_s"]
        )
    table.to_csv(OUT / "bog_timing.csv", index=False)
    runs = "; ".join(
        f"{e}: t = 0-{w:g} tau"
        + (f", full_run_loop_s = loop_s x {t_full / w:g} (linear extrapolation)" if w < t_full else "")
        for e, w in windows.items()
    )
    note = (
        f"Fig. 5(b) protocol at N = {args.n}: R_conf {p['radius']:.1f} -> {p['final']:.1f} R over t = 0-{t_full:g} tau, "
        f"dt = {args.dt_scale:g} x the default step; {runs}. A linear extrapolation is an estimate (denser but slower "
        "later); full_run_process_s adds the window's start-up, observations and writes once"
        + f"; load average at the end {os.getloadavg()} on {os.cpu_count()} cores"
    )
    (OUT / "bog_timing.md").write_text(_markdown(table) + "\n\n" + note + "\n")
    print(note)
    if (OUT / "bog" / "native" / "trajectory.npz").exists():
        from pipeline.simulation.figures import raft_figure_from_run

        print(raft_figure_from_run(OUT / "bog" / "native", OUT / "bog_raft.png"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
