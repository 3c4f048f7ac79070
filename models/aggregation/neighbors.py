"""Cell lists and Verlet neighbour lists with a skin (numba, both cores).

A :class:`NeighborList` stores, for every berry, others closer than
``r_list = r_cut + skin`` at the positions where it was built, in one of two
kinds. A *full* list (``half=False``; the placement's soft discs) holds all
of them; a *half* list (``half=True``; the force field) holds each pair once,
so the force loop computes each pair once and applies it to both berries
(Newton's third law). Either way the neighbours of ``i`` are
``index[start[i]:start[i] + count[i]]``. The runs are written in one pass, in
fixed chunks of berries, each chunk's runs back to back, so the force loop
reads the list as a nearly compact array (~1.8x faster than from per-berry
slots) with no compaction pass. It stays exact for the pair force
with cut ``r_cut`` while no berry has moved more than ``skin / 2`` since then.

Half list and stripes: cells of edge ``cell_size`` are binned row by row
(``order`` lists the berries by cell, row-major); a berry's half list holds
the later berries of its own cell row within ``reach`` cells and all berries
of the ``reach`` cell rows above, so a cell row (a *stripe*) receives pair
forces only from itself and the ``reach`` stripes below it. Stripes of one
of the ``reach + 1`` colours (stripe index mod ``reach + 1``) never write the
same berry and run in parallel, colour after colour; each berry's force is
summed in a fixed order whatever the number of threads.

Each berry's list is filled by one thread in a fixed order, so the lists and
every force built on them do not depend on the number of threads; a
different cell size only reorders a list, changing force sums by round-off.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from .serial import for_size, serial


@njit(cache=True)
def _bin(x, origin, cell_size, ncx, ncy):
    """Counting sort of berries into square cells: (cell of each, cell starts, berries by cell)."""
    n = x.shape[0]
    cell = np.empty(n, np.int64)
    start = np.zeros(ncx * ncy + 1, np.int64)
    for i in range(n):
        cx = min(max(int((x[i, 0] - origin[0]) / cell_size), 0), ncx - 1)
        cy = min(max(int((x[i, 1] - origin[1]) / cell_size), 0), ncy - 1)
        cell[i] = cy * ncx + cx
        start[cell[i] + 1] += 1
    for c in range(ncx * ncy):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    members = np.empty(n, np.int64)
    for i in range(n):
        members[fill[cell[i]]] = i
        fill[cell[i]] += 1
    return cell, start, members


#: largest list skin (R): a skin wider than any boom (1e6 R) only makes every pair a candidate
MAX_SKIN = 1e6

#: berries are filled in this many fixed consecutive chunks (independent of the thread count)
FILL_CHUNKS = 256


@njit(cache=True)
def _capacity(cell, start, members, ncx, ncy, reach, half):
    """Offsets of per-berry slots, in the fill's order, bounding each berry's list.

    Full list (rows in order): the berry's block of (2 reach + 1)^2 cells;
    half list (in ``members`` order): the later berries of its cell row's
    block and the (2 reach + 1) wide blocks of the ``reach`` rows above.
    """
    n = cell.shape[0]
    cap = np.zeros(n + 1, np.int64)
    for p in range(n):
        i = members[p] if half else p
        cx = cell[i] % ncx
        cy = cell[i] // ncx
        c = 0
        for oy in range(cy if half else max(cy - reach, 0), min(cy + reach + 1, ncy)):
            row = oy * ncx
            lo = p + 1 if half and oy == cy else start[row + max(cx - reach, 0)]
            c += start[row + min(cx + reach + 1, ncx)] - lo
        cap[p + 1] = cap[p] + c
    return cap


@njit(parallel=True, cache=True)
def _fill(x, cell, start, members, ncx, ncy, reach, r2max, cap, index, first, count):
    """Write the neighbours of each berry into ``index`` from ``first[i]``; their number into ``count``.

    The berries of one of :data:`FILL_CHUNKS` fixed chunks are written one
    after the other from the chunk's first slot, so the used part of a chunk is compact (the force loop
    reads it contiguously) and no copy into a compact array is needed. The
    slots bound every candidate of a block, so the unconditional write at
    ``k`` stays inside the chunk's slots. The cells of one row of the block
    are consecutive in ``members``, so each row is one contiguous scan.
    """
    n = x.shape[0]
    for ch in prange(FILL_CHUNKS):
        lo = ch * n // FILL_CHUNKS
        k = cap[lo]
        for i in range(lo, (ch + 1) * n // FILL_CHUNKS):
            cx = cell[i] % ncx
            cy = cell[i] // ncx
            first[i] = k
            for oy in range(max(cy - reach, 0), min(cy + reach + 1, ncy)):
                row = oy * ncx
                for m in range(start[row + max(cx - reach, 0)], start[row + min(cx + reach + 1, ncx)]):
                    j = members[m]
                    dx = x[i, 0] - x[j, 0]
                    dy = x[i, 1] - x[j, 1]
                    index[k] = j  # written always, kept only if close: no unpredictable branch
                    k += j != i and dx * dx + dy * dy < r2max
            count[i] = k - first[i]


@njit(parallel=True, cache=True)
def _fill_half(x, cell, start, members, ncx, ncy, reach, r2max, cap, index, first, count):
    """The half lists (see the module docstring) into ``index``, chunk by chunk in ``members`` order.

    As :func:`_fill`, but a pair is kept only by the berry that comes first in
    the cell order when both lie in one cell row, else by the lower row's
    berry: each pair once, and about half the candidates scanned.
    """
    n = x.shape[0]
    for ch in prange(FILL_CHUNKS):
        lo = ch * n // FILL_CHUNKS
        k = cap[lo]
        for p in range(lo, (ch + 1) * n // FILL_CHUNKS):
            i = members[p]
            cx = cell[i] % ncx
            cy = cell[i] // ncx
            xi, yi = x[i, 0], x[i, 1]
            first[i] = k
            for oy in range(cy, min(cy + reach + 1, ncy)):
                row = oy * ncx
                lo_m = p + 1 if oy == cy else start[row + max(cx - reach, 0)]
                for m in range(lo_m, start[row + min(cx + reach + 1, ncx)]):
                    j = members[m]
                    dx = xi - x[j, 0]
                    dy = yi - x[j, 1]
                    index[k] = j  # written always, kept only if close: no unpredictable branch
                    k += dx * dx + dy * dy < r2max
            count[i] = k - first[i]


@njit(parallel=True, cache=True)
def max_displacement2(x, x_ref, n_chunks):
    """Largest squared displacement |x_i - x_ref_i|^2; inf if any coordinate is not finite."""
    n = x.shape[0]
    out = np.zeros(n_chunks)
    for c in prange(n_chunks):
        m = 0.0
        for i in range(c * n // n_chunks, (c + 1) * n // n_chunks):
            d2 = (x[i, 0] - x_ref[i, 0]) ** 2 + (x[i, 1] - x_ref[i, 1]) ** 2
            if d2 != d2:
                d2 = np.inf
            m = max(m, d2)
        out[c] = m
    return out.max()


@njit(inline="always", cache=True)
def _close_later(x, i, j, r2max, half):
    """Whether the listed pair (i, j) is counted (j > i, or any j of a half list) and closer than sqrt(r2max)."""
    return (half | (j > i)) & ((x[i, 0] - x[j, 0]) ** 2 + (x[i, 1] - x[j, 1]) ** 2 < r2max)


@njit(parallel=True, cache=True)
def _pairs_within(x, start, count, index, r2max, half, n_chunks):
    """Pairs (i, j), i < j, of the list closer than sqrt(r2max); two passes over fixed chunks (deterministic)."""
    n = x.shape[0]
    offset = np.zeros(n_chunks + 1, np.int64)
    for c in prange(n_chunks):
        k = 0
        for i in range(c * n // n_chunks, (c + 1) * n // n_chunks):
            run = index[start[i] : start[i] + count[i]]
            for m in range(run.size):
                k += _close_later(x, i, run[m], r2max, half)
        offset[c + 1] = k
    for c in range(n_chunks):
        offset[c + 1] += offset[c]
    out = np.empty((offset[n_chunks], 2), np.int64)
    for c in prange(n_chunks):
        k = offset[c]
        for i in range(c * n // n_chunks, (c + 1) * n // n_chunks):
            run = index[start[i] : start[i] + count[i]]
            for m in range(run.size):
                if _close_later(x, i, run[m], r2max, half):
                    out[k, 0] = min(i, run[m])
                    out[k, 1] = max(i, run[m])
                    k += 1
    return out


#: the list's parallel kernels without OpenMP regions (:mod:`.serial`), for few berries
_fill_serial, _fill_half_serial = serial(_fill), serial(_fill_half)
max_displacement2_serial, _pairs_within_serial = serial(max_displacement2), serial(_pairs_within)


def _grid(x, cell_size, max_cells):
    """Origin, cell size and cell counts of a grid covering ``x`` with at most ~max_cells cells."""
    # column by column: numpy's strided x.min(axis=0) of an (N, 2) array is ~30x slower (50 ms at N = 1e6)
    lo = np.array([x[:, 0].min(), x[:, 1].min()])
    span = np.maximum(np.array([x[:, 0].max(), x[:, 1].max()]) - lo, 1e-12)
    while np.prod(np.floor(span / cell_size) + 1) > max_cells:
        cell_size *= 1.5
    ncx, ncy = (np.floor(span / cell_size) + 1).astype(np.int64)
    return lo, cell_size, int(ncx), int(ncy)


@njit(inline="always", cache=True)
def _spread_bits(v):
    """Bits of a 32-bit integer moved to the even positions (for Morton keys)."""
    v &= 0xFFFFFFFF
    v = (v | (v << 16)) & 0x0000FFFF0000FFFF
    v = (v | (v << 8)) & 0x00FF00FF00FF00FF
    v = (v | (v << 4)) & 0x0F0F0F0F0F0F0F0F
    v = (v | (v << 2)) & 0x3333333333333333
    return (v | (v << 1)) & 0x5555555555555555


@njit(cache=True)
def _morton_keys(x, origin, cell_size, ncx, ncy):
    """Z-order (Morton) key of each berry's cell."""
    key = np.empty(x.shape[0], np.int64)
    for i in range(x.shape[0]):
        cx = min(max(int((x[i, 0] - origin[0]) / cell_size), 0), ncx - 1)
        cy = min(max(int((x[i, 1] - origin[1]) / cell_size), 0), ncy - 1)
        key[i] = _spread_bits(cx) | (_spread_bits(cy) << 1)
    return key


#: bits of the key sorted per pass of :func:`stable_argsort`
RADIX_BITS = 16


@njit(cache=True)
def stable_argsort(key):
    """``np.argsort(key, kind="stable")`` of non-negative int64 keys by LSD radix sort (O(N) per 16 bits).

    Each pass is a stable counting sort on the next :data:`RADIX_BITS` bits,
    carrying the keys along with the indices; 3 passes for the Morton keys of
    1e6 berries, about 2x faster than NumPy's merge sort there.
    """
    n = key.size
    order, keys = np.arange(n), key.copy()
    order_out, keys_out = np.empty(n, np.int64), np.empty(n, np.int64)
    top = keys.max() if n else 0
    mask = (1 << RADIX_BITS) - 1
    shift = 0
    while (top >> shift) > 0:
        count = np.zeros(mask + 2, np.int64)
        for i in range(n):
            count[((keys[i] >> shift) & mask) + 1] += 1
        for d in range(mask + 1):
            count[d + 1] += count[d]
        for i in range(n):
            d = (keys[i] >> shift) & mask
            order_out[count[d]] = order[i]
            keys_out[count[d]] = keys[i]
            count[d] += 1
        order, order_out, keys, keys_out = order_out, order, keys_out, keys
        shift += RADIX_BITS
    return order


def cell_order(x, cell_size):
    """Permutation sorting berries by cell along a Z-order curve, for memory locality of the force loop.

    Row-major cell order would put the rows above and below a berry a whole
    row of the domain away in memory (~200 kB at N = 1e6, beyond the L2
    cache); the Z-order keeps the neighbours of most berries close. Berries
    of one cell keep their order (a stable sort).
    """
    x = np.ascontiguousarray(x, dtype=float)
    origin, size, ncx, ncy = _grid(x, cell_size, 4 * len(x) + 16)
    return stable_argsort(_morton_keys(x, origin, size, ncx, ncy))


def check_skin(skin: float) -> None:
    """ValueError unless 0 < ``skin`` <= MAX_SKIN (berry radii): the list's margin beyond the cut-off."""
    if not 0 < skin <= MAX_SKIN:
        raise ValueError(f"skin={skin} must be positive and at most {MAX_SKIN:g} R")


class NeighborList:
    """Full or half Verlet list with skin, built from a cell list.

    Parameters
    ----------
    r_cut : float
        Interaction cut-off (lengths in berry radii R).
    skin : float
        Extra shell; the list stays valid until a berry moves ``skin / 2``.
    cell_size : float, optional
        Cell edge (default ``r_cut + skin``); candidates come from the block
        of cells within ``reach = ceil((r_cut + skin) / cell_size)`` cells of a
        berry's own (smaller cells scan less area but more rows; 3x3 blocks
        of full-size cells built fastest here). Cells are enlarged when the
        berries spread over more than ~4 N cells.
    half : bool
        Each pair once, in stripes of ``colours = reach + 1`` colours (module docstring).

    After :meth:`build`: ``start``, ``count``, ``index`` (the runs), ``order``
    (berries by cell, row-major), ``stripes`` (offsets of the cell rows in
    ``order``), ``colours``.
    """

    def __init__(self, r_cut: float, skin: float = 0.5, cell_size: float | None = None, half: bool = False):
        check_skin(skin)
        self.r_cut = float(r_cut)
        self.skin = float(skin)
        self.r_list = self.r_cut + self.skin
        self.cell_size = self.r_list if cell_size is None else float(cell_size)
        if not self.cell_size > 0:
            raise ValueError(f"cell_size={cell_size} must be positive")
        self.half = bool(half)
        self.builds = 0
        self.start = self.count = self.index = self.x_ref = self.order = self.stripes = None
        self.colours = 1
        self._binned = None  # the last cell_sort's binning, for a presorted build

    def cell_sort(self, x: np.ndarray) -> np.ndarray:
        """Permutation putting the rows of ``x`` in this list's cell order (rebuilding there reads memory in order).

        Half list: its own row-major cell order (the stripes become
        consecutive rows, the force loop streams through memory), and the
        binning is kept for ``build(x[p], presorted=True)``, which then skips
        binning again; full list: :func:`cell_order`.
        """
        if not self.half:
            return cell_order(x, self.cell_size)
        grid = _grid(x, self.cell_size, 4 * len(x) + 16)
        cell, start, members = _bin(x, *grid)
        self._binned = (grid, cell[members], start)
        return members

    def build(self, x: np.ndarray, presorted: bool = False) -> None:
        """(Re)build the list at positions ``x`` (shape (N, 2), float64, C order).

        ``presorted``: ``x`` is the last :meth:`cell_sort`'s input permuted by
        its result, so its binning is reused (cells in order, no second sort).
        """
        n = len(x)
        kept, self._binned = self._binned, None
        if presorted and kept is not None and len(kept[1]) == n:
            (origin, size, ncx, ncy), cell, start = kept
            members = np.arange(n)
        else:
            origin, size, ncx, ncy = _grid(x, self.cell_size, 4 * n + 16)
            cell, start, members = _bin(x, origin, size, ncx, ncy)
        reach = int(np.ceil(self.r_list / size))
        cap = _capacity(cell, start, members, ncx, ncy, reach, self.half)
        index = self._buffer("_index", cap[-1])
        first = np.empty(n, np.int64)
        count = np.empty(n, np.int64)
        fill = for_size(n, *((_fill_half, _fill_half_serial) if self.half else (_fill, _fill_serial)))
        fill(x, cell, start, members, ncx, ncy, reach, self.r_list**2, cap, index, first, count)
        self.start, self.count, self.index, self.x_ref = first, count, index, x.copy()
        self.order, self.stripes, self.colours = members, start[::ncx].copy(), reach + 1
        self.builds += 1

    def _buffer(self, name: str, size: int) -> np.ndarray:
        """The first ``size`` entries of a kept int32 buffer, regrown by 25 % when too small.

        Reusing the buffers spares the page faults of fresh arrays at every
        rebuild (about a third of the build time at N = 1e6).
        """
        buf = getattr(self, name, None)
        if buf is None or buf.size < size:
            buf = np.empty(int(1.25 * size) + 16, np.uint32)
            setattr(self, name, buf)
        return buf[:size]

    def displacement2(self, x: np.ndarray) -> float:
        """Largest squared displacement since the last build (inf for non-finite positions)."""
        return for_size(len(x), max_displacement2, max_displacement2_serial)(x, self.x_ref, 64)

    def pairs_within(self, x: np.ndarray, r: float) -> np.ndarray:
        """All pairs (i, j), i < j, closer than ``r`` <= r_cut at positions ``x``, shape (P, 2).

        Raises
        ------
        ValueError
            If ``r`` exceeds the cut or the list is not valid at ``x``.
        """
        if r > self.r_cut:
            raise ValueError(f"r={r} beyond the list's cut-off {self.r_cut}")
        if not self.valid_for(x):
            raise ValueError("neighbour list is stale for these positions: rebuild it first")
        pairs_within = for_size(len(x), _pairs_within, _pairs_within_serial)
        return pairs_within(x, self.start, self.count, self.index, float(r) ** 2, self.half, 64)

    def valid_for(self, x: np.ndarray) -> bool:
        """Whether the list is still exact at positions ``x``."""
        return self.x_ref is not None and len(x) == len(self.x_ref) and self.displacement2(x) <= (self.skin / 2) ** 2
