"""Cluster scenes: tracks, the boom's schedule, g(r) and cluster statistics against time.

Positions are reported in image pixels, in berry radii R (the model's unit,
origin at the boom's centre, axes along the image's x right / y down) and
in metres. R in pixels is ``cranberry.radius_m * px_per_m`` when the scene
gives the radius, else the median fitted berry radius. Every observable of
a configuration comes from :mod:`models.aggregation.observables`:

* g(r): :func:`~models.aggregation.pair_correlation` with the exact edge
  correction for the disc the centres live in (radius R_conf - 1), averaged
  over the frames of a time window; its uncertainty is the standard
  deviation of moving-block bootstrap replicates over frames (blocks of
  consecutive frames keep their correlation), and the first peak's position
  (parabola through the highest bin in 1.5 < r/R < 3 and its neighbours)
  has the spread of the replicates' peaks as its uncertainty.
* clusters of the contact network r_ij < 2 + delta (count, largest, size
  distribution), psi_6 (bonds r < 2 + delta), area fraction N / R_conf^2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from models.aggregation import area_fraction, cluster_size_distribution, clusters, pair_correlation, psi6
from pipeline.core.detections import Detections
from pipeline.core.errors import CranberryError
from pipeline.core.scene import Scene

CONTACT_DELTA = 0.1  # contact network r < 2 + delta (R)
G_R_MAX = 6.0  # R
G_R_BINS = 50  # bin width 0.12 R: contact (2 R) lies inside a bin, not on an edge
N_BOOT = 200
PEAK_RANGE = (1.5, 3.0)  # where the first peak of g(r) is looked for (R)
MIN_SHRINK = 0.01  # relative boom radius change that counts as shrinking
LINK_MEMORY = 3  # frames a berry may be missed and keep its track
#: most that a given radius (``cranberry.radius_m`` or ``boom_radius_m`` on the scale) may differ from the berries'
#: or the ring's measured one, as a factor: beyond it the scale or the radius is mistyped (the model's unit R, or
#: its boom, would be wrong by as much)
GIVEN_RADIUS_FACTOR = 2.0


def link_tracks(table: pd.DataFrame, radius_px: float, memory: int = LINK_MEMORY) -> pd.DataFrame:
    """Link detections (frame, x_px, y_px, ...) into tracks (adds ``particle``) with trackpy.

    The search range is one berry radius (half the distance of touching
    centres, so neighbours are never confused), shrunk adaptively where a
    subnetwork is too large; ``memory`` frames of absence are bridged.
    """
    import trackpy

    trackpy.quiet()
    linked = trackpy.link(
        table,
        search_range=radius_px,
        pos_columns=["x_px", "y_px"],
        t_column="frame",
        memory=memory,
        adaptive_stop=0.2 * radius_px,
    )
    return linked.sort_values(["frame", "particle"]).reset_index(drop=True)


def boom_schedule(t: np.ndarray, r: np.ndarray) -> tuple[float, float | None, float | None, float]:
    """Fit the boom radius against time with the model's ramp r0 + (r1 - r0) min((t - t0) / ts, 1).

    Returns ``(r0, r1, ts, scatter)``; ``r1`` and ``ts`` are None when the
    ramp is not significant (change below 3 scatter or below 1 % of r), with
    ``r0`` then the mean radius. ``scatter`` is the per-frame standard
    deviation about the fit (same units as ``r``).
    """
    t = np.asarray(t, float) - float(t[0])
    r = np.asarray(r, float)
    const = float(r.mean())
    scatter0 = float(r.std(ddof=1)) if r.size > 1 else 0.0
    best = None
    for ts in np.linspace(t[-1] / 20, t[-1], 40) if r.size >= 4 and t[-1] > 0 else []:
        x = np.minimum(t / ts, 1.0)
        a = np.column_stack([np.ones_like(x), x])
        coef, *_ = np.linalg.lstsq(a, r, rcond=None)
        sse = float(np.sum((a @ coef - r) ** 2))
        if best is None or sse < best[0]:
            best = (sse, float(coef[0]), float(coef[0] + coef[1]), float(ts))
    if best is None:
        return const, None, None, scatter0
    sse, r0, r1, ts = best
    scatter = math.sqrt(sse / max(r.size - 3, 1))
    if abs(r1 - r0) < max(3 * scatter, MIN_SHRINK * abs(r0)):
        return const, None, None, scatter0
    return r0, r1, ts, scatter


def g_of_r(
    frames: list[np.ndarray],
    domain_radii: np.ndarray,
    r_max: float = G_R_MAX,
    n_bins: int = G_R_BINS,
    n_boot: int = N_BOOT,
    seed: int = 0,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, float, float]:
    """Frame-averaged g(r), its bootstrap error, and the first peak's position and error.

    Parameters
    ----------
    frames : list of (N_k, 2) arrays
        Berry centres of each frame in the window (R, origin at the boom centre).
    domain_radii : array
        R_conf - 1 of each frame (R).

    Returns
    -------
    r, g, g_err : arrays (n_bins,)
    peak, peak_err : float (R)
    """
    per = np.array([pair_correlation(x, float(d), r_max, n_bins)[1] for x, d in zip(frames, domain_radii)])
    r = pair_correlation(frames[0], float(domain_radii[0]), r_max, n_bins)[0]
    per = np.nan_to_num(per)
    g = per.mean(axis=0)
    k = len(per)
    rng = np.random.default_rng(seed)
    block = max(1, int(round(math.sqrt(k))))
    n_blocks = -(-k // block)
    reps = np.empty((n_boot, len(r)))
    for b in range(n_boot):
        starts = rng.integers(0, k - block + 1, n_blocks)
        idx = (starts[:, None] + np.arange(block)[None, :]).ravel()[:k]
        reps[b] = per[idx].mean(axis=0)
    g_err = reps.std(axis=0, ddof=1) if n_boot > 1 else np.zeros_like(g)
    peak = first_peak(r, g)
    peaks = np.array([first_peak(r, rep) for rep in reps])
    return r, g, g_err, peak, float(np.nanstd(peaks, ddof=1)) if n_boot > 1 else 0.0


def first_peak(r: np.ndarray, g: np.ndarray, window: tuple[float, float] = PEAK_RANGE) -> float:
    """Position of the highest bin of g in ``window``, refined by a parabola through it and its neighbours."""
    inside = np.flatnonzero((r > window[0]) & (r < window[1]))
    if inside.size == 0 or not np.isfinite(g[inside]).any():
        return float("nan")
    i = int(inside[np.nanargmax(g[inside])])
    if 0 < i < len(r) - 1:
        y0, y1, y2 = g[i - 1], g[i], g[i + 1]
        denom = y0 - 2 * y1 + y2
        if denom < 0:
            return float(r[i] + 0.5 * (y0 - y2) / denom * (r[1] - r[0]))
    return float(r[i])


def frame_observables(x: np.ndarray, boom_radius: float, delta: float = CONTACT_DELTA) -> dict:
    """Cluster count and sizes, psi_6 and area fraction of one configuration (R units)."""
    _, sizes = clusters(x, delta)
    return {
        "n_berries": len(x),
        "n_clusters": len(sizes),
        "largest_cluster": int(sizes.max()),
        "mean_cluster_size": float(sizes.mean()),
        "psi6": psi6(x, 2.0 + delta)[1],
        "area_fraction": float(area_fraction(len(x), boom_radius)),
    }


def given_px(scene: Scene, key: str, value_m: float, fitted_px: float, found: str) -> float:
    """scene.yaml's length ``key`` (``value_m``, m) on the scene's scale, px; a one-line error when it is more
    than :data:`GIVEN_RADIUS_FACTOR` from what the video measures (``fitted_px``; ``found`` says what that is):
    a mistyped scale or length."""
    px = value_m * scene.px_per_m
    if not 1 / GIVEN_RADIUS_FACTOR <= px / fitted_px <= GIVEN_RADIUS_FACTOR:
        raise CranberryError(
            f"'{key}' {value_m:g} m is {px:.3g} px on the scale {scene.px_per_m:.4g} px/m, but {found} "
            f"{fitted_px:.3g} px: check px_per_m (pixels per metre, not per cm) and {key.split('.')[-1]} (metres)",
            scene.yaml_path,
        )
    return px


def given_boom(scene: Scene, detections: Detections) -> pd.DataFrame:
    """The detections with the boom radius of scene.yaml (``boom_radius_m``) in place of the fitted one, if given.

    The fitted centre is kept. A fitted radius that differs from the given
    one by more than 2 % adds a warning; by more than :data:`GIVEN_RADIUS_FACTOR` it is a one-line error (a
    mistyped radius or scale: 999 m for a ring of 162 px was fitted, A and Bo off by 4 and 3 times).
    """
    table = detections.table
    if scene.boom_radius_m is None:
        return table
    fitted = float(table["boom_r_px"].median())
    given = given_px(scene, "boom_radius_m", scene.boom_radius_m, fitted, "the ring found measures")
    if abs(fitted - given) > 0.02 * given:
        detections.warnings.append(
            f"the fitted boom radius {fitted:.1f} px differs from scene.yaml's boom_radius_m "
            f"({given:.1f} px) by more than 2 %; the given radius is used"
        )
    return table.assign(boom_r_px=given)


@dataclass
class ClusterMeasurement:
    """What a cluster video shows, in the units of the module docstring."""

    tracks: pd.DataFrame  # frame, t_s, particle, x_px, y_px, r_px, x_R, y_R, x_m, y_m
    boom: pd.DataFrame  # per frame: frame, t_s, cx_px, cy_px, r_px, r_R
    schedule: tuple  # boom_schedule of r_R against t_s: (r0, r1, ts, scatter)
    radius_px: float
    series: pd.DataFrame  # per frame: t_s and frame_observables
    g_r: pd.DataFrame  # r_over_R, g, g_err
    peak: float
    peak_err: float
    sizes_final: pd.DataFrame  # size, count (last frame)

    def positions(self, frame: int) -> np.ndarray:
        """Centres (R) of one frame."""
        f = self.tracks[self.tracks["frame"] == frame]
        return f[["x_R", "y_R"]].to_numpy()


def model_radius_px(scene: Scene, table: pd.DataFrame) -> float:
    """The model's unit R in pixels: ``cranberry.radius_m * px_per_m`` when scene.yaml gives the radius, else the
    median fitted berry radius of the detections ``table`` (with the boom's ``boom_r_px``).

    A one-line error when the given radius is more than :data:`GIVEN_RADIUS_FACTOR` from the fitted one (a
    mistyped scale or radius), or when the boom is not larger than a berry.
    """
    fitted_px = float(table["r_px"].median())
    radius_px = fitted_px
    if scene.cranberry.radius_m is not None:
        radius_px = given_px(scene, "cranberry.radius_m", scene.cranberry.radius_m, fitted_px, "the berries measure")
    boom_px = float(table["boom_r_px"].min())
    if not boom_px > radius_px:  # the model's berries need a boom larger than one of them
        given = [
            k
            for k, v in (("boom_radius_m", scene.boom_radius_m), ("cranberry.radius_m", scene.cranberry.radius_m))
            if v is not None
        ]
        raise CranberryError(
            f"the boom ({boom_px:.3g} px) is not larger than a berry ({radius_px:.3g} px): "
            + (f"check {' and '.join(given)} against the scale" if given else "the boom is not where it was detected"),
            scene.yaml_path if given else scene.media,
        )
    return radius_px


def model_radius_rel_err(scene: Scene) -> float:
    """The relative error of the model's unit R that the scale brings: ``scale_rel_err`` when scene.yaml gives
    ``cranberry.radius_m`` (R in px = radius_m px_per_m), none for the berries' own radius (pixels over pixels).
    """
    return scene.scale_rel_err if scene.cranberry.radius_m is not None else 0.0


def measure(scene: Scene, detections: Detections, window_s: tuple[float, float] | None = None) -> ClusterMeasurement:
    """Tracks and observables of a cluster scene; g(r) over ``window_s`` (default: the whole video)."""
    need = {"frame", "t_s", "x_px", "y_px", "r_px", "boom_cx_px", "boom_cy_px", "boom_r_px"}
    if not need <= set(detections.table.columns):
        missing = ", ".join(sorted(need - set(detections.table.columns)))
        raise CranberryError(f"cluster detections lack the columns {missing}", scene.folder)
    table = given_boom(scene, detections)
    if table.empty:
        raise CranberryError("no berries detected", scene.media)
    radius_px = model_radius_px(scene, table)
    tracks = link_tracks(table, radius_px)
    boom = (
        table.groupby("frame", sort=True)
        .agg(
            t_s=("t_s", "first"),
            cx_px=("boom_cx_px", "first"),
            cy_px=("boom_cy_px", "first"),
            r_px=("boom_r_px", "first"),
        )
        .reset_index()
    )
    boom["r_R"] = boom["r_px"] / radius_px
    centre = tracks[["frame"]].merge(boom, on="frame", how="left")
    tracks["x_R"] = (tracks["x_px"].to_numpy() - centre["cx_px"].to_numpy()) / radius_px
    tracks["y_R"] = (tracks["y_px"].to_numpy() - centre["cy_px"].to_numpy()) / radius_px
    tracks["x_m"] = tracks["x_R"] * radius_px / scene.px_per_m
    tracks["y_m"] = tracks["y_R"] * radius_px / scene.px_per_m
    schedule = boom_schedule(boom["t_s"].to_numpy(), boom["r_R"].to_numpy())

    by_frame = {f: g[["x_R", "y_R"]].to_numpy() for f, g in tracks.groupby("frame")}
    rows = []
    for f, t, r_conf in boom[["frame", "t_s", "r_R"]].itertuples(index=False):
        if f in by_frame and len(by_frame[f]) >= 2:
            rows.append(
                {
                    "frame": int(f),
                    "t_s": float(t),
                    "boom_radius_R": float(r_conf),
                    **frame_observables(by_frame[f], r_conf),
                }
            )
    if not rows:
        raise CranberryError("fewer than two berries in every frame: no g(r) or clusters", scene.media)
    series = pd.DataFrame(rows)
    sel = series
    if window_s is not None:
        sel = series[(series["t_s"] >= window_s[0]) & (series["t_s"] <= window_s[1])]
        if sel.empty:
            raise CranberryError(f"no frame in the g(r) window {window_s} s", scene.media)
    frames = [by_frame[f] for f in sel["frame"]]
    r, g, g_err, peak, peak_err = g_of_r(frames, sel["boom_radius_R"].to_numpy() - 1.0)
    last = by_frame[int(series["frame"].iloc[-1])]
    s, count = cluster_size_distribution(clusters(last, CONTACT_DELTA)[1])
    return ClusterMeasurement(
        tracks=tracks[["frame", "t_s", "particle", "x_px", "y_px", "r_px", "x_R", "y_R", "x_m", "y_m"]],
        boom=boom,
        schedule=schedule,
        radius_px=radius_px,
        series=series,
        g_r=pd.DataFrame({"r_over_R": r, "g": g, "g_err": g_err}),
        peak=peak,
        peak_err=peak_err,
        sizes_final=pd.DataFrame({"size": s, "count": count}),
    )
