"""Pile scenes: the heap's free-surface profile above the plate, frame by frame.

Per frame (photo: one frame):

1. Segmentation on the shading-invariant redness q = 64 (Cr - Cb) / (Y + 16)
   (as :mod:`pipeline.detect.rise`): the threshold is Otsu's on the image's
   own histogram, the background and berry levels are the medians on either
   side, and the contrast must stand out of the background's robust noise,
   so no colour is assumed beyond "the berries are redder than their
   surroundings"; a reddish background (the redder class reaching the
   border) or two background levels (the first split not standing out) are
   split off once more. Holes (highlights, gaps) are filled; the heap is the
   largest connected region with the regions closer to it than their own
   inscribed radius (berries touching it at a point); other regions smaller
   than a fifth of it (loose berries, a berry in flight) are left out.
2. Checks, each a one-line error: no heap; two heaps (a second region of
   comparable size, or a second summit behind a deep valley in the profile);
   a heap touching the image (or ``roi``) border.
3. The base line: the plate's top edge beside the heap, where the luma and
   chroma change most sharply near the heap's bottom, located to sub-pixel
   by a parabola through the gradient peak in each column and fitted with a
   Theil-Sen line (searched near the line the heap's lowest pixels rest on);
   its slope is the camera roll. Without a visible edge that supporting line
   is used, with a warning.
4. The profile: in each column of the heap the first crossing (from the top)
   of the half level of the soft berry weight clip((q - bg) / (berry - bg), 0, 1),
   interpolated to sub-pixel, converted to (u, h): distance along and height
   above the base line.

Output rows (one per profile column): ``frame, t_s, x_px, y_px, u_px, h_px,
roll_deg, base_x_px, base_y_px, plate_edge``; x, y in image pixels of the
upright picture (the media's when ``up`` is the default).
"""

from __future__ import annotations

import math

import cv2
import numpy as np
import pandas as pd
from scipy import ndimage, stats
from skimage.filters import threshold_otsu
from tqdm import tqdm

from pipeline.detections import Detections
from pipeline.errors import CranberryError
from pipeline.media import Media
from pipeline.scene import Scene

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


class Profile:
    """One frame's heap: profile points and base line (image px; u, h in the base frame)."""

    def __init__(self, x, y, base_x, base_y, roll, plate_edge, bbox):
        self.x, self.y = np.asarray(x, float), np.asarray(y, float)
        self.base_x, self.base_y, self.roll, self.plate_edge, self.bbox = base_x, base_y, roll, plate_edge, bbox
        c, s = math.cos(roll), math.sin(roll)
        dx, dy = self.x - base_x, self.y - base_y
        self.u = dx * c + dy * s
        self.h = dx * s - dy * c


def redness(rgb: np.ndarray) -> np.ndarray:
    """64 (Cr - Cb) / (Y + 16) on the full image (float32)."""
    ycc = cv2.cvtColor(rgb, cv2.COLOR_RGB2YCrCb).astype(np.float32)
    return 64.0 * (ycc[..., 1] - ycc[..., 2]) / (ycc[..., 0] + 16.0)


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
    return thr, bg, float(np.median(high)), 1.4826 * float(np.median(np.abs(low - bg))) + 0.5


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


def _heap_region(weight: np.ndarray) -> tuple[np.ndarray, list[int]]:
    """(heap mask, areas of the other regions, largest first) of the soft weight's half level.

    The heap is the largest connected region together with every region
    that lies closer to it than its own inscribed radius (the maximum of its
    distance transform): a berry or two at the toe that touch the heap only
    at points where the weight dips below 1/2 (highlights, dark contacts),
    whereas a second heap or a loose berry stands off by more than its own
    size.
    """
    mask = cv2.morphologyEx((weight > 0.5).astype(np.uint8), cv2.MORPH_CLOSE, np.ones((3, 3), np.uint8))
    mask = ndimage.binary_fill_holes(mask).astype(np.uint8)
    n, labels, st, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    if n < 2:
        return np.zeros(mask.shape, bool), []
    order = np.argsort(st[1:, cv2.CC_STAT_AREA])[::-1] + 1
    heap = labels == order[0]
    gap = cv2.distanceTransform((~heap).astype(np.uint8), cv2.DIST_L2, 5)
    inscribed = ndimage.maximum(cv2.distanceTransform(mask, cv2.DIST_L2, 5), labels, order[1:])
    near = ndimage.minimum(gap, labels, order[1:])
    joined = order[1:][np.asarray(near) <= np.asarray(inscribed)]
    heap |= np.isin(labels, joined)
    rest = [int(st[k, cv2.CC_STAT_AREA]) for k in order[1:] if k not in set(joined)]
    return heap, rest


def segment(rgb: np.ndarray, where) -> tuple[np.ndarray, np.ndarray]:
    """(heap mask, soft berry weight) of one picture; CranberryError when no single whole heap is seen.

    The redder Otsu class is split once more, and its redder part taken as
    the berries, when the first split does not stand out of the noise (two
    background levels, a wall and a table, with the small heap inside the
    redder one) or when its heap reaches the border (a reddish table or
    wall behind redder berries), provided that second split is itself well
    separated (MIN_SNR, or DESCEND_SNR after a heap reaching the border).
    """
    q = cv2.blur(redness(rgb), (3, 3))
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
            raise CranberryError(f"no pile found: nothing redder than the background stands out "
                                 f"(contrast {berry - bg:.1f}, noise {sigma:.1f})", where)
        weight = np.clip((q - bg) / (berry - bg), 0.0, 1.0)
        heap, rest = _heap_region(weight)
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
        raise CranberryError(f"the pile is cut by the {side} edge of the image (or 'roi'): frame the whole heap",
                             where)
    if rest and rest[0] >= SECOND_PILE_FRACTION * area:
        raise CranberryError(f"two piles found (red regions of {area} and {rest[0]} px): "
                             "frame one heap per scene, or set 'roi'", where)
    return heap, weight


def _edge_rows(feature: np.ndarray, columns: np.ndarray, predict, half: float) -> tuple[np.ndarray, np.ndarray]:
    """Sub-pixel rows of the strongest vertical edge of ``feature`` near ``predict(x)`` in each column.

    A column counts when its peak stands 6 robust noise units (+2 levels)
    above the median gradient of its window, away from the window's ends.
    """
    grad = np.abs(np.diff(feature, axis=0))  # grad[r] lies between rows r and r + 1
    n = int(2 * half) + 1
    lo = np.round(predict(columns.astype(float)) - half).astype(int)
    ok = (lo >= 1) & (lo + n < grad.shape[0] - 1)
    columns, lo = columns[ok], lo[ok]
    if columns.size == 0:
        return np.zeros(0), np.zeros(0)
    g = grad[lo[:, None] + np.arange(n)[None, :], columns[:, None]]
    k = np.argmax(g, axis=1)
    med = np.median(g, axis=1)
    noise = 1.4826 * np.median(np.abs(g - med[:, None]), axis=1) + 1e-3
    idx = np.arange(columns.size)
    peak = g[idx, k]
    good = (peak >= med + 6 * noise + 2.0) & (k > 0) & (k < n - 1)
    idx, k = idx[good], k[good]
    a, b, c = g[idx, k - 1], g[idx, k], g[idx, k + 1]
    curv = a - 2 * b + c
    off = np.where(curv != 0, 0.5 * (a - c) / np.where(curv != 0, curv, 1.0), 0.0)
    return columns[idx].astype(float), lo[idx] + k + off + 0.5


def _support_line(cols: np.ndarray, rows: np.ndarray) -> tuple[float, float]:
    """(slope, intercept) of the line the lowest heap pixels rest on (the plate under the heap).

    Theil-Sen through the lowest pixel of each column, then again through
    the points on or below the line until it supports them.
    """
    xs, inv = np.unique(cols, return_inverse=True)
    ys = np.full(xs.size, -np.inf)
    np.maximum.at(ys, inv, rows.astype(float) + 0.5)
    thin = max(xs.size // 200, 1)  # Theil-Sen is quadratic in the number of points
    xs, ys = xs[::thin], ys[::thin]
    keep = np.ones(xs.size, bool)
    for _ in range(4):
        s, i, *_ = stats.theilslopes(ys[keep], xs[keep])
        resid = ys - (i + s * xs)
        new = resid > -1.0
        if new.sum() < 10 or np.array_equal(new, keep):
            break
        keep = new
    return float(s), float(i)


def base_line(rgb: np.ndarray, mask: np.ndarray, weight: np.ndarray) -> tuple[float, float, float, bool]:
    """(x, y, roll in rad, found): a point of the plate's top edge and its inclination atan(dy/dx)."""
    rows, cols = np.nonzero(mask)
    x_lo, x_hi = int(cols.min()), int(cols.max())
    x_c = 0.5 * (x_lo + x_hi)
    slope, icpt = _support_line(cols, rows)
    icpt += slope * x_c
    height = float(rows.max() - rows.min())
    feature = cv2.GaussianBlur(cv2.cvtColor(rgb, cv2.COLOR_RGB2YCrCb).astype(np.float32), (0, 0), 1.0)
    feature = feature[..., 0] + 2.0 * (np.abs(feature[..., 1] - 128) + np.abs(feature[..., 2] - 128))
    red = cv2.dilate((weight > 0.3).astype(np.uint8), np.ones((7, 7), np.uint8)).any(axis=0)
    columns = np.flatnonzero(~red)
    columns = columns[(columns > 1) & (columns < mask.shape[1] - 2)]
    found = False
    half = max(0.1 * height, 5.0)
    for _ in range(2):
        xs, ys = _edge_rows(feature, columns, lambda x: icpt + slope * (x - x_c), half)
        if (xs < x_lo).sum() < 5 or (xs > x_hi).sum() < 5:
            break
        s, i, *_ = stats.theilslopes(ys, xs - x_c)
        resid = ys - (i + s * (xs - x_c))
        good = np.abs(resid) < 3 * 1.4826 * np.median(np.abs(resid)) + 0.5
        s, i, *_ = stats.theilslopes(ys[good], xs[good] - x_c)
        slope, icpt, half, found = float(s), float(i), 3.0, True
    return x_c, icpt, math.atan(slope), found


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
    for side in (h[:i], h[i + 1:][::-1]):
        if side.size < 3:
            continue
        j = int(np.argmax(side))
        second = float(side[j])
        valley = float(side[j:].min())
        if second >= SECOND_SUMMIT * top and valley <= VALLEY_DEPTH * second:
            raise CranberryError(f"two piles found (summits {top:.0f} and {second:.0f} px high with a valley "
                                 f"{valley:.0f} px between them): frame one heap per scene, or set 'roi'", where)


def profile_of(rgb: np.ndarray, where) -> tuple[Profile, list[str]]:
    """The heap profile of one upright picture (see the module docstring)."""
    mask, weight = segment(rgb, where)
    warnings = []
    bx, by, roll, found = base_line(rgb, mask, weight)
    if not found:
        warnings.append("no plate edge found beside the pile: the base line is the line the lowest pile pixels rest on")
    xs, ys = top_profile(mask, weight)
    rows, cols = np.nonzero(mask)
    p = Profile(xs, ys, bx, by, roll, found, (int(cols.min()), int(rows.min()), int(cols.max()), int(rows.max())))
    _check_single_summit(p, where)
    return p, warnings


def upright(frame_rgb: np.ndarray, scene: Scene) -> tuple[np.ndarray, tuple[int, int]]:
    """The picture turned so the scene's ``up`` points up, cropped to ``roi``; and the crop offset."""
    x0, y0, x1, y1 = scene.roi_box(frame_rgb.shape[1], frame_rgb.shape[0])
    img, offset = frame_rgb[y0:y1, x0:x1], (x0, y0)
    return np.ascontiguousarray(np.rot90(img, _quarter_turns(scene.up))), offset


def detect(scene: Scene, out_dir=None, progress: bool = False) -> Detections:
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
        rows.append(pd.DataFrame({
            "frame": frame.index, "t_s": frame.t_s, "x_px": p.x + ox, "y_px": p.y + oy,
            "u_px": p.u, "h_px": p.h, "roll_deg": math.degrees(p.roll),
            "base_x_px": p.base_x + ox, "base_y_px": p.base_y + oy, "plate_edge": p.plate_edge,
        }, index=range(n)))
    if not rows:
        reason = failures[0][1].split(": ", 1)[-1] if failures else "no frames"
        raise CranberryError(f"{reason} (in every frame)", scene.media)
    if failures:
        warnings.append(f"{len(failures)} frames without a usable pile (first: frame {failures[0][0]}: "
                        f"{failures[0][1].split(': ', 1)[-1]})")
    table = pd.concat(rows, ignore_index=True).round({c: 3 for c in ("x_px", "y_px", "u_px", "h_px", "base_x_px",
                                                                     "base_y_px")} | {"roll_deg": 5})
    return Detections(table=table, warnings=list(media.warnings) + list(dict.fromkeys(warnings)),
                      meta={"media": scene.media.name, "width": media.info.width, "height": media.info.height,
                            "codec": media.info.codec, "nominal_fps": media.info.nominal_fps,
                            "is_image": media.info.is_image, "n_frames": int(table["frame"].nunique()),
                            "quarter_turns": _quarter_turns(scene.up), "roi": list(scene.roi) if scene.roi else None})
