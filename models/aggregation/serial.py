"""Serial builds of the N-body kernels, for runs too small to share among threads.

Each OpenMP parallel region costs ~8 us of CPU even on one thread (start,
barrier), and a time step of the fused loop opens about four (the kick and
drift pass, one per stripe colour of the pair pass): at 60 berries that is
a quarter of a 31-36 us step. :func:`serial` compiles the same Python
kernel a second time with ``parallel=False`` (``prange`` becomes
``range``), with the error model numba gives the bodies of parallel loops
(``"numpy"``: no division checks), so every berry's arithmetic is the same
and the positions are identical bit for bit (tested). Nothing of the
kernels' source is copied: the clone shares their code object, and only
the names of the parallel kernels it calls are rebound to their serial
builds.

Every kernel with a serial build is called through :func:`for_size`: a run
of fewer than :data:`SERIAL_BELOW` berries (the fused step, the list
builds, the forces and energies at rebuilds and observations) opens no
OpenMP region at all, and a process that simulates only small systems (a
cluster scene's sweep and fit) compiles or loads none of the parallel builds.
"""

from __future__ import annotations

import types

from numba import njit

#: below this many berries the kernels run their serial builds: CPU per step serial / parallel on one thread
#: 0.59 at N = 60, 0.88 at 300, 1.05 at 1000, 1.01 at 4000 (benchmarks/bench_serial.py, one run, loaded machine)
SERIAL_BELOW = 1000


def serial(kernel, **callees):
    """``kernel`` (a numba dispatcher) compiled again without OpenMP, the global ``callees`` rebound.

    Parameters
    ----------
    kernel : numba dispatcher
        A kernel of :mod:`models.aggregation`; its own options are kept but ``parallel``.
    **callees : numba dispatcher
        Kernels it calls, by the global name it calls them with, replaced by these (their serial builds).

    Returns
    -------
    A numba dispatcher with the same Python signature, cached (under the kernel's qualified name +
    ``_serial``, beside the kernel's own cache entries). It resolves the kernel's other globals as they
    are when it is made: make it after every function the kernel calls is defined.
    """
    f = kernel.py_func
    missing = set(callees) - set(f.__code__.co_names)
    if missing:
        raise ValueError(f"{f.__qualname__} calls no {sorted(missing)}")
    clone = types.FunctionType(f.__code__, {**f.__globals__, **callees}, f.__name__, f.__defaults__, f.__closure__)
    clone.__qualname__ = f"{f.__qualname__}_serial"
    clone.__doc__, clone.__module__ = f.__doc__, f.__module__
    options = {k: v for k, v in kernel.targetoptions.items() if k != "nopython"}  # njit's own
    if options.pop("parallel", False):
        options["error_model"] = "numpy"  # what numba compiles a parallel loop's body with
    return njit(cache=True, **options)(clone)


def for_size(n: int, kernel, serial_kernel):
    """``serial_kernel`` for fewer than :data:`SERIAL_BELOW` berries (read at each call), else ``kernel``."""
    return serial_kernel if n < SERIAL_BELOW else kernel
