"""Peak memory of ``cranberry analyze`` on a 10-minute 1080p rise video (goal: peak RSS < 1 GB).

The pipeline streams frames, so its memory should not grow with the length of
the video. The video: its first ``--clip`` seconds are rendered by
:func:`pipeline.kinds.rise.synth.render_rise` (a berry released near the bottom of a
1920x1080 frame rising to the surface and settling there), and the rest, up to
``--minutes``, holds the settled last frame, all re-encoded into one H.264
stream at the same frame rate with true timestamps. (Rendering all 18 000
frames of 10 minutes at 30 fps through the renderer costs about 0.25 s a
frame, over an hour; the tracker decodes and searches every frame either way.)

Peak resident memory of the analysing process comes from ``/usr/bin/time -v``
("Maximum resident set size") when present, else from psutil polling.

    python benchmarks/bench_memory.py [--minutes 10] [--fps 30]

writes results/bench/memory.{csv,md} (the video stays under results/bench/rise-10min-1080p/).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "results" / "bench"


def make_video(folder: Path, minutes: float, fps: float, clip_s: float) -> Path:
    """The long scene folder (cached): rendered clip, then the settled last frame held, one H.264 stream."""
    import av

    from pipeline.core.atomic import atomic_path
    from pipeline.kinds.rise.synth import RiseSpec, render_rise

    spec = {"minutes": minutes, "fps": fps, "clip_s": clip_s}
    stamp = folder / "bench_spec.json"
    if stamp.is_file() and json.loads(stamp.read_text()) == spec:
        return folder
    clip = folder.with_name(folder.name + "-clip")
    render_rise(
        clip,
        RiseSpec(
            seed=7,
            duration_s=clip_s,
            fps=fps,
            width=1920,
            height=1080,
            px_per_m=1500.0,
            surface_y_px=80.0,
            radius_m=0.007,
            density_ratio=0.75,
        ),
    )
    folder.mkdir(parents=True, exist_ok=True)
    with atomic_path(folder / "rise.mp4") as tmp:
        with av.open(str(clip / "rise.mp4")) as src, av.open(str(tmp), "w") as dst:
            out = dst.add_stream("libx264", rate=round(fps))
            out.width, out.height, out.pix_fmt = 1920, 1080, "yuv420p"
            out.time_base = out.codec_context.time_base = src.streams.video[0].time_base
            out.options = {"crf": "20", "preset": "veryfast"}
            last = None
            for frame in src.decode(video=0):
                last_pts = frame.pts
                frame.time_base = out.time_base
                for packet in out.encode(frame):
                    dst.mux(packet)
                last = frame
            step = int(round(1 / (fps * float(out.time_base))))
            n_tail = int(round(minutes * 60 * fps)) - int(round(clip_s * fps))
            held = last.reformat(format="yuv420p")
            for i in range(1, n_tail + 1):
                held.pts = last_pts + i * step
                for packet in out.encode(held):
                    dst.mux(packet)
            for packet in out.encode():
                dst.mux(packet)
    for name in ("scene.yaml", "truth.json"):
        shutil.copy(clip / name, folder / name)
    stamp.write_text(json.dumps(spec))
    return folder


def peak_rss_mb(cmd: list[str]) -> tuple[float, float, str]:
    """(peak RSS in MB, wall s, output) of ``cmd``."""
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    start = time.perf_counter()
    if Path("/usr/bin/time").is_file():
        proc = subprocess.run(["/usr/bin/time", "-v", *cmd], capture_output=True, text=True, env=env, cwd=ROOT)
        wall = time.perf_counter() - start
        if proc.returncode != 0:
            sys.exit(proc.stdout + proc.stderr)
        kb = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", proc.stderr).group(1))
        return kb / 1024, wall, proc.stdout
    import psutil

    proc = psutil.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env, cwd=ROOT)
    peak = 0
    while proc.poll() is None:
        try:
            peak = max(peak, proc.memory_info().rss + sum(c.memory_info().rss for c in proc.children(recursive=True)))
        except psutil.Error:
            pass
        time.sleep(0.05)
    if proc.returncode != 0:
        sys.exit(proc.stdout.read())
    return peak / 2**20, time.perf_counter() - start, proc.stdout.read()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--fps", type=float, default=30.0)
    ap.add_argument("--clip", type=float, default=8.0, help="seconds rendered by the renderer")
    args = ap.parse_args()
    folder = make_video(OUT / "rise-10min-1080p", args.minutes, args.fps, args.clip)

    from pipeline.core.media import Media

    info = Media(folder / "rise.mp4").info
    result = OUT / "rise-10min-1080p-result"
    rss, wall, output = peak_rss_mb(
        [sys.executable, "-m", "pipeline.cli", "analyze", str(folder), "--out", str(result), "--quiet"]
    )
    m = json.loads((result / "measurement.json").read_text())
    truth = json.loads((folder / "truth.json").read_text())
    row = {
        "video": f"{info.width}x{info.height} H.264",
        "frames": info.n_frames,
        "duration_s": info.n_frames / args.fps,
        "peak_rss_mb": rss,
        "wall_s": wall,
        "v_T_m_s": m["v_T_m_s"],
        "v_T_truth_m_s": truth["v_T_m_s"],
    }
    table = pd.DataFrame([row])
    OUT.mkdir(parents=True, exist_ok=True)
    table.to_csv(OUT / "memory.csv", index=False)
    (OUT / "memory.md").write_text(
        f"# Peak memory of `cranberry analyze` on a {row['duration_s'] / 60:.3g}-minute 1080p rise video\n\n"
        + table.to_markdown(index=False, floatfmt=".4g")
        + f"\n\nPeak RSS {rss:.0f} MB ({'under' if rss < 1024 else 'OVER'} the 1 GB goal), "
        f"{info.n_frames / wall:.0f} frames/s end to end.\n"
    )
    print(table.to_string(index=False))
    print(output.strip())


if __name__ == "__main__":
    main()
