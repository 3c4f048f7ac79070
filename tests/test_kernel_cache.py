"""numba's cache folder keyed by the kernels' sources (pipeline/kernel_cache.py)."""

from __future__ import annotations

import os
import subprocess
import sys
import time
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


def _folder(root: Path, name: str, age_s: float, now: float) -> Path:
    f = root / name
    f.mkdir(parents=True)
    (f / kernel_cache.STAMP).touch()
    os.utime(f / kernel_cache.STAMP, (now - age_s, now - age_s))
    return f


def test_prune_removes_stale_and_surplus_folders_but_not_busy_ones(tmp_path):
    """Folders unused for STALE_DAYS go; beyond KEEP the least recently used go unless in use this hour."""
    now = 1.0e9
    day, hour = 86400.0, 3600.0
    keep = _folder(tmp_path, "current", 0.0, now)
    stale = _folder(tmp_path, "stale", (kernel_cache.STALE_DAYS + 1) * day, now)
    recent = [_folder(tmp_path, f"recent{i}", (i + 1) * hour * 2, now) for i in range(kernel_cache.KEEP + 1)]
    busy = [_folder(tmp_path, f"busy{i}", 60.0 * (i + 1), now) for i in range(kernel_cache.KEEP)]
    removed = set(kernel_cache.prune(tmp_path, keep=keep, now=now))
    assert stale in removed and keep.is_dir()
    assert not removed & set(busy)  # in use: kept even beyond KEEP
    assert set(recent) <= removed  # ranked after KEEP - 1 busy ones and not in use
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["current"] + [b.name for b in busy])


def test_prune_keeps_the_most_recent(tmp_path):
    """Below KEEP folders that are not stale nothing is removed; the first use of a new folder prunes."""
    now = 1.0e9
    old = [_folder(tmp_path, f"f{i}", (i + 2) * 3600.0, now) for i in range(kernel_cache.KEEP - 1)]
    assert kernel_cache.prune(tmp_path, keep=tmp_path / "none", now=now) == []
    assert all(f.is_dir() for f in old)


def test_first_use_of_a_new_folder_prunes_the_stale(tmp_path):
    """A fresh process importing pipeline stamps its folder and removes a stale sibling."""
    root = tmp_path / "cranberry-bog" / "numba"
    stale = _folder(root, "0123456789abcdef", (kernel_cache.STALE_DAYS + 1) * 86400.0, time.time())
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env.update(PYTHONPATH=str(Path(__file__).resolve().parents[1]), XDG_CACHE_HOME=str(tmp_path))
    subprocess.run([sys.executable, "-c", "import pipeline"], env=env, check=True)
    assert not stale.exists()
    assert (root / kernel_cache.sources_hash() / kernel_cache.STAMP).is_file()
