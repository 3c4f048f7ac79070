"""Float scenes: the undisturbed waterline and a geometric circle fit to each berry's above-water arc.

Per frame (image pixels, y down):

1. **Waterline.** The rows' median colour changes most across the water
   surface; air and water colours are taken per column from rows well above
   and below it. In each column the air ends and the water begins at the
   sub-pixel half-way crossings of the colour distances to air and to water
   (in units of |air - water|, linear across a blurred edge, so exact for any
   symmetric blur); a thin line between them is the surface seen edge-on
   (the level is its centre), a wide band the meniscus climbing the tank
   wall (the level is its lower edge, see :func:`_column_edges`). Each
   step is taken above its column's own noise floor (the distance maps are
   norms of colour noise, never zero) by ``STEP_SIGMAS`` robust sigmas and by
   ``CODEC_LEVELS`` (the steps between a lossy codec's blocks of a flat colour), and
   the air and water colours of the berries' columns are interpolated from
   the clean columns beside them (:func:`_column_colours`). A straight
   line (the camera may be tilted) is fitted to the columns away from the
   berries' meniscus bands (``MENISCUS_REACH`` capillary lengths beyond each
   berry, half that where too few columns remain) and the walls, with
   iterative 3-sigma clipping; where berries crowd the surface, to the
   columns farthest from them, their menisci's rise there a doubt of the
   level (:func:`crowded_columns`). A ``waterline``
   marked in scene.yaml takes the place of the strongest step: the line is
   fitted in the rows around the marked one.
2. **Berries.** Above the waterline the berries stand out on the
   shading-invariant redness 64 (Cr - Cb) / (Y + 16); levels are estimated
   from the image (median and MAD of the air, median of the strongly red
   pixels) and each connected region above half way is one berry.
3. **Outline.** Rays from a first circle (algebraic fit to the region's
   boundary) cross the outline; along each ray the RGB samples are projected
   onto the berry-minus-outside colour of that ray and the half-way crossing
   is the edge (sub-pixel, again exact for a symmetric blur). Edge points
   whose outside is not air (the meniscus climbing the berry, a band at the
   tank wall; judged against the air and water colours of the point's own
   column, where those differ beyond the air's own scatter outside the
   outline, ``AIR_WATER_SCATTER``), and all points up to the highest of them that rise from the
   level without ``DRY_RUN_POINTS`` points in a row seen against the air
   (within 2 capillary lengths of the waterline; :func:`_wet_top`) or at
   least ``MIN_BAND_PX`` above it, are left out: the meniscus band; so are the points below where the red region ends
   above the level (a band in front of the berry hides it there) and those
   farther than ``EDGE_REGION_PX`` from the region (the band's own top edge
   beside a short cap, a neighbour). A geometric circle fit (orthogonal distances,
   Gauss-Newton, :func:`pipeline._shared.numerics.circle_fit`, started from
   the algebraic fit, stray points beyond 4 robust sigmas clipped) gives
   the centre and R with their covariance (scaled by the residual scatter,
   inflated for correlated neighbours); rays and fit are repeated from the
   new circle until it moves less than 0.01 px. A thin cap constrains R by
   its curvature alone (``thin_cap`` when R is known to worse than
   ``R_WARN_REL``).
4. **Cap height.** h = R - d, d the signed distance of the centre below the
   waterline, measured perpendicular to it; h/R and its (statistical) error
   propagate the circle covariance and the waterline's error at the berry,
   with the convexity of h/R in a poorly known R (:func:`convex_excess`). The
   berry's bottom seen through the water (:func:`submerged_bottom`, found
   without the circle, against the water of the clean columns that show no
   red below the level, :func:`submerged_red_regions`: a neighbour whose cap
   the surface band hides has no region above it) gives the vertical semi-axis, which h/R is in wherever
   it is seen; else the circle's R carries the berry's shape (``SHAPE_REL``). To h the outline's common
   shift at the cap's top adds :func:`edge_shift_px` (the circle fit's own rms residual: this picture's
   noise, compression and skin), and the level's error carries the edge error common to the clean columns,
   through the fitted slope at a berry far from them (:meth:`Waterline.edge_err`). The variance's parts are
   kept by source (``BerryFit.terms``, :data:`BUDGET_TERMS`; ``benchmarks/float_error_budget.py`` prints them).
   The level at each berry is checked against where the surface cuts the berry seen through the water
   (:func:`submerged_top`, :func:`_level_at_berry`): with the camera below the surface that cut is the level
   at the berry; one far below the waterline found shows a band whose lower edge it missed
   (:func:`missed_band_px`).

5. **Contact angle.** On the first frame, the water's top above the level in
   the columns beside each berry (clear of the others) is its raised
   meniscus, fitted with the Young-Laplace profile for the contact angle
   (:mod:`pipeline.kinds.float.contact`; NaN with the reason where none is seen).

A video of berries at rest is measured on at most ``MAX_VIDEO_FRAMES``
evenly spaced frames; berries are matched to the first frame's by x.
Output columns (one row per berry and frame): ``frame, t_s, berry, x_px,
y_px, radius_px, radius_err_px, h_px, h_over_R, h_over_R_err, waterline_y_px,
waterline_err_px, waterline_slope, n_points, arc_deg, band_px, rms_px,
cut_by_edge, thin_cap, radius_vertical_px, radius_vertical_err_px (the vertical semi-axis where h/R is in it,
else NaN), surface_band_px, contact_angle_deg,
contact_angle_err_deg, contact_angle_scale_deg (theta's change per unit relative change of the scale, which
sets the capillary length in px; NaN without a measured angle), contact_angle_note, meniscus_cover_px``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
import pandas as pd
from scipy import ndimage
from tqdm import tqdm

from models import water
from models.constants import CONTACT_ANGLE_DEG, CONTACT_ANGLE_ERR_DEG
from models.floating import STANDARD_GRAVITY
from pipeline._shared.numerics import (
    autocorrelation_inflation,
    circle_fit,
    kasa_circle,
    redness,
    robust_sigma,
)
from pipeline.core.detections import Detections
from pipeline.core.errors import CranberryError
from pipeline.core.media import Media
from pipeline.core.scene import Scene
from pipeline.kinds.float import contact

#: columns within this many capillary lengths of a berry's outline are kept out of the waterline fit
MENISCUS_REACH = 4.0
#: columns at each side of the image kept out of the waterline fit (walls, vignetting), fraction of the width
WALL_FRACTION = 0.02
#: minimal air/water contrast of the row medians (8-bit levels) for a waterline
MIN_WATER_CONTRAST = 10.0
#: half-width of the per-column step window (px) and of the level windows beside it
STEP_HALF = 6
LEVEL_WIDTH = 6
#: a step must hold for most of this many rows (px) past it; a thin line across the backdrop does not
PERSIST_ROWS = 2 * STEP_HALF + 1
#: a step of a colour distance map must exceed its noise floor by this many robust sigmas
STEP_SIGMAS = 5.0
#: and be at least this large (RGB levels): lossy codecs (JPEG, video) quantise the colour of flat areas block by
#: block, leaving steps between blocks that no pixel noise reveals (3 levels in the clear water of the
#: ray-traced JPEG floor seeds 60000+, 0.4 of its 7.5-level contrast with the backdrop; 3.5 and 4 measured alike
#: there, 6 missed a true water end 6.5 levels deep)
CODEC_LEVELS = 4.0
#: fewest columns clear of every berry's meniscus reach, hidden caps' too, to fit the waterline to (crowded berries)
MIN_CLEAN_COLUMNS = 20
#: crowded berries (fewer clean columns than that at half the reach): the waterline is fitted to the
#: MIN_CLEAN_COLUMNS columns farthest from every berry if those lie at least CROWD_MIN_REACH capillary lengths
#: from the nearest, the neighbours' raised menisci there a doubt of the level (:func:`crowded_columns`)
CROWD_MIN_REACH = 1.0
#: a line between air and water at most this thick (px) is the surface seen edge-on (level at its centre)
THIN_LINE_PX = 4.0
#: smallest band above the waterline left out of the circle fit: max(px, fraction of R)
MIN_BAND_PX, MIN_BAND_R = 1.5, 0.03
#: a meniscus rises at most 2 capillary lengths (the 2-D limit sqrt(2 (1 - cos psi))): water seen higher is not one
MENISCUS_MAX_L = 2.0
#: the meniscus band seen at a berry ends at this many outline points in a row (in order of height) whose
#: outside is air
DRY_RUN_POINTS = 4
#: margin above the highest meniscus point seen at a berry (px)
BAND_MARGIN_PX = 2.0
#: how the reason starts for a region that is something else (a ruler, a wall): listed in the measurement's
#: ``regions_left_out``, not a warning (a berry that could not be measured is one)
NOT_A_BERRY = "not a berry"
#: a red region less than PALE_REL of the way from the air's redness to the reddest region's (medians), its red
#: over green under GREY_REL of that region's, is something grey or beige (:func:`grey_region`)
PALE_REL, GREY_REL = 0.35, 0.06
#: what stands out from the air's redness by this many robust standard deviations is kept out of the
#: waterline's clean columns (:func:`faint_regions`)
FAINT_SIGMA = 6.0
#: half-length of each ray across the outline (px) and its sampling step
RAY_HALF, RAY_STEP = 7.0, 0.25
#: fewest edge points for a circle fit
MIN_POINTS = 8
#: a berry whose R is known to worse than this relative error gets a warning
R_WARN_REL = 0.05
#: rays within this angle of straight up see the air above a berry (its local air colour), degrees
TOP_AIR_DEG = 40.0
#: air and water colours closer than this many times the air's own scatter outside a berry's outline cannot
#: be told apart there (a white backdrop over clear water, a phone's tone curve and vignetting)
AIR_WATER_SCATTER = 4.0
#: level uncertainty, as a fraction of the surface band's height, when the camera is above or below the surface
OFF_LEVEL_ERR_BAND = 0.25
#: the tallest band (capillary lengths) that a camera level with the surface sees between air and water (the
#: glass meniscus): set on the ray-traced floor seeds 60000+ (0.74-1.07 with the camera level, 1.36-1.47 with it
#: 1 cm below, where a band under sqrt(2) capillary lengths left the level 2.9 px off, h/R z +3.6)
LEVEL_BAND_MAX_L = 1.1
#: red seen this far (px) below the waterline is a berry through the water (the blurred surface lies above it)
SUBMERGED_GAP_PX = 2.0
#: the least colour contrast (RGB levels) of the submerged berry over the water below it
MIN_SUBMERGED_CONTRAST = 20.0
#: the submerged bottom: columns within this fraction of the visible cap's half-width (at most R) of the centre;
#: a berry's vertical semi-axis (used for h/R when its bottom is seen) differing from the circle's R by more
#: than OBLONG_REL makes it oblong (a warning)
BOTTOM_COLUMNS_R = 0.25
#: the submerged berry's colour: rows (px) just below the level; the water's beside it: this many clean columns
BERRY_ROWS_PX = 4
BESIDE_COLUMNS = 20
#: a berry's cap top is its red region's top: a circle whose top lies farther off (px, or fraction of R) is
#: fitted to something else, or to too short an arc
TOP_MATCH_PX, TOP_MATCH_R = 3.0, 0.15
#: edge points farther than this (px) from the berry's red region lie on something else (the top of the
#: surface band beside a short cap, a neighbour)
EDGE_REGION_PX = 2.5
OBLONG_REL = 0.02
#: beyond this relative difference the "bottom" found is not the berry's (hidden by the water, or another object)
OBLONG_MAX = 0.12
#: central columns' bottoms may spread this much (px) beyond the circle's own curvature
BOTTOM_SPREAD_PX = 1.0
#: uncertainty of the submerged bottom: half a pixel of edge, and the flat front wall's magnification of the
#: submerged part about the optical axis (1-2 %: apparent depth D (1 - 1/n) of a berry D behind the glass, seen
#: from L = 0.4-0.8 m), as a fraction of the bottom's depth below the level
BOTTOM_EDGE_PX = 0.5
BOTTOM_MAG_REL = 0.02
#: the same with the camera above or below the surface (:func:`camera_off_level`): the optical axis, about
#: which the wall magnifies, then lies off the level by an unknown height (set on the ray-traced floor seeds
#: 60000+: vertical semi-axes 1.8-2.5 % large 2 cm above)
BOTTOM_MAG_REL_OFF_LEVEL = 0.05
#: where the bottom is not seen, the cap's circle stands for the vertical semi-axis: a berry's shape (oblong
#: by a few %) leaves this relative uncertainty in R (set on the ray-traced floor seeds 60000+)
SHAPE_REL = 0.05
#: a common shift (px) of the outline points above the meniscus band, which a short arc turns into a large
#: error of its circle's R: sigma_R = R * EDGE_SYST_PX / s_arc, s_arc = R (1 - cos(arc / 2)) the arc's own
#: sagitta, in full below ARC_FULL_DEG and fading to nothing at ARC_NONE_DEG (:func:`_short_arc_r_err`)
EDGE_SYST_PX = 0.6
#: the outline's common shift at the cap's top (px, in h: :func:`edge_shift_px`), from the picture's own
#: evidence: EDGE_SHIFT_RMS times the circle fit's rms residual, in quadrature with EDGE_SHIFT_MIN_PX (h-floatsyn's
#: values: the factor set on the synthetic floor seeds 30000-30039, where on the berries whose arc passes 180 deg
#: h is mostly within 2 rms residuals; the least shift 0.1 px after four tall caps of clean synthetic pictures
#: came out 0.13-0.17 px high at rms residual 0.03 px)
EDGE_SHIFT_RMS = 1.0
EDGE_SHIFT_MIN_PX = 0.1
#: the submerged bottom lies at least this many R below the level (else it is the waterline's edge)
MIN_BOTTOM_DEPTH_R = 0.2
#: the submerged berry's top (:func:`submerged_top`): the surface cuts the berry seen through the front glass
#: along a straight line, the front waterline with the camera level or above the surface, the level at the
#: berry itself with it below (total internal reflection hides what lies above). Its redness contrast over the
#: band above it at least MIN_BODY_REDNESS, in at least TOP_MIN_COLUMNS central columns whose tops spread by at
#: most TOP_SPREAD_PX (a straight cut), below at least TOP_GAP_ROWS rows of no red
MIN_BODY_REDNESS = 8.0
TOP_MIN_COLUMNS = 3
TOP_SPREAD_PX = 2.0
TOP_GAP_ROWS = 2
GAP_LIKE_BESIDE = 0.25
#: a floating berry's red region reaches down to the surface band, or to a meniscus (at most sqrt(2) capillary
#: lengths up a berry or the glass): one ending more than HIDDEN_MAX times the taller of the two above the
#: waterline is something else red above the water (a ruler or label turned red by a warm white balance)
HIDDEN_MAX = 1.5
#: a submerged top more than BODY_ABOVE_PX above the waterline found: the camera is below the surface and the
#: top is the level at the berry, within hypot(TOP_EDGE_PX, TOP_OFFSET_REL x its height above the waterline)
#: (the front half of the berry's contact line and the glass's magnification about the optical axis both
#: project off the level in proportion to the camera's angle below the surface, as that height does; set on
#: the ray-traced floor seeds 60000+: tops 1.8 px above to 0.6 px below the level at heights 2-5 px)
BODY_ABOVE_PX = 1.5
#: ... and at most this fraction of the surface band above it (the level at any berry lies within the band, the
#: waterline found near its lower edge: 2-5 px of 20-22 px bands on the ray-traced seeds); farther is no berry's
BODY_ABOVE_MAX_BAND = 0.5
TOP_EDGE_PX, TOP_OFFSET_REL = 0.5, 0.3
#: a submerged top more than BODY_BELOW_L capillary lengths (at least BODY_BELOW_MIN_PX) below the waterline
#: found: that waterline is the top of a band whose lower edge was missed (a camera above the surface, whose
#: front waterline cuts the berry there; with the camera level the top lies 0-3 px below it on the ray-traced
#: seeds); the level is taken at the top, uncertain by OFF_LEVEL_ERR_BAND of the band down to it
BODY_BELOW_L, BODY_BELOW_MIN_PX = 0.3, 4.0
CUT_NOTE = "its level taken where the surface cuts it seen through the water, "
MISSED_NOTE = "the surface is seen as a band down to there (camera above the surface?)"
SQRT2 = math.sqrt(2.0)
ARC_FULL_DEG, ARC_NONE_DEG = 60.0, 180.0
#: the sources of a berry's h/R variance (:class:`BerryFit` ``terms``): the outline points' scatter (circle fit),
#: the level's error, the outline's common shift at the top (in h) and through a short arc's R
#: (:func:`_short_arc_r_err`), the submerged bottom's edge and the wall's magnification, the berry's shape
#: (circle and vertical semi-axis apart beyond their errors, or SHAPE_REL where the bottom is unseen) and
#: h/R's convexity in R
BUDGET_TERMS = ("outline", "level", "edge_shift", "short_arc", "bottom_edge", "bottom_mag", "shape", "convex")
#: a longer video is measured on this many frames, evenly spaced (berries at rest: more adds nothing)
MAX_VIDEO_FRAMES = 30
#: the edge error common to the waterline's clean columns (px, :meth:`Waterline.edge_err`):
#: hypot(LEVEL_EDGE_MIN_PX, LEVEL_EDGE_BAND x the surface band's height). A level camera's band is the glass
#: meniscus, whose foot lies on the front glass, in front of the berries: where it projects against the level
#: at the berries depends on the camera's height (a millimetre above or below), on what is seen through the
#: meniscus (clear or dyed water) and varies slowly along the glass (as OFF_LEVEL_ERR_BAND, for a camera surely
#: off level, takes a quarter of the band). Set by benchmarks/float_error_budget.py's level_off_px (the
#: fitted level against the truth's at each berry) over the levers sqrt(1 + ((x - x_mean) / x_sd)^2): on the
#: synthetic floor seeds 30000-30039 (bands under 3.5 px; 126 berries) its rms 0.039 px (largest 0.095); on
#: the ray-traced floor seeds 60000-60017 with the camera level (bands 15-16 px, 28 berries) 0.153 px
#: (largest 0.32): the band's lower edge lies 0.12-0.18 px below the level at the berries in dyed water,
#: 0.3-0.45 px in clear water, where it also rises by 0.1-0.2 px along a short span of clean columns (60013,
#: 60015, 60017: up to 0.8 px off 100 px beyond them)
LEVEL_EDGE_MIN_PX = 0.04
LEVEL_EDGE_BAND = 0.0094
#: largest tilt of 'up' from the image vertical that the waterline fit absorbs (degrees)
MAX_UP_TILT_DEG = 10.0
#: largest slope of the fitted waterline from the horizontal that 'up' gives (degrees): a camera rolled by
#: more states it in 'up'
MAX_LEVEL_TILT_DEG = 5.0


@dataclass
class Waterline:
    """The undisturbed water level y = c0 + c1 x (pixels) with the covariance of (c0, c1)."""

    c0: float
    c1: float
    cov: np.ndarray
    n_columns: int
    air_rgb: np.ndarray  # per image column (W x 3): light is uneven along the surface
    water_rgb: np.ndarray
    surface_band_px: float  # median height of the band between air and water in the clean columns
    x_mean: float  # mean and standard deviation of the columns the line is fitted to (px)
    x_sd: float
    crowd_px: float = 0.0  # the neighbours' menisci's doubt of the level (px) where the berries crowd the surface

    def y(self, x):
        return self.c0 + self.c1 * np.asarray(x, dtype=float)

    def err(self, x: float) -> float:
        """The level's error at column ``x`` (px): the fit's, in quadrature with :meth:`edge_err` and, among
        crowded berries, ``crowd_px`` (:func:`crowded_columns`)."""
        g = np.array([1.0, x])
        return float(math.hypot(math.sqrt(max(g @ self.cov @ g, 0.0)), self.edge_err(x), self.crowd_px))

    def edge_err(self, x: float) -> float:
        """The columns' common edge error's part of the level's error at column ``x`` (px):
        sigma_e sqrt(1 + ((x - x_mean) / x_sd)^2), sigma_e = hypot(LEVEL_EDGE_MIN_PX, LEVEL_EDGE_BAND band).

        Where the band's lower edge lies against the undisturbed level at the berries is the same
        unknown for all the clean columns, and varies slowly along them (what is seen through the glass
        meniscus, the berries' distance behind its foot, a camera a millimetre above the surface): as if
        the clean columns measured the level at their mean and its slope over their spread once each,
        both with that error, which a berry far from the clean columns meets through the slope.
        """
        lever = (x - self.x_mean) / self.x_sd if self.x_sd > 0 else 0.0
        return level_edge_px(self.surface_band_px) * math.sqrt(1.0 + lever**2)


def level_edge_px(band_px: float) -> float:
    """The edge error common to the waterline's clean columns (px) with a surface band ``band_px`` tall:
    hypot(LEVEL_EDGE_MIN_PX, LEVEL_EDGE_BAND max(band_px, 0))."""
    return math.hypot(LEVEL_EDGE_MIN_PX, LEVEL_EDGE_BAND * max(band_px, 0.0))


def capillary_length_px(scene: Scene) -> float:
    """sqrt(sigma / (rho_f g)) at the scene's water temperature, in pixels."""
    t = scene.water_temperature_c
    return math.sqrt(float(water.surface_tension(t)) / (float(water.density(t)) * STANDARD_GRAVITY)) * scene.px_per_m


def _noise_sigma(gray: np.ndarray) -> float:
    """Robust per-pixel noise: robust sigma of horizontal differences / sqrt(2)."""
    return robust_sigma(np.diff(gray, axis=1)) / math.sqrt(2.0) + 1e-3


def _coarse_level(img: np.ndarray, where) -> int:
    """Row of the strongest colour step of the row medians."""
    h = img.shape[0]
    med = np.median(img, axis=1)  # H x 3
    k = max(3, h // 50)
    c = np.vstack([np.zeros((1, 3)), np.cumsum(med, axis=0)])
    ys = np.arange(k, h - k)
    above = (c[ys] - c[ys - k]) / k
    below = (c[ys + k] - c[ys]) / k
    step = np.linalg.norm(below - above, axis=1)
    if step.size == 0:
        raise CranberryError("image too small to find a waterline", where)
    i = int(np.argmax(step))
    y0 = int(ys[i])
    if step[i] < MIN_WATER_CONTRAST:
        raise CranberryError(
            f"no waterline found (strongest horizontal colour step {step[i]:.1f} levels; "
            "is the water surface in view, seen from the side?)",
            where,
        )
    return y0


def _step_edges(m: np.ndarray, from_top: bool, threshold) -> np.ndarray:
    """Sub-pixel row (per column) where the distance map ``m`` first steps up, seen from the top or bottom.

    The step is the first place, coming from that side, where m >= ``threshold``
    for two rows running and for most (over half) of the ``PERSIST_ROWS`` rows
    from there: a step to the far side persists, a thin line across the
    backdrop (a tile joint, a grid line) returns to the near level. Its
    position is the half-way crossing, interpolated
    linearly, between the near level ``l0`` (median of ``LEVEL_WIDTH`` rows
    before the window) and the far level ``l1`` (median of the three rows
    past the first one over the threshold: the far side, or a thin line on
    it). The half-way point of a symmetrically blurred step is its true
    position.
    NaN where no step is found.
    """
    m = m if from_top else m[::-1]
    n_rows, n_cols = m.shape
    high = m >= threshold  # threshold: a number or one per column
    c = np.vstack([np.zeros((1, n_cols)), np.cumsum(high, axis=0)])
    ahead = np.zeros(high.shape, bool)
    n_ahead = n_rows - PERSIST_ROWS + 1
    if n_ahead > 0:
        ahead[:n_ahead] = (c[PERSIST_ROWS:] - c[:n_ahead]) > 0.5 * PERSIST_ROWS
    run = high[:-1] & high[1:] & ahead[:-1]
    has = run.any(axis=0)
    first = np.argmax(run, axis=0)
    ok = has & (first - STEP_HALF - LEVEL_WIDTH >= 0) & (first + STEP_HALF < n_rows) & (first + 4 <= n_rows)
    out = np.full(n_cols, np.nan)
    cols = np.flatnonzero(ok)
    if cols.size:
        near = first[cols] - STEP_HALF
        l0 = np.median(m[near[None, :] - 1 - np.arange(LEVEL_WIDTH)[:, None], cols[None, :]], axis=0)
        rows = near[None, :] + np.arange(2 * STEP_HALF + 1)[:, None]
        win = m[rows, cols[None, :]]
        l1 = np.median(m[first[cols][None, :] + 1 + np.arange(3)[:, None], cols[None, :]], axis=0)
        half = 0.5 * (l0 + l1)
        above = win >= half[None, :]
        j = np.argmax(above, axis=0)  # first sample at or above half way
        good = (l1 - l0 > 0.5 * np.broadcast_to(threshold, (n_cols,))[cols]) & (j > 0)
        j = np.maximum(j, 1)
        lo_v = win[j - 1, np.arange(cols.size)]
        hi_v = win[j, np.arange(cols.size)]
        frac = (half - lo_v) / np.where(hi_v > lo_v, hi_v - lo_v, 1.0)
        out[cols[good]] = (near + j - 1 + frac)[good]
    return out if from_top else (n_rows - 1) - out


def _above_floor(m: np.ndarray, ref_rows: slice) -> tuple[np.ndarray, np.ndarray]:
    """``m`` minus its per-column noise floor, and the floor's spread (robust sigma), from ``ref_rows``.

    A colour distance |c - c_ref| is the norm of the noise vector where the
    colour is c_ref: positive, about sqrt(3) sigma / |air - water| on average,
    so a fixed step threshold would sit in the noise of a dim or low-contrast
    waterline; measured from the floor, with ``STEP_SIGMAS`` spreads, it does not.
    """
    ref = m[ref_rows]
    return m - np.median(ref, axis=0)[None, :], robust_sigma(ref, axis=0)


def _along_surface(m: np.ndarray) -> np.ndarray:
    """A 5-column running mean along the (nearly level) surface only (float32)."""
    return cv2.blur(m.astype(np.float32), (5, 1))


def _column_edges(
    img_band: np.ndarray, air: np.ndarray, wat: np.ndarray, air_rows: slice, water_rows: slice
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sub-pixel undisturbed water level per column of an RGB band of rows around it (NaN where none),
    the thickness e_water - e_air of the band between air and water per column (px), and e_air.

    ``air`` and ``wat`` are per-column colours (W x 3; light is uneven), taken
    from the band's rows ``air_rows`` and ``water_rows``. With
    D_a, D_w the colour distances to the air and to the water in units
    of |air - water| (linear in the mixing fraction across a blurred edge),
    above their noise floors (:func:`_above_floor`; a step must also reach
    ``CODEC_LEVELS`` levels, which a codec's blocks of clear water do not),
    the air ends at e_air (first step of D_a from the top) and the water
    begins at e_water (first step of D_w from the bottom). Without a band
    between them both are the step. A thin line between them (at most
    ``THIN_LINE_PX``: the surface seen edge-on) stands for the level at its
    centre; a wider band is the meniscus climbing the tank wall, above the
    undisturbed level, which is then its lower edge e_water.
    """
    # (a column whose air and water look alike has no edge: its steps, in units of a vanishing contrast, never
    # reach the codec's)
    scale = np.maximum(np.linalg.norm(air - wat, axis=-1), 1e-6)[None, :]
    codec = CODEC_LEVELS / scale[0]
    d_air = np.linalg.norm(img_band - air[None], axis=-1) / scale
    d_water = np.linalg.norm(img_band - wat[None], axis=-1) / scale
    m_air, s_air = _above_floor(_along_surface(d_air), air_rows)
    m_water, s_water = _above_floor(_along_surface(d_water), water_rows)
    e_air = _step_edges(m_air, from_top=True, threshold=np.maximum(np.maximum(0.5, STEP_SIGMAS * s_air), codec))
    # a band at the wall may look much like water: any clear change of colour ends the water
    e_water = _step_edges(m_water, from_top=False, threshold=np.maximum(np.maximum(0.25, STEP_SIGMAS * s_water), codec))
    both = np.isfinite(e_air) & np.isfinite(e_water)
    if not both.any():
        return np.full(img_band.shape[1], np.nan), np.full(img_band.shape[1], np.nan), e_air
    thickness = float(np.median(e_water[both] - e_air[both]))
    return (0.5 * (e_air + e_water) if thickness <= THIN_LINE_PX else e_water), e_water - e_air, e_air


def _robust_line(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Line fit y = c0 + c1 x with iterative 3-sigma clipping; (coef, cov, kept mask).

    The first fit keeps the points near the median level (within 3 MAD, at
    least 1 px, plus a tilt allowance of 2 % of the width), so that even
    many outliers (berry tops, meniscus bumps) cannot drag it.
    """
    keep = np.isfinite(y)
    med = np.median(y[keep])
    keep &= np.abs(y - med) < max(3.0 * 1.4826 * np.median(np.abs(y[keep] - med)), 1.0) + 0.02 * (x.max() - x.min())
    coef = np.array([np.nanmedian(y), 0.0])
    for _ in range(8):
        if keep.sum() < 3:
            break
        a = np.column_stack([np.ones(keep.sum()), x[keep]])
        coef, *_ = np.linalg.lstsq(a, y[keep], rcond=None)
        res = y - (coef[0] + coef[1] * x)
        scale = 1.4826 * np.median(np.abs(res[keep])) + 1e-3
        new = np.isfinite(y) & (np.abs(res) < max(3.0 * scale, 0.3))
        if np.array_equal(new, keep):
            break
        keep = new
    a = np.column_stack([np.ones(keep.sum()), x[keep]])
    res = y[keep] - a @ coef
    dof = max(int(keep.sum()) - 2, 1)
    cov = np.linalg.pinv(a.T @ a) * float(res @ res) / dof
    return coef, cov, keep


def _column_colours(rows: np.ndarray, clean: np.ndarray) -> np.ndarray:
    """Per-column colour (W x 3) of an RGB strip of rows, from the ``clean`` columns only.

    Elsewhere (the berries and their meniscus reach, the walls) the strip shows
    the berry, in the air and through the water, or the wall, not the air or
    the water. The clean columns' medians are smoothed along the surface by a
    15-column running median taken in their own order (it reaches across a
    gap, so a few odd columns beside one cannot set its colour), and the gaps
    are interpolated linearly per channel, as light varies smoothly along the
    surface.
    """
    x = np.arange(rows.shape[1])
    col = ndimage.median_filter(np.median(rows[:, clean], axis=0), size=(15, 1), mode="nearest")
    return np.stack([np.interp(x, x[clean], col[:, c]) for c in range(3)], axis=1)


def find_waterline(
    img: np.ndarray, exclude: np.ndarray | None, where, level: float | None = None
) -> tuple[Waterline, np.ndarray, np.ndarray]:
    """The undisturbed waterline (columns with ``exclude`` True left out), the per-column edges and the
    per-column top of the water seen from the air (rows, NaN where none: a meniscus raised beside a berry).

    ``level`` (px), the row of a waterline marked by hand, replaces the search
    for the strongest colour step: the line is then fitted around it.
    """
    h, w = img.shape[:2]
    if level is None:
        y0 = _coarse_level(img, where)
    elif 0 <= level < h:
        y0 = int(round(level))
    else:
        raise CranberryError("the marked 'waterline' lies outside the picture (or 'roi')", where)
    band = max(40, h // 8)
    y_lo, y_hi = max(y0 - band, 0), min(y0 + band, h)
    clean = np.ones(w, bool)
    wall = max(1, int(WALL_FRACTION * w))
    clean[:wall] = clean[-wall:] = False
    if exclude is not None:
        clean &= ~exclude
    if clean.sum() < 10:
        raise CranberryError(
            f"no waterline found: only {int(clean.sum())} image columns show water away from the berries and walls",
            where,
        )
    # per-column air and water colours from the ends of the band
    gap = band // 2
    air_rows, water_rows = slice(0, max(y0 - gap - y_lo, 1)), slice(min(y0 + gap, y_hi - 1) - y_lo, None)
    col_air = _column_colours(img[y_lo:y_hi][air_rows], clean)
    col_wat = _column_colours(img[y_lo:y_hi][water_rows], clean)
    edges, thickness, top = _column_edges(img[y_lo:y_hi], col_air, col_wat, air_rows, water_rows)
    edges, top = edges + y_lo, top + y_lo
    x = np.arange(w, dtype=float)
    use = clean & np.isfinite(edges)
    if use.sum() < 10:
        raise CranberryError(
            f"no waterline found: only {int(use.sum())} image columns show level water away from the berries and walls",
            where,
        )
    coef, cov, keep = _robust_line(x[use], edges[use])
    # neighbouring columns share the 5-column smoothing: inflate for it
    band = thickness[use & np.isfinite(thickness)]
    fitted = x[use][keep]
    line = Waterline(
        float(coef[0]),
        float(coef[1]),
        cov * 5.0,
        int(keep.sum()),
        col_air,
        col_wat,
        float(np.median(band)) if band.size else 0.0,
        float(fitted.mean()) if fitted.size else 0.0,
        float(fitted.std()) if fitted.size else 0.0,
    )
    return line, edges, top


def _redness_map(img: np.ndarray) -> np.ndarray:
    """The shading-invariant redness 64 (Cr - Cb) / (Y + 16) of an RGB image, 3 x 3 box-smoothed (float32)."""
    ycc = cv2.cvtColor(np.clip(img, 0, 255).astype(np.float32), cv2.COLOR_RGB2YCrCb)
    return cv2.blur(redness(ycc[..., 0], ycc[..., 1], ycc[..., 2]), (3, 3))


@dataclass(frozen=True)
class Zone:
    """A part of the picture (boolean ``mask``: the air above the waterline, or the water below it) and the
    levels of the redness map there: its median ``bg`` and robust standard deviation plus half a level
    ``sigma`` (:func:`zone_levels`), taken once per frame for every test against them."""

    mask: np.ndarray
    bg: float
    sigma: float


def zone_levels(q: np.ndarray, mask: np.ndarray) -> Zone:
    """The :class:`Zone` of ``mask`` in the redness map ``q``."""
    return Zone(mask, float(np.median(q[mask])), robust_sigma(q[mask]) + 0.5)


def _red_regions(q: np.ndarray, zone: Zone, min_area: int) -> list[np.ndarray] | None:
    """Boolean masks of the red regions of ``zone`` of the redness map ``q``, left to right; None where
    nothing red stands out.

    Levels from the zone itself: its median (the air, or the water) and robust
    sigma; strongly red pixels stand out by max(10 sigma, 8); each connected
    region of the zone above half way from the median to the strongly red
    pixels' median is one region (holes filled: a specular highlight is not
    red) if it has ``min_area`` pixels.
    """
    bg, sigma = zone.bg, zone.sigma
    strong = zone.mask & (q > bg + max(10.0 * sigma, 8.0))
    if strong.sum() < min_area:
        return None
    interior = float(np.median(q[strong]))
    labels, _ = ndimage.label(zone.mask & (q > bg + 0.5 * (interior - bg)))
    regions = []
    for i, sl in enumerate(ndimage.find_objects(labels), start=1):
        if sl is None:
            continue
        region = ndimage.binary_fill_holes(labels == i)
        if region.sum() >= min_area:
            regions.append(region)
    regions.sort(key=lambda r: float(np.mean(np.nonzero(r)[1])))
    return regions


def air_above(q: np.ndarray, line: Waterline, where) -> Zone:
    """The :class:`Zone` of the pixels more than a pixel above the waterline ``line`` in the redness map ``q``;
    a one-line error naming ``where`` if fewer than 100 are."""
    yy, xx = np.mgrid[0 : q.shape[0], 0 : q.shape[1]]
    above = yy < line.y(xx) - 1.0
    if above.sum() < 100:
        raise CranberryError("the waterline is at the top of the image: no air above it to see berries in", where)
    return zone_levels(q, above)


def find_berry_regions(
    img: np.ndarray, q: np.ndarray, air: Zone, min_area: int, where
) -> tuple[list[np.ndarray], list[str | None]]:
    """Boolean masks of the red regions of the air above the waterline (``air``: :func:`air_above`; one per
    berry) of the redness map ``q`` (:func:`_redness_map`) of the RGB picture ``img``, left to right, and per
    region why it is no berry (:func:`grey_region`) or None."""
    regions = _red_regions(q, air, min_area)
    if regions is None:
        raise CranberryError("no berry found above the waterline (nothing red stands out from the air)", where)
    if not regions:
        raise CranberryError("no berry found above the waterline (red regions too small)", where)
    bg = air.bg
    reds = [float(np.median(q[r])) for r in regions]
    reddest = int(np.argmax(reds))
    warm = [_warmth(img[r]) for r in regions]
    return regions, [grey_region(red, bg, reds[reddest], wm, warm[reddest]) for red, wm in zip(reds, warm)]


def _warmth(rgb: np.ndarray) -> float:
    """Median (R - G) / (R + G + B) of an N x 3 array of RGB pixels: 0 for grey, beige or yellow, ~0.35 for a
    cranberry's red."""
    rgb = rgb.astype(np.float32)
    return float(np.median((rgb[:, 0] - rgb[:, 1]) / (rgb.sum(axis=1) + 1.0)))


def grey_region(red: float, bg: float, reddest: float, warm: float, warmest: float) -> str | None:
    """Why a red region is no berry, or None: its median redness ``red`` lies less than PALE_REL of the way
    from the air's ``bg`` to the reddest region's ``reddest``, and its red over green (:func:`_warmth`)
    ``warm`` is under GREY_REL of that region's ``warmest``.

    The regions are what stands out half way from the air to the median of the strongly red pixels
    (:func:`_red_regions`); a beige ruler or label barely redder than the air, large enough to be most of
    those pixels, pulls that median, and the threshold, down to itself (ray-traced 50017, 50305, 50410: a
    ruler's lower end at the waterline, redness 5 against the air's -3 and the berries' 37, red over green
    -0.003 against 0.36, measured as a berry; the rulers were 89 % of the regions' pixels there). A cap only
    a few pixels tall is pale too (blurred into the air: redness 5-11, 27-34 % of the way, on 50012, 50200,
    50206, 50301, 50421) but still red, not grey (red over green 0.046-0.080)."""
    frac = (red - bg) / (reddest - bg) if reddest > bg else 1.0
    if frac >= PALE_REL or warm >= GREY_REL * warmest:
        return None
    return (
        f"{NOT_A_BERRY}: its redness ({red:.0f}) lies {100 * frac:.0f} % of the way from the air's ({bg:.0f}) to "
        f"the reddest region's ({reddest:.0f}), and its red over green ({warm:.3f}) is {100 * warm / warmest:.0f} % "
        f"of that region's: something grey or beige (a ruler, a label)"
    )


def faint_regions(q: np.ndarray, air: Zone, min_area: int) -> list[np.ndarray]:
    """Masks of what stands out from the air above the waterline (``air``: :func:`air_above`) by more than
    FAINT_SIGMA of its robust scatter in the redness map ``q`` (at least ``min_area`` px): beige rulers and labels that no red
    threshold takes for a region once a phone's warm balance has raised the air's redness (ray-traced
    50005, 50017, 60011 through the phone's look: rulers 9.6-10.4 against the air's 3.2, scatter 0.8-0.9).
    Only kept out of the waterline's clean columns, never fitted."""
    labels, _ = ndimage.label(air.mask & (q > air.bg + FAINT_SIGMA * air.sigma))
    sizes = np.bincount(labels.ravel())
    return [labels == i for i in np.flatnonzero(sizes >= min_area) if i > 0]


def submerged_red_regions(q: np.ndarray, line: Waterline, min_area: int) -> list[np.ndarray]:
    """Boolean masks of the red regions of the redness map ``q`` below the waterline (from SUBMERGED_GAP_PX
    under it): berries seen through the water, also those whose cap a surface band hides (no region above the
    level), left to right. Their columns show no clean water: their colour is no reference for the water
    beside another berry."""
    h, w = q.shape
    yy, xx = np.mgrid[0:h, 0:w]
    below = yy > line.y(xx) + SUBMERGED_GAP_PX
    if below.sum() < 100:
        return []
    return _red_regions(q, zone_levels(q, below), min_area) or []


def _edge_points(img, circle, line: Waterline, band_px: float, noise: float):
    """Sub-pixel outline points along rays from ``circle``: (x, y, outside-not-air, n_clipped) for the valid rays."""
    h, w = img.shape[:2]
    cx, cy, r = circle
    n_rays = max(int(2 * math.pi * r), 32)
    phi = np.linspace(-math.pi, math.pi, n_rays, endpoint=False)
    ux, uy = np.cos(phi), np.sin(phi)
    px, py = cx + r * ux, cy + r * uy
    up_ok = py < line.y(px) - band_px + 1.0  # candidate points above the band (final cut below)
    s = np.arange(-RAY_HALF, RAY_HALF + 1e-9, RAY_STEP)
    mx = (px[:, None] + s[None, :] * ux[:, None]).astype(np.float32)
    my = (py[:, None] + s[None, :] * uy[:, None]).astype(np.float32)
    inside = (mx.min(1) >= 0) & (my.min(1) >= 0) & (mx.max(1) <= w - 1) & (my.max(1) <= h - 1)
    ok = up_ok & inside
    if ok.sum() < MIN_POINTS:
        return None
    mx, my, ux, uy, px, py = mx[ok], my[ok], ux[ok], uy[ok], px[ok], py[ok]
    samples = np.stack([cv2.remap(img[..., c], mx, my, cv2.INTER_LINEAR) for c in range(3)], axis=-1)
    n_s = s.size
    centre = np.full(len(px), RAY_HALF)
    for _ in range(2):  # levels from fixed windows, then from windows beside the first crossing
        c_s = (centre - RAY_HALF)[:, None]  # current edge estimate, as s along the ray
        in_win = (s[None, :] >= c_s - 5.0) & (s[None, :] <= c_s - 2.0)
        out_win = (s[None, :] >= c_s + 2.0) & (s[None, :] <= c_s + 5.0)
        n_in = np.maximum(in_win.sum(1), 1)[:, None]
        n_out = np.maximum(out_win.sum(1), 1)[:, None]
        col_in = (samples * in_win[..., None]).sum(1) / n_in
        col_out = (samples * out_win[..., None]).sum(1) / n_out
        d = col_in - col_out
        dd = np.maximum((d * d).sum(1), 1e-6)
        prof = ((samples - col_out[:, None, :]) * d[:, None, :]).sum(-1) / dd[:, None]
        # crossing of 1/2 nearest to the current centre, from inside (1) to outside (0)
        hi = prof[:, :-1] >= 0.5
        lo = prof[:, 1:] < 0.5
        cross = hi & lo
        j_all = np.arange(n_s - 1)[None, :]
        dist = np.where(cross, np.abs(j_all * RAY_STEP - centre[:, None]), np.inf)
        j = np.argmin(dist, axis=1)
        found = np.isfinite(dist[np.arange(len(j)), j])
        p0, p1 = prof[np.arange(len(j)), j], prof[np.arange(len(j)), j + 1]
        frac = (p0 - 0.5) / np.where(p0 - p1 == 0, 1.0, p0 - p1)
        centre = np.where(found, (j + frac) * RAY_STEP, centre)
    contrast = np.sqrt(dd)
    good = found & (contrast > max(8.0 * noise, 15.0))
    sp = centre - RAY_HALF
    ex, ey = px + sp * ux, py + sp * uy
    # outside must be air: where it is water (the meniscus climbing the berry), a band at the tank wall
    # or the berry itself, the crossing is no outline
    # (compared with the air and water colours of the point's own column, and with the air seen above the
    # berry: the median outside of the rays within TOP_AIR_DEG of straight up, which the column colours
    # miss when an object beside the berry, e.g. a hanging ruler, sets them)
    col = np.clip(np.round(px).astype(int), 0, w - 1)
    air_c, water_c = line.air_rgb[col], line.water_rgb[col]
    to_air = np.linalg.norm(col_out - air_c, axis=1)
    top = good & (-uy > math.cos(math.radians(TOP_AIR_DEG)))
    # the air's own scatter outside the outline (noise, a codec's chroma, light falling off): the median distance
    # of the top rays' outsides from their median, else that of the pixel noise over the window
    scatter = math.sqrt(3.0) * noise
    if top.sum() >= 5:
        from_top = np.linalg.norm(col_out - np.median(col_out[top], axis=0), axis=1)
        to_air = np.minimum(to_air, from_top)
        scatter = max(scatter, float(np.median(from_top[top])))
    to_water = np.linalg.norm(col_out - water_c, axis=1)
    scale = np.linalg.norm(air_c - water_c, axis=1)
    # where air and water differ by less than AIR_WATER_SCATTER times that scatter, colour cannot tell them
    # apart: there an outside is no air where it differs from the air by half that many scatters (the glass
    # meniscus's band), or by half the outline's contrast
    told = scale > AIR_WATER_SCATTER * scatter
    wet = (
        (told & (to_air > to_water))
        | (to_air > 0.5 * np.maximum(scale, AIR_WATER_SCATTER * scatter))
        | (to_air > 0.5 * contrast)
    )
    return ex[good], ey[good], wet[good], int((~inside & up_ok).sum())


@dataclass
class BerryFit:
    x_px: float
    y_px: float
    radius_px: float
    radius_err_px: float
    h_px: float
    h_over_R: float
    h_over_R_err: float
    waterline_y_px: float
    waterline_err_px: float
    n_points: int
    arc_deg: float
    band_px: float
    rms_px: float
    cut_by_edge: bool
    thin_cap: bool
    radius_vertical_px: float  # the vertical semi-axis where its submerged bottom is seen (else NaN): half the
    # vertical extent, combined with the cap's circle within the berry's shape
    radius_vertical_err_px: float  # its error, the one h/R carries (NaN with it)
    terms: dict[str, float]  # h/R's variance by source (:data:`BUDGET_TERMS`), summing to h_over_R_err^2
    level: Level | None = None  # how the level at the berry was found (:func:`_level_at_berry`)


def camera_off_level(line: Waterline, ell_px: float) -> bool:
    """True when the band between air and water is taller than any wall meniscus: the camera is above or below the surface.

    Water climbs a vertical wall by at most sqrt(2) capillary lengths (a
    perfectly wetting wall, Young-Laplace); a taller band is the surface
    itself seen from above (its front and back edges) or from below (total
    internal reflection). The level at a berry behind the front glass then
    lies somewhere inside the band, not at its lower edge: its uncertainty
    becomes OFF_LEVEL_ERR_BAND of the band's height.
    """
    return line.surface_band_px > math.sqrt(2.0) * ell_px


def off_level_err_px(band_px: float, ell_px: float) -> float:
    """The level's uncertainty (px) from a surface band ``band_px`` tall: OFF_LEVEL_ERR_BAND of it where the
    camera is surely off level (taller than sqrt(2) capillary lengths ``ell_px``, :func:`camera_off_level`),
    none up to LEVEL_BAND_MAX_L ell (a level camera's glass meniscus) and rising linearly in between, where
    the band may be a wetting glass's meniscus or the surface seen from just above or below."""
    lo, hi = LEVEL_BAND_MAX_L * ell_px, math.sqrt(2.0) * ell_px
    return OFF_LEVEL_ERR_BAND * band_px * min(max((band_px - lo) / (hi - lo), 0.0), 1.0)


def _water_beside(strip: np.ndarray, cols: np.ndarray, clean: np.ndarray) -> np.ndarray | None:
    """Per row of an RGB ``strip`` of rows (rows x W x 3), the water's colour beside columns ``cols``: the
    median over the BESIDE_COLUMNS clean columns nearest to them on either side (light and depth vary the
    water's colour slowly); None without clean columns."""
    x = np.flatnonzero(clean)
    if x.size == 0:
        return None
    mid = 0.5 * (cols.min() + cols.max())
    near = x[np.argsort(np.abs(x - mid), kind="stable")[:BESIDE_COLUMNS]]
    return np.median(strip[:, near], axis=1)  # rows x 3


def submerged_bottom(img: np.ndarray, cx: float, half_width: float, y_line: float, clean: np.ndarray) -> float | None:
    """The lowest point of the berry seen through the water (y px), or None where the water hides it.

    Independent of the fitted circle (whose R a short arc leaves poorly known):
    in the columns within BOTTOM_COLUMNS_R of the visible cap's half-width
    ``half_width`` (at most R) of ``cx``, from just below the level
    ``y_line`` to the image's bottom, the colour distance D to the water
    beside the berry at the same row (:func:`_water_beside`, from the
    ``clean`` columns), in units of the submerged berry's contrast over it
    (the berry's colour: median of the central columns over BERRY_ROWS_PX
    just below the level), steps up where the berry ends, seen from below:
    the first persistent step from the image's bottom, at its half-way
    crossing (:func:`_step_edges`, sub-pixel; a shaded, darker bottom is far
    from the water too). The lowest over the columns is returned when most
    columns have one and they lie on a nearly flat outline. The refraction
    of the flat front wall magnifies the submerged part by 1-2 % about the
    optical axis, which is left in (BOTTOM_MAG_REL).
    """
    h, w = img.shape[:2]
    x0, x1 = (
        max(int(round(cx - BOTTOM_COLUMNS_R * half_width)), 0),
        min(int(round(cx + BOTTOM_COLUMNS_R * half_width)) + 1, w),
    )
    y0 = int(math.ceil(y_line)) + 1
    if x1 - x0 < 3 or h - y0 < BERRY_ROWS_PX + 2 * (STEP_HALF + LEVEL_WIDTH):
        return None
    strip = img[y0:, x0:x1].astype(np.float32)  # rows x columns x 3
    water = _water_beside(img[y0:].astype(np.float32), np.arange(x0, x1), clean)
    if water is None:
        return None
    berry = np.median(strip[:BERRY_ROWS_PX], axis=0)  # columns x 3
    scale = np.linalg.norm(berry - water[:BERRY_ROWS_PX].mean(axis=0), axis=1)  # columns
    if np.median(scale) < MIN_SUBMERGED_CONTRAST:
        return None
    d = np.linalg.norm(strip - water[:, None, :], axis=-1) / np.maximum(scale, 1e-6)[None, :]
    edges = _step_edges(d, from_top=False, threshold=0.5)
    bottoms = edges[np.isfinite(edges) & (scale > MIN_SUBMERGED_CONTRAST)] + y0
    if bottoms.size < 0.5 * (x1 - x0):
        return None
    # the outline is nearly flat over the central columns (for any R >= half_width): a spread beyond
    # BOTTOM_SPREAD_PX is no outline
    if (
        float(np.max(bottoms) - np.median(bottoms))
        > BOTTOM_SPREAD_PX + (1 - math.cos(math.asin(BOTTOM_COLUMNS_R))) * half_width
    ):
        return None
    return float(np.max(bottoms))


def submerged_top(
    q: np.ndarray, cx: float, half_width: float, y_from: float, y_to: float, clean: np.ndarray
) -> float | None:
    """The top (y px) of the berry seen through the water below a band without red, or None where none is seen.

    In the columns within BOTTOM_COLUMNS_R of the visible cap's half-width
    ``half_width`` of ``cx``, on the picture's redness ``q`` (:func:`_redness_map`) of the rows
    ``y_from`` (below the cap seen in the air) to ``y_to`` (inside the
    submerged berry): per column, the first row from the top where the redness
    rises past half way from the band's (10th percentile) to the berry's
    (90th percentile of the lower half) and stays there for three rows, after
    at least TOP_GAP_ROWS rows below half way; its sub-pixel half-way crossing.
    The median over the columns is returned when at least TOP_MIN_COLUMNS (and
    half of them) have one, with contrast MIN_BODY_REDNESS, and they lie on a
    straight cut (spread TOP_SPREAD_PX): the surface's, not the berry's round outline.
    The band above the cut must look like what the ``clean`` columns (no berry)
    show in the same rows: its redness within GAP_LIKE_BESIDE of the berry's
    contrast over theirs (a shaded berry seen through the water is no band).
    """
    h, w = q.shape
    x0 = max(int(round(cx - BOTTOM_COLUMNS_R * half_width)), 0)
    x1 = min(int(round(cx + BOTTOM_COLUMNS_R * half_width)) + 1, w)
    y0, y1 = max(int(math.ceil(y_from)), 0), min(int(y_to) + 1, h)
    if x1 - x0 < TOP_MIN_COLUMNS or y1 - y0 < 2 * TOP_GAP_ROWS + 8 or not clean.any():
        return None
    beside = np.median(q[y0:y1, clean], axis=1)  # per row, where no berry is
    tops = []
    for p in q[y0:y1, x0:x1].T:
        gap, body = float(np.percentile(p, 10)), float(np.percentile(p[p.size // 2 :], 90))
        if body - gap < MIN_BODY_REDNESS:
            continue
        half = 0.5 * (gap + body)
        up = p >= half
        run = up[:-2] & up[1:-1] & up[2:]
        below = np.cumsum(~up)
        j = next((int(i) for i in np.flatnonzero(run) if i > 0 and below[i - 1] >= TOP_GAP_ROWS), None)
        if j is None:
            continue
        # the crossing half way between the levels just above and just below it (the berry's redness varies)
        above, bg = float(np.median(p[max(j - 4, 0) : j])), float(np.median(beside[max(j - 4, 0) : j]))
        if above - bg > GAP_LIKE_BESIDE * (body - bg):
            continue
        half = 0.5 * (above + float(np.median(p[j + 1 : j + 4])))
        k = next((i for i in range(max(j - 2, 1), min(j + 3, p.size)) if p[i] >= half), j)
        tops.append(y0 + k - 1 + (half - p[k - 1]) / max(p[k] - p[k - 1], 1e-6))
    if len(tops) < max(TOP_MIN_COLUMNS, 0.5 * (x1 - x0)) or np.ptp(tops) > TOP_SPREAD_PX:
        return None
    return float(np.median(tops))


def edge_shift_px(rms_px):
    """The outline's common shift (px) at a cap's top: hypot(EDGE_SHIFT_RMS rms_px, EDGE_SHIFT_MIN_PX), rms_px
    the circle fit's rms residual (a number or an array)."""
    return np.hypot(EDGE_SHIFT_RMS * np.asarray(rms_px, dtype=float), EDGE_SHIFT_MIN_PX)


def _short_arc_r_err(r: float, arc_deg: float) -> float:
    """Systematic error (px) of a circle's R fitted to an arc of ``arc_deg`` degrees: a common outward or
    inward shift EDGE_SYST_PX of the outline points moves the arc's sagitta s_arc = R (1 - cos(arc / 2)) by
    that much, and R by R EDGE_SYST_PX / s_arc; weighted 1 below ARC_FULL_DEG, 0 above ARC_NONE_DEG."""
    weight = min(max((ARC_NONE_DEG - arc_deg) / (ARC_NONE_DEG - ARC_FULL_DEG), 0.0), 1.0)
    sagitta = r * (1.0 - math.cos(math.radians(min(arc_deg, 180.0)) / 2.0))
    return weight * r * EDGE_SYST_PX / sagitta if weight > 0 and sagitta > 0 else 0.0


def _wet_top(height: np.ndarray, wet: np.ndarray, limit: float) -> float | None:
    """The top (px above the level) of the wet points rising from the level, None where none is wet.

    Taken over the outline points below ``limit`` in order of height (both
    sides of the berry interleaved): the wet run ends at the first
    ``DRY_RUN_POINTS`` dry ones in a row. A wet point above that is no
    meniscus (a meniscus climbs from the level; one point whose outside
    looks unlike the air, e.g. where air and water look alike, would
    otherwise take the whole cap into the band).
    """
    order = np.argsort(height)
    h, w = height[order], wet[order]
    below = h < limit
    h, w = h[below], w[below]
    c = np.concatenate([[0], np.cumsum(~w)])
    dry = c[DRY_RUN_POINTS:] - c[:-DRY_RUN_POINTS] == DRY_RUN_POINTS  # a dry run starts here
    end = int(np.argmax(dry)) if dry.any() else h.size
    wet_h = h[:end][w[:end]]
    return float(wet_h.max()) if wet_h.size else None


def _near_region(region: np.ndarray, ex: np.ndarray, ey: np.ndarray) -> np.ndarray:
    """True for the points (x, y px) within EDGE_REGION_PX of the boundary of the boolean mask ``region``."""
    h, w = region.shape
    ys, xs = np.nonzero(region)
    pad = int(math.ceil(RAY_HALF + EDGE_REGION_PX)) + 2
    y0, x0 = max(ys.min() - pad, 0), max(xs.min() - pad, 0)
    sub = region[y0 : ys.max() + pad + 1, x0 : xs.max() + pad + 1]
    # distance of each pixel to the region's boundary: outside to the nearest region pixel, inside to the
    # nearest outside one
    dist = np.where(sub, ndimage.distance_transform_edt(sub), ndimage.distance_transform_edt(~sub))
    iy = np.clip(np.round(ey).astype(int) - y0, 0, sub.shape[0] - 1)
    ix = np.clip(np.round(ex).astype(int) - x0, 0, sub.shape[1] - 1)
    inside = (ey >= y0 - 0.5) & (ey <= y0 + sub.shape[0] - 0.5) & (ex >= x0 - 0.5) & (ex <= x0 + sub.shape[1] - 0.5)
    return inside & (dist[iy, ix] <= EDGE_REGION_PX)


def convex_excess(h: float, r: float, r_err: float) -> float:
    """What the linear error h r_err / R^2 of h/R misses of R's error (px in, dimensionless out).

    h/R is convex in R: over R +- r_err it spans [h / (R + r_err), h / (R - r_err)],
    wider above than the linear step; and as h <= 2 R the top end is at most 2
    (reached where R - r_err <= h / 2). Returned: sqrt(max(d_hi, d_lo)^2 - lin^2)
    with d_hi, d_lo the distances of the interval's ends from h/R and lin the
    linear step, so that adding it in quadrature to the linear error quotes the
    interval's wider side (0 for a well-known R).
    """
    if not (r_err > 0 and r > 0 and h > 0):
        return 0.0
    hr = h / r
    hi = min(h / (r - r_err), 2.0) if r - r_err > 0.5 * h else 2.0
    wide = max(hi - hr, hr - h / (r + r_err))
    lin = h * r_err / r**2
    return math.sqrt(max(wide**2 - lin**2, 0.0))


@dataclass
class Level:
    """The level at one berry (px), its error (px) and, where it is not the waterline found, a note saying how
    it was found (for the warnings)."""

    y: float
    err: float
    note: str = ""


def _missed_level(y_line: float, shift: float, line: Waterline, cx: float) -> tuple[float, float]:
    """The level ``shift`` px below the waterline found, uncertain by OFF_LEVEL_ERR_BAND of the band down to it."""
    return y_line + shift, math.hypot(line.err(cx), OFF_LEVEL_ERR_BAND * (line.surface_band_px + shift))


def _cut_kind(d: float, line: Waterline, ell_px: float) -> str:
    """What a cut ``d`` px below the waterline found (NaN: none seen) says (:func:`_level_at_berry`): "below"
    (a camera below the surface), "missed" (a band's lower edge the waterline missed) or ""."""
    if d < -BODY_ABOVE_PX and -d <= BODY_ABOVE_MAX_BAND * line.surface_band_px:
        return "below"
    if max(BODY_BELOW_L * ell_px, BODY_BELOW_MIN_PX) < d <= HIDDEN_MAX * max(line.surface_band_px, SQRT2 * ell_px):
        return "missed"
    return ""


def _cut_offset(q, region, cx: float, half_width: float, r: float, y_line: float, clean: np.ndarray) -> float:
    """Where the surface cuts the berry of ``region`` seen through the water (:func:`submerged_top`, below
    the region's central columns, down to 0.8 ``r`` under the waterline at ``y_line``), in px below
    ``y_line``; NaN where no cut is seen. ``clean``: the columns without berries."""
    cols = np.abs(np.arange(q.shape[1]) - cx) <= BOTTOM_COLUMNS_R * half_width
    rows = np.flatnonzero(region[:, cols].any(axis=1))
    top = submerged_top(q, cx, half_width, rows.max() + 1.0, y_line + 0.8 * r, clean) if rows.size else None
    return math.nan if top is None else top - y_line


def missed_band_px(q, regions: list[np.ndarray], line: Waterline, ell_px: float, clean: np.ndarray) -> float | None:
    """The shift (px) from the waterline found down to the front waterline where berries' cuts show a band
    whose lower edge it missed (the median over those regions; every berry's, as the front waterline is),
    None where none does or the regions whose cuts show a camera below the surface are as wide in all.
    Each region's cut is sought below its central columns (its mean x, half its width as half-width and R)."""
    cuts, widths = [], []
    for region in regions:
        xs = np.flatnonzero(region.any(axis=0))
        cx, half = float(np.mean(np.nonzero(region)[1])), 0.5 * (xs.max() - xs.min() + 1)
        cuts.append(_cut_offset(q, region, cx, half, half, float(line.y(cx)), clean))
        widths.append(2.0 * half)
    kinds = [_cut_kind(d, line, ell_px) for d in cuts]
    wide = {k: sum(w for w, kk in zip(widths, kinds) if kk == k) for k in ("missed", "below")}
    if wide["missed"] <= wide["below"]:
        return None
    return float(np.median([d for d, k in zip(cuts, kinds) if k == "missed"]))


def _level_at_berry(
    q, region, cx, half_width, r, y_line, wl_err, line: Waterline, ell_px: float, clean, missed_px=None
) -> Level:
    """The level at a berry, checked against the top of the berry seen through the water
    (:func:`submerged_top`), where the surface cuts it.

    That top lies on the front waterline with the camera level or above the
    surface (0-3 px below the waterline found, on the ray-traced seeds), and
    on the level at the berry with it below (total internal reflection hides
    the rest). A top more than BODY_ABOVE_PX (at most BODY_ABOVE_MAX_BAND of
    the surface band) above the waterline found is the level at the berry,
    seen from below: within hypot(TOP_EDGE_PX, TOP_OFFSET_REL d) of it, d its
    height above the waterline. A top more than BODY_BELOW_L capillary lengths
    (at least BODY_BELOW_MIN_PX; at most HIDDEN_MAX times the band or a
    meniscus) below it: the waterline found is the top of a band whose lower
    edge was missed; the level is taken at the top, uncertain by
    OFF_LEVEL_ERR_BAND of the band down to it (a camera above the surface
    sees the berry's level inside it). ``missed_px``: the berries' cuts say so
    (:func:`missed_band_px`), for a berry whose own cut does not.
    Elsewhere the waterline found stands.
    """
    d = _cut_offset(q, region, cx, half_width, r, y_line, clean)
    kind = _cut_kind(d, line, ell_px)
    if kind == "below":
        err = math.hypot(TOP_EDGE_PX, TOP_OFFSET_REL * d)
        note = f"{-d:.1f} px above the waterline found (+- {err:.1f} px): the camera is below the surface"
        return Level(y_line + d, err, CUT_NOTE + note)
    if kind == "missed":
        y, err = _missed_level(y_line, d, line, cx)
        note = f"{d:.1f} px below the waterline found (+- {err:.1f} px): {MISSED_NOTE}"
        return Level(y, err, CUT_NOTE + note)
    if missed_px is not None:
        y, err = _missed_level(y_line, missed_px, line, cx)
        note = (
            f"its level taken {missed_px:.1f} px below the waterline found (+- {err:.1f} px), where the surface cuts "
            f"the berries seen through the water: {MISSED_NOTE}"
        )
        return Level(y, err, note)
    return Level(y_line, wl_err)


def fit_berry(
    img,
    q: np.ndarray,
    region: np.ndarray,
    line: Waterline,
    noise: float,
    ell_px: float,
    clean: np.ndarray,
    missed_px: float | None = None,
) -> BerryFit | str:
    """Fit one berry's above-water arc; a BerryFit, or the reason why not (a string). ``q``: the picture's
    redness (:func:`_redness_map`); ``clean``: the image
    columns that show only air and water (for the water's colour beside the submerged berry); ``missed_px``:
    see :func:`_level_at_berry`."""
    w = img.shape[1]
    ys, xs = np.nonzero(region)
    cut = bool(xs.min() <= 0 or ys.min() <= 0 or xs.max() >= w - 1)
    boundary = region & ~ndimage.binary_erosion(region)
    by, bx = np.nonzero(boundary)
    half_width = (xs.max() - xs.min() + 1) / 2.0
    sagitta = float(line.y(xs.mean())) - (ys.min() - 0.5)  # visible cap height
    if sagitta <= 0.5:
        return "too little of it above the waterline to fit a circle"
    # first circle: the chord and sagitta of the visible cap, or (taller caps) an algebraic fit to the
    # region's boundary without its bottom, which the water (and meniscus) cuts
    r0 = (half_width**2 + sagitta**2) / (2.0 * sagitta)
    start = (float(xs.mean()), float(ys.min() - 0.5 + r0), float(r0))
    boundary = region & ~ndimage.binary_erosion(region)
    by, bx = np.nonzero(boundary)
    sel = (by < np.minimum(line.y(bx), ys.max()) - 3.0) & (bx > 0) & (by > 0) & (bx < w - 1)
    if sagitta > 0.5 * half_width and sel.sum() >= 5:
        kasa = kasa_circle(bx[sel].astype(float), by[sel].astype(float))
        if 0.9 * half_width <= kasa[2] <= 4.0 * half_width + 10.0:  # a cap is never narrower than its circle
            start = kasa
    # the red region ends this far above the level (px, beyond the 1 px the region's mask leaves): a band in
    # front of the berry (the surface seen from just above, a meniscus on the glass) hides its outline there
    hidden = float(line.y(xs[ys == ys.max()].mean())) - 1.0 - (ys.max() + 0.5)
    reach = HIDDEN_MAX * max(line.surface_band_px, SQRT2 * ell_px)
    if hidden > reach:
        return (
            f"{NOT_A_BERRY}: its red ends {hidden:.0f} px above the waterline, higher than the surface band or a "
            f"meniscus could hide a floating berry ({reach:.0f} px; something red above the water, e.g. a ruler)"
        )
    circle = start
    for _ in range(8):
        # rays down to the smallest band, so that the meniscus (outside not air) is seen every time
        pts = _edge_points(img, circle, line, max(MIN_BAND_PX, MIN_BAND_R * circle[2]), noise)
        if pts is None:
            return "too few outline points above the waterline"
        ex, ey, wet, n_clipped = pts
        height = (line.y(ex) - ey) / math.sqrt(1 + line.c1**2)
        wet_top = _wet_top(height, wet, MENISCUS_MAX_L * ell_px)
        band = max(
            MIN_BAND_PX,
            MIN_BAND_R * circle[2],
            wet_top + BAND_MARGIN_PX if wet_top is not None else 0.0,
            hidden + BAND_MARGIN_PX if hidden > MIN_BAND_PX else 0.0,
        )
        use = (~wet) & (height > band) & _near_region(region, ex, ey)
        if use.sum() < MIN_POINTS:
            return f"only {int(use.sum())} outline points above the meniscus band ({band:.1f} px)"
        fit = circle_fit(ex[use], ey[use])
        # drop stray edge points (highlight, neighbours) and refit
        inlier = np.abs(fit.residuals) < max(4.0 * robust_sigma(fit.residuals), 0.5)
        if inlier.sum() >= MIN_POINTS and not inlier.all():
            use[np.flatnonzero(use)[~inlier]] = False
            fit = circle_fit(ex[use], ey[use], start=fit[:3])
        params = fit[:3]
        if not np.all(np.isfinite(params)) or fit.r <= 0:
            return "circle fit failed"
        if fit.r > max(img.shape[:2]) or not (
            -fit.r <= fit.cx <= w + fit.r and -fit.r <= fit.cy <= img.shape[0] + fit.r
        ):
            return f"{NOT_A_BERRY}: its outline fits a circle of R {fit.r:.0f} px centred outside the picture"
        moved = max(abs(a - b) for a, b in zip(params, circle))
        circle = params
        if moved < 0.01:
            break
    cut = cut or n_clipped > 0
    cx, cy, r = circle
    if not 0 <= cx <= w - 1:
        return f"its outline's circle is centred outside the picture (x = {cx:.0f} px): too little of it in view"
    res = fit.residuals
    order = np.argsort(np.arctan2(ey[use] - cy, ex[use] - cx))
    inflate = autocorrelation_inflation(res[order])
    cov = fit.cov * inflate**2
    cosb = 1.0 / math.sqrt(1 + line.c1**2)
    y_line = float(line.y(cx))
    # off level, the level at the berry lies somewhere in the surface band
    wl_err = math.hypot(line.err(cx), off_level_err_px(line.surface_band_px, ell_px))
    level = _level_at_berry(q, region, cx, half_width, r, y_line, wl_err, line, ell_px, clean, missed_px)
    y_line, wl_err = level.y, level.err
    dist = (cy - y_line) * cosb  # centre below the level (px)
    h_px = r - dist
    hr = h_px / r
    angles = np.sort(np.degrees(np.arctan2(ey[use] - cy, ex[use] - cx)))
    arc = 360.0 - float(np.max(np.diff(np.concatenate([angles, angles[:1] + 360.0]))))
    sagitta_arc = r * (1.0 - math.cos(math.radians(min(arc, 180.0)) / 2.0))
    if sagitta_arc < EDGE_SYST_PX:
        return (
            f"its outline above the band is straight (an arc of {arc:.0f} deg, sagitta {sagitta_arc:.2f} px, below "
            f"the outline's {EDGE_SYST_PX} px systematic): no circle in it (a sliver of a cap, or no berry)"
        )
    top_off = (cy - r) - (ys.min() - 0.5)
    if abs(top_off) > max(TOP_MATCH_PX, TOP_MATCH_R * r):
        return (
            f"the top of its outline's circle lies {top_off:+.0f} px from the top of the red region: the outline "
            "above the band is no berry's arc, or too short a one"
        )
    r_syst = _short_arc_r_err(r, arc)
    # h/R's variance by source (:data:`BUDGET_TERMS`): of h itself d h / d(cx, cy, R) with the outline's
    # scatter, the level's error and the outline's common shift at the top; of R the outline's scatter and
    # the short arc's systematic
    gh = np.array([line.c1 * cosb, -cosb, 1.0])
    h_fit_var, level_var = float(gh @ cov @ gh), (cosb * wl_err) ** 2
    rms = float(np.sqrt(np.mean(res**2)))
    edge_h_var = float(edge_shift_px(rms)) ** 2
    r_fit_var = cov[2, 2]  # R's variance from the outline's scatter alone
    r_err = math.sqrt(max(r_fit_var + r_syst**2, 0.0))
    g = np.array([line.c1 * cosb / r, -cosb / r, dist / r**2])
    terms = {
        "outline": float(g @ cov @ g),
        "level": level_var / r**2,
        "edge_shift": edge_h_var / r**2,
        "short_arc": (g[2] * r_syst) ** 2,
        "convex": convex_excess(h_px, r, r_err) ** 2,
    }
    r_vert = r_vert_err = math.nan
    thin = bool(r_err > R_WARN_REL * r)
    # the cap's circle for the vertical semi-axis (the bottom unseen, or not the berry's): the berry's shape
    shape = SHAPE_REL * r
    bottom = submerged_bottom(img, cx, half_width, y_line, clean)
    if bottom is not None:
        r_vert = 0.5 * (bottom - (cy - r))  # half the vertical extent, top of the fitted arc to the bottom
        # half the quadrature sum of the bottom's (edge, wall magnification) and the arc top's (cy - R) errors;
        # the top's with the covariance of cy and R, which a short arc correlates (its top is well placed)
        mag = BOTTOM_MAG_REL_OFF_LEVEL if camera_off_level(line, ell_px) else BOTTOM_MAG_REL
        g_top = np.array([0.0, 1.0, -1.0])
        vert_parts = {  # variances of r_vert
            "outline": 0.25 * max(float(g_top @ cov @ g_top), 0.0),
            "bottom_edge": 0.25 * BOTTOM_EDGE_PX**2,
            "bottom_mag": 0.25 * (mag * (bottom - y_line)) ** 2,
        }
        r_vert_err = math.sqrt(sum(vert_parts.values()))
        # the berry's own bottom (within OBLONG_MAX of the circle, or of 3 of its R's errors: the short arc's
        # systematic and the outline's scatter, which a poor fit to a short arc makes large; and below the
        # level by MIN_BOTTOM_DEPTH_R: not the waterline's own edge): h/R in the vertical semi-axis, the R
        # that h/R is defined in, combined with the cap's circle (that of the berry's horizontal section)
        # as one more estimate of it, which carries the berry's shape: the difference seen beyond the errors
        own = abs(r_vert - r) < OBLONG_MAX * r + 3.0 * r_err and bottom - y_line > MIN_BOTTOM_DEPTH_R * r
        if own:
            excess2 = max((r_vert - r) ** 2 - r_vert_err**2 - r_err**2, 0.0)
            w_vert, w_circle = 1.0 / r_vert_err**2, 1.0 / max(r_err**2 + excess2, 1e-12)
            r_vert = (w_vert * r_vert + w_circle * r) / (w_vert + w_circle)
            r_vert_err = 1.0 / math.sqrt(w_vert + w_circle)
            hr = h_px / r_vert
            # the weighted mean's variance, (f_v^2 var_v + f_c^2 var_c), split by source
            f_v, f_c = w_vert / (w_vert + w_circle), w_circle / (w_vert + w_circle)
            s = (hr / r_vert) ** 2
            terms = {
                "outline": h_fit_var / r_vert**2 + s * (f_v**2 * vert_parts["outline"] + f_c**2 * r_fit_var),
                "level": level_var / r_vert**2,
                "edge_shift": edge_h_var / r_vert**2,
                "short_arc": s * f_c**2 * r_syst**2,
                "bottom_edge": s * f_v**2 * vert_parts["bottom_edge"],
                "bottom_mag": s * f_v**2 * vert_parts["bottom_mag"],
                "shape": s * f_c**2 * excess2,
                "convex": convex_excess(h_px, r_vert, r_vert_err) ** 2,
            }
            shape = 0.0
        else:
            r_vert = r_vert_err = math.nan  # not used: not reported
    if shape > 0:
        terms["shape"] = (hr * shape / r) ** 2
        r_err = math.hypot(r_err, shape)
    var = sum(terms.values())
    if hr - 2.0 * math.sqrt(var) > 2.0:  # a cap taller than the whole sphere (by 2 errors): it hangs above
        return (
            f"{NOT_A_BERRY}: its cap stands h/R = {hr:.2f} above the water, more than a whole sphere "
            "(something hanging above the surface, e.g. a ruler)"
        )
    return BerryFit(
        cx,
        cy,
        r,
        r_err,
        h_px,
        hr,
        math.sqrt(var),
        y_line,
        wl_err,
        int(use.sum()),
        arc,
        band,
        rms,
        cut,
        thin,
        r_vert,
        r_vert_err,
        terms,
        level,
    )


def measure_frame(
    img: np.ndarray, ell_px: float, where, level: float | None = None
) -> tuple[Waterline, list[BerryFit | str], np.ndarray, float, list[np.ndarray]]:
    """Waterline and berry fits of one RGB frame (float32), the height of the water's top above the level
    per column (px: a meniscus raised beside a berry), that height in the clean columns, and, per berry,
    the columns that sample only its meniscus; ``level``: see :func:`find_waterline`."""
    w = img.shape[1]
    rough, _, _ = find_waterline(img, None, where, level)
    gray = img.mean(axis=2)
    noise = _noise_sigma(gray)
    q = _redness_map(img)  # once per frame: the regions above the level and those seen through the water
    air = air_above(q, rough, where)  # the air's mask and redness levels, once for the regions and the faint ones
    regions, grey = find_berry_regions(img, q, air, min_area=20, where=where)
    # the waterline is fitted away from every berry, also one whose cap the surface band hides: it has no region
    # above the level (none over its columns), but it shows red through the water (no water colour there: the
    # band seemed to end at its top) and raises a meniscus; where that leaves under a tenth of the columns, half
    # the reach, and where even that leaves fewer than MIN_CLEAN_COLUMNS, half the reach about the caps seen only
    sunk = submerged_red_regions(q, rough, min_area=20)
    caps = _reach_columns(regions, 0.0, w)
    faint = faint_regions(q, air, min_area=20)
    berries = regions + [s for s in sunk if not (s.any(axis=0) & caps).any()] + faint
    reach = MENISCUS_REACH * ell_px
    exclude, crowd = _reach_columns(berries, reach, w), 0.0
    if (~exclude).sum() < 0.1 * w:
        exclude = _reach_columns(berries, reach / 2, w)
        if (~exclude).sum() < MIN_CLEAN_COLUMNS:
            exclude = _reach_columns(regions + faint, reach / 2, w)
        if (~exclude).sum() < MIN_CLEAN_COLUMNS:
            exclude, crowd = crowded_columns(regions, ell_px, w, where)
    line, _, top = find_waterline(img, exclude, where, level)
    line.crowd_px = crowd
    # the water beside a berry (its colour under the level) is in none of the columns showing a berry through
    # the water
    beside = ~exclude & ~_reach_columns(sunk, 0.0, w)
    wall = max(1, int(WALL_FRACTION * w))
    beside[:wall] = beside[-wall:] = False
    # the front waterline is every berry's: where berries' cuts show a band whose lower edge the waterline missed
    # (more widely than cuts show a camera below the surface), those without such a cut of their own take that shift
    missed = missed_band_px(q, regions, line, ell_px, beside)
    fits = [why or fit_berry(img, q, region, line, noise, ell_px, beside, missed) for region, why in zip(regions, grey)]
    # the water's top above the level per column, and its median over the clean columns: what hides a
    # lower meniscus (the upper half of a surface line, a wall band; about 0 without)
    x = np.arange(w)
    rise = line.y(x) - top
    clean = ~exclude & np.isfinite(rise)
    cover = float(np.median(rise[clean])) if clean.any() else 0.0
    return line, fits, rise, cover, [m & np.isfinite(rise) for m in _meniscus_columns(regions, ell_px, w)]


def _reach_columns(regions: list[np.ndarray], reach: float, w: int) -> np.ndarray:
    """Column mask of the regions' column spans widened by ``reach`` (px) at each side."""
    out = np.zeros(w, bool)
    for lo, hi in _spans(regions):
        out[max(int(lo - reach), 0) : min(int(hi + reach) + 1, w)] = True
    return out


def _spans(regions: list[np.ndarray]) -> list[tuple[int, int]]:
    """(first, last) image column of each region."""
    return [tuple(np.flatnonzero(region.any(axis=0))[[0, -1]]) for region in regions]


def crowded_columns(regions: list[np.ndarray], ell_px: float, w: int, where) -> tuple[np.ndarray, float]:
    """(columns kept out of the waterline fit, the level's doubt in px) where berries crowd the surface.

    The MIN_CLEAN_COLUMNS columns farthest from every berry region (clear of
    the walls) are fitted; they must lie at least CROWD_MIN_REACH capillary
    lengths l_c from the nearest region. There the neighbours' raised menisci
    lift the water's top: a meniscus raised by a contact angle theta rises at
    most l_c sqrt(2 (1 - sin theta)) at its contact line (a vertical wall's;
    a sphere's contact line above its equator tilts inwards, which lowers
    it) and decays at least as fast as exp(-d / l_c) with the distance d
    from it (a vertical wall's decay; the axisymmetric K0(r / l_c) decays
    faster), so each column's rise is at most b(x) = z_max sum_k
    exp(-d_k / l_c) over the regions k, z_max at the smallest contact angle
    of the prior (CONTACT_ANGLE_DEG - CONTACT_ANGLE_ERR_DEG). The fitted level
    is then raised by 0 to b (the mean over the kept columns; less for a
    contact angle nearer 90 deg, below the level for none), taken as a
    uniform doubt of +-b: b / sqrt(3).

    Raises
    ------
    CranberryError
        If fewer than MIN_CLEAN_COLUMNS columns lie that far from every berry.
    """
    x = np.arange(w, dtype=float)
    spans = _spans(regions)
    dist = np.array([np.maximum(np.maximum(lo - x, x - hi), 0.0) for lo, hi in spans]).reshape(-1, w)
    nearest = dist.min(axis=0) if len(spans) else np.full(w, np.inf)
    wall = max(1, int(WALL_FRACTION * w))
    nearest[:wall] = nearest[-wall:] = -1.0
    reach = float(np.sort(nearest)[::-1][MIN_CLEAN_COLUMNS - 1]) if w >= MIN_CLEAN_COLUMNS else -1.0
    if not reach >= CROWD_MIN_REACH * ell_px:
        raise CranberryError(
            f"no waterline found: the berries crowd the surface; fewer than {MIN_CLEAN_COLUMNS} image columns "
            f"lie {CROWD_MIN_REACH:g} capillary length ({ell_px:.0f} px) or more from every berry and wall, "
            "where the level can be seen beside their menisci: leave some clear water between them",
            where,
        )
    keep = nearest >= reach
    theta = math.radians(CONTACT_ANGLE_DEG - CONTACT_ANGLE_ERR_DEG)
    z_max = ell_px * math.sqrt(2.0 * (1.0 - math.sin(theta)))
    rise = z_max * np.exp(-dist[:, keep] / ell_px).sum(axis=0)
    return ~keep, float(np.mean(rise)) / math.sqrt(3.0)


def _meniscus_columns(regions: list[np.ndarray], ell_px: float, w: int) -> list[np.ndarray]:
    """Per berry region, a column mask clear of the walls and of every other berry and its meniscus reach."""
    wall = max(1, int(WALL_FRACTION * w))
    masks = []
    for k in range(len(regions)):
        m = ~_reach_columns(regions[:k] + regions[k + 1 :], MENISCUS_REACH * ell_px, w)
        m[:wall] = m[-wall:] = False
        masks.append(m)
    return masks


COLUMNS = [
    "frame",
    "t_s",
    "berry",
    "x_px",
    "y_px",
    "radius_px",
    "radius_err_px",
    "h_px",
    "h_over_R",
    "h_over_R_err",
    "waterline_y_px",
    "waterline_err_px",
    "waterline_slope",
    "n_points",
    "arc_deg",
    "band_px",
    "rms_px",
    "cut_by_edge",
    "thin_cap",
    "radius_vertical_px",
    "radius_vertical_err_px",
    "surface_band_px",
    "contact_angle_deg",
    "contact_angle_err_deg",
    "contact_angle_scale_deg",
    "contact_angle_note",
    "meniscus_cover_px",
]


#: relative step of the capillary length in px for the contact angle's sensitivity to the scale
SCALE_STEP = 0.01


def _contact_angle(fit: BerryFit, rise: np.ndarray, cover: float, usable: np.ndarray, ell_px: float):
    """(theta, error, d theta / d ln(scale), "") in degrees from the meniscus beside the berry (:mod:`contact`),
    or (NaN, NaN, NaN, why).

    The meniscus profile is fitted in capillary lengths, ell_px = ell_m px_per_m: a scale off by a fraction e
    moves theta by about e d theta / d ln(ell_px), the central difference at ell_px (1 +- SCALE_STEP) (0
    where a stepped fit finds no angle); the fit adds it with the scale's error (:mod:`~pipeline.kinds.float.fit`).
    """
    cols = contact.berry_columns(fit.x_px, fit.radius_px, ell_px, usable)

    def angle(ell: float):
        return contact.contact_angle(
            np.abs(cols - fit.x_px),
            rise[cols],
            cover,
            fit.h_over_R,
            fit.h_over_R_err,
            fit.radius_px,
            ell,
            fit.waterline_err_px,
            contact.FLOOR_PX,
        )

    theta, err, why = angle(ell_px)
    if theta is None:
        return math.nan, math.nan, math.nan, why
    up, down = angle(ell_px * (1 + SCALE_STEP))[0], angle(ell_px * (1 - SCALE_STEP))[0]
    slope = (up - down) / (2 * SCALE_STEP) if up is not None and down is not None else 0.0
    return theta, err, slope, ""


def detect(scene: Scene, progress: bool = False) -> Detections:
    ux, uy = scene.up
    if math.degrees(math.atan2(abs(ux), -uy)) > MAX_UP_TILT_DEG:
        raise CranberryError(
            f"float scenes need the water surface roughly horizontal in the image ('up' = "
            f"[{ux:g}, {uy:g}]); rotate the media or fix 'up'",
            scene.yaml_path,
        )
    media = Media(scene.media, scene.frame_rate)
    ell_px = capillary_length_px(scene)
    rows, warnings, left_out = [], list(media.warnings), []
    refs: list[float] = []  # berry x positions of the first frame, for matching
    line = None
    n_total = media.info.n_frames or None
    every = max(1, -(-(n_total or 1) // MAX_VIDEO_FRAMES))
    for frame in tqdm(media, total=n_total, disable=not progress, desc=f"float {scene.name}", unit="frame"):
        if frame.index % every:
            continue
        img = frame.rgb().astype(np.float32)
        x_off, y_off, x1, y1 = scene.roi_box(img.shape[1], img.shape[0])
        img = img[y_off:y1, x_off:x1]
        level = None if scene.waterline is None else scene.waterline_y(0.5 * (x_off + x1)) - y_off
        line, fits, rise, cover, columns = measure_frame(img, ell_px, scene.media, level)
        tilt = math.degrees(math.atan(line.c1)) - math.degrees(math.atan2(ux, -uy))
        if abs(tilt) > MAX_LEVEL_TILT_DEG:  # edges on other things: air and water look alike
            raise CranberryError(
                f"no waterline found: the level fitted to the columns' air-water edges slopes by {tilt:+.1f} deg "
                f"from the horizontal of 'up' (more than {MAX_LEVEL_TILT_DEG:g}); are air and water told apart "
                "in the picture? (a rolled camera: set 'up')",
                scene.media,
            )
        for k, fit in enumerate(fits):
            if isinstance(fit, str):
                if frame.index == 0:  # a region that is no berry (a ruler, a wall) is listed, not a warning
                    line_k = f"berry region {k + 1} (left to right) not measured: {fit}"
                    (left_out if fit.startswith(NOT_A_BERRY) else warnings).append(line_k)
                continue
            theta, theta_err, theta_scale, why = (
                _contact_angle(fit, rise, cover, columns[k], ell_px)
                if frame.index == 0
                else (math.nan, math.nan, math.nan, "")
            )
            x = fit.x_px + x_off
            if fit.level is not None and fit.level.note and frame.index == 0:
                warnings.append(f"the berry at x = {x:.0f} px: {fit.level.note}")
            if not refs or frame.index == 0:
                refs.append(x)
                berry = len(refs) - 1
            else:
                dists = np.abs(np.asarray(refs) - x)
                berry = int(np.argmin(dists))
                if dists[berry] > 0.5 * fit.radius_px:
                    warnings.append(
                        f"frame {frame.index}: a berry at x = {x:.0f} px matches none of the first frame; left out"
                    )
                    continue
            rows.append(
                (
                    frame.index,
                    frame.t_s,
                    berry,
                    x,
                    fit.y_px + y_off,
                    fit.radius_px,
                    fit.radius_err_px,
                    fit.h_px,
                    fit.h_over_R,
                    fit.h_over_R_err,
                    fit.waterline_y_px + y_off,
                    fit.waterline_err_px,
                    line.c1,
                    fit.n_points,
                    fit.arc_deg,
                    fit.band_px,
                    fit.rms_px,
                    fit.cut_by_edge,
                    fit.thin_cap,
                    fit.radius_vertical_px,
                    fit.radius_vertical_err_px,
                    line.surface_band_px,
                    theta,
                    theta_err,
                    theta_scale,
                    why,
                    cover,
                )
            )
    table = pd.DataFrame(rows, columns=COLUMNS)
    if table.empty:
        why = (warnings + left_out)[-3:]
        if line is not None and camera_off_level(line, ell_px):  # the surface's band seen from above/below
            why = [
                f"the water surface is seen as a band {line.surface_band_px:.0f} px tall, taller than any meniscus "
                f"on the glass ({math.sqrt(2.0) * ell_px:.0f} px), and it hides the berries' outlines: the camera "
                "is above or below the surface; film with the camera level with the water surface"
            ] + why[-1:]
        raise CranberryError("no berry could be measured: " + "; ".join(why), scene.media)
    return Detections(
        table=table,
        warnings=warnings,
        meta={
            **media.info.facts(),
            "n_frames": int(table["frame"].nunique()),
            "capillary_length_px": ell_px,
            "regions_left_out": left_out,
        },
    )
