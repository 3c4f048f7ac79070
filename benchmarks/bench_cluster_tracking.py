"""Cluster tracking throughput: 300 berries in 1080p H.264 (goal >= 10 frames/s).

Renders (once, cached under results/bench/) the ``hd`` preset of the cluster
renderer (1920x1080, 300 berries of R = 20 px, 20 frames) and times the full
detector (pipeline.kinds.cluster.detect.detect: decode, RGB, boom fit, berries),
and for comparison decoding with RGB conversion alone; also the accuracy
against the truth (misses, false detections, centre RMS).

    python benchmarks/bench_cluster_tracking.py [--repeats N]

writes results/bench/cluster_tracking.{csv,md}.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import pandas as pd

from pipeline.core.media import Media
from pipeline.core.scene import load_scene
from pipeline.kinds.cluster.detect import detect
from pipeline.kinds.cluster.synth import match_to_truth, render_preset

OUT = Path(__file__).resolve().parents[1] / "results" / "bench"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    folder = OUT / "cluster_hd_scene"
    if not (folder / "truth.json").is_file():
        render_preset(folder, seed=2, preset="hd")
    scene = load_scene(folder)
    truth = pd.read_csv(folder / "truth_positions.csv")
    rows = []
    for rep in range(args.repeats):
        t0 = time.perf_counter()
        n = sum(1 for f in Media(scene.media) if f.rgb() is not None)
        t_decode = time.perf_counter() - t0
        t0 = time.perf_counter()
        det = detect(scene)
        t_track = time.perf_counter() - t0
        misses, false, err = match_to_truth(det.table, truth, 20.0)
        rms = float(np.sqrt(np.mean(np.sum(err**2, axis=1))))
        rows.append(
            {
                "repeat": rep,
                "frames": n,
                "berries": int(truth["id"].nunique()),
                "decode_rgb_fps": n / t_decode,
                "tracking_fps": n / t_track,
                "misses": misses,
                "false": false,
                "centre_rms_px": rms,
            }
        )
    table = pd.DataFrame(rows)
    OUT.mkdir(parents=True, exist_ok=True)
    table.to_csv(OUT / "cluster_tracking.csv", index=False)
    best = table["tracking_fps"].max()
    md = (
        f"# Cluster tracking, 300 berries, 1920x1080 H.264\n\n{table.to_markdown(index=False)}\n\n"
        f"best tracking rate {best:.1f} frames/s (goal >= 10); median {table['tracking_fps'].median():.1f}\n"
    )
    (OUT / "cluster_tracking.md").write_text(md)
    print(md)


if __name__ == "__main__":
    main()
