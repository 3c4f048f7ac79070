"""numba's cache folder keyed by the kernels' sources (pipeline/kernel_cache.py)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from pipeline import kernel_cache


def test_hash_follows_every_source_file(tmp_path, monkeypatch):
    """An edit of any module of the package (not only a kernel's own file) gives a new cache folder."""
    pkg = tmp_path / "kernels_pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "helpers.py").write_text("def f(x):\n    return x\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    before = kernel_cache.sources_hash("kernels_pkg")
    assert before == kernel_cache.sources_hash("kernels_pkg")
    (pkg / "helpers.py").write_text("def f(x):\n    return 2 * x\n")
    assert kernel_cache.sources_hash("kernels_pkg") != before


def test_cache_dir_set_before_numba(tmp_path):
    """A fresh process importing pipeline has numba read the keyed folder; a folder already set is kept."""
    code = "import pipeline, numba; print(numba.config.CACHE_DIR)"
    root = str(Path(__file__).resolve().parents[1])
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env.update(PYTHONPATH=root, XDG_CACHE_HOME=str(tmp_path))
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == str(tmp_path / "cranberry-bog" / "numba" / kernel_cache.sources_hash())
    env["NUMBA_CACHE_DIR"] = str(tmp_path / "mine")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == str(tmp_path / "mine")
