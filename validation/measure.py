"""Run the pipeline on a rendered scene folder as a user would: ``cranberry analyze`` in a fresh process."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def analyze(folder: Path, out: Path) -> tuple[dict | None, str, float]:
    """(measurement.json content or None, the one-line error or '', wall seconds) of one analysis."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    t = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-m", "pipeline.cli", "analyze", str(folder), "--out", str(out)],
        capture_output=True,
        text=True,
        env=env,
        cwd=ROOT,
    )
    wall = time.perf_counter() - t
    if proc.returncode != 0:
        lines = [ln for ln in proc.stderr.strip().splitlines() if "error" in ln.lower()]
        lines = lines or proc.stderr.strip().splitlines()[-1:]
        return None, lines[-1] if lines else f"exit {proc.returncode}", wall
    return json.loads((out / "measurement.json").read_text()), "", wall
