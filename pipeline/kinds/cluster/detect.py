"""Cluster scenes: every berry inside the boom, and the boom itself, in every frame (image pixels).

Colour model
    On the first frame the water colour w is the median colour of the
    non-red pixels (the berries are the red ones: Otsu threshold of the
    chromaticity (R - (G + B) / 2) / (R + G + B + 48)). Every pixel is then
    mapped to p = |P rgb| / |P c_b|, the length of its colour component
    orthogonal to w (P = I - w w^T / |w|^2), normalised by the median berry
    value. Water of any brightness maps to p ~ 0, so uneven light does not
    move the background level, and because water has no component along
    the projection, an edge pixel covering a fraction alpha of a berry has
    p = alpha p_berry: p mixes linearly across edges.

Boom (the ring)
    On a 4x downscaled frame, rays from the ring's centre (first frame: the
    centroid of everything unlike water) are followed inward from the frame
    border to the ring's outer edge (first crossing of half the ray's
    largest colour distance from water); a geometric circle fit with
    outlier rejection gives the centre (first frame only). The inner edge,
    where the berries are confined, is found at full resolution on 180
    rays, followed inward from just outside the previous frame's inner
    edge (predicted with its last change): a first estimate where the
    colour's distance from the band reaches half its largest value, the
    steepest point near it, then the half-way crossing between the colour
    1.5 px inside and the band's colour extrapolated to the edge
    (:func:`_two_level_crossing`). Rays that meet a berry pressed into the
    boom are left out while 20 rays meet water; a geometric circle fit
    with outlier rejection gives ``boom_cx_px, boom_cy_px, boom_r_px``
    (the inner radius, R_conf in pixels) for each frame, so a shrinking
    boom is followed. On rendered scenes the radius comes out 0.1-0.4 px
    (0.1-0.3 %) too large.

Berries
    Coarse: the Euclidean distance transform of the mask p > 1/2 inside
    the boom (on the 2x downscaled frame once R >= 14 px) peaks at the centre of each berry with a value ~R, also for
    berries touching in rafts (the contact is a narrow neck, the transform
    has a saddle there); peaks above 0.45 R are kept with non-maximum
    suppression at one radius (touching centres are 2R apart).
    Fine (sub-pixel): from each coarse centre, rays sample the RGB image
    around the expected edge. On a ray, with inner level a (colour 3 px
    inside) and outer level b (3 px outside), the edge is where the
    projection s = (v - b).(a - b) / |a - b|^2 crosses 1/2: the half-coverage
    point of the anti-aliased edge, independent of how bright the berry is
    on that side, so shading does not bias the centre. Rays whose outer
    samples would enter a neighbouring berry or the ring are dropped; the
    remaining crossing distances rho_k are fitted by the linearised circle
    rho_k = r + dx cos(theta_k) + dy sin(theta_k) (least squares, a weak
    prior r ~ median radius), first with 24 rays and a window of 0.4 R,
    then with 32 rays and +-3 px. This fit gives each berry's radius, and
    the free berries (at least 12 usable rays) as references; every berry's
    final centre then comes from aligning its luma (full resolution) with
    the mean image of the references (:func:`align_to_template`), which
    needs no visible edge, so berries inside rafts are located as well as
    free ones (about 0.15 px RMS on rendered scenes). On the first frame
    the distance-transform peaks underestimate R (dark rims fall below
    p = 1/2) and the edge fit's radius is bounded by its prior, so R is
    refitted until it changes by less than 0.1 px.
    Overlaps: the model's soft repulsion lets berries overlap by up to
    ~0.3 R, and where three or four overlap the distance-transform peak
    lies between them. After alignment each detection's correlation with
    the template tells berries from such seeds (:func:`_uncrowd`, and
    correlation > :data:`MIN_CORRELATION`); then the berry mask left
    unexplained by the detected discs seeds the berries not yet found
    (:func:`explain_away`), and the fit is repeated (at most
    :data:`EXPLAIN_ROUNDS` times, only in the frames that need it). Output columns:
    ``frame, t_s, x_px, y_px, r_px, n_rays, boom_cx_px, boom_cy_px, boom_r_px``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
import pandas as pd
from scipy.spatial import cKDTree
from tqdm import tqdm

from pipeline._shared.numerics import robust_circle_fit
from pipeline.core.detections import Detections
from pipeline.core.errors import CranberryError
from pipeline.core.media import Media
from pipeline.core.scene import Scene

N_RAYS = 32  # rays per berry for the edge fit
EDGE_HALF_WINDOW = 3.0  # px inside / outside the edge where the two levels are read
RAY_STEP = 0.5  # px between samples along a ray
MIN_PEAK = 0.45  # distance-transform peaks below this fraction of R are not berries
MIN_RAYS = 6  # fewer valid rays: keep the coarse centre
RADIUS_PRIOR = 2.0  # weight (in rays) of the prior r ~ median radius
WIDE_RAYS = 24  # rays of the first, wide-window pass
REFERENCE_RAYS = 12  # berries with at least this many rays build the template
TEMPLATE_SAMPLES = 10.0  # template grid: R / 10 px (or 1 px), about 300 samples per berry
BOOM_RAYS = 180
MIN_WATER_RAYS = 20  # boom rays meeting water needed to leave out those meeting berries
BAND_LEVEL_AT = 1.5  # px from the ring's inner edge where its two colour levels are read
BAND_START = 1.5  # px outside the predicted inner edge where its search starts
SMALL = 4  # downscale factor of the boom's coarse search
MIN_SIDE_PX = 32  # smallest picture side searched for a boom (px)
COARSE_HALF_FROM = 14.0  # berries at least this large (R, px) are found coarsely at half resolution
UNEXPLAINED = 0.25  # berry-mask parts this deep (in R) outside every detected disc are missed berries
LLOYD_REACH = 2.5  # seeds this close (in R) to a new seed are re-centred on the mask
LLOYD_ITERATIONS = 6
CROWDED = 1.4  # seeds closer than this (in R) to another are checked
MIN_UNIQUE = 0.25  # re-centred seeds explaining less of their disc than this alone are dropped
FIRST_FRAME_ROUNDS = 4  # at most this many refits of R on the first frame
RADIUS_TOLERANCE = 0.1  # px: the first frame's R is refitted until it changes less than this
MIN_CORRELATION = 0.5  # detections whose shading correlates less with the mean berry's are not berries
GREEDY_SEEDS = 4  # at most this many new seeds per unexplained part and round
EXPLAIN_ROUNDS = 2  # at most this many explain-away rounds per frame


def _sample(img: np.ndarray, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    """Bilinear samples of ``img`` (H x W or H x W x C) at float coordinates (any shape); float32.

    The points are laid out 512 to a row for cv2.remap, which is several
    times faster on wide maps than on long thin ones.
    """
    shape = xs.shape
    n = xs.size
    rows = -(-n // 512)
    mx = np.zeros(rows * 512, np.float32)
    my = np.zeros(rows * 512, np.float32)
    mx[:n], my[:n] = xs.reshape(-1), ys.reshape(-1)
    out = cv2.remap(
        img, mx.reshape(rows, 512), my.reshape(rows, 512), cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE
    )
    out = out.reshape(rows * 512, *img.shape[2:])[:n]
    return out.reshape(*shape, *img.shape[2:]).astype(np.float32)


def _half_crossing(s: np.ndarray, start: int) -> tuple[np.ndarray, np.ndarray]:
    """First index j >= start along axis 1 where s[:, j] < 1/2 after s[:, j-1] >= 1/2, interpolated.

    Returns (position in samples, found).
    """
    below = s[:, start:] < 0.5
    j = np.argmax(below, axis=1) + start
    found = below.any(axis=1) & (j > start)
    rows = np.arange(len(s))
    j = np.clip(j, 1, s.shape[1] - 1)
    s0, s1 = s[rows, j - 1], s[rows, j]
    frac = np.clip((s0 - 0.5) / np.maximum(s0 - s1, 1e-9), 0, 1)
    return j - 1 + frac, found


@dataclass
class ColourModel:
    """Projection of RGB orthogonal to the water colour (see the module docstring)."""

    water: np.ndarray  # RGB of the water
    basis: np.ndarray  # 2 x 3 orthonormal basis of the plane orthogonal to ``water``
    berry_level: float  # median |P rgb| of berry pixels

    @classmethod
    def from_frame(cls, rgb: np.ndarray, where) -> ColourModel:
        small = cv2.resize(rgb, None, fx=1 / SMALL, fy=1 / SMALL, interpolation=cv2.INTER_AREA).astype(np.float32)
        chroma = (small[..., 0] - 0.5 * (small[..., 1] + small[..., 2])) / (small.sum(axis=2) + 48.0)
        scaled = np.clip((chroma + 1) * 127.5, 0, 255).astype(np.uint8)
        thr, _ = cv2.threshold(scaled, 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
        red = scaled > thr
        if red.sum() < 4 or (~red).sum() < 4:
            raise CranberryError("no red berries stand out from the water in the first frame", where)
        water = np.median(small[~red], axis=0) + 1.0
        u = water / np.linalg.norm(water)
        e1 = np.cross(u, [0.0, 0.0, 1.0] if abs(u[2]) < 0.9 else [1.0, 0.0, 0.0])
        e1 /= np.linalg.norm(e1)
        basis = np.stack([e1, np.cross(u, e1)]).astype(np.float32)
        proj = np.linalg.norm(small[red] @ basis.T, axis=1)
        water_proj = np.linalg.norm(small[~red] @ basis.T, axis=1)
        level = float(np.median(proj))
        if level < 4 * float(np.median(water_proj)) + 4:
            raise CranberryError("the berries have too little colour contrast against the water", where)
        return cls(water.astype(np.float32), basis, level)

    def p_map(self, rgb: np.ndarray) -> np.ndarray:
        """p = |P rgb| / berry level (float32, same height and width as ``rgb``)."""
        two = cv2.transform(rgb.astype(np.float32), self.basis)
        return cv2.magnitude(np.ascontiguousarray(two[..., 0]), np.ascontiguousarray(two[..., 1])) / self.berry_level


@dataclass
class Boom:
    """The ring: inner edge (the confining circle) and outer edge, image pixels."""

    cx: float
    cy: float
    r: float
    r_outer: float
    dr: float = 0.0  # change of r since the previous frame


def find_boom(rgb: np.ndarray, colours: ColourModel, guess: Boom | None, where) -> Boom:
    """Fit the ring's outer edge (coarse, 4x downscaled) and inner edge (full resolution).

    With ``guess`` (the previous frame's boom) only the inner edge is searched,
    from the middle of the previous band inward.
    """
    theta = np.linspace(0, 2 * np.pi, BOOM_RAYS, endpoint=False)
    c, s = np.cos(theta), np.sin(theta)
    if guess is None:  # outer edge, a first inner edge, then the same search as on later frames
        ocx, ocy, r_out = _outer_edge(rgb, colours, c, s, where)
        t_start, t_stop = r_out - 1.5, 0.5 * r_out
        first = _inner_edge(rgb, colours, ocx, ocy, c, s, t_start, t_stop, where)
        found = find_boom(rgb, colours, Boom(first[0], first[1], first[2], r_out), where)
        return Boom(found.cx, found.cy, found.r, found.r_outer)
    else:
        ocx, ocy, r_out = guess.cx, guess.cy, guess.r_outer
        width = guess.r_outer - guess.r
        # start just outside the predicted inner edge, where the band has the colour of its edge
        predicted = guess.r + guess.dr
        t_start = predicted + min(BAND_START + abs(guess.dr), 0.5 * width)
        t_stop = max(predicted - width - 6, 1.0)
    cx, cy, r_in = _inner_edge(rgb, colours, ocx, ocy, c, s, t_start, t_stop, where)
    r_out = r_in + (guess.r_outer - guess.r)  # the band keeps its width
    if not (4 < r_in < r_out):
        raise CranberryError(f"implausible boom fit (inner radius {r_in:.1f} px, outer {r_out:.1f} px)", where)
    return Boom(cx, cy, r_in, r_out, r_in - guess.r)


def _steepest(prof: np.ndarray, guess: np.ndarray, half: int) -> np.ndarray:
    """Sub-sample position of the largest colour gradient |dv/dt| within +-``half`` samples of ``guess``.

    The steepest point of an anti-aliased edge is its middle, and unlike a
    half-level crossing it does not move when the colour on either side
    varies slowly (a shaded ring, shaded berries).
    """
    grad = np.linalg.norm(prof[:, 2:] - prof[:, :-2], axis=2)  # at samples 1 .. m-2
    rows = np.arange(len(prof))[:, None]
    idx = np.clip(np.round(guess).astype(int)[:, None] + np.arange(-half, half + 1)[None, :], 1, prof.shape[1] - 2)
    g = grad[rows, idx - 1]
    k = np.argmax(g, axis=1)
    inner = (k > 0) & (k < g.shape[1] - 1)
    kk = np.clip(k, 1, g.shape[1] - 2)
    y0, y1, y2 = g[rows[:, 0], kk - 1], g[rows[:, 0], kk], g[rows[:, 0], kk + 1]
    denom = y0 - 2 * y1 + y2
    frac = np.where(inner & (denom < 0), 0.5 * (y0 - y2) / np.where(denom < 0, denom, -1.0), 0.0)
    return idx[rows[:, 0], k] + np.clip(frac, -0.5, 0.5)


def _two_level_crossing(prof: np.ndarray, centre: np.ndarray, h: int) -> np.ndarray:
    """Half-coverage point of the edge near sample ``centre`` on profiles running from the band inward.

    Inner level: the colour ``h`` samples inward. Band level at the edge:
    extrapolated linearly from the samples ``h`` and ``2 h`` outward
    (2 v(-h) - v(-2h)), which removes the bias of a band whose shading
    varies across it. The edge is where the projection of the colour onto
    (band - inner) crosses half way.
    """
    rows = np.arange(len(prof))
    k = np.clip(np.round(centre).astype(int), 2 * h, prof.shape[1] - 1 - h)
    inner = prof[rows, k + h]
    band = 2 * prof[rows, k - h] - prof[rows, k - 2 * h]
    diff = band - inner
    win = k[:, None] + np.arange(-h, h + 1)[None, :]
    s = np.einsum("rwc,rc->rw", prof[rows[:, None], win] - inner[:, None, :], diff)
    s /= np.maximum(np.sum(diff * diff, axis=1), 1e-6)[:, None]
    pos, found = _half_crossing(s, 1)
    return np.where(found, k - h + pos, centre)


def _inner_edge(rgb, colours: ColourModel, ocx, ocy, c, s, t_start, t_stop, where) -> tuple[float, float, float]:
    """Circle through the points where rays from inside the band, going inward, leave the band's colour.

    The edge on each ray is first the half-way crossing of the colour
    distance from the band, then the steepest point near it (:func:`_steepest`).

    Berries pressed into the (soft) boom hide its edge, so rays that meet a
    berry there are left out while at least :data:`MIN_WATER_RAYS` rays meet water.
    """
    t = np.arange(t_start, t_stop, -RAY_STEP)
    px, py = ocx + c[:, None] * t[None, :], ocy + s[:, None] * t[None, :]
    prof = _sample(rgb, px, py)  # rays x samples x 3
    band = prof[:, :2].mean(axis=1)
    d_band = np.linalg.norm(prof - band[:, None, :], axis=2)
    top = d_band.max(axis=1)
    pos, found = _half_crossing(1.0 - d_band / np.maximum(top, 1e-6)[:, None], 1)
    ok = found & (top > 20.0)
    pos = _two_level_crossing(
        prof, _steepest(prof, pos, int(round(EDGE_HALF_WINDOW / RAY_STEP))), int(round(BAND_LEVEL_AT / RAY_STEP))
    )
    t_in = t_start - pos * RAY_STEP
    beyond = np.clip(np.round(pos + 2 * EDGE_HALF_WINDOW / RAY_STEP).astype(int), 0, len(t) - 1)
    inside = prof[np.arange(len(c)), beyond]
    berry = np.linalg.norm(inside @ colours.basis.T, axis=1) / colours.berry_level > 0.5
    if (ok & ~berry).sum() >= MIN_WATER_RAYS:
        ok &= ~berry
    try:
        edge, _ = robust_circle_fit(ocx + c[ok] * t_in[ok], ocy + s[ok] * t_in[ok])
    except ValueError:
        raise CranberryError("the boom's inner edge could not be found", where) from None
    return edge.cx, edge.cy, edge.r


def _outer_edge(
    rgb: np.ndarray, colours: ColourModel, c: np.ndarray, s: np.ndarray, where
) -> tuple[float, float, float]:
    """Centre and radius of the ring's outer edge, on rays followed inward from the frame border."""
    h, w = rgb.shape[:2]
    small = cv2.resize(rgb, None, fx=1 / SMALL, fy=1 / SMALL, interpolation=cv2.INTER_AREA).astype(np.float32)
    dist = np.linalg.norm(small - colours.water, axis=2)
    off = (SMALL - 1) / 2.0  # small pixel i covers SMALL*i .. SMALL*i + SMALL - 1
    scaled = np.clip(dist, 0, 255).astype(np.uint8)
    thr, _ = cv2.threshold(scaled, 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
    ys, xs = np.nonzero(scaled > thr)
    if xs.size < 10:
        raise CranberryError("no boom (ring) found around the berries", where)
    cx0, cy0 = xs.mean() * SMALL + off, ys.mean() * SMALL + off
    t_hi = math.hypot(w, h)
    t = np.arange(t_hi, 0.0, -SMALL / 2.0)
    px, py = cx0 + c[:, None] * t[None, :], cy0 + s[:, None] * t[None, :]
    inside = (px >= 0) & (px <= w - 1) & (py >= 0) & (py <= h - 1)
    prof = _sample(dist, (px - off) / SMALL, (py - off) / SMALL)
    peak = np.max(np.where(inside, prof, -1.0), axis=1)
    first = np.argmax(inside, axis=1)
    start_level = prof[np.arange(len(c)), first]
    norm = np.where(inside, 1.0 - prof / np.maximum(peak, 1e-6)[:, None], 1.0)
    pos, found = _half_crossing(norm, 0)
    ok = found & (start_level < 0.5 * peak) & (peak > 20.0) & (pos > first)
    t_out = t_hi - pos * SMALL / 2.0
    try:
        edge, _ = robust_circle_fit(cx0 + c[ok] * t_out[ok], cy0 + s[ok] * t_out[ok])
    except ValueError:
        raise CranberryError("no boom (ring) found around the berries", where) from None
    return edge.cx, edge.cy, edge.r


def _coarse(
    p: np.ndarray, boom: Boom, x0: int, y0: int, radius: float | None, scale: int = 1
) -> tuple[np.ndarray, np.ndarray]:
    """Distance-transform peaks of the berry mask inside the boom: centres (K x 2, image px) and DT values (px).

    ``p`` is the map of the crop with top-left image pixel (x0, y0), downscaled
    by ``scale`` (its pixel i covers crop pixels scale*i .. scale*i + scale - 1).
    """
    off = (scale - 1) / 2.0
    if radius is not None:
        radius = radius / scale
    mask = (p > 0.5).astype(np.uint8)
    disc = np.zeros_like(mask)
    cv2.circle(
        disc,
        (int(round((boom.cx - x0 - off) / scale * 16)), int(round((boom.cy - y0 - off) / scale * 16))),
        int((boom.r - 1.0) / scale * 16),
        1,
        -1,
        shift=4,
    )
    mask &= disc
    dt = cv2.distanceTransform(mask, cv2.DIST_L2, 5)
    if radius is None:  # first frame: radius from the 5x5 local maxima
        peaks = (dt >= cv2.dilate(dt, np.ones((5, 5), np.uint8))) & (dt > 2.0)
        vals = dt[peaks]
        if vals.size == 0:
            raise ValueError("no berry")
        top = np.percentile(vals, 75)
        radius = float(np.median(vals[vals > 0.5 * top]))
    k = 2 * max(1, int(0.5 * radius)) + 1
    cand = ((dt >= cv2.dilate(dt, np.ones((k, k), np.uint8))) & (dt > MIN_PEAK * radius)).astype(np.uint8)
    n, _, _, cents = cv2.connectedComponentsWithStats(cand, connectivity=8)
    cents = cents[1:]
    if len(cents) == 0:
        return np.empty((0, 2)), np.empty(0), mask
    vals = dt[
        np.clip(np.round(cents[:, 1]).astype(int), 0, dt.shape[0] - 1),
        np.clip(np.round(cents[:, 0]).astype(int), 0, dt.shape[1] - 1),
    ]
    order = np.argsort(-vals)
    cents, vals = cents[order], vals[order]
    keep = np.ones(len(cents), bool)
    for i, j in sorted(cKDTree(cents).query_pairs(radius), key=lambda ij: ij[0]):
        if keep[i] and keep[j]:
            keep[j] = False  # j has the smaller peak (sorted by value)
    return cents[keep] * scale + off + (x0, y0), vals[keep] * scale, mask


def explain_away(
    mask: np.ndarray, centres: np.ndarray, radii: np.ndarray, x0: int, y0: int, scale: int, radius: float
) -> np.ndarray | None:
    """Corrected seeds where the detections do not explain the berry mask, or None where they do.

    Where three berries overlap (the soft repulsion lets them overlap by up
    to ~0.3 R) the distance transform's single peak lies between them and
    the non-maximum suppression removes the true centres. Two checks, on the
    berry mask ``mask`` (the crop's, downscaled by ``scale`` as in
    :func:`_coarse`):

    * missed berries: each detected berry's model disc (radius r + 1 px) is
      removed from the mask; a remaining part deeper than
      :data:`UNEXPLAINED` R (distance-transform peak) is a berry not yet
      found. Its deepest point becomes a new seed, and the seeds within
      :data:`LLOYD_REACH` R of it are moved to the centroids of the mask
      pixels nearest to them (Lloyd iterations over pixels within 1.2 R of
      a seed), which brings them near the berry centres for the edge fit;
    * seeds between berries: berries lie at least ~1.6 R apart, so seeds
      closer than :data:`CROWDED` R to another (and the re-centred ones) are
      checked, worst first, and dropped while the mask pixels within
      R - 1 px of them and farther than R + 1 px from every other seed
      cover less than :data:`MIN_UNIQUE` of a disc.

    Returns all seeds (image px), or None where nothing changed.
    """
    off = (scale - 1) / 2.0
    model = np.zeros_like(mask)

    def draw(points, radii_px):
        for (x, y), r in zip(points, radii_px):
            cv2.circle(
                model,
                (int(round((x - x0 - off) / scale * 16)), int(round((y - y0 - off) / scale * 16))),
                int(round((r + 1.0) / scale * 16)),
                1,
                -1,
                shift=4,
            )

    draw(centres, radii)
    crowded = np.zeros(len(centres), bool)
    pairs = cKDTree(centres).query_pairs(CROWDED * radius, output_type="ndarray")
    crowded[pairs.reshape(-1)] = True
    found = []
    for _ in range(GREEDY_SEEDS):  # a part left after one new berry's disc may hold more berries
        dt = cv2.distanceTransform(mask & (1 - model), cv2.DIST_L2, 5)
        n, labels = cv2.connectedComponents((dt > UNEXPLAINED * radius / scale).astype(np.uint8), connectivity=8)
        if n <= 1:
            break
        flat = labels.reshape(-1)
        inside = np.nonzero(flat > 0)[0]
        idx = inside[np.argsort(-dt.reshape(-1)[inside], kind="stable")]
        _, first = np.unique(flat[idx], return_index=True)  # deepest pixel of each component
        iy, ix = np.unravel_index(idx[first], mask.shape)
        found.append(np.column_stack([ix, iy]) * scale + off + (x0, y0))
        draw(found[-1], np.full(len(ix), radius))
    if not found and not crowded.any():
        return None
    new = np.concatenate(found) if found else np.empty((0, 2))
    seeds = np.concatenate([centres, new])
    moved = cKDTree(new).query(seeds)[0] < LLOYD_REACH * radius if len(new) else np.zeros(len(seeds), bool)
    check = moved | np.concatenate([crowded, np.ones(len(new), bool)])
    ys, xs = np.nonzero(mask)
    pix = np.column_stack([xs, ys]) * scale + off + (x0, y0)
    pix = pix[cKDTree(seeds[check]).query(pix, distance_upper_bound=1.2 * radius + LLOYD_REACH * radius)[0] < np.inf]
    for _ in range(LLOYD_ITERATIONS if moved.any() else 0):
        dist, owner = cKDTree(seeds).query(pix)
        ok = dist < 1.2 * radius
        counts = np.bincount(owner[ok], minlength=len(seeds))
        sums = np.stack([np.bincount(owner[ok], weights=pix[ok, k], minlength=len(seeds)) for k in range(2)], 1)
        move = moved & (counts > 0)
        seeds[move] = sums[move] / counts[move, None]
    full = math.pi * ((radius - 1.0) / scale) ** 2
    while check.any() and len(seeds) > 1:
        dist, owner = cKDTree(seeds).query(pix, k=2)
        alone = (dist[:, 0] < radius - 1.0) & (dist[:, 1] > radius + 1.0)
        unique = np.bincount(owner[alone, 0], minlength=len(seeds)) / full
        worst = int(np.argmin(np.where(check, unique, np.inf)))
        if unique[worst] >= MIN_UNIQUE:
            break
        seeds, check = np.delete(seeds, worst, axis=0), np.delete(check, worst)
    return None if len(new) == 0 and len(seeds) == len(centres) else seeds


def _uncrowd(centres: np.ndarray, score: np.ndarray, radius: float) -> np.ndarray:
    """Which detections to keep: of two closer than :data:`CROWDED` R (berries lie >= ~1.6 R apart), the lower ``score``'s goes."""
    keep = np.ones(len(centres), bool)
    pairs = cKDTree(centres).query_pairs(CROWDED * radius, output_type="ndarray")
    for i, j in pairs[np.argsort(-np.maximum(score[pairs[:, 0]], score[pairs[:, 1]]), kind="stable")]:
        if keep[i] and keep[j]:
            keep[j if score[j] < score[i] else i] = False
    return keep


def _ray_block(centres: np.ndarray, radii: np.ndarray, c: np.ndarray, s: np.ndarray, boom: Boom) -> np.ndarray:
    """Distance along each ray (berries x rays) at which it enters a neighbour (radius + 1 px) or the ring."""
    n = len(centres)
    ex, ey = centres[:, 0] - boom.cx, centres[:, 1] - boom.cy
    eu = ex[:, None] * c[None, :] + ey[:, None] * s[None, :]
    rho = boom.r - 1.0
    block = -eu + np.sqrt(np.maximum(eu * eu - (ex * ex + ey * ey)[:, None] + rho * rho, 0.0))
    pairs = cKDTree(centres).query_pairs(2.0 * radii.max() + 2 * EDGE_HALF_WINDOW + 2, output_type="ndarray")
    if len(pairs):
        i, j = np.concatenate([pairs[:, 0], pairs[:, 1]]), np.concatenate([pairs[:, 1], pairs[:, 0]])
        dx, dy = centres[j, 0] - centres[i, 0], centres[j, 1] - centres[i, 1]
        b = dx[:, None] * c[None, :] + dy[:, None] * s[None, :]
        disc = b * b - (dx * dx + dy * dy)[:, None] + ((radii[j] + 1.0) ** 2)[:, None]
        enter = np.where((b > 0) & (disc >= 0), b - np.sqrt(np.maximum(disc, 0.0)), np.inf)
        flat = block.reshape(-1)
        idx = (i[:, None] * len(c) + np.arange(len(c))[None, :]).reshape(-1)
        np.minimum.at(flat, idx, enter.reshape(-1))
        block = flat.reshape(n, len(c))
    return block


def refine(
    rgb: np.ndarray,
    centres: np.ndarray,
    radii: np.ndarray,
    boom: Boom,
    r_prior: float,
    iterations: int = 2,
    h: float = EDGE_HALF_WINDOW,
    step: float = RAY_STEP,
    n_rays: int = N_RAYS,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sub-pixel centres and radii by the half-coverage edge fit (module docstring); also the rays used.

    ``h`` (px) is how far inside and outside the expected edge the two levels
    are read; it bounds the centre correction of one iteration.
    """
    theta = np.linspace(0, 2 * np.pi, n_rays, endpoint=False)
    c, s = np.cos(theta), np.sin(theta)
    offs = np.arange(-h - 0.5, h + 0.5 + 1e-9, step)
    n_in = 2  # samples averaged for each level
    centres, radii = centres.astype(float).copy(), radii.astype(float).copy()
    used = np.zeros(len(centres), int)
    design = np.stack([np.ones_like(c), c, s], axis=1)  # rays x 3
    outer_design = (design[:, :, None] * design[:, None, :]).reshape(len(c), 9)
    for _ in range(iterations):
        block = _ray_block(centres, radii, c, s, boom)
        t = radii[:, None, None] + offs[None, None, :]  # berries x 1 x samples
        px = centres[:, 0, None, None] + c[None, :, None] * t
        py = centres[:, 1, None, None] + s[None, :, None] * t
        n, k, m = px.shape
        prof = _sample(rgb, px.reshape(n * k, m), py.reshape(n * k, m))  # (n k) x m x 3
        inner = prof[:, :n_in].mean(axis=1)
        outer = prof[:, -n_in:].mean(axis=1)
        diff = inner - outer
        contrast2 = np.sum(diff * diff, axis=1)
        unit = diff / np.maximum(contrast2, 1e-6)[:, None]
        proj = sum((prof[:, :, ch] - outer[:, ch, None]) * unit[:, ch, None] for ch in range(3))
        pos, found = _half_crossing(proj, n_in)
        contrast2 = contrast2.reshape(n, k)
        rho = radii[:, None] + offs[0] + pos.reshape(n, k) * step
        valid = (
            found.reshape(n, k)
            & (block > radii[:, None] + h + 1.0)
            & (contrast2 > 15.0**2)
            & (np.abs(rho - radii[:, None]) < h - 0.5)
        )
        wgt = valid.astype(float)
        mat = (wgt @ outer_design).reshape(n, 3, 3)
        vec = (wgt * rho) @ design
        mat[:, 0, 0] += RADIUS_PRIOR
        vec[:, 0] += RADIUS_PRIOR * r_prior
        # without edges on both sides the centre is not constrained: keep it (weak prior at dx = dy = 0)
        mat[:, 1, 1] += 1e-3
        mat[:, 2, 2] += 1e-3
        sol = np.linalg.solve(mat, vec[..., None])[..., 0]
        used = valid.sum(axis=1)
        good = used >= MIN_RAYS
        shift = np.clip(sol[:, 1:], -h, h)
        centres[good] += shift[good]
        radii[good] = np.clip(sol[good, 0], 0.8 * r_prior, 1.25 * r_prior)
    return centres, radii, used


def align_to_template(
    gray: np.ndarray,
    centres: np.ndarray,
    radius: float,
    reference: np.ndarray,
    targets: np.ndarray,
    iterations: int = 3,
    mask_radius: float | None = None,
) -> np.ndarray:
    """Centres of the ``targets`` berries by aligning their shading with the mean berry image.

    For berries whose edge is hidden by neighbours (inside rafts): the mean
    luma image T(u) of the ``reference`` berries (sampled around their
    edge-fitted centres, each normalised to zero mean and unit variance
    over the disc) is fitted to each target's image as a T(u - delta) + b
    over the disc |u| < ``mask_radius`` (default R - 1/2, inside the berry,
    so neighbours do not enter); linearised in delta (Lucas-Kanade), so the
    regressors are T, 1, -dT/du, -dT/dv, iterated. Returns the updated
    centres (image px) and each target's correlation coefficient with the
    template at its final centre.
    """
    grid = max(1.0, radius / TEMPLATE_SAMPLES)
    half = math.ceil((radius + 2) / grid)
    u = np.arange(-half, half + 1, dtype=np.float32) * grid
    uu, vv = np.meshgrid(u, u)
    rm = radius - 0.5 if mask_radius is None else mask_radius
    disc = (uu * uu + vv * vv) < rm * rm

    def patches(cs):
        xs = cs[:, 0, None, None] + uu[None]
        ys = cs[:, 1, None, None] + vv[None]
        k = len(cs)
        return _sample(gray, xs.reshape(k, -1), ys.reshape(k, -1)).reshape(k, *uu.shape)

    ref = patches(centres[reference])
    vals = ref[:, disc]
    ref = (ref - vals.mean(axis=1)[:, None, None]) / np.maximum(vals.std(axis=1), 1e-3)[:, None, None]
    tmpl = ref.mean(axis=0)
    gy, gx = np.gradient(tmpl, grid)
    design = np.stack([tmpl[disc], np.ones(disc.sum(), np.float32), -gx[disc], -gy[disc]], axis=1)
    pinv = np.linalg.pinv(design)
    out = centres.astype(float).copy()
    for _ in range(iterations):
        img = patches(out[targets])[:, disc]  # targets x pixels
        coef = img @ pinv.T  # a, b, a dx, a dy
        a = np.where(np.abs(coef[:, 0]) > 1e-6, coef[:, 0], 1e-6)
        delta = np.clip(coef[:, 2:] / a[:, None], -1.5, 1.5)
        out[targets] += delta
    img = patches(out[targets])[:, disc]
    img -= img.mean(axis=1)[:, None]
    t0 = tmpl[disc] - tmpl[disc].mean()
    corr = img @ t0 / np.maximum(np.linalg.norm(img, axis=1) * np.linalg.norm(t0), 1e-6)
    return out, corr


def detect(scene: Scene, progress: bool = False) -> Detections:
    media = Media(scene.media, scene.frame_rate)
    rows = []
    colours, boom, radius = None, None, None
    warn_hidden = 0
    n_total = media.info.n_frames or None
    for frame in tqdm(media, total=n_total, disable=not progress, desc=f"track {scene.name}", unit="frame"):
        rgb = frame.rgb()
        hgt, wid = rgb.shape[:2]
        if colours is None:
            if min(hgt, wid) < MIN_SIDE_PX:
                raise CranberryError(
                    f"a {wid}x{hgt} picture is too small for a boom (need {MIN_SIDE_PX} px a side)", scene.media
                )
            colours = ColourModel.from_frame(rgb, scene.media)
        boom = find_boom(rgb, colours, boom, scene.media)
        x0 = max(int(boom.cx - boom.r - 2), 0)
        y0 = max(int(boom.cy - boom.r - 2), 0)
        x1 = min(int(boom.cx + boom.r + 3), wid)
        y1 = min(int(boom.cy + boom.r + 3), hgt)
        if scene.roi is not None:
            x0, y0 = max(x0, scene.roi[0]), max(y0, scene.roi[1])
            x1, y1 = min(x1, scene.roi[2]), min(y1, scene.roi[3])
        if x1 - x0 < 8 or y1 - y0 < 8:
            raise CranberryError("the boom lies outside the frame or 'roi'", scene.yaml_path)
        crop = rgb[y0:y1, x0:x1]
        scale = 2 if radius is not None and radius >= COARSE_HALF_FROM else 1
        if scale > 1:
            crop = cv2.resize(crop, None, fx=1 / scale, fy=1 / scale, interpolation=cv2.INTER_AREA)
        try:
            centres, peak_vals, mask = _coarse(colours.p_map(crop), boom, x0, y0, radius, scale)
        except ValueError:
            centres, peak_vals = np.empty((0, 2)), np.empty(0)
        if len(centres) == 0:
            continue
        first = radius is None
        if first:  # first frame: the peaks underestimate R (dark rims fall below p = 1/2); R is refitted below
            radius = float(np.median(peak_vals))
        refits = explained = 0
        gray = None
        while True:
            radii = np.full(len(centres), radius)
            # a coarse pass (few rays, wide window: the coarse centres are off by up to ~2 px), then the fine one
            centres, radii, _ = refine(
                rgb,
                centres,
                radii,
                boom,
                radius,
                1,
                max(EDGE_HALF_WINDOW, 0.4 * radius),
                step=2 * RAY_STEP,
                n_rays=WIDE_RAYS,
            )
            centres, radii, used = refine(rgb, centres, radii, boom, radius, 1)
            fitted = used >= MIN_RAYS
            previous = radius
            if fitted.sum() >= 3:
                radius = float(np.median(radii[fitted]))
            if first and abs(radius - previous) > RADIUS_TOLERANCE and refits < FIRST_FRAME_ROUNDS:
                refits += 1
                continue  # the edge fit's radius is bounded by the prior: fit again with the new one
            first = False
            reference = used >= REFERENCE_RAYS
            if reference.sum() >= 3:
                if gray is None:
                    gray = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
                centres, corr = align_to_template(gray, centres, radius, reference, np.ones(len(centres), bool))
                keep = _uncrowd(centres, corr, radius) & (corr > MIN_CORRELATION)
                centres, radii, used = centres[keep], radii[keep], used[keep]
            seeds = explain_away(mask, centres, radii, x0, y0, scale, radius) if explained < EXPLAIN_ROUNDS else None
            if seeds is None:
                break
            centres = seeds
            explained += 1
        if reference.sum() < 3 and (used < REFERENCE_RAYS).any():
            warn_hidden += 1
        for (x, y), r, u in zip(centres, radii, used):
            rows.append((frame.index, frame.t_s, x, y, r, int(u), boom.cx, boom.cy, boom.r))
    if colours is None or not rows:
        raise CranberryError("no berry found in any frame (are red berries inside a ring in view?)", scene.media)
    warnings = list(media.warnings)
    if warn_hidden:
        warnings.append(
            f"{warn_hidden} frames had berries with hidden edges but too few free berries "
            "to build the shading template: their centres are coarse (about 1 px)"
        )
    table = pd.DataFrame(
        rows, columns=["frame", "t_s", "x_px", "y_px", "r_px", "n_rays", "boom_cx_px", "boom_cy_px", "boom_r_px"]
    )
    meta = {
        **media.info.facts(),
        "n_frames": int(len(media.timestamps)),
        "radius_px": radius,
        "water_rgb": [float(v) for v in colours.water],
    }
    det = Detections(table=table, warnings=warnings, meta=meta)
    from pipeline.kinds.cluster.fit import setup_from, setup_outputs

    det.outputs.update(setup_outputs(setup_from(scene, det)))  # the simulation's start, for the sweep jobs
    return det
