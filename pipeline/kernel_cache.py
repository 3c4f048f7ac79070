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
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import sys
from pathlib import Path

#: the package whose sources key the cache (its kernels inline helpers across its modules)
KERNELS = "models.aggregation"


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
    os.environ["NUMBA_CACHE_DIR"] = str(cache_root() / sources_hash())
    if "numba" in sys.modules:  # imported first (e.g. by a script): make its config read the variable now
        from numba.core import config

        config.reload_config()
