"""``cranberry simulate --engine lammps``: the same run as a LAMMPS input deck, run and read back.

The deck is the paper's dimensionless model (lengths R, time tau, mass 1):

- ``pair_style morse/smooth/linear`` with D0 = A, alpha = sqrt(Bo), r0 = 2 and
  the native engine's cut-off: E = D0 [e^{-2 alpha (r - r0)} - 2 e^{-alpha (r - r0)}],
  force shifted to zero at the cut, which is the native force-shifted Morse
  U_s up to the constant A (irrelevant for the dynamics; energies are
  recomputed natively from the positions read back);
- the boom as an exact radial force: ``fix efield/lepton`` on unit charges
  with the potential U_conf = B tanh(sqrt(Bo) (sqrt(x^2 + y^2 + 1e-300) + 1 - R_conf(t)))
  (Lepton differentiates it analytically; the 1e-300 keeps the gradient 0 at
  the centre), R_conf(t) an equal-style variable re-evaluated every step;
- ``fix viscous 1.0`` (the drag x'), ``fix nve``, ``fix enforce2d``.

LAMMPS integrates with velocity Verlet and the drag as a force, so it agrees
with the native exact-drag schemes to O(dt^2) per unit time, not to round-off.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pipeline.core.errors import CranberryError


@dataclass(frozen=True)
class LammpsRun:
    """What the deck describes (dimensionless units of the model)."""

    positions: np.ndarray
    t_end: float
    dt: float
    A: float
    bond: float
    B: float
    r_cut: float
    skin: float
    boom_radius: float
    boom_final: float | None = None
    shrink_time: float | None = None
    dump_every: int = 0

    @property
    def steps(self) -> int:
        """Number of steps of size dt to reach t_end."""
        return int(round(self.t_end / self.dt))


def write_deck(run: LammpsRun, folder: Path) -> Path:
    """Write ``in.lmp`` and ``data.lmp`` into ``folder``; return the input file's path."""
    folder.mkdir(parents=True, exist_ok=True)
    x = np.asarray(run.positions, dtype=float)
    lo, hi = x.min(axis=0) - 1.0, x.max(axis=0) + 1.0
    rows = "\n".join(f"{i + 1} 1 1.0 {a:.17g} {b:.17g} 0.0" for i, (a, b) in enumerate(x))
    (folder / "data.lmp").write_text(
        "cranberry-bog aggregation run (dimensionless)\n\n"
        f"{len(x)} atoms\n1 atom types\n\n"
        f"{lo[0]:.17g} {hi[0]:.17g} xlo xhi\n{lo[1]:.17g} {hi[1]:.17g} ylo yhi\n-0.5 0.5 zlo zhi\n\n"
        f"Masses\n\n1 1.0\n\nAtoms # charge\n\n{rows}\n"
    )
    s = np.sqrt(run.bond)
    if run.boom_final is None:
        radius = f"{run.boom_radius:.17g}"
    else:
        radius = (
            f"ternary(time<{run.shrink_time:.17g},{run.boom_radius:.17g}+({run.boom_final:.17g}"
            f"-{run.boom_radius:.17g})*time/{run.shrink_time:.17g},{run.boom_final:.17g})"
        )
    dump = (
        (
            f"dump traj all custom {run.dump_every} traj.lammpstrj id x y vx vy\n"
            "dump_modify traj sort id format float %.17g\n"
        )
        if run.dump_every
        else ""
    )
    deck = f"""# cranberry-bog: x'' + x' = -grad U_s - grad U_conf (written by pipeline/simulation/lammps.py)
units lj
dimension 2
boundary s s p
atom_style charge
read_data data.lmp
pair_style morse/smooth/linear {run.r_cut:.17g}
pair_coeff 1 1 {run.A:.17g} {s:.17g} 2.0
neighbor {run.skin:.17g} bin
neigh_modify every 1 delay 0 check yes
variable R equal "{radius}"
fix boom all efield/lepton "{run.B:.17g}*tanh({s:.17g}*(sqrt(x^2+y^2+1e-300)+1-v_R))"
fix drag all viscous 1.0
fix move all nve
fix plane all enforce2d
timestep {run.dt:.17g}
thermo {max(run.steps, 1)}
{dump}run {run.steps}
write_dump all custom final.lammpstrj id x y vx vy modify sort id format float %.17g
"""
    path = folder / "in.lmp"
    path.write_text(deck)
    return path


def find_lammps() -> str | None:
    """Path of an ``lmp`` executable (on PATH or inside the ``lammps`` Python package), or None."""
    exe = shutil.which("lmp")
    if exe:
        return exe
    try:
        import lammps
    except ImportError:
        return None
    candidate = Path(lammps.__file__).parent / "lmp"
    return str(candidate) if candidate.exists() else None


def _environment() -> dict:
    """Environment with the Python prefix's lib (where the PyPI wheel's libmpi lands) on LD_LIBRARY_PATH."""
    env = dict(os.environ)
    lib = str(Path(sys.prefix) / "lib")
    env["LD_LIBRARY_PATH"] = lib + (os.pathsep + env["LD_LIBRARY_PATH"] if env.get("LD_LIBRARY_PATH") else "")
    env.setdefault("OMP_NUM_THREADS", "1")
    return env


def run_deck(deck: Path, mpirun: int | None = None) -> dict:
    """Run LAMMPS on ``deck`` in its folder; return final positions, velocities and timings.

    Returns
    -------
    dict with ``positions``, ``velocities`` (rows in atom-id order), ``loop_s``
    (LAMMPS's own loop time), ``wall_s`` (the whole process).

    Raises
    ------
    CranberryError
        When LAMMPS is not installed or fails.
    """
    exe = find_lammps()
    if exe is None:
        raise CranberryError(
            "LAMMPS is not installed (pip install 'lammps[mpi]'); the deck was written and can be run elsewhere",
            path=deck,
        )
    cmd = [exe, "-in", deck.name, "-log", "log.lammps", "-screen", "none"]
    if mpirun:
        launcher = shutil.which("mpirun") or str(Path(sys.prefix) / "bin" / "mpirun")
        cmd = [launcher, "-np", str(int(mpirun)), *cmd]
    start = time.perf_counter()
    proc = subprocess.run(cmd, cwd=deck.parent, env=_environment(), capture_output=True, text=True)
    wall = time.perf_counter() - start
    log = deck.parent / "log.lammps"
    text = log.read_text() if log.exists() else ""
    if proc.returncode != 0 or not (deck.parent / "final.lammpstrj").exists():
        last = next((ln for ln in reversed((text + proc.stderr + proc.stdout).splitlines()) if ln.strip()), "")
        raise CranberryError(f"LAMMPS failed (exit {proc.returncode}): {last.strip()}", path=deck)
    loop = re.findall(r"Loop time of ([0-9.eE+-]+) on", text)
    data = read_dump(deck.parent / "final.lammpstrj")
    return {
        "positions": data[:, 0:2],
        "velocities": data[:, 2:4],
        "loop_s": float(loop[-1]) if loop else wall,
        "wall_s": wall,
    }


def read_dump(path: Path) -> np.ndarray:
    """Columns after ``id`` of the last frame of a LAMMPS custom dump, rows sorted by id."""
    lines = Path(path).read_text().splitlines()
    start = max(i for i, ln in enumerate(lines) if ln.startswith("ITEM: ATOMS"))
    table = np.loadtxt(lines[start + 1 :], ndmin=2)
    return table[np.argsort(table[:, 0]), 1:]


def read_trajectory(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(timesteps, positions (K, N, 2), velocities (K, N, 2)) of every frame of an ``id x y vx vy`` dump."""
    lines = Path(path).read_text().splitlines()
    steps, frames = [], []
    i = 0
    while i < len(lines):
        steps.append(int(lines[i + 1]))
        n = int(lines[i + 3])
        table = np.loadtxt(lines[i + 9 : i + 9 + n], ndmin=2)
        frames.append(table[np.argsort(table[:, 0]), 1:5])
        i += 9 + n
    frames = np.asarray(frames)
    return np.asarray(steps), frames[..., 0:2], frames[..., 2:4]
