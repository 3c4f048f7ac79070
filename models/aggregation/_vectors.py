"""Let LLVM use the CPU's widest vectors for numba kernels (imported first by the package).

LLVM's tuning for AVX-512 CPUs prefers 256-bit vectors (``prefer-256-bit``),
so numba's host target compiles the pair loop 4 doubles wide on a CPU that
has 8-wide registers. Adding ``-prefer-256-bit`` to the host's features
makes it 8 wide: the force pass ran 1.2x faster at N = 1e5 (one thread,
benchmarks/bench_aggregation.py --only kernel). It changes only how loops
are vectorised, so results change at round-off level and stay independent of
the thread count. It takes effect only if no numba kernel has been compiled
or loaded in this process yet (the target machine is made once) and never
overrides a ``NUMBA_CPU_FEATURES`` that is set; numba's cache keys on the
features, so cached kernels of either setting stay valid. On a CPU without
AVX-512 (the shared Zen 3 machine of 2026-12) it does nothing.
"""

from __future__ import annotations

import os

#: fast-math flags of the vectorised kernels; they keep NaN and inf semantics (the blow-up guards rely on them)
FASTMATH = {"contract", "arcp", "nsz", "afn", "reassoc"}

#: the environment variable numba reads its host features from
FEATURES_VAR = "NUMBA_CPU_FEATURES"


def prefer_wide_vectors() -> None:
    """Set numba's host features to the CPU's own plus ``-prefer-256-bit``, unless already chosen."""
    if FEATURES_VAR in os.environ:
        return
    import llvmlite.binding as llvm
    from numba.core import config

    features = llvm.get_host_cpu_features().flatten()
    if "+avx512f" not in features.split(","):
        return
    os.environ[FEATURES_VAR] = features + ",-prefer-256-bit"
    config.reload_config()


prefer_wide_vectors()
