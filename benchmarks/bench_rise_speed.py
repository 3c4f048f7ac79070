"""Whole-process `cranberry analyze` of a 1080p rise clip against a decode-only process of the same file.

Renders (once, into ``--work``, default a folder under the system's temporary
directory) two 1920x1080 H.264 rise clips: 5 s at 120 fps and 60 s at 60 fps
(the berry drifts 5 px/s there, so that it stays in the picture for the
minute). Then times, in one run and alternating, (a) a fresh Python process
that decodes every frame with PyAV and nothing else, and (b) a fresh
``cranberry analyze CLIP --quiet`` process (imports, decoding, tracking, fit,
figures, writes). The figure of merit is the ratio of their throughputs,
decode wall time / analyze wall time (goal >= 0.7 on 5 s, >= 0.9 on 60 s).
Each process's CPU time is recorded beside its wall time (the machine may be
shared). ``--paths`` chooses what is timed against the decode: ``analyze``
(the one process above) and ``steps``, the Snakefile's two processes
``cranberry track CLIP --out OUT`` then ``cranberry analyze CLIP --out OUT
--detections OUT/detections.csv`` (wall and CPU summed; column ``path``).
``--baseline DIR`` also times, in the same run and alternating, the
same of another checkout (``DIR``, e.g. a worktree of main)
on the same clip: before and after from one run (column ``code``).

    python benchmarks/bench_rise_speed.py [--repeats N] [--clips 5 60] [--paths analyze steps] [--work DIR] \
        [--baseline DIR]

writes results/bench/rise_speed.{csv,md}. ``--decode-only FILE`` is the
decode-only process itself (it imports nothing but PyAV).
"""

from __future__ import annotations

import argparse
import itertools
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "results" / "bench"
#: clip duration (s) -> (frame rate, lateral drift in px/s)
CLIPS = {5: (120.0, 30.0), 60: (60.0, 5.0)}


def decode_only(path: Path) -> int:
    """Decode every frame of ``path`` with PyAV (threaded, as the pipeline does); the frame count."""
    import av

    n = 0
    with av.open(str(path)) as container:
        stream = container.streams.video[0]
        stream.thread_type = "AUTO"
        for _ in container.decode(stream):
            n += 1
    return n


def clip(work: Path, seconds: int) -> Path:
    """The scene folder of the ``seconds``-long clip, rendered on first use."""
    folder = work / f"rise-1080p-{seconds}s"
    if not (folder / "scene.yaml").exists():
        from pipeline.kinds.rise.synth import RiseSpec, render_rise

        fps, drift = CLIPS[seconds]
        spec = RiseSpec(
            seed=42,
            width=1920,
            height=1080,
            px_per_m=3600.0,
            fps=fps,
            surface_y_px=80.0,
            drift_px_s=drift,
            crf=18,
            duration_s=float(seconds),
        )
        print(f"rendering {folder} ({seconds} s at {fps:g} fps)", flush=True)
        render_rise(folder, spec)
    return folder


def timed(cmd: list[str], cwd: Path) -> tuple[float, float, str]:
    """(wall s, CPU s of the child, its stdout) of one process, run in ``cwd`` with ``cwd`` first on its path."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(cwd), *filter(None, [os.environ.get("PYTHONPATH")])])}
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, check=True, env=env)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, proc.stdout


def commands(folder: Path, out: Path, path: str) -> list[list[str]]:
    """The ``cranberry`` processes of one ``path`` (``analyze``, or the workflow's ``steps``) on ``folder``."""
    cli = [sys.executable, "-m", "pipeline.cli"]
    if path == "analyze":
        return [[*cli, "analyze", str(folder), "--out", str(out), "--quiet"]]
    detections = str(out / "detections.csv")
    return [
        [*cli, "track", str(folder), "--out", str(out), "--quiet"],
        [*cli, "analyze", str(folder), "--out", str(out), "--detections", detections, "--quiet"],
    ]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--clips", type=int, nargs="+", choices=sorted(CLIPS), default=sorted(CLIPS))
    ap.add_argument("--paths", nargs="+", choices=("analyze", "steps"), default=["analyze", "steps"])
    ap.add_argument("--work", type=Path, default=Path(tempfile.gettempdir()) / "cranberry-bench-rise")
    ap.add_argument("--baseline", type=Path, help="another checkout whose analyze is timed beside this one's")
    ap.add_argument("--decode-only", type=Path, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.decode_only:
        print(decode_only(args.decode_only))
        return
    import pandas as pd

    from pipeline.core.scene import load_scene

    checkouts = {"this": ROOT} | ({"baseline": args.baseline.resolve()} if args.baseline else {})
    rows = []
    for seconds in args.clips:
        folder = clip(args.work, seconds)
        media = load_scene(folder).media
        decode = [sys.executable, str(Path(__file__).resolve()), "--decode-only", str(media)]
        for rep in range(args.repeats):
            subprocess.run(decode, check=True, capture_output=True)  # the file in the page cache
            for (code, checkout), path in itertools.product(checkouts.items(), args.paths):
                t_dec, c_dec, n = timed(decode, ROOT)
                out = args.work / f"out-{seconds}s-{code}-{path}"
                t_an = c_an = 0.0
                for cmd in commands(folder, out, path):
                    wall, cpu, _ = timed(cmd, checkout)  # that checkout's code (cwd and path)
                    t_an, c_an = t_an + wall, c_an + cpu
                rows.append(
                    {
                        "clip_s": seconds,
                        "code": code,
                        "path": path,
                        "repeat": rep,
                        "frames": int(n),
                        "decode_wall_s": t_dec,
                        "decode_cpu_s": c_dec,
                        "analyze_wall_s": t_an,
                        "analyze_cpu_s": c_an,
                        "decode_fps": int(n) / t_dec,
                        "analyze_fps": int(n) / t_an,
                        "ratio": t_dec / t_an,
                        "cpu_ratio": c_dec / c_an,
                    }
                )
                print(pd.DataFrame(rows[-1:]).to_string(index=False, header=len(rows) == 1), flush=True)
    table = pd.DataFrame(rows)
    OUT.mkdir(parents=True, exist_ok=True)
    table.to_csv(OUT / "rise_speed.csv", index=False)
    med = table.groupby(["clip_s", "code", "path"], sort=False).median(numeric_only=True)
    lines = [
        f"- {s} s clip ({int(r['frames'])} frames), {code}, {path}: decode {r['decode_fps']:.0f} frames/s "
        f"({r['decode_cpu_s']:.2f} CPU s), analyze {r['analyze_fps']:.0f} frames/s ({r['analyze_cpu_s']:.2f} CPU s), "
        f"ratio analyze/decode {r['ratio']:.2f} wall, {r['cpu_ratio']:.2f} CPU (median of {args.repeats})"
        for (s, code, path), r in med.iterrows()
    ]
    (OUT / "rise_speed.md").write_text(
        "# Whole-process `cranberry analyze` vs decode-only, 1920x1080 H.264 rise clips, one run\n\n"
        + table.to_markdown(index=False, floatfmt=".3g")
        + "\n\n"
        + "\n".join(lines)
        + "\n"
    )
    print("\n".join(lines))


if __name__ == "__main__":
    main()
