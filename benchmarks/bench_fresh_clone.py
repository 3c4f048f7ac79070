"""A fresh clone's whole Snakemake run, compile included: wall time, CPU, and where it goes (results/bench/fresh_clone*).

Issue 15 asks that ``snakemake --cores all`` on a fresh clone (the shipped
scenes of ``videos/``, numba compiling the N-body kernels) stay under 3
minutes on this machine. This clones the repository (``git clone``, so only
committed files) into a temporary folder for each revision asked for, gives
it an empty numba cache (``XDG_CACHE_HOME`` in the folder: see
:mod:`pipeline.kernel_cache`) and ``PYTHONPATH`` at the clone (the
``cranberry`` commands import the clone's code), runs ``snakemake --cores
N`` there, and reads the rules' ``benchmark:`` files. Several revisions run
one after the other in the same invocation, so their ratio is measured
under the same load.

Writes ``results/bench/fresh_clone.csv`` (one row per revision and rule:
jobs, summed wall and CPU seconds of its jobs, first start and last end in
seconds after the run began) and ``fresh_clone.md`` (per revision: the run's
wall time, the CPU time of snakemake and all its jobs, the rules' own CPU
sum, the load average at the end).

    nice -n 10 python benchmarks/bench_fresh_clone.py [--revs HEAD main~3] [--cores 2]
"""

from __future__ import annotations

import argparse
import csv
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "results" / "bench"


def run_clone(rev: str, cores: str, work: Path) -> tuple[dict, pd.DataFrame]:
    """Clone ``rev`` into ``work``, run its whole workflow there; (summary, per-rule table)."""
    clone = work / "clone"
    subprocess.run(["git", "clone", "-q", str(ROOT), str(clone)], check=True)
    subprocess.run(["git", "-C", str(clone), "checkout", "-q", rev], check=True)
    commit = subprocess.run(
        ["git", "-C", str(clone), "rev-parse", "--short", "HEAD"], capture_output=True, text=True, check=True
    ).stdout.strip()
    env = {**os.environ, "XDG_CACHE_HOME": str(work / "cache"), "PYTHONPATH": str(clone)}
    env.pop("NUMBA_CACHE_DIR", None)
    log = work / "snakemake.log"
    t0 = time.perf_counter()
    before = os.times()
    with log.open("w") as fh:
        proc = subprocess.run(["snakemake", "--cores", cores], cwd=clone, env=env, stdout=fh, stderr=subprocess.STDOUT)
    wall = time.perf_counter() - t0
    after = os.times()
    if proc.returncode:
        sys.exit(f"bench_fresh_clone: snakemake failed on {rev} (exit {proc.returncode}); see {log}")
    rows = []
    bench = clone / "results" / "bench" / "rules"
    for tsv in bench.rglob("*.tsv"):
        with tsv.open() as fh:
            (row,) = list(csv.DictReader(fh, delimiter="\t"))
        rule = tsv.relative_to(bench).parts[0].removesuffix(".tsv")
        end = tsv.stat().st_mtime
        rows.append({"rule": rule, "s": float(row["s"]), "cpu_s": float(row.get("cpu_time") or 0), "end": end})
    jobs = pd.DataFrame(rows)
    start = jobs["end"].min() - jobs.loc[jobs["end"].idxmin(), "s"]
    jobs["end"] -= start
    jobs["begin"] = jobs["end"] - jobs["s"]
    table = (
        jobs.groupby("rule")
        .agg(
            jobs=("s", "size"),
            wall_s=("s", "sum"),
            cpu_s=("cpu_s", "sum"),
            first_start_s=("begin", "min"),
            last_end_s=("end", "max"),
        )
        .reset_index()
        .sort_values("wall_s", ascending=False)
    )
    table.insert(0, "rev", rev)
    table.insert(1, "commit", commit)
    summary = {
        "rev": rev,
        "commit": commit,
        "wall_s": round(wall, 1),
        "cpu_s": round(
            (after.children_user + after.children_system) - (before.children_user + before.children_system), 1
        ),
        "jobs": int(table["jobs"].sum()),
        "rule_cpu_s": round(float(table["cpu_s"].sum()), 1),
        "load_after": tuple(round(v, 1) for v in os.getloadavg()),
    }
    return summary, table


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--revs", nargs="+", default=["HEAD"], help="revisions to clone and run, one after the other")
    p.add_argument("--cores", default="all", help="snakemake --cores (default all)")
    args = p.parse_args(argv)
    OUT.mkdir(parents=True, exist_ok=True)
    summaries, tables = [], []
    for rev in args.revs:
        with tempfile.TemporaryDirectory(prefix="fresh-clone-") as tmp:
            print(f"bench_fresh_clone: {rev}: cloning and running snakemake --cores {args.cores}", file=sys.stderr)
            summary, table = run_clone(rev, args.cores, Path(tmp))
        print(summary, file=sys.stderr)
        summaries.append(summary)
        tables.append(table)
    pd.concat(tables).to_csv(OUT / "fresh_clone.csv", index=False)
    lines = [
        "| rev | commit | wall s | CPU s (all processes) | jobs | rules' CPU s | load average after |",
        "|---|---|---|---|---|---|---|",
    ]
    lines += [
        f"| {s['rev']} | {s['commit']} | {s['wall_s']} | {s['cpu_s']} | {s['jobs']} | {s['rule_cpu_s']} | {s['load_after']} |"
        for s in summaries
    ]
    if len(summaries) > 1:
        lines.append(
            f"\nwall time {summaries[0]['rev']} / {summaries[-1]['rev']}: "
            f"{summaries[0]['wall_s'] / summaries[-1]['wall_s']:.3f}"
        )
    (OUT / "fresh_clone.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
