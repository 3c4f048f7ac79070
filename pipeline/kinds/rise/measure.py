"""Rise scenes: detections to the height track z(t) and the window to fit.

Heights are measured along the scene's ``up`` direction from the first
detection, in metres (``px_per_m``); ``x_m`` is the lateral position. The
fit window starts at the first usable detection and ends before the berry
reaches the surface: the surface level is where the berry comes to rest (the
median height over the last ``REST_TAIL_S`` when the berry is slow there;
detections cut by the picture's edge count where they continue the track: a
berry floating partly above the top edge is cut by it but still, one that
leaves the frame keeps moving), and points within
``SURFACE_MARGIN_R`` radii below the highest point or the rest level are left
out, which removes the deceleration and the bobbing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from pipeline.core.detections import Detections
from pipeline.core.errors import CranberryError
from pipeline.core.scene import Scene

SURFACE_MARGIN_R = 1.5
#: the berry is at rest when its median speed over the last this many seconds (at least 3 frames)
#: is below a quarter of its peak speed
REST_TAIL_S = 0.2
MIN_FIT_POINTS = 8


@dataclass
class RiseTrack:
    """The berry's track (SI units) and the slice of it that follows the rise model."""

    table: pd.DataFrame  # t_s, x_m, z_m, r_m, usable, in_fit
    radius_px: float  # median moment radius of the usable detections
    edge_radii_px: np.ndarray  # silhouette radii (edge.py) of the fitted frames that have one, in time order
    arrived: bool  # came to rest at the surface inside the video
    t_arrival_s: float | None

    @property
    def fit(self) -> pd.DataFrame:
        return self.table[self.table["in_fit"]]


def measure(scene: Scene, detections: Detections) -> RiseTrack:
    d = detections.table
    found = d["found"].astype(bool)
    usable = found & ~d["edge"].astype(bool)
    if usable.sum() < MIN_FIT_POINTS:
        raise CranberryError(
            f"the berry is found in only {int(usable.sum())} frames (need {MIN_FIT_POINTS})", scene.media
        )
    ux, uy = scene.up
    x, y = d["x_px"].to_numpy(), d["y_px"].to_numpy()
    z_px = x * ux + y * uy
    lat_px = x * (-uy) + y * ux
    first = int(np.flatnonzero(usable.to_numpy())[0])
    z_px = z_px - z_px[first]
    lat_px = lat_px - lat_px[first]
    radius_px = float(np.nanmedian(d.loc[usable, "r_px"]))
    s = scene.px_per_m
    table = pd.DataFrame({"t_s": d["t_s"], "x_m": lat_px / s, "z_m": z_px / s, "r_m": d["r_px"] / s, "usable": usable})

    t = table["t_s"].to_numpy()
    z = table["z_m"].to_numpy()
    ok = usable.to_numpy()
    r_m = radius_px / s
    zu = z[ok]
    # a berry that leaves the frame: its last detection touches the border or it vanishes for good
    last_found = int(np.flatnonzero(found.to_numpy())[-1])
    left_early = bool(d["edge"].iloc[last_found]) or last_found < len(d) - max(3, len(d) // 20)
    # at rest: judged on the usable detections and those cut by the border that continue the track
    # (within 2 R sideways of its last usable point, at most R below its top): a berry floating partly
    # above the picture's top edge has a biased but still centroid; one leaving the frame keeps moving,
    # and a still red patch elsewhere at the border is no berry
    last_ok = int(np.flatnonzero(ok)[-1])
    lat = lat_px / s
    on = ok | (found.to_numpy() & (np.abs(lat - lat[last_ok]) < 2 * r_m) & (z >= zu.max() - r_m))
    tf, zf = t[on], z[on]
    speed = np.abs(np.gradient(zf, tf)) if tf.size > 2 else np.zeros_like(zf)
    v_peak = float(np.percentile(speed, 95))
    tail = slice(min(int(np.searchsorted(tf, tf[-1] - REST_TAIL_S)), tf.size - 3), None)
    at_rest = v_peak > 0 and float(np.median(speed[tail])) < 0.25 * v_peak
    if left_early and not at_rest:
        raise CranberryError(
            f"the berry leaves the frame at t = {t[last_found]:.3f} s (frame {last_found}) "
            "before reaching the surface; film the whole rise or set 'roi'",
            scene.media,
        )
    top = float(zu.max())
    limit = top - SURFACE_MARGIN_R * r_m
    t_arrival = None
    if at_rest:
        rest = float(np.median(zf[tail]))
        limit = min(limit, rest - SURFACE_MARGIN_R * r_m)
        t_arrival = float(tf[np.argmax(zf >= rest - 0.5 * r_m)])
    in_fit = ok & (z < limit)
    # only the approach: nothing after the berry first crosses the limit
    cross = np.flatnonzero(ok & (z >= limit))
    if cross.size:
        in_fit &= np.arange(len(z)) < cross[0]
    table["in_fit"] = in_fit
    if in_fit.sum() < MIN_FIT_POINTS:
        raise CranberryError(
            f"only {int(in_fit.sum())} frames of rise before the surface (need {MIN_FIT_POINTS})", scene.media
        )
    # the silhouette radius of the fitted frames only: at the surface the waterline, its meniscus and the
    # air above cross the outline (those frames gave edge radii 0.5-3 % larger on the tilted and blur presets)
    edge = d["r_edge_px"].to_numpy()[in_fit] if "r_edge_px" in d else np.empty(0)
    return RiseTrack(
        table=table, radius_px=radius_px, edge_radii_px=edge[np.isfinite(edge)], arrived=at_rest, t_arrival_s=t_arrival
    )
