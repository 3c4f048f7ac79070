"""Where numba caches the compiled N-body kernels: a folder named by a hash of their sources.

numba checks a cached kernel against the file of the function it compiled
only, but the kernels of :mod:`models.aggregation` inline helpers from its
other modules (forces, neighbours, exp32): after an edit there, a kernel
loaded from the cache would still hold the old helper (a crash was seen).
:func:`use_source_keyed_cache` points ``NUMBA_CACHE_DIR`` at
``<user cache>/cranberry-bog/numba/<hash of models/aggregation/*.py>``, so
any change of those sources compiles afresh, and every process of one
checkout (Snakemake's jobs, the tests) loads the same compile. numba
separates checkouts below that folder by their source paths. It runs when
:mod:`pipeline` is imported, before numba is (numba reads the variable when
it is imported); a ``NUMBA_CACHE_DIR`` already set is left as it is.

Each use stamps its folder; the first use of a new folder (an edit of the
kernels, a new checkout) prunes the others: those unused for
:data:`STALE_DAYS`, and beyond the :data:`KEEP` most recently used those
unused for :data:`BUSY_HOURS` (a checkout whose jobs run now keeps its
compile), so edits do not pile up compiles (2-20 MB each) in the user cache.
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import shutil
import sys
import time
from pathlib import Path

#: the package whose sources key the cache (its kernels inline helpers across its modules)
KERNELS = "models.aggregation"
#: a folder's last use: this file's modification time (written at each use)
STAMP = ".last_used"
#: days after its last use a cache folder is removed
STALE_DAYS = 14.0
#: folders kept however old their last use within STALE_DAYS, the most recent first
KEEP = 6
#: hours within which a folder counts as in use (never removed)
BUSY_HOURS = 1.0


def sources_hash(package: str = KERNELS) -> str:
    """First 16 hex digits of the SHA-256 of the package's ``*.py`` files (names and contents, sorted)."""
    folder = Path(importlib.util.find_spec(package).origin).parent
    digest = hashlib.sha256()
    for path in sorted(folder.glob("*.py")):
        digest.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()[:16]


def cache_root() -> Path:
    """``$XDG_CACHE_HOME`` (default ``~/.cache``) / cranberry-bog / numba."""
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "cranberry-bog" / "numba"


def use_source_keyed_cache() -> None:
    """Set ``NUMBA_CACHE_DIR`` to :func:`cache_root` / :func:`sources_hash` unless it is set already."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    folder = cache_root() / sources_hash()
    os.environ["NUMBA_CACHE_DIR"] = str(folder)
    try:
        new = not (folder / STAMP).exists()
        folder.mkdir(parents=True, exist_ok=True)
        (folder / STAMP).touch()
        if new:
            prune(folder.parent, keep=folder)
    except OSError:  # a read-only or full cache: numba compiles without it, as it would anyway
        pass
    if "numba" in sys.modules:  # imported first (e.g. by a script): make its config read the variable now
        from numba.core import config

        config.reload_config()


def last_used(folder: Path) -> float:
    """When ``folder`` was last used (s since the epoch): its :data:`STAMP`'s mtime, else its own."""
    stamp = folder / STAMP
    return (stamp if stamp.exists() else folder).stat().st_mtime


def prune(root: Path, keep: Path, now: float | None = None) -> list[Path]:
    """Remove the cache folders under ``root`` (not ``keep``) unused for :data:`STALE_DAYS` days, and those
    beyond the :data:`KEEP` most recently used that are unused for :data:`BUSY_HOURS`; the removed ones."""
    now = time.time() if now is None else now
    ages = sorted(((now - last_used(f), f) for f in root.iterdir() if f.is_dir() and f != keep), key=lambda a: a[0])
    removed = [
        f
        for rank, (age, f) in enumerate(ages, start=1)
        if age > STALE_DAYS * 86400 or (rank >= KEEP and age > BUSY_HOURS * 3600)
    ]
    for f in removed:
        shutil.rmtree(f, ignore_errors=True)  # another process may be removing it too
    return removed
