"""Helpers shared by the tests: the checkout's root and ``cranberry`` as a separate process.

Most CLI tests call ``pipeline.cli.main`` in this process through the ``cranberry`` fixture
(``tests/conftest.py``); :func:`run_process` is for the tests about the process itself (its exit
status, what reaches its stderr, command-line arguments through the operating system).
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def run_process(*args, cwd: Path | None = None) -> subprocess.CompletedProcess:
    """Run ``python -m pipeline.cli ARGS`` (this checkout first on ``PYTHONPATH``) and capture its output."""
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    return subprocess.run(
        [sys.executable, "-m", "pipeline.cli", *map(str, args)],
        cwd=cwd or ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
