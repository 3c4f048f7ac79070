"""Benchmarks of the aggregation engine, written to results/bench/.

1. Throughput (aggregation_throughput.csv/.md), particle-steps per second
   at N = 150, 1e4, 1e5, 1e6 of the native engine, a plain NumPy O(N^2)
   right-hand side integrated by scipy's solve_ivp (RK45, only where it
   finishes in reasonable time), and LAMMPS through ``pipeline.simulation.lammps``
   (same system, initial positions, dt and cut-off; when installed), all in
   one run, with the native/LAMMPS ratio and
   the largest difference of final positions.

   Measured 2026-12-21 15:16-15:22 on the quiet 2-core machine (nothing else
   running, load average 1.9 at the end; ``--only throughput --sizes 10000
   100000 1000000 --repeat 3``, LAMMPS on 2 MPI ranks, native on 2 threads):
   native/LAMMPS 5.04x at N = 1e4 (1.07e7 against 2.12e6 particle-steps/s,
   3000 steps), 4.03x at 1e5 (1.08e7 / 2.68e6, 300 steps), 4.10x at 1e6
   (1.32e7 / 3.23e6, 40 steps); positions within 4.2e-4, 3.8e-4 and 7.5e-5
   of LAMMPS at dt = 1e-3. The kernel is the one an earlier run of the same
   command measured at 5.21x / 3.89x / 3.87x (a busier machine): at 1e5
   and 1e6 the 4x is met by 1-2.5 %, within the run-to-run noise.
2. Agreement with LAMMPS against dt (aggregation_lammps_agreement.csv/.md):
   final-position error of both engines against a fine native reference at
   N = 1e4, dt = 0.005 ... 0.000625, with the observed order (LAMMPS's drag
   is first order in dt, the native schemes second order).
3. The force pass alone (aggregation_kernel.csv/.md): one thread, CPU time,
   at N = 1e5 after 200 steps, in ns per berry and per listed pair, Mpairs/s
   per core and cycles per pair at the nominal clock; the float32 pair
   arithmetic alone over a contiguous buffer of the same separations (the
   ceiling without index traffic); the largest force difference from the
   float64 pass. For the default 512-bit vectors and numba's 256-bit default
   (a child process each, alternated, ``NUMBA_CPU_FEATURES`` set to the
   host's own features for the latter; see models/aggregation/_vectors.py),
   or the one setting where the host has no AVX-512 (both would be the
   same). The list is a half list (models/aggregation/neighbors.py): each
   pair is listed and computed once, so ns per listed pair covers both
   berries of the pair.

   Measured 2026-12-20 on the shared 2-core AMD EPYC (Zen 3, AVX2, no
   AVX-512; load average 8-12 from other jobs), kernel children of main and
   of the float32 grouped pass alternated, three each (``--kernel-child
   100000`` with PYTHONPATH at each tree): 159, 159, 210 ns per berry (8.4,
   8.4, 11.1 ns per listed pair, 119 Mpairs/s per core at best) against 110,
   110, 146 (5.8, 5.8, 7.7 ns; 172 Mpairs/s): 1.44-1.45x. ``--only kernel
   --repeat 3`` right after: 6.9-8.5 ns per pair in the pass against 1.09-1.13
   ns for its float32 arithmetic alone (880-920 Mpairs/s per core, the
   ceiling), so ~5.7 ns of the 6.9 are the gather of the neighbours'
   positions and the scatter of the reactions (scalar on AVX2); largest
   force difference from float64 1.6e-5 at a largest force of 19.8 (8e-7).
4. Work-precision (aggregation_work_precision.csv/.md/.png): error of the
   final positions and of g(r) against a tight DOP853 reference (rtol =
   atol = 1e-12 on the same cut model) versus wall time, for each
   integrator and dt / tolerance, at N = 150 and 1e4.

    python benchmarks/bench_aggregation.py [--quick] [--only throughput|agreement|kernel|precision] [--sizes N ...]

Timings are the best of ``--repeat`` runs (the machine may be shared).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.integrate import solve_ivp

os.environ.setdefault("OMP_WAIT_POLICY", "passive")  # as `cranberry simulate` does (shared machines)
ROOT = Path(__file__).resolve().parents[1]

from models.aggregation import Boom, ForceField, Model, SimulationError, pair_correlation, place_berries, simulate  # noqa: E402
from pipeline.simulation import lammps  # noqa: E402

OUT = ROOT / "results" / "bench"


def system(n: int, seed: int = 1):
    """N berries placed at the paper's density (150 in R_conf = 15; else N / (R - 1)^2 = 0.7)."""
    radius = 15.0 if n == 150 else float(np.sqrt(n / 0.7) + 1.0)
    return place_berries(n, radius, seed=seed), radius


# -- the baseline a companion notebook would write ---------------------------------------------
def numpy_rhs(model: Model, radius: float):
    """dy/dt of y = (x, v) with all-pairs NumPy forces of the same force-shifted cut model."""
    s, rc, fs = model.s, model.r_cut, model.shift_force

    def rhs(t, y):
        n = y.size // 4
        x, v = y[: 2 * n].reshape(n, 2), y[2 * n :].reshape(n, 2)
        d = x[:, None, :] - x[None, :, :]
        r = np.sqrt((d**2).sum(-1))
        np.fill_diagonal(r, np.inf)
        e = np.exp(-s * (r - 2.0))
        g = np.where(r < rc, (2 * model.A * s * e * (1 - e) - fs) / r, 0.0)
        f = -(g[..., None] * d).sum(1)
        rr = np.sqrt((x**2).sum(1))
        f -= (model.B * s / np.cosh(s * (rr + 1 - radius)) ** 2 / np.maximum(rr, 1e-300))[:, None] * x
        return np.concatenate([v.ravel(), (f - v).ravel()])

    return rhs


def run_numpy(x0, radius, model, t_end):
    rhs = numpy_rhs(model, radius)
    start = time.perf_counter()
    sol = solve_ivp(
        rhs, (0, t_end), np.concatenate([x0.ravel(), np.zeros(x0.size)]), method="RK45", rtol=1e-6, atol=1e-9
    )
    wall = time.perf_counter() - start
    steps = len(sol.t) - 1
    return {"wall_s": wall, "steps": steps, "nfev": sol.nfev, "x": sol.y[: x0.size, -1].reshape(-1, 2)}


def run_native(x0, radius, model, dt, steps):
    return simulate(x0, dt * steps, Boom(radius), model, dt=dt, observe_every=0)


def run_lammps(x0, radius, model, dt, steps, np_):
    with tempfile.TemporaryDirectory() as tmp:
        spec = lammps.LammpsRun(
            positions=x0,
            t_end=dt * steps,
            dt=dt,
            A=model.A,
            bond=model.bond,
            B=model.B,
            r_cut=model.r_cut,
            skin=0.5,
            boom_radius=radius,
        )
        return lammps.run_deck(lammps.write_deck(spec, Path(tmp)), mpirun=np_)


def interleaved(x0, radius, model, dt, steps, repeat, np_, with_lammps):
    """Best of ``repeat`` native and LAMMPS runs, alternated so both see the same machine load."""
    nat = lmp = None
    for _ in range(repeat):
        res = run_native(x0, radius, model, dt, steps)
        nat = res if nat is None or res.wall_s < nat.wall_s else nat
        if with_lammps:
            got = run_lammps(x0, radius, model, dt, steps, np_)
            lmp = got if lmp is None or got["loop_s"] < lmp["loop_s"] else lmp
    return nat, lmp


def throughput(sizes, repeat, np_, numpy_max):
    model = Model()
    have_lammps = lammps.find_lammps() is not None
    simulate([[-1.5, 0.0], [1.5, 0.0]], 0.05, Boom(6.0), model, observe_every=0)  # compile outside timings
    rows = []
    for n in sizes:
        x0, radius = system(n)
        dt = model.stable_dt()
        steps = int(np.clip(3e7 / n, 40, 4000))
        nat, lmp = interleaved(x0, radius, model, dt, steps, repeat, np_, have_lammps)
        row = {
            "n": n,
            "boom_radius": radius,
            "dt": dt,
            "steps": steps,
            "native_particle_steps_per_s": nat.particle_steps_per_s,
            "native_wall_s": nat.wall_s,
            "native_ns_per_particle_step": 1e9 * nat.wall_s / (n * nat.steps),
            "native_neighbor_builds": nat.neighbor_builds,
        }
        if n <= numpy_max:
            t_np = min(steps * dt, 2.0)
            got = run_numpy(x0, radius, model, t_np)
            ref = simulate(x0, t_np, Boom(radius), model, dt=1e-4, observe_every=0).positions
            row.update(
                numpy_particle_steps_per_s=n * got["steps"] / got["wall_s"],
                numpy_wall_s=got["wall_s"],
                numpy_steps=got["steps"],
                numpy_nfev=got["nfev"],
                numpy_t=t_np,
                numpy_sim_time_per_s=t_np / got["wall_s"],
                native_sim_time_per_s=steps * dt / nat.wall_s,
                numpy_max_dx_vs_native_fine=float(np.abs(got["x"] - ref).max()),
            )
        if have_lammps:
            row.update(
                lammps_particle_steps_per_s=n * steps / lmp["loop_s"],
                lammps_loop_s=lmp["loop_s"],
                native_over_lammps=(n * steps / nat.wall_s) / (n * steps / lmp["loop_s"]),
                max_dx_native_vs_lammps=float(np.abs(lmp["positions"] - nat.positions).max()),
            )
            # agreement at a step where LAMMPS's first-order drag error is small (see `agreement`)
            t_ag = AGREEMENT_T if n <= 100_000 else 0.1
            a = simulate(x0, t_ag, Boom(radius), model, dt=1e-3, observe_every=0).positions
            b = run_lammps(x0, radius, model, 1e-3, round(t_ag / 1e-3), np_)["positions"]
            row.update(agreement_t=t_ag, **{"max_dx_native_vs_lammps_at_dt_0.001": float(np.abs(a - b).max())})
        rows.append(row)
        print(pd.Series(row).to_string(), "\n", flush=True)
    table = pd.DataFrame(rows)
    table.to_csv(OUT / "aggregation_throughput.csv", index=False)
    notes_load = f"load average (1, 5, 15 min) at the end: {os.getloadavg()} on {os.cpu_count()} cores"
    skipped = [n for n in sizes if n > numpy_max]
    notes = [
        f"NumPy O(N^2) + solve_ivp skipped at N = {', '.join(map(str, skipped))} (O(N^2) memory/time)"
        if skipped
        else ""
    ]
    if not have_lammps:
        notes.append("LAMMPS not installed: no LAMMPS column")
    notes.append(notes_load)
    (OUT / "aggregation_throughput.md").write_text(_markdown(table) + "\n\n" + "\n".join(x for x in notes if x) + "\n")
    return table


# -- agreement with LAMMPS against dt -----------------------------------------------------------
#: simulated time of the agreement runs at dt = 1e-3 (shorter at N = 1e6)
AGREEMENT_T = 0.5


def agreement(n, t_end, dts, np_):
    """Final-position error of native and LAMMPS runs against a fine native reference, per dt.

    LAMMPS's velocity Verlet with ``fix viscous`` evaluates the drag with the
    half-step velocity, a first-order error in dt; the native schemes
    integrate the drag exactly and are second order. The native/LAMMPS
    difference at a given dt is therefore mostly LAMMPS's own step error.
    """
    model = Model()
    x0, radius = system(n, seed=3)
    ref = simulate(x0, t_end, Boom(radius), model, dt=min(dts) / 16, observe_every=0).positions
    rows = []
    for dt in dts:
        nat = simulate(x0, t_end, Boom(radius), model, dt=dt, observe_every=0).positions
        lmp = run_lammps(x0, radius, model, dt, round(t_end / dt), np_)["positions"]
        rows.append(
            {
                "n": n,
                "t_end": t_end,
                "dt": dt,
                "native_max_error": float(np.abs(nat - ref).max()),
                "lammps_max_error": float(np.abs(lmp - ref).max()),
                "max_dx_native_vs_lammps": float(np.abs(nat - lmp).max()),
            }
        )
        print(rows[-1], flush=True)
    table = pd.DataFrame(rows)
    for col in ("native_max_error", "lammps_max_error"):  # observed order between successive dt
        table[col.replace("max_error", "order")] = np.log2(table[col].shift(1) / table[col]) / np.log2(
            table.dt.shift(1) / table.dt
        )
    table.to_csv(OUT / "aggregation_lammps_agreement.csv", index=False)
    (OUT / "aggregation_lammps_agreement.md").write_text(
        _markdown(table) + f"\n\nreference: native exp-verlet at dt = {min(dts) / 16:g}\n"
    )
    return table


# -- the force pass alone ---------------------------------------------------------------------
def _arithmetic_only(bx, by, A, s, r_cut, f_shift, gx, gy):
    """The float32 pair arithmetic of the force pass over contiguous separations (no gather, no scatter)."""
    from numba import njit

    from models.aggregation._vectors import FASTMATH
    from models.aggregation.forces import _pair_force32

    @njit(fastmath=FASTMATH, error_model="numpy")
    def run(bx, by, A, s, rc2, f_shift, gx, gy):
        for k in range(bx.size):
            r2 = bx[k] * bx[k] + by[k] * by[k]
            g = _pair_force32(r2, A, s, f_shift)
            gx[k] = g * bx[k] if r2 < rc2 else np.float32(0.0)
            gy[k] = g * by[k] if r2 < rc2 else np.float32(0.0)

    f32 = np.float32
    return lambda: run(bx, by, f32(A), f32(s), f32(r_cut * r_cut), f32(f_shift), gx, gy)


def _best_cpu_s(fn, reps: int) -> float:
    """Best of 5 CPU times (this thread) of ``reps`` calls of ``fn``, per call."""
    fn()
    best = np.inf
    for _ in range(5):
        start = time.thread_time()
        for _ in range(reps):
            fn()
        best = min(best, (time.thread_time() - start) / reps)
    return best


def kernel_child(n: int) -> dict:
    """CPU time of one force pass (one thread) on a relaxed state of ``n`` berries at the benchmark density.

    Also the float32 pair arithmetic alone over a contiguous buffer of the
    same listed separations (the ceiling without index traffic), and the
    largest difference of the pass's forces from the float64 pass (the one
    with energies) against the largest force.
    """
    import numba

    from models.aggregation import Dynamics
    from models.aggregation.forces import cut_forces

    numba.set_num_threads(1)
    model = Model()
    x0, radius = system(n)
    dyn = Dynamics(x0, np.zeros_like(x0), ForceField(model), Boom(radius))
    dyn.run(model.stable_dt(), 200)
    dyn.rebuild()
    nl, f = dyn.ff.nlist, np.empty_like(dyn.x)
    reps = max(3, int(2e6 / n))
    best = _best_cpu_s(lambda: cut_forces(dyn.x, nl, *dyn.ff.args, radius, f, None), reps)
    pairs = int(nl.count.sum())
    i = np.repeat(np.arange(n), nl.count)
    j = np.concatenate([nl.index[a : a + c] for a, c in zip(nl.start, nl.count)]).astype(np.int64)
    bx, by = ((dyn.x[i, d] - dyn.x[j, d]).astype(np.float32) for d in (0, 1))
    arith = _arithmetic_only(bx, by, *dyn.ff.args[:4], np.empty_like(bx), np.empty_like(by))
    f64 = dyn.ff.compute(dyn.x, radius, energy=True)[0]
    return {
        "n": n,
        "listed_per_berry": pairs / n,
        "ns_per_berry": 1e9 * best / n,
        "ns_per_pair": 1e9 * best / pairs,
        "arithmetic_only_ns_per_pair": 1e9 * _best_cpu_s(arith, reps) / pairs,
        "max_force_error_vs_float64": float(np.abs(f - f64).max()),
        "max_force": float(np.abs(f64).max()),
    }


def kernel(n: int, repeat: int) -> pd.DataFrame:
    """:func:`kernel_child` with 512-bit (default) and 256-bit vectors, alternated in child processes."""
    import llvmlite.binding as llvm

    features = llvm.get_host_cpu_features().flatten()
    if "+avx512f" in features.split(","):
        settings = {"512-bit (default)": None, "256-bit (numba's default)": features}
    else:
        settings = {"256-bit (no AVX-512 on this host)": None}
    mhz = _nominal_mhz()
    rows = []
    for _ in range(repeat):
        for label, features in settings.items():
            env = dict(os.environ)
            if features is not None:
                env["NUMBA_CPU_FEATURES"] = features
            cmd = [sys.executable, __file__, "--kernel-child", str(n)]
            got = json.loads(subprocess.run(cmd, env=env, check=True, capture_output=True, text=True).stdout)
            rows.append({"vectors": label, **got, "mpairs_per_s_core": 1e3 / got["ns_per_pair"]})
            rows[-1]["arithmetic_only_mpairs_per_s_core"] = 1e3 / got["arithmetic_only_ns_per_pair"]
            rows[-1]["cycles_per_pair"] = got["ns_per_pair"] * mhz / 1e3
            print(rows[-1], flush=True)
    table = pd.DataFrame(rows)
    table = table.loc[table.groupby("vectors", sort=False).ns_per_berry.idxmin()]  # the best repeat of each
    table.to_csv(OUT / "aggregation_kernel.csv", index=False)
    (OUT / "aggregation_kernel.md").write_text(
        _markdown(table) + f"\n\nbest of {repeat}; cycles at the nominal {mhz:g} MHz of /proc/cpuinfo; "
        f"load average {os.getloadavg()} on {os.cpu_count()} cores\n"
    )
    return table


def _nominal_mhz() -> float:
    """The first ``cpu MHz`` of /proc/cpuinfo (nan where there is none)."""
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return float("nan")
    return next((float(ln.split(":")[1]) for ln in text.splitlines() if ln.startswith("cpu MHz")), float("nan"))


# -- work-precision ---------------------------------------------------------------------------
def reference(x0, radius, model, t_end):
    """DOP853 at rtol = atol = 1e-12 with the native O(N) force of the same cut model."""
    ff = ForceField(model)
    n = len(x0)

    def rhs(t, y):
        f, _ = ff.compute(y[: 2 * n].reshape(n, 2), radius)
        return np.concatenate([y[2 * n :], f.ravel() - y[2 * n :]])

    start = time.perf_counter()
    sol = solve_ivp(
        rhs, (0, t_end), np.concatenate([x0.ravel(), np.zeros(2 * n)]), method="DOP853", rtol=1e-12, atol=1e-12
    )
    return sol.y[: 2 * n, -1].reshape(n, 2), time.perf_counter() - start


def work_precision(sizes, quick):
    model = Model()
    rows = []
    for n in sizes:
        x0, radius = system(n, seed=2)
        t_end = 1.0 if n <= 1000 else 0.5
        ref, ref_wall = reference(x0, radius, model, t_end)
        r_g, g_ref = pair_correlation(ref, radius - 1.0, 8.0, 80)
        cases = [
            (name, "dt", dt)
            for name in ("exp-verlet", "baoab")
            for dt in ((0.02, 0.01, 0.005, 0.0025) if quick else (0.04, 0.02, 0.01, 0.005, 0.0025, 0.00125))
        ]
        cases += [
            ("adaptive", "tol", tol) for tol in ((1e-3, 1e-5, 1e-7) if quick else (1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8))
        ]
        for name, kind, value in cases:
            kw = {"dt": value} if kind == "dt" else {"tol": value, "dt": 0.01}
            try:
                res = simulate(x0, t_end, Boom(radius), model, integrator=name, observe_every=0, **kw)
                err = float(np.abs(res.positions - ref).max())
                g_err = float(np.nanmax(np.abs(pair_correlation(res.positions, radius - 1.0, 8.0, 80)[1] - g_ref)))
                rows.append(
                    {
                        "n": n,
                        "integrator": name,
                        kind: value,
                        "wall_s": res.wall_s,
                        "steps": res.steps,
                        "max_position_error": err,
                        "max_g_error": g_err,
                    }
                )
            except SimulationError as exc:
                rows.append(
                    {
                        "n": n,
                        "integrator": name,
                        kind: value,
                        "wall_s": np.nan,
                        "steps": np.nan,
                        "max_position_error": np.inf,
                        "max_g_error": np.inf,
                        "note": str(exc)[:60],
                    }
                )
            print(rows[-1], flush=True)
        rows.append(
            {
                "n": n,
                "integrator": "reference DOP853 1e-12",
                "wall_s": ref_wall,
                "max_position_error": 0.0,
                "max_g_error": 0.0,
            }
        )
    table = pd.DataFrame(rows)
    table.to_csv(OUT / "aggregation_work_precision.csv", index=False)
    (OUT / "aggregation_work_precision.md").write_text(_markdown(table) + "\n")
    _plot(table, sizes)
    return table


def _plot(table, sizes):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, len(sizes), figsize=(5 * len(sizes), 8), squeeze=False)
    for col, n in enumerate(sizes):
        sub = table[(table.n == n) & np.isfinite(table.max_position_error) & (table.max_position_error > 0)]
        for name, marker in (("exp-verlet", "o-"), ("baoab", "s--"), ("adaptive", "^-")):
            s = sub[sub.integrator == name].sort_values("wall_s")
            for row, key in enumerate(("max_position_error", "max_g_error")):
                axes[row, col].loglog(s.wall_s, s[key], marker, label=name)
        for row, label in enumerate(("max |x - x_ref| (R)", "max |g - g_ref|")):
            ax = axes[row, col]
            ax.set_xlabel("wall time of the integration (s)")
            ax.set_ylabel(label)
            ax.set_title(f"N = {n}")
            ax.grid(True, which="both", alpha=0.3)
            ax.legend()
    fig.suptitle("Work-precision against DOP853 (rtol = atol = 1e-12), same cut model")
    fig.tight_layout()
    fig.savefig(OUT / "aggregation_work_precision.png", dpi=120)


def _markdown(table: pd.DataFrame) -> str:
    cols = list(table.columns)
    fmt = lambda v: f"{v:.4g}" if isinstance(v, float) else str(v)  # noqa: E731
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    lines += ["| " + " | ".join(fmt(v) for v in row) + " |" for row in table.itertuples(index=False)]
    return "\n".join(lines)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="N = 150 and 1e4 only, fewer repeats and cases")
    p.add_argument("--only", choices=("throughput", "agreement", "kernel", "precision"))
    p.add_argument("--repeat", type=int, help="timing repeats (default 3, quick 1)")
    p.add_argument("--mpirun", type=int, default=2, help="LAMMPS MPI ranks (default 2)")
    p.add_argument("--sizes", type=int, nargs="+", help="throughput: berry numbers (default 150 1e4 1e5 1e6)")
    p.add_argument("--kernel-child", type=int, metavar="N", help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.kernel_child:
        print(json.dumps(kernel_child(args.kernel_child)))
        return
    OUT.mkdir(parents=True, exist_ok=True)
    repeat = args.repeat or (1 if args.quick else 3)
    if args.only in (None, "throughput"):
        sizes = args.sizes or ([150, 10_000] if args.quick else [150, 10_000, 100_000, 1_000_000])
        print(throughput(sizes, repeat, args.mpirun, numpy_max=1000).to_string())
    if args.only in (None, "agreement") and lammps.find_lammps() is not None:
        print(
            agreement(2000 if args.quick else 10_000, 1.0, (0.005, 0.0025, 0.00125, 0.000625), args.mpirun).to_string()
        )
    if args.only in (None, "kernel"):
        print(kernel(10_000 if args.quick else 100_000, repeat).to_string())
    if args.only in (None, "precision"):
        print(work_precision([150, 10_000], args.quick).to_string())


if __name__ == "__main__":
    main()
