"""Shared fixtures: synthetic scenes rendered once per session."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def run_cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    """Run ``python -m pipeline.cli ARGS`` and capture its output."""
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    return subprocess.run([sys.executable, "-m", "pipeline.cli", *args], cwd=cwd or ROOT, env=env,
                          capture_output=True, text=True, timeout=600)


@pytest.fixture(scope="session")
def rise_scenes(tmp_path_factory):
    """Every rise preset rendered once (seeded), keyed by preset name."""
    from pipeline.kinds.rise.synth import PRESETS, render_preset

    root = tmp_path_factory.mktemp("rise")
    return {name: render_preset(root / name, seed=100 + i, preset=name) for i, name in enumerate(PRESETS)}
