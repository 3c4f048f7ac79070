"""``cranberry simulate``: run the paper's aggregation model and write its outputs.

Writes into ``--out DIR`` (atomically, only after a successful run):
``final.csv`` (x, y per berry in the initial order, units of R), ``run.json``
(n, steps, dt, wall_s, particle_steps_per_s, energy_final and the run's
parameters), ``observables.csv`` (the time series of
:data:`models.aggregation.SERIES`) and ``trajectory.npz`` (``t``, ``x`` of
shape (frames, N, 2)). ``--engine lammps`` writes the same run as a LAMMPS
deck in ``DIR/lammps/`` and runs it (see :mod:`pipeline.simulation.lammps`).
``--collect RUN_JSON... --out sweep.csv`` gathers run.json files into a table.
Several ``--A`` or ``--bond`` values (or ``--grid``) run every combination in
one process, one after the other from the same start, each into ``DIR/A<A>_Bo<Bo>/``
(:func:`point_folder`: a cluster scene's sweep runs a row of its grid per
job, so the start-up and the kernels' loading are paid once a row).
``--options-file FILE`` reads options from a file (a cluster scene's
``sim/args.txt``, written by its track step); options after it on the
command line override its values. ``--quiet`` (as for ``analyze`` and
``track``) turns the progress bar off; ``--no-progress``, its older
spelling, still works and is not listed by ``--help``.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import sys
from pathlib import Path

from models.constants import BOND_NUMBER, BOOM_B, MORSE_A
from pipeline.core.errors import CranberryError, DataWarning

OUTPUTS = ("final.csv", "run.json", "observables.csv", "trajectory.npz")
#: default limit of berry-steps (N x steps) of one run: ~3 h at 1e7 berry-steps/s
MAX_WORK = 1e11
#: memory per berry of a run (bytes: positions, velocities, forces, neighbour list, cells), for the estimate
BYTES_PER_BERRY = 1200
#: memory per observables row (bytes: its values as Python floats, its time in the event sets; ~400 measured)
BYTES_PER_ROW = 500


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Options of docs/scenes.md plus engine, integrator and output controls."""
    p.add_argument("--n", type=int, help="number of berries (taken from --init when given)")
    p.add_argument("--boom-radius", type=float, help="boom radius R_conf at t=0, berry radii")
    p.add_argument("--boom-final", type=float, help="final boom radius (linear shrink; needs --shrink-time)")
    p.add_argument("--shrink-time", type=float, help="time over which the boom goes to --boom-final (tau)")
    p.add_argument("--t-end", type=float, help="duration, viscous times tau")
    p.add_argument("--dt", type=float, help="time step (default: chosen from the stiffness)")
    p.add_argument(
        "--dt-scale",
        type=float,
        default=1.0,
        help="multiply the time step (--dt, or the one chosen from the stiffness) by this (default 1; "
        "2.5 with --skin 1.5 ran the million-berry bog in 16 min instead of 35, clusters and energies within 2 %% "
        "at 3e4 berries: README, benchmarks/bench_bog_dt.py)",
    )
    p.add_argument(
        "--A",
        type=float,
        nargs="+",
        default=[MORSE_A],
        help="Morse well depth A (default 1); several values (or several --bond): one run per combination, "
        "each into OUT/A<A>_Bo<Bo>/",
    )
    p.add_argument("--bond", type=float, nargs="+", default=[BOND_NUMBER], help="Bond number Bo (default 10)")
    p.add_argument(
        "--grid",
        action="store_true",
        help="each (A, Bo) point into OUT/A<A>_Bo<Bo>/ even when there is one (several values imply it)",
    )
    p.add_argument("--B", type=float, default=BOOM_B, help="boom strength B (default 10)")
    start = p.add_mutually_exclusive_group()
    start.add_argument(
        "--seed", type=int, default=0, help="seed of the random dense placement, a non-negative integer (default 0)"
    )
    start.add_argument("--init", type=Path, help="CSV of initial positions with columns x, y (berry radii)")
    p.add_argument("--out", type=Path, help="output folder (with --collect: the CSV file)")
    p.add_argument(
        "--engine",
        choices=("native", "lammps"),
        default="native",
        help="native: the project's numba integrator (default); lammps: the same run as a LAMMPS deck in OUT/lammps/, "
        "run with lmp (on PATH or from the lammps package)",
    )
    p.add_argument("--mpirun", type=int, metavar="NP", help="lammps engine: run under mpirun -np NP (NP >= 1)")
    p.add_argument("--deck-only", action="store_true", help="lammps engine: write the deck, do not run it")
    p.add_argument(
        "--integrator",
        choices=("exp-verlet", "baoab", "adaptive"),
        default="exp-verlet",
        help="native engine's scheme: exp-verlet (kick, exact damped drift, kick; default), baoab (noise-free BAOAB: "
        "the drag as an exact damping between half drifts), adaptive (step-doubled exp-verlet to --tol)",
    )
    p.add_argument("--tol", type=float, default=1e-6, help="adaptive integrator: local error per step")
    p.add_argument("--force-tol", type=float, default=1e-6, help="largest pair-force error of the cut-off")
    p.add_argument("--skin", type=float, default=0.5, help="Verlet list skin, berry radii")
    p.add_argument(
        "--observe-every",
        type=float,
        help="time between observables rows (default t_end/100; 0: only the start and the end)",
    )
    p.add_argument(
        "--save-every",
        type=float,
        help="time between trajectory frames (default, or 0: only the start and the end)",
    )
    p.add_argument(
        "--threads",
        type=int,
        help="numba threads, at least 1; more than numba's NUMBA_NUM_THREADS (all cores) are that many "
        "(default: all cores)",
    )
    p.add_argument(
        "--max-work",
        type=float,
        default=MAX_WORK,
        help=f"refuse a run of more berry-steps than this, or stop an adaptive one when it passes it "
        f"(default {MAX_WORK:.0e}: hours on a laptop)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar or progress messages on stderr")
    # the spelling before --quiet, kept for scripts and older sim/args.txt files; hidden from --help
    p.add_argument("--no-progress", dest="quiet", action="store_true", help=argparse.SUPPRESS)
    p.add_argument(
        "--collect",
        nargs="+",
        type=Path,
        metavar="RUN_JSON",
        help="instead of simulating, gather these run.json files into the CSV --out",
    )
    p.add_argument(
        "--options-file",
        type=Path,
        metavar="FILE",
        action=_OptionsFile,
        help="read options from FILE (shell-style words, e.g. a cluster scene's sim/args.txt)",
    )


class _OptionsFile(argparse.Action):
    """``--options-file FILE``: FILE's options parsed in place, as if written on the command line there."""

    def __call__(self, parser, namespace, values, option_string=None):
        try:
            words = shlex.split(Path(values).read_text())
        except (OSError, ValueError) as exc:
            parser.error(f"{option_string} {values}: {exc}")
        setattr(namespace, self.dest, values)
        parser.parse_args(words, namespace)


def run(args: argparse.Namespace) -> int:
    """Execute the subcommand; errors become :class:`CranberryError`."""
    if args.collect:
        return _collect(args.collect, args.out)
    for name in ("boom_radius", "t_end", "out"):
        if getattr(args, name) is None:
            raise CranberryError(f"--{name.replace('_', '-')} is required")
    # sleeping (not spinning) OpenMP workers: on a shared machine spinning threads wait on
    # descheduled ones at every barrier; runs under 4096 berries use one thread anyway. Set before
    # the first parallel kernel (the placement's) starts the OpenMP runtime, which reads it once.
    os.environ.setdefault("OMP_WAIT_POLICY", "passive")
    import numpy as np

    from models.aggregation import Boom, Model, check_skin, place_berries

    _check_counts(args)
    if args.threads is not None:
        import numba

        numba.set_num_threads(max(1, min(args.threads, numba.config.NUMBA_NUM_THREADS)))

    try:
        models = [Model(A=a, bond=b, B=args.B, force_tol=args.force_tol) for a in args.A for b in args.bond]
        boom = Boom(args.boom_radius, args.boom_final, args.shrink_time)
        check_skin(args.skin)  # here, not after the placement has compiled and run
    except ValueError as exc:
        raise CranberryError(str(exc)) from None
    if not (args.t_end >= 0 and np.isfinite(args.t_end)):
        raise CranberryError(f"--t-end {args.t_end} must be finite and non-negative")
    if args.dt is not None and not args.dt > 0:
        raise CranberryError(f"--dt {args.dt} must be positive")
    if not (args.dt_scale > 0 and np.isfinite(args.dt_scale)):
        raise CranberryError(f"--dt-scale {args.dt_scale} must be positive and finite")
    for name in ("observe_every", "save_every"):
        every = getattr(args, name)
        if every is not None and not (every >= 0 and np.isfinite(every)):
            option = f"--{name.replace('_', '-')}"
            raise CranberryError(f"{option} {every} must be finite and non-negative (0: only the start and the end)")
    if args.n is not None:
        _check_memory(args.n, 0)
    out = Path(args.out)
    grid = args.grid or len(models) > 1
    outs = [out / point_folder(m.A, m.bond) for m in models] if grid else [out]
    for folder in outs:  # never leave a previous run's results beside a failed one
        for name in OUTPUTS:
            (folder / name).unlink(missing_ok=True)
    if args.init is not None:
        x0 = _read_init(args.init, args.n)
    else:
        if args.n is None:
            raise CranberryError("--n is required without --init")
        if not args.quiet:
            print(f"cranberry simulate: placing {args.n} berries", file=sys.stderr, flush=True)
        try:
            x0 = place_berries(args.n, args.boom_radius, seed=args.seed)
        except ValueError as exc:
            raise CranberryError(str(exc), path="--n") from None
    steps = [_time_step(args, model, x0) for model in models]
    for model, dt in zip(models, steps):  # every point checked before the first runs
        _check_work(args, x0, model, dt)
        _warn_boom_drag(len(x0), boom, model)
    engine = _run_lammps if args.engine == "lammps" else _run_native
    for k, (model, dt, folder) in enumerate(zip(models, steps, outs)):
        if grid and not args.quiet:
            print(f"cranberry simulate: point {k + 1}/{len(models)}, {folder.name}", file=sys.stderr, flush=True)
        args.dt = dt
        engine(args, x0, model, boom, folder)
    return 0


def _check_counts(args) -> None:
    """The integer options (--seed, --threads, --mpirun), each named in its own one-line error."""
    if args.seed < 0:  # numpy's message would blame no option
        raise CranberryError(f"--seed {args.seed} must be a non-negative integer")
    if args.threads is not None and args.threads < 1:
        raise CranberryError(f"--threads {args.threads} must be at least 1 (leave it out for all cores)")
    if args.mpirun is not None and args.mpirun < 1:
        raise CranberryError(f"--mpirun {args.mpirun} must be at least 1 (leave it out to run lmp directly)")


def point_folder(A: float, bond: float) -> str:
    """The folder of one (A, Bo) point of a sweep: ``A<A>_Bo<Bo>`` (``%g``: A0.5335_Bo3)."""
    return f"A{A:g}_Bo{bond:g}"


def _time_step(args, model, x0) -> float | None:
    """The run's step: --dt (or None: the engine chooses the stable one) times --dt-scale (then chosen here)."""
    if args.dt_scale == 1.0:
        return args.dt
    from models.aggregation import closest_distance  # one step for every engine and check

    return args.dt_scale * (args.dt if args.dt is not None else model.stable_dt(closest_distance(x0)))


def _check_memory(n: int, frames: int, rows: int = 0) -> None:
    """Refuse a run whose berries (BYTES_PER_BERRY each), saved frames (16 bytes a berry) and observables rows
    (BYTES_PER_ROW each) exceed the memory."""
    if n <= 0:
        raise CranberryError(f"--n {n} must be positive")
    need = n * (BYTES_PER_BERRY + 16 * frames) + BYTES_PER_ROW * rows
    have = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    if need > 0.8 * have:
        held = f" and {frames} saved frames" if frames else ""
        held += f" and {rows} observables rows" if rows else ""
        raise CranberryError(
            f"{n} berries{held} need about {need / 2**30:.3g} GiB, more than 80 % of this machine's "
            f"{have / 2**30:.3g} GiB"
        )


def _warn_boom_drag(n: int, boom, model) -> None:
    """Warn before the run when the shrinking boom is expected to let berries through
    (:func:`models.aggregation.boom_drag_ratio` above LEAK_RATIO)."""
    import warnings

    from models.aggregation import LEAK_RATIO, boom_drag_ratio

    p = boom_drag_ratio(n, boom, model)
    if p > LEAK_RATIO:
        warnings.warn(
            f"the boom is expected to let berries through: {n} berries pushed at "
            f"{boom.speed:.3g} R/tau by a boom of B = {model.B:g} give a drag ratio "
            f"{p:.3g} (> {LEAK_RATIO:g}: berries escaped on the paper's schedule from 0.25 on); a longer "
            "--shrink-time or a larger --B holds them",
            DataWarning,
            stacklevel=2,
        )


def _check_work(args, x0, model, dt) -> None:
    """Refuse a run of more than --max-work berry-steps (t_end / dt steps of N berries), or whose saved frames
    and observables rows exceed the memory, before starting it."""
    import math

    from models.aggregation import closest_distance

    dt = dt if dt is not None else model.stable_dt(closest_distance(x0))
    steps = args.t_end / dt if dt > 0 else math.inf
    work = len(x0) * steps
    adaptive = args.integrator == "adaptive"
    if not adaptive and not work <= args.max_work:
        raise CranberryError(
            f"{len(x0)} berries for {args.t_end:g} tau at dt = {dt:.3g} are {work:.3g} berry-steps, "
            f"more than --max-work {args.max_work:.3g} (raise it to run this anyway)"
        )

    def events(every):  # start, end and one an interval: at most one a step of a fixed-step run
        if not every:
            return 2
        count = args.t_end / every if adaptive else min(args.t_end / every, steps)
        return int(min(count, 1e12)) + 2

    every = args.t_end / 100 if args.observe_every is None else args.observe_every
    rows = events(every) if args.engine == "native" else 0  # a lammps run is observed at its saved frames
    if adaptive and not len(x0) * rows <= args.max_work:  # each row ends a step, at least
        raise CranberryError(
            f"observables every {every:g} tau are {rows} rows, at least one step of {len(x0)} berries each: "
            f"more than --max-work {args.max_work:.3g} berry-steps (a larger --observe-every, or raise --max-work)"
        )
    _check_memory(len(x0), events(args.save_every) if args.save_every else 0, rows)


def _read_init(path: Path, n: int | None):
    """Initial positions from a CSV with columns x, y; checked finite, within MAX_BOOM_RADIUS of the boom's
    centre, distinct and matching --n."""
    import numpy as np
    import pandas as pd
    from scipy.spatial import cKDTree

    from models.aggregation.potentials import MAX_BOOM_RADIUS

    try:
        table = pd.read_csv(path)
    except (OSError, ValueError) as exc:
        raise CranberryError(f"cannot read initial positions: {exc}", path=path) from None
    missing = [c for c in ("x", "y") if c not in table.columns]
    if missing:
        raise CranberryError(f"missing column(s) {', '.join(missing)}; need x, y", path=path)
    try:
        x0 = table[["x", "y"]].to_numpy(dtype=float)
    except ValueError:
        raise CranberryError("columns x, y must be numbers", path=path) from None
    if len(x0) == 0:
        raise CranberryError("no berries in the file", path=path)
    if not np.isfinite(x0).all():
        raise CranberryError(f"non-finite position in row {int(np.argmin(np.isfinite(x0).all(axis=1))) + 2}", path=path)
    far = np.hypot(x0[:, 0], x0[:, 1]) > MAX_BOOM_RADIUS
    if far.any():  # float64 cannot resolve a berry far out (and 1e300 overflows the distance checks)
        row = int(np.argmax(far))
        raise CranberryError(
            f"row {row + 2}: position ({x0[row, 0]:g}, {x0[row, 1]:g}) is more than {MAX_BOOM_RADIUS:g} R "
            "(the largest boom radius) from the boom's centre",
            path=path,
        )
    if n is not None and n != len(x0):
        raise CranberryError(f"--n {n} but the file has {len(x0)} berries", path=path)
    same = cKDTree(x0).query_pairs(1e-9, output_type="ndarray")
    if len(same):
        i, j = sorted(same[0])
        raise CranberryError(f"berries in rows {i + 2} and {j + 2} sit at the same place", path=path)
    return x0


def _progress(t_end: float, disabled: bool):
    """A tqdm bar on stderr over simulated time, and the callback that advances it."""
    from tqdm import tqdm

    bar = tqdm(
        total=t_end,
        unit="tau",
        file=sys.stderr,
        disable=disabled,
        desc="simulate",
        bar_format="{l_bar}{bar}| {n:.3g}/{total:.3g} tau [{elapsed}<{remaining}]",
    )

    def update(t):
        bar.update(t - bar.n)

    return bar, update


def _run_native(args, x0, model, boom, out: Path) -> int:
    from models.aggregation import SimulationError, simulate

    bar, update = _progress(args.t_end, args.quiet)
    try:
        result = simulate(
            x0,
            args.t_end,
            boom,
            model,
            dt=args.dt,
            integrator=args.integrator,
            tol=args.tol,
            skin=args.skin,
            observe_every=args.observe_every,
            save_every=args.save_every,
            progress=update,
            max_steps=args.max_work / len(x0),  # an adaptive run's work is known only as it goes
        )
    except (SimulationError, ValueError) as exc:
        raise CranberryError(str(exc), path=out) from None
    finally:
        bar.close()
    info = {
        "engine": "native",
        "integrator": args.integrator,
        "steps": result.steps,
        "dt": result.dt,
        "wall_s": result.wall_s,
        "particle_steps_per_s": result.particle_steps_per_s,
        "neighbor_builds": result.neighbor_builds,
        "rejected_steps": result.rejected_steps,
    }
    _write(out, args, model, boom, x0, result.positions, result.series, result.snapshot_t, result.snapshots, info)
    return 0


def _run_lammps(args, x0, model, boom, out: Path) -> int:
    import numpy as np

    from models.aggregation import SERIES, ForceField, closest_distance, measure
    from pipeline.simulation import lammps

    if args.integrator == "adaptive":
        raise CranberryError("--engine lammps runs at fixed dt; choose --integrator exp-verlet or give --dt")
    dt = args.dt if args.dt is not None else model.stable_dt(closest_distance(x0))
    steps = max(1, int(np.ceil(args.t_end / dt - 1e-9)))
    dt = args.t_end / steps if args.t_end > 0 else dt
    every = min(steps, max(1, round(args.save_every / dt))) if args.save_every else 0  # 0: start and end
    spec = lammps.LammpsRun(
        positions=x0,
        t_end=args.t_end,
        dt=dt,
        A=model.A,
        bond=model.bond,
        B=model.B,
        r_cut=model.r_cut,
        skin=args.skin,
        boom_radius=boom.radius,
        boom_final=boom.final,
        shrink_time=boom.shrink_time,
        dump_every=every,
    )
    deck = lammps.write_deck(spec, out / "lammps")
    if args.deck_only:
        print(f"cranberry simulate: LAMMPS deck written to {deck}", file=sys.stderr)
        return 0
    got = lammps.run_deck(deck, args.mpirun)
    if every:
        frames_step, frames, velocities = lammps.read_trajectory(deck.parent / "traj.lammpstrj")
        snap_t = frames_step * dt
    else:
        snap_t = np.array([0.0, spec.steps * dt])
        frames = np.stack([x0, got["positions"]])
        velocities = np.stack([np.zeros_like(x0), got["velocities"]])
    ff = ForceField(model, args.skin)
    rows = [measure(x, v, t, boom, model, 0.1, ff) for t, x, v in zip(snap_t, frames, velocities)]
    series = {k: np.array([r[k] for r in rows]) for k in SERIES}
    info = {
        "engine": "lammps",
        "integrator": "velocity-verlet + fix viscous",
        "steps": spec.steps,
        "dt": dt,
        "wall_s": got["loop_s"],
        "process_wall_s": got["wall_s"],
        "particle_steps_per_s": len(x0) * spec.steps / got["loop_s"] if got["loop_s"] > 0 else None,
        "mpirun": args.mpirun,
    }
    _write(out, args, model, boom, x0, got["positions"], series, snap_t, frames, info)
    return 0


def _write(out, args, model, boom, x0, final, series, snap_t, snaps, info) -> None:
    import numpy as np
    import pandas as pd

    from pipeline.core.atomic import atomic_path, write_csv, write_json

    with atomic_path(out / "trajectory.npz") as tmp:
        np.savez_compressed(tmp, t=np.asarray(snap_t), x=np.asarray(snaps))
    write_csv(out / "observables.csv", pd.DataFrame(series))
    write_csv(out / "final.csv", pd.DataFrame({"x": final[:, 0], "y": final[:, 1]}))
    meta = {
        "n": len(x0),
        **info,
        "energy_final": float(series["energy"][-1]),
        "t_end": args.t_end,
        "boom_radius": boom.radius,
        "boom_final": boom.final,
        "shrink_time": boom.shrink_time,
        "A": model.A,
        "bond": model.bond,
        "B": model.B,
        "force_tol": model.force_tol,
        "r_cut": model.r_cut,
        "skin": args.skin,
        "dt_scale": args.dt_scale,
        "seed": None if args.init else args.seed,
        "init": str(args.init) if args.init else None,
        "area_fraction_final": float(series["area_fraction"][-1]),
        "escaped_final": float(series["escaped"][-1]),
        "escaped_max": float(np.max(series["escaped"])),
        "n_clusters_final": int(series["n_clusters"][-1]),
        "largest_cluster_final": int(series["largest_cluster"][-1]),
        "psi6_final": float(series["psi6"][-1]),
    }
    write_json(out / "run.json", meta)  # last: its presence marks a complete run
    _warn_escaped(out, series, model, boom)


def _warn_escaped(out, series, model, boom) -> None:
    """Warn (a :class:`DataWarning`) when berries were outside the boom at an observation: its observables
    then describe a raft that leaked, not the confined one asked for."""
    import warnings

    import numpy as np

    out_share = np.asarray(series["escaped"])
    if not np.any(out_share > 0):
        return
    first = float(series["t"][int(np.argmax(out_share > 0))])
    shrink = f" shrinking at {boom.speed:.3g} R/tau" if boom.speed > 0 else ""
    warnings.warn(
        f"{out}: {100 * out_share[-1]:.3g} % of the berries ended outside the boom (up to "
        f"{100 * out_share.max():.3g} %, first at t = {first:.4g} tau): the boom (B = {model.B:g}, peak force "
        f"B sqrt(Bo) = {model.B * model.s:.3g}){shrink} cannot hold this raft; area_fraction counts only the "
        "berries inside (observables.csv: escaped, berries wholly past the boom line)",
        DataWarning,
        stacklevel=2,
    )


def sweep_points(cfg: dict) -> dict[str, str]:
    """Point name -> ``cranberry simulate`` arguments for every combination of a ``sweep:`` config.

    ``cfg`` holds lists ``n``, ``A``, ``bond``, ``boom`` (schedules
    ``{name, radius[, final, shrink_time]}``) and scalars ``t_end``, ``seed``;
    names look like ``n150_A1_Bo10_fixed15`` (used by rules/simulate.smk).
    """
    import itertools

    points = {}
    for n, a, bond, spec in itertools.product(cfg["n"], cfg["A"], cfg["bond"], cfg["boom"]):
        args = [
            f"--n {n}",
            f"--A {a}",
            f"--bond {bond}",
            f"--boom-radius {spec['radius']}",
            f"--t-end {cfg['t_end']}",
            f"--seed {cfg['seed']}",
        ]
        if "final" in spec:
            args += [f"--boom-final {spec['final']}", f"--shrink-time {spec['shrink_time']}"]
        points[f"n{n}_A{a:g}_Bo{bond:g}_{spec['name']}"] = " ".join(args)
    return points


def _collect(paths: list[Path], out: Path | None) -> int:
    """Gather run.json files (one row each, with their folder as ``point``) into the CSV ``out``."""
    import pandas as pd

    from pipeline.core.atomic import write_csv

    if out is None:
        raise CranberryError("--collect needs --out FILE.csv")
    rows = []
    for path in paths:
        try:
            rows.append({"point": Path(path).parent.name, **json.loads(Path(path).read_text())})
        except (OSError, ValueError) as exc:
            raise CranberryError(f"cannot read run summary: {exc}", path=path) from None
    write_csv(out, pd.DataFrame(rows))
    return 0
