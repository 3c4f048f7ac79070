"""Work-precision of the rise ODE solvers: error against the analytic tanh solution vs wall time.

For constant c_D the rise ODE (models.rise.solve_rise, drag="constant") has
the closed-form solution z = v_T tau ln cosh(t / tau); every scipy method is
run at a ladder of tolerances and its maximum error in z (relative to the
distance risen) is set against its wall time (best of several repeats).

    python benchmarks/bench_rise_ode.py [--quick]

writes results/bench/rise_ode_work_precision.{csv,md,png}.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import pandas as pd

from models import rise

OUT = Path(__file__).resolve().parents[1] / "results" / "bench"
METHODS = ("RK23", "RK45", "DOP853", "LSODA", "Radau", "BDF")


#: (label, radius m, density ratio): a real berry, and a tiny one whose transient (~20 ms)
#: is 1 % of the 2 s window (the stiff end: explicit methods need many steps)
CASES = (("cranberry R=7mm", 0.007, 0.75), ("tiny R=10um", 1e-5, 0.75))


def measure(method: str, rtol: float, repeats: int, t: np.ndarray, r: float, rho: float) -> dict:
    exact = rise.height(t, r, rho)
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        sol = rise.solve_rise(r, rho, t, drag="constant", method=method, rtol=rtol, atol=rtol * 1e-3)
        best = min(best, time.perf_counter() - start)
    err = float(np.max(np.abs(sol.z_m - exact)) / exact[-1])
    return {"method": method, "rtol": rtol, "max_rel_error_z": err, "wall_s": best, "n_rhs": sol.n_rhs}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer tolerances and repeats")
    args = ap.parse_args()
    tols = [1e-3, 1e-6, 1e-9] if args.quick else [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12]
    repeats = 2 if args.quick else 5
    t = np.linspace(0.0, 2.0, 201)
    rows = [
        {"case": label, **measure(m, tol, repeats, t, r, rho)}
        for label, r, rho in CASES
        for m in METHODS
        for tol in tols
    ]
    table = pd.DataFrame(rows)
    OUT.mkdir(parents=True, exist_ok=True)
    table.to_csv(OUT / "rise_ode_work_precision.csv", index=False)
    (OUT / "rise_ode_work_precision.md").write_text(
        "# Rise ODE work-precision (constant c_D, rho = 0.75, t = 0-2 s)\n\n"
        + table.to_markdown(index=False, floatfmt=".3g")
        + "\n"
    )

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(CASES), figsize=(11, 4.5), sharey=True)
    for ax, (label, _, _) in zip(axes, CASES):
        for method, group in table[table["case"] == label].groupby("method", sort=False):
            ax.loglog(group["wall_s"] * 1e3, group["max_rel_error_z"].clip(lower=1e-17), "o-", label=method, ms=4)
        ax.set_xlabel("wall time (ms, best of repeats)")
        ax.set_title(f"{label}: error against the tanh solution", fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("max |z - z_exact| / z(2 s)")
    axes[0].legend()
    fig.tight_layout()
    fig.savefig(OUT / "rise_ode_work_precision.png", dpi=110)
    print(table.to_string(index=False))


if __name__ == "__main__":
    main()
