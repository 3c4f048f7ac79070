"""Pile scenes: the heap's free-surface profile above the plate, frame by frame.

Per frame (photo: one frame):

1. Segmentation on the shading-invariant redness q = 64 (Cr - Cb) / (Y + 16)
   (as :mod:`pipeline.kinds.rise.detect`): the threshold is Otsu's on the image's
   own histogram, the background and berry levels are the medians on either
   side, and the contrast must stand out of the background's robust noise,
   so no colour is assumed beyond "the berries are redder than their
   surroundings"; a reddish background (the redder class reaching the
   border) or two background levels (the first split not standing out) are
   split off once more. Holes (highlights, gaps) are filled; the heap is the
   largest connected region with the regions whose gap to it is at most
   their own radius (berries touching it at a point); other regions smaller
   than a fifth of it (loose berries, a berry in flight) are left out.
2. Checks, each a one-line error: no heap; two heaps (a second region of
   comparable size, or a second summit behind a deep valley in the profile);
   a heap touching the image (or ``roi``) border.
3. The base line: the plate's top edge beside the heap. The background
   columns on both sides of the heap are cut into strips; each strip is
   sampled along the line the heap's lowest pixels rest on and averaged
   (a textured table's grain averages out, the edge does not), and its
   sharpest step, located to sub-pixel by a parabola, counts where it
   stands out of that strip's own noise (no fixed contrast). Luma first
   (chroma is subsampled and snaps to JPEG block rows), luma + chroma
   where luma shows no edge. A line through the strips' edges (Theil-Sen,
   outliers cut, least squares) is refined within a few pixels; it is the
   plate edge when strips on both sides of the heap hold it, on the
   refined search too; its slope is the camera roll, with the fit's slope
   error. Where the steps on the two sides go opposite ways (light below
   dark on one, dark below light on the other: two edges, a line through
   them turned), only steps of one sign count. Without an edge there it is looked for again in a window reaching
   higher above that line (a camera above the plate sees its far rim above
   the heap's foot). When the heap's lowest pixels lie below the edge, the
   camera looks down on the plate and the edge is its far rim: the heap's
   foot lies between the two, and the base line is taken midway, its error
   that of a uniform doubt over the gap (gap / sqrt(12)). An edge well
   below both toes is the plate's front rim, below the heap's front foot
   (a camera above the plate), and refused where the far rim is found
   above it (curving away from the heap, it is looked for in the strips
   near the heap too); alone, it is kept. Without such an
   edge the supporting line is used, with a warning and its own (larger)
   slope error.
4. The profile: in each column of the heap the first crossing (from the top)
   of the half level of the soft berry weight clip((q - bg) / (berry - bg), 0, 1),
   interpolated to sub-pixel, converted to (u, h): distance along and height
   above the base line.

Output rows (one per profile column): ``frame, t_s, x_px, y_px, u_px, h_px,
roll_deg, roll_deg_err, base_err_px, toe_doubt_px, toe_inset_px, toe_inset_err_px, base_x_px, base_y_px,
plate_edge``; ``base_err_px``: the base line's height error below the heap's middle (px), ``toe_doubt_px``: the
heap's extent's doubt from regions that could have been joined either way (px, :func:`_heap_region`),
``toe_inset_px``, ``toe_inset_err_px``: how far the outline's ends lie beyond the outer pixel edges of the
profile's outermost columns, both toes together, and its error (px, measured: :func:`toe_insets`); x, y in image
pixels of the upright picture (the media's when ``up`` is the default).
"""

from __future__ import annotations

import math

import cv2
import numpy as np
import pandas as pd
from scipy import ndimage, stats
from skimage.filters import threshold_otsu
from tqdm import tqdm

from pipeline._shared.numerics import redness, robust_sigma, theil_sen_line
from pipeline.core.detections import Detections
from pipeline.core.errors import CranberryError
from pipeline.core.media import Media
from pipeline.core.scene import Scene

#: berry/background contrast needed, in robust noise units and in redness levels
MIN_SNR = 8.0
MIN_CONTRAST = 8.0
#: a heap reaching the border is looked for again in the redder class when that class splits by this many
#: robust noise units (an Otsu split of pure Gaussian noise gives about 2.7; a textured reddish table, more
#: spread than noise, needs less than MIN_SNR); a heap that still reaches the border is reported cut
DESCEND_SNR = 4.0
#: smallest heap, as a fraction of the analysed area
MIN_AREA_FRACTION = 0.002
#: a second region at least this fraction of the heap's area is a second heap
SECOND_PILE_FRACTION = 0.2
#: a second summit this high (fraction of H) behind a valley this deep (fraction of the lower summit)
SECOND_SUMMIT, VALLEY_DEPTH = 0.35, 0.6
#: a plate-edge step counts when it stands this many robust noise units above its strip's other differences;
#: strips with an edge needed on each side of the heap; the refined search (px about the first line);
#: one strip edge's location (px, at least, in the roll's error)
EDGE_SNR, MIN_STRIPS, REFINE_PX, EDGE_FLOOR_PX = 6.0, 2, 3.0, 0.2
#: on the refined line a sharp step is found again in at least this fraction of the strips that saw it
#: on each side (a broad shading change is not)
REFOUND = 0.5
#: the first search window widens away from the heap by this many of the supporting line's slope errors
SEARCH_SD = 2.0
#: without an edge there, the plate's edge is looked for again up to this many first windows above the
#: supporting line, below one window under it (a camera above the plate sees the far rim above the heap's foot)
FAR_RIM_REACH = 2.0
#: an edge lying more than FRONT_RIM windows below the lowest pixel edges of both toes (the heap's lowest rows within
#: FOOT_NEAR columns of its outermost ones) is the plate's front rim, seen below the heap's front foot by a camera
#: above the plate, and refused where another edge is found; without one the far rim is looked for once more in the
#: strips within NEAR_STRIPS of the heap's width of it (an ellipse seen from above, it is straight only near the
#: heap), and without that the edge below the toes is kept (the foreign renderer's low heap of 22-px berries seen
#: level, tests/test_foreign_pile_cluster.py: the toes' lowest pixels at their outermost columns lie up to a berry's
#: radius above the foot, the plate edge 6.0 and 14.3 px, 0.9 and 2.2 windows, below them). On the 103 heaps of the ray-traced 50006-50015, 60000-60016, 50300-50311 and the synthetic
#: 20000-20039, 30000-30023, the edge found before lies at most 0.06 windows (0.5 px) below both toes, except on
#: 50311 (the front rim: 1.06, 14.6 px)
FRONT_RIM, NEAR_STRIPS = 0.5, 0.2
#: an outline edge (px): the half level of the redness, not linear in a pixel's coverage (a half-covered pixel
#: before a brighter background is less than half as red), lies inside the geometric edge, by EDGE_INSET_PX on
#: average at the heap's top (before the wall, past the summit smoothing's 1/R: :mod:`~pipeline.kinds.pile.measure`)
#: and scatters by EDGE_LOC_PX about that; set on the coverage benchmark's floor seeds 30000-30023
#: (``benchmarks/bench_coverage.py --split floor``: the height 0.30 px low past 1/R, scatter 0.24 px). At the toes
#: the inset is measured in the picture (:func:`toe_insets`); TOE_INSET_PX (the width 1.04 px low on those seeds,
#: two toes) stands in, with its own size as error, for a toe where no row shows a luma step
EDGE_INSET_PX, TOE_INSET_PX, EDGE_LOC_PX = 0.30, 0.52, 0.25
#: a toe row: the outline within TOE_VERTICAL_PX of vertical over 5 rows, in the lowest TOE_BAND of the heap;
#: sampled TOE_REACH px either side of its edge, the levels the medians of the 3 outermost samples on each side,
#: counted where the luma steps by at least TOE_STEP levels (1/16 of the range: noise and 8-bit rounding of a few
#: levels move its half crossing by well under 0.1 px)
TOE_VERTICAL_PX, TOE_BAND, TOE_REACH, TOE_STEP = 1.5, 0.3, 6, 16.0
#: a toe end's least location error (px; the rows' half crossings can agree by chance): set on the floor seeds,
#: synthetic (30000-30023) and ray-traced (60000-60016), where the width's rms z is 0.81 and 0.80 with it and was
#: 1.18 and 0.90 without (the synthetic one before the ends were measured from the profile's outermost columns)
TOE_LOC_PX = 0.1
#: a toe's foot (the red core's, thinning to nothing on the plate past the berries): the heap's lowest FOOT_ROWS
#: rows within FOOT_NEAR columns of its outermost column and FOOT_BELOW rows under them (the 3 x 3 smoothing and
#: chroma subsampling spread a thin foot's redness down), against the FOOT_ABOVE rows above those (a toe berry's
#: side, twice the smallest berries' radius), followed outwards over FOOT_REACH columns, the last FOOT_FAR of them
#: the plate's level; the foot ends where its weight stands less than FOOT_LEVEL above that level (a foot of
#: 0.15 px under the smoothing alone). On the ray-traced floor seeds 60000-60016 the 8 toes whose outline the
#: core's foot makes reach 1-3 px past the mask, their weight falling from 0.4-0.6 to the plate's 0.1 over 2-5
#: columns, redder there than the rows above by 0.02-0.09; a blurred berry toe (the synthetic floor seeds
#: 30000-30023) fades as slowly, but its side above is the redder (by 0.02-0.6)
FOOT_ROWS, FOOT_BELOW, FOOT_ABOVE, FOOT_NEAR, FOOT_REACH, FOOT_FAR, FOOT_LEVEL = 3, 2, 12, 10, 15, 5, 0.05
#: a region's gap to the heap less its inscribed radius, both read off the mask (pixel centre to pixel centre,
#: the maximum of the distance transform), exceeds the berry's geometric gap less its radius by JOIN_OFFSET_PX on
#: average, with a scatter of JOIN_SD_PX: the mask's edges lie inside the berry's (:data:`EDGE_INSET_PX`: they widen
#: the gap twice and shrink the radius once) and the distance transform's maximum lies about 1 px below r + 1/2
#: (the disc's centre off the pixel grid, the nearest outside pixel centre just beyond the edge); both set on
#: the coverage benchmark's floor seeds (120 loose berries of seeds 30000-30059: 2.71 and 0.64 px; JPEG 2.80, PNG 2.18,
#: video 3.21); a region within JOIN_DOUBT_PX (2 JOIN_SD_PX) of the join could have been joined either way
JOIN_OFFSET_PX, JOIN_SD_PX = 2.71, 0.64
JOIN_DOUBT_PX = 2 * JOIN_SD_PX


class Profile:
    """One frame's heap: profile points and base line (image px; u, h in the base frame)."""

    def __init__(self, x, y, base_x, base_y, roll, plate_edge, bbox):
        self.x, self.y = np.asarray(x, float), np.asarray(y, float)
        self.base_x, self.base_y, self.roll, self.plate_edge, self.bbox = base_x, base_y, roll, plate_edge, bbox
        c, s = math.cos(roll), math.sin(roll)
        dx, dy = self.x - base_x, self.y - base_y
        self.u = dx * c + dy * s
        self.h = dx * s - dy * c


def _quarter_turns(up: tuple[float, float]) -> int:
    """Counter-clockwise quarter turns that bring the scene's ``up`` nearest to image up."""
    angle = math.degrees(math.atan2(-up[1], up[0]))  # 90 for the default (0, -1)
    return int(round((90.0 - angle) / 90.0)) % 4


def _levels(q: np.ndarray) -> tuple[float, float, float, float] | None:
    """Otsu split of ``q``: (threshold, lower median, upper median, lower robust sigma), or None if uniform."""
    try:
        thr = float(threshold_otsu(q))
    except ValueError:
        return None
    low, high = q[q <= thr], q[q > thr]
    if high.size == 0 or low.size == 0:
        return None
    bg = float(np.median(low))
    return thr, bg, float(np.median(high)), robust_sigma(low) + 0.5


def _touches(mask: np.ndarray) -> str | None:
    """The image side a region reaches, or None."""
    if mask[:, 0].any():
        return "left"
    if mask[0].any():
        return "top"
    if mask[:, -1].any():
        return "right"
    if mask[-1].any():
        return "bottom"
    return None


def _separated(levels, snr: float = MIN_SNR) -> bool:
    """Whether an Otsu split's upper level stands ``snr`` robust sigma (and MIN_CONTRAST) above its lower one."""
    return levels is not None and levels[2] - levels[1] >= max(snr * levels[3], MIN_CONTRAST)


def _heap_region(weight: np.ndarray) -> tuple[np.ndarray, list[int], float]:
    """(heap mask, areas of the other regions, largest first, toe doubt in px) of the soft weight's half level.

    The heap is the largest connected region together with every region
    whose gap to it (edge to edge) is at most its own radius, again with the
    regions so joined until none is added: a berry or two at the toe that
    touch the heap only at points where the weight dips below 1/2
    (highlights, dark contacts), whereas a second heap or a loose berry
    stands off by more than its own size. On the mask that margin, gap less
    radius, is the distance transform's: the least distance of the region's
    pixels to the heap's less the region's inscribed radius (the maximum of
    its distance transform), less JOIN_OFFSET_PX (what that exceeds the
    berry's own gap less radius by). A region whose margin lies within
    JOIN_DOUBT_PX of 0 could have gone either way; the toe doubt is the rms change of the heap's
    extent (columns) had each such region gone the other way:
    sqrt((E_left^2 + E_right^2) / 2) for the largest change E on each side
    (the true extent is the measured one or E away, alike likely).
    """
    mask = cv2.morphologyEx((weight > 0.5).astype(np.uint8), cv2.MORPH_CLOSE, np.ones((3, 3), np.uint8))
    mask = ndimage.binary_fill_holes(mask).astype(np.uint8)
    n, labels, st, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    if n < 2:
        return np.zeros(mask.shape, bool), [], 0.0
    order = np.argsort(st[1:, cv2.CC_STAT_AREA])[::-1] + 1
    heap = labels == order[0]
    inscribed = dict(zip(order[1:], ndimage.maximum(cv2.distanceTransform(mask, cv2.DIST_L2, 5), labels, order[1:])))
    margin, joined = {}, set()  # gap - radius of each region, when last measured
    while left := [k for k in order[1:] if k not in joined]:
        gap = cv2.distanceTransform((~heap).astype(np.uint8), cv2.DIST_L2, 5)
        margin.update((k, d - inscribed[k] - JOIN_OFFSET_PX) for k, d in zip(left, ndimage.minimum(gap, labels, left)))
        new = [k for k in left if margin[k] <= 0]
        if not new:
            break
        joined.update(new)
        heap |= np.isin(labels, new)
    rest = [int(st[k, cv2.CC_STAT_AREA]) for k in order[1:] if k not in joined]
    cols = np.flatnonzero(heap.any(axis=0))
    change = [0.0, 0.0]
    for k in (k for k, d in margin.items() if abs(d) <= JOIN_DOUBT_PX):
        other = np.flatnonzero((heap ^ (labels == k) if k in joined else heap | (labels == k)).any(axis=0))
        change[0] = max(change[0], abs(float(other[0] - cols[0])))
        change[1] = max(change[1], abs(float(other[-1] - cols[-1])))
    return heap, rest, math.sqrt(0.5 * (change[0] ** 2 + change[1] ** 2))


def _rise_at(prof: np.ndarray, level: float) -> float:
    """Sub-pixel index where ``prof`` (rising from index 0) first reaches ``level``; NaN if at 0 or never."""
    k = np.flatnonzero(prof >= level)
    if k.size == 0 or k[0] == 0:
        return math.nan
    a, b = prof[k[0] - 1], prof[k[0]]
    return k[0] - 1 + (level - a) / max(b - a, 1e-9)


def _linear_light(rgb: np.ndarray) -> np.ndarray:
    """sRGB-encoded 8-bit ``rgb`` decoded to linear light, 0..255 (IEC 61966-2-1)."""
    v = rgb.astype(np.float32) / 255.0
    return 255.0 * np.where(v <= 0.04045, v / 12.92, ((v + 0.055) / 1.055) ** 2.4)


def _toe_rows(mask: np.ndarray, side: int) -> list[tuple[int, int]]:
    """(row, outermost column) of the rows where the heap's outline on ``side`` (-1 left, +1 right) is near
    vertical (within TOE_VERTICAL_PX over 5 rows) in the lowest TOE_BAND of its height."""
    rows = np.flatnonzero(mask.any(axis=1))
    edge = np.full(mask.shape[0], np.nan)
    for r in rows:
        cols = np.flatnonzero(mask[r])
        edge[r] = cols[0] if side < 0 else cols[-1]
    low = rows[rows > rows.max() - TOE_BAND * (rows.max() - rows.min())]
    out = []
    for r in low:
        near = edge[max(r - 2, 0) : r + 3]
        c = int(edge[r])
        if near.size == 5 and np.isfinite(near).all() and np.ptp(near) <= TOE_VERTICAL_PX:
            if TOE_REACH <= c < mask.shape[1] - TOE_REACH:
                out.append((int(r), c))
    return out


def _lowest_row_near(mask: np.ndarray, column: int) -> int:
    """The heap's lowest row within FOOT_NEAR columns of ``column`` (a toe's outermost one): where its foot
    or, on a round berry seen level, up to a radius above it, its side meets the outermost columns."""
    lo, hi = max(column - FOOT_NEAR, 0), column + FOOT_NEAR + 1
    return int(np.flatnonzero(mask[:, lo:hi].any(axis=1)).max())


def _below_toes(edge: tuple, x_c: float, columns: tuple[int, int], toes: list[float]) -> float:
    """How far (px) the edge line (slope, y at column ``x_c``, ...) lies below both toes: the lesser, over the
    toes' outermost ``columns``, of its row there minus the toe's lowest pixel edge (``toes``)."""
    slope, y_c = edge[0], edge[1]
    return min(y_c + slope * (c - x_c) - t for c, t in zip(columns, toes))


def _foot(mask: np.ndarray, weight: np.ndarray, side: int) -> float:
    """How far (px) past the outer edge of the heap's outermost column on ``side`` a foot below half weight
    reaches; -inf without one.

    The weight's maximum over the heap's lowest rows there (FOOT_ROWS, FOOT_BELOW, FOOT_NEAR), column by column
    outwards from the outermost one, against the plate's level (the median of the last FOOT_FAR of FOOT_REACH
    columns): the foot ends where that stands less than FOOT_LEVEL above the level (interpolated). It is a foot
    where, in its last column above that, the lowest rows are redder than the FOOT_ABOVE rows above them (a
    berry's side, blurred, is redder above its lowest rows); none where the picture ends first.
    """
    cols = np.flatnonzero(mask.any(axis=0))
    c = int(cols[0] if side < 0 else cols[-1])
    far = c + side * FOOT_REACH
    if not 0 <= far < mask.shape[1]:
        return -math.inf
    bottom = _lowest_row_near(mask, c)
    top = bottom - FOOT_ROWS + 1
    span = c + side * np.arange(FOOT_REACH + 1)
    low = weight[max(top, 0) : bottom + FOOT_BELOW + 1][:, span].max(axis=0)
    above = weight[max(top - FOOT_ABOVE, 0) : max(top, 0)][:, span].max(axis=0, initial=0.0)
    plate = float(np.median(low[-FOOT_FAR:]))
    excess = low - plate - FOOT_LEVEL
    k = int(np.argmax(excess < 0)) if (excess < 0).any() else FOOT_REACH
    if k == 0 or low[k - 1] <= max(above[k - 1], plate):
        return -math.inf
    return k - 1.5 + excess[k - 1] / (excess[k - 1] - excess[k])


def _half_crossings(luma: np.ndarray, toe_rows: list[tuple[int, int]], side: int) -> np.ndarray:
    """Image x (sub-pixel) where the luma crosses half way from the background's level to the berry's on each of
    ``toe_rows`` (samples TOE_REACH px either side, the levels the medians of the 3 outermost; rows stepping by
    less than TOE_STEP and rows without a crossing left out)."""
    out = []
    for r, c in toe_rows:
        xs = np.arange(c - TOE_REACH, c + TOE_REACH + 1)[::-side]  # from outside in
        f = luma[r, xs]
        bg, berry = float(np.median(f[:3])), float(np.median(f[-3:]))
        if abs(berry - bg) >= TOE_STEP:
            k = _rise_at((f - bg) / (berry - bg), 0.5)
            if math.isfinite(k):
                out.append(xs[0] - side * k)
    return np.asarray(out)


def toe_insets(rgb: np.ndarray, mask: np.ndarray, weight: np.ndarray, span: tuple[float, float]) -> tuple[float, float]:
    """(sum over both toes of the distance from the outer pixel edges of the profile's outermost columns ``span``
    out to the outline's ends, its error), px, measured in the picture (the profile's outermost columns are the
    mask's, or a column inside where the profile's smoothed weight stays below half there).

    A berry toe: on the toe rows (:func:`_toe_rows`) at the mask's outermost column (the berry's widest rows) the
    luma's half level between the background's and the berry's (the geometric edge, where a pixel is half
    covered: luma mixes linearly with the coverage, the redness does not, and the 3 x 3 smoothed redness's half
    level lies about a pixel inside). Where the light mixed, before the picture was encoded (a camera's optics
    and pixels; a ray tracer's antialiasing) or after (a picture composited or resampled in its encoded values),
    is not seen in the picture, so the luma's half level is taken both in the encoded values and in linear light
    (sRGB decoded); the toe's end is the mean of the two medians over its rows, and its error combines half their
    difference (alike on both toes: added), the medians' standard errors sqrt(pi / 2) s / sqrt(n) (s their rows'
    robust scatter; 1/2 px from one row) and TOE_LOC_PX. A toe without such a row ends TOE_INSET_PX beyond the
    mask's outermost column's pixel edge, its error that size, the mask edge's location EDGE_LOC_PX and the
    outline's edge anywhere within that pixel (1 / sqrt(12) px) together. A foot reaching past that end
    (:func:`_foot`: the red core's, thinning to nothing on the plate) makes the toe: its end, where the foot is
    still as thick as the outline counts it, lies anywhere between the berry's end and the foot's, taken midway
    with that interval's uniform doubt (length / sqrt(12)).
    """
    y = cv2.cvtColor(rgb, cv2.COLOR_RGB2YCrCb)[..., 0].astype(np.float32)
    lin = _linear_light(rgb) @ np.array([0.299, 0.587, 0.114], np.float32)
    cols = np.flatnonzero(mask.any(axis=0))
    total, tone, var = 0.0, 0.0, 0.0
    for side, outer, first in ((-1, cols[0], span[0]), (1, cols[-1], span[1])):
        rows = [(r, c) for r, c in _toe_rows(mask, side) if c == outer]
        ends = [side * (_half_crossings(luma, rows, side) - (first + 0.5 * side)) for luma in (y, lin)]
        beyond = side * (outer - first)  # the mask's outermost column past the profile's
        if min(v.size for v in ends) == 0:
            inset, shade, spread = beyond + TOE_INSET_PX, 0.0, TOE_INSET_PX**2 + EDGE_LOC_PX**2 + 1.0 / 12.0
        else:
            enc, lit = (float(np.median(v)) for v in ends)
            inset, shade = 0.5 * (enc + lit), 0.5 * (lit - enc)
            stat = sum(math.pi / 2 * robust_sigma(v) ** 2 / v.size if v.size > 1 else 0.25 for v in ends)
            spread = TOE_LOC_PX**2 + 0.25 * stat
        foot = beyond + _foot(mask, weight, side)
        if foot > inset:
            inset, shade, spread = 0.5 * (inset + foot), 0.0, (foot - inset) ** 2 / 12.0 + spread
        total, tone, var = total + inset, tone + shade, var + spread
    return total, math.sqrt(tone * tone + var)


def segment(rgb: np.ndarray, where) -> tuple[np.ndarray, np.ndarray, float]:
    """(heap mask, soft berry weight, toe doubt in px: :func:`_heap_region`) of one picture; CranberryError
    when no single whole heap is seen.

    The redder Otsu class is split once more, and its redder part taken as
    the berries, when the first split does not stand out of the noise (two
    background levels, a wall and a table, with the small heap inside the
    redder one) or when its heap reaches the border (a reddish table or
    wall behind redder berries), provided that second split is itself well
    separated (MIN_SNR, or DESCEND_SNR after a heap reaching the border).
    """
    ycc = cv2.cvtColor(rgb, cv2.COLOR_RGB2YCrCb)
    q = cv2.blur(redness(ycc[..., 0], ycc[..., 1], ycc[..., 2]), (3, 3))
    levels = _levels(q)
    if levels is None:
        raise CranberryError("no pile found: the picture is uniform", where)
    snr = MIN_SNR
    for _ in range(3):
        thr, bg, berry, sigma = levels
        inner = _levels(q[q > thr])
        if not _separated(levels, snr):
            if _separated(inner):
                levels = inner
                continue
            raise CranberryError(
                f"no pile found: nothing redder than the background stands out "
                f"(contrast {berry - bg:.1f}, noise {sigma:.1f})",
                where,
            )
        weight = np.clip((q - bg) / (berry - bg), 0.0, 1.0)
        heap, rest, toe_doubt = _heap_region(weight)
        if not heap.any():
            raise CranberryError("no pile found", where)
        side = _touches(heap)
        if side is None or not _separated(inner, DESCEND_SNR):
            break
        levels, snr = inner, DESCEND_SNR  # background: the reddish background's level; berries: the redder class's
    area = int(heap.sum())
    if area < MIN_AREA_FRACTION * q.size:
        raise CranberryError(f"no pile found: the largest red region has only {area} px", where)
    if side is not None:
        raise CranberryError(f"the pile is cut by the {side} edge of the image (or 'roi'): frame the whole heap", where)
    if rest and rest[0] >= SECOND_PILE_FRACTION * area:
        raise CranberryError(
            f"two piles found (red regions of {area} and {rest[0]} px): frame one heap per scene, or set 'roi'", where
        )
    return heap, weight, toe_doubt


def _strips(columns: np.ndarray, width: int) -> list[np.ndarray]:
    """``columns`` (sorted) cut into runs of consecutive columns, each cut into strips of ``width`` (at least half)."""
    if columns.size == 0:
        return []
    runs = np.split(columns, np.flatnonzero(np.diff(columns) > 1) + 1)
    out = []
    for run in runs:
        for k in range(0, run.size, width):
            strip = run[k : k + width]
            if strip.size >= max(width // 2, 3):
                out.append(strip)
    return out


def _strip_edges(
    feature: np.ndarray,
    strips: list[np.ndarray],
    predict,
    wide: float,
    search,
    x_c: float = 0.0,
    spread: float = 0.0,
    sign: int = 0,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sub-pixel rows of the strongest step of ``feature`` within ``search`` px of ``predict(x)``, one per strip.

    Each strip's columns are sampled along the predicted line (offsets
    -wide..wide, bilinear) and averaged, so a textured surface's grain
    averages out while the edge, which follows the line, does not. The step
    is the largest |difference| of that mean profile, located by a parabola
    through its neighbours; it counts when it stands EDGE_SNR robust noise
    units above the other differences of the same (wide) window (and above
    the 8-bit rounding noise of the mean): a threshold relative to the
    strip's own noise, independent of the window the peak is searched in.
    Both windows widen by ``spread`` |x - x_c| away from the heap (the
    predicted line's slope uncertainty); ``sign`` +1 (-1) takes only steps up
    (down) the rows, 0 either. Returns x, y and the step's sign (+1 up the
    rows) of the strips that count.
    """
    xs, ys, signs = [], [], []
    for cols in strips:
        x = cols.astype(float)
        extra = spread * abs(float(x.mean()) - x_c)
        n = int(math.ceil(wide + extra))
        d = np.arange(-n, n + 1, dtype=float)
        mid = 0.5 * (d[1:] + d[:-1])
        rows = predict(x)[None, :] + d[:, None]
        if rows.min() < 0 or rows.max() > feature.shape[0] - 1:
            continue
        prof = (
            ndimage.map_coordinates(
                feature, [rows.ravel(), np.repeat(x[None, :], d.size, 0).ravel()], order=1, mode="nearest"
            )
            .reshape(rows.shape)
            .mean(axis=1)
        )
        g = np.abs(np.diff(prof)) if sign == 0 else sign * np.diff(prof)
        inside = np.flatnonzero(np.abs(mid) <= search + extra)
        if inside.size < 3:
            continue
        k = int(inside[np.argmax(g[inside])])
        if k == 0 or k == g.size - 1:
            continue
        off = np.abs(np.arange(g.size) - k) > 3
        if off.sum() < 4:
            continue
        med = float(np.median(g[off]))
        # at least the 8-bit rounding's noise of a difference of two strip means
        noise = max(robust_sigma(g[off]), math.sqrt(2.0 / (12.0 * x.size)))
        if g[k] < med + EDGE_SNR * noise or g[k] < max(g[k - 1], g[k + 1]):
            continue
        a, b, c = g[k - 1], g[k], g[k + 1]
        curv = a - 2 * b + c
        shift = 0.5 * (a - c) / curv if curv != 0 else 0.0
        xs.append(float(x.mean()))
        signs.append(1.0 if prof[k + 1] > prof[k] else -1.0)
        ys.append(float(predict(np.array([x.mean()]))[0]) + mid[k] + float(np.clip(shift, -0.5, 0.5)))
    return np.asarray(xs), np.asarray(ys), np.asarray(signs)


def _support_line(cols: np.ndarray, rows: np.ndarray) -> tuple[float, float, float]:
    """(slope, intercept, slope error) of the line the lowest heap pixels rest on (the plate under the heap).

    Theil-Sen through the lowest pixel of each column, then again through
    the points on or below the line until it supports them. The slope
    error: the Theil-Sen 68 % interval, but at least that of one pixel's
    doubt (a contact's bottom pixel, anti-aliased and compressed) at each
    end of the supported span, sqrt(2) / span.
    """
    xs, inv = np.unique(cols, return_inverse=True)
    ys = np.full(xs.size, -np.inf)
    np.maximum.at(ys, inv, rows.astype(float) + 0.5)
    thin = max(xs.size // 200, 1)  # Theil-Sen is quadratic in the number of points
    xs, ys = xs[::thin], ys[::thin]
    keep = np.ones(xs.size, bool)
    for _ in range(4):
        s, i, lo, hi = stats.theilslopes(ys[keep], xs[keep], alpha=0.68)
        resid = ys - (i + s * xs)
        new = resid > -1.0
        if new.sum() < 10 or np.array_equal(new, keep):
            break
        keep = new
    span = max(float(np.ptp(xs[keep])), 1.0)
    return float(s), float(i), max(0.5 * float(hi - lo), math.sqrt(2.0) / span)


def _edge_pass(feature, strips, centre, window, spread, x_c, heap, sign):
    """The line (:class:`~pipeline._shared.numerics.Line`, x about x_c), its edges' sides (-1 left, +1 right) and
    steps' signs of the two-pass search of :func:`base_line` about ``centre`` (slope, y at x_c) within ``window`` px, steps of
    ``sign`` (0: either); None without MIN_STRIPS edges kept on each side of the ``heap`` (x_lo, x_hi), on the
    refined line too (REFOUND of the first pass's), within ``window`` of ``centre``."""
    slope, icpt = centre
    search, first = window, np.zeros(2)
    for passes in range(2):
        xs, ys, signs = _strip_edges(
            feature, strips, lambda x, a=icpt, b=slope: a + b * (x - x_c), window, search, x_c, spread, sign
        )
        side = np.where(xs < heap[0], -1, np.where(xs > heap[1], 1, 0))
        if (side < 0).sum() < MIN_STRIPS or (side > 0).sum() < MIN_STRIPS:
            return None
        line = theil_sen_line(xs - x_c, ys, pad=0.5, floor=EDGE_FLOOR_PX)
        good = line.weights > 0
        n_sides = np.array([(good & (side < 0)).sum(), (good & (side > 0)).sum()])
        if (n_sides < MIN_STRIPS).any() or (passes and (n_sides < REFOUND * first).any()):
            return None
        if abs(line.intercept - centre[1]) > window:
            return None
        first, slope, icpt, search, spread = n_sides, line.slope, line.intercept, REFINE_PX, 0.0
    return line, side, signs


def _plate_edge(feature, strips, centre, window, spread, x_c, heap) -> tuple[float, float, float, float] | None:
    """(slope, y at x_c, slope error, y error) of the plate's edge found by :func:`_edge_pass`, or None.

    Steps of either sign first; where most kept steps on one side of the heap go up the rows and most on the
    other go down, the strongest step is another edge on each side (a table's back edge above the plate's
    rim on one, the rim on the other: a line through both is tilted), and steps of each sign alone are
    searched, the line nearest ``centre`` kept; None where neither sign gives one (no one edge on both sides).
    """
    first = _edge_pass(feature, strips, centre, window, spread, x_c, heap, 0)
    if first is None:
        return None
    line, side, signs = first
    good = line.weights > 0
    if np.sign(signs[good & (side < 0)].sum()) * np.sign(signs[good & (side > 0)].sum()) < 0:
        one_sign = [_edge_pass(feature, strips, centre, window, spread, x_c, heap, sign) for sign in (1, -1)]
        lines = [one[0] for one in one_sign if one is not None]
        if not lines:
            return None
        line = min(lines, key=lambda ln: abs(ln.intercept - centre[1]))
    return line.slope, line.intercept, line.slope_err, math.sqrt(float(line.cov[0, 0]))


def base_line(rgb: np.ndarray, mask: np.ndarray, weight: np.ndarray) -> tuple[float, float, float, bool, float, float]:
    """(x, y, roll in rad, found, roll error in rad, y error in px): a point of the plate's top edge below the
    heap's middle column x, its inclination atan(dy/dx) and their errors.

    The plate edge is searched near the line the heap rests on, in strips
    of background columns on both sides of the heap (:func:`_strip_edges`),
    first within a tenth of the heap's height of that line (widened away
    from the heap by SEARCH_SD slope errors of that line), then within
    REFINE_PX of the line fitted to the first edges; a line through the
    strips' edges (:func:`~pipeline._shared.numerics.theil_sen_line`:
    Theil-Sen, edges beyond 3 robust sigma + 1/2 px cut, least squares on
    the rest, its residual scale at least EDGE_FLOOR_PX, one edge's
    location) counts as the plate edge when it holds at least MIN_STRIPS
    strips on each side of the heap and, at the heap, lies within the first
    search window of the supporting line; without one, the same search runs
    once more from one window below that line to FAR_RIM_REACH windows above
    it, and then in the strips within NEAR_STRIPS of the heap's width of it
    only (the far rim, an ellipse seen from above, curves away from the
    heap). An edge more than FRONT_RIM windows below the lowest pixel edges
    of both toes is refused where another one is found: the plate's front
    rim, which a camera above the plate sees below the heap's front foot
    (alone, it is kept: large berries seen level have their toes' lowest
    pixels near their middle). A line whose strips on the
    two sides disagree (:func:`_plate_edge`: two edges, one on each side) is
    looked for again in steps of one sign only (light below dark, dark below
    light), the agreeing line nearest the supporting line kept. An edge above the supporting line is the plate's far rim seen from
    above: the base line is moved midway down to the supporting line, and
    the gap's uniform doubt (gap / sqrt(12)) joins its y error.
    Otherwise the supporting line is the base line. The roll error is the
    fitted line's slope error; the y error, its intercept's at x (the
    plate-edge line's, the strips' edges on both sides of the heap; the
    supporting line's: one pixel's doubt at each end of the supported span,
    1 / sqrt(2) px, as its slope error).
    """
    rows, cols = np.nonzero(mask)
    x_lo, x_hi = int(cols.min()), int(cols.max())
    x_c = 0.5 * (x_lo + x_hi)
    slope, icpt, slope_err = _support_line(cols, rows)
    icpt += slope * x_c
    support = (slope, icpt)
    height = float(rows.max() - rows.min())
    ycc = cv2.GaussianBlur(cv2.cvtColor(rgb, cv2.COLOR_RGB2YCrCb).astype(np.float32), (0, 0), 1.0)
    red = cv2.dilate((weight > 0.3).astype(np.uint8), np.ones((7, 7), np.uint8)).any(axis=0)
    columns = np.flatnonzero(~red)
    columns = columns[(columns > 1) & (columns < mask.shape[1] - 2)]
    strips = _strips(columns, max(8, mask.shape[1] // 100))
    wide = max(0.1 * height, 6.0)
    # luma first: full resolution in every codec, whereas chroma is subsampled and coarsely quantised
    # (its edges snap to the block rows of a low-quality JPEG); luma and chroma where luma shows no edge
    features = (
        np.ascontiguousarray(ycc[..., 0]),
        ycc[..., 0] + 2.0 * (np.abs(ycc[..., 1] - 128) + np.abs(ycc[..., 2] - 128)),
    )
    # the window about the supporting line first (a camera level with the plate: its edge meets the heap's
    # foot), then one reaching FAR_RIM_REACH windows above it (a camera above the plate sees its far rim there),
    # then that one in the strips near the heap only (the far rim curves away from it)
    toes = [_lowest_row_near(mask, c) + 0.5 for c in (x_lo, x_hi)]
    near = [s for s in strips if x_lo - NEAR_STRIPS * (x_hi - x_lo) < s.mean() < x_hi + NEAR_STRIPS * (x_hi - x_lo)]
    far = (-0.5 * (FAR_RIM_REACH - 1.0), 0.5 * (FAR_RIM_REACH + 1.0))
    edge = front = None
    for (shift, reach), where in (((0.0, 1.0), strips), (far, strips), (far, near)):
        centre = (support[0], support[1] + shift * wide)
        for feature in features:
            edge = _plate_edge(feature, where, centre, reach * wide, SEARCH_SD * slope_err, x_c, (x_lo, x_hi))
            if edge is not None and _below_toes(edge, x_c, (x_lo, x_hi), toes) > FRONT_RIM * wide:
                front, edge = front or edge, None  # the plate's front rim, below the heap's front foot?
            if edge is not None:
                break
        if edge is not None:
            break
    # no other edge (a far rim): the one below the toes is the plate's edge after all (large berries on a plate
    # seen level: a toe's lowest pixels, at its outermost column, lie near the berry's middle, well above the foot)
    edge = front if edge is None else edge
    found = edge is not None
    if found:
        slope, icpt, slope_err, offset_err = edge
    if found and support[1] > icpt:
        # the heap's lowest pixels below the plate's edge: the camera looks down on the plate and the edge is
        # its far rim; the heap's foot at its silhouette lies between the two, taken as uniform there
        gap = support[1] - icpt
        icpt, offset_err = icpt + 0.5 * gap, math.hypot(offset_err, gap / math.sqrt(12.0))
    if not found:
        slope, icpt, offset_err = *support, math.sqrt(0.5)
    return x_c, icpt, math.atan(slope), found, slope_err / (1 + slope * slope), offset_err


def top_profile(mask: np.ndarray, weight: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sub-pixel rows where the soft weight first reaches 1/2 from the top, in each column of the heap."""
    near = cv2.dilate(mask.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)
    w = np.where(near, cv2.blur(weight, (3, 1)), 0.0)
    cols = np.flatnonzero(mask.any(axis=0))
    xs, ys = [], []
    for x in cols:
        col = w[:, x]
        above = np.flatnonzero(col >= 0.5)
        if above.size == 0:
            continue
        r = int(above[0])
        if r == 0:
            continue
        a, b = col[r - 1], col[r]
        xs.append(float(x))
        ys.append(r - 1 + (0.5 - a) / max(b - a, 1e-6))
    return np.asarray(xs), np.asarray(ys)


def _check_single_summit(p: Profile, where) -> None:
    """Two heaps joined by berries on the plate: a second summit behind a deep valley."""
    order = np.argsort(p.u)
    h = ndimage.uniform_filter1d(p.h[order], 5)
    top = float(h.max())
    i = int(np.argmax(h))
    for side in (h[:i], h[i + 1 :][::-1]):
        if side.size < 3:
            continue
        j = int(np.argmax(side))
        second = float(side[j])
        valley = float(side[j:].min())
        if second >= SECOND_SUMMIT * top and valley <= VALLEY_DEPTH * second:
            raise CranberryError(
                f"two piles found (summits {top:.0f} and {second:.0f} px high with a valley "
                f"{valley:.0f} px between them): frame one heap per scene, or set 'roi'",
                where,
            )


def profile_of(rgb: np.ndarray, where) -> tuple[Profile, list[str]]:
    """The heap profile of one upright picture (see the module docstring)."""
    mask, weight, toe_doubt = segment(rgb, where)
    warnings = []
    bx, by, roll, found, roll_err, base_err = base_line(rgb, mask, weight)
    if not found:
        warnings.append("no plate edge found beside the pile: the base line is the line the lowest pile pixels rest on")
    xs, ys = top_profile(mask, weight)
    rows, cols = np.nonzero(mask)
    p = Profile(xs, ys, bx, by, roll, found, (int(cols.min()), int(rows.min()), int(cols.max()), int(rows.max())))
    p.roll_err, p.base_err, p.toe_doubt = roll_err, base_err, toe_doubt
    p.toe_inset, p.toe_inset_err = toe_insets(rgb, mask, weight, (float(xs.min()), float(xs.max())))
    _check_single_summit(p, where)
    return p, warnings


def upright(frame_rgb: np.ndarray, scene: Scene) -> tuple[np.ndarray, tuple[int, int]]:
    """The picture turned so the scene's ``up`` points up, cropped to ``roi``; and the crop offset."""
    x0, y0, x1, y1 = scene.roi_box(frame_rgb.shape[1], frame_rgb.shape[0])
    img, offset = frame_rgb[y0:y1, x0:x1], (x0, y0)
    return np.ascontiguousarray(np.rot90(img, _quarter_turns(scene.up))), offset


def picture(scene: Scene, index: int) -> np.ndarray:
    """Frame ``index`` of the scene's media in the detections' x, y pixels (:func:`upright` without ``roi``)."""
    for frame in Media(scene.media, scene.frame_rate):
        if frame.index == index:
            return upright(frame.rgb(), scene)[0] if scene.roi is None else frame.rgb()
    raise IndexError(index)


def detect(scene: Scene, progress: bool = False) -> Detections:
    media = Media(scene.media, scene.frame_rate)
    rows, warnings, failures = [], [], []
    n_total = media.info.n_frames or None
    for frame in tqdm(media, total=n_total, disable=not progress, desc=f"track {scene.name}", unit="frame"):
        img, (ox, oy) = upright(frame.rgb(), scene)
        try:
            p, w = profile_of(img, scene.media)
        except CranberryError as exc:
            if media.info.is_image:
                raise
            failures.append((frame.index, str(exc)))
            continue
        warnings.extend(w)
        n = p.x.size
        rows.append(
            pd.DataFrame(
                {
                    "frame": frame.index,
                    "t_s": frame.t_s,
                    "x_px": p.x + ox,
                    "y_px": p.y + oy,
                    "u_px": p.u,
                    "h_px": p.h,
                    "roll_deg": math.degrees(p.roll),
                    "roll_deg_err": math.degrees(p.roll_err),
                    "base_err_px": p.base_err,
                    "toe_doubt_px": p.toe_doubt,
                    "toe_inset_px": p.toe_inset,
                    "toe_inset_err_px": p.toe_inset_err,
                    "base_x_px": p.base_x + ox,
                    "base_y_px": p.base_y + oy,
                    "plate_edge": p.plate_edge,
                },
                index=range(n),
            )
        )
    if not rows:
        reason = failures[0][1].split(": ", 1)[-1] if failures else "no frames"
        raise CranberryError(f"{reason} (in every frame)", scene.media)
    if failures:
        warnings.append(
            f"{len(failures)} frames without a usable pile (first: frame {failures[0][0]}: "
            f"{failures[0][1].split(': ', 1)[-1]})"
        )
    table = pd.concat(rows, ignore_index=True).round(
        {c: 3 for c in ("x_px", "y_px", "u_px", "h_px", "base_x_px", "base_y_px")}
        | {"roll_deg": 5, "roll_deg_err": 5, "base_err_px": 3, "toe_doubt_px": 3}
        | {"toe_inset_px": 3, "toe_inset_err_px": 3}
    )
    return Detections(
        table=table,
        warnings=list(media.warnings) + list(dict.fromkeys(warnings)),
        meta={
            **media.info.facts(),
            "is_image": media.info.is_image,
            "n_frames": int(table["frame"].nunique()),
            "quarter_turns": _quarter_turns(scene.up),
            "roi": list(scene.roi) if scene.roi else None,
        },
    )
