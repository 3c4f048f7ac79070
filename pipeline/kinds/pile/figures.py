"""Pile figures: the annotated picture, the angle against time, and the paper's Fig. 6(c).

Each ``plot_*`` function draws what it is given (no media, no fitting) on
``ax`` or, when ``ax`` is None, on a new figure, and returns the axes;
:func:`paper_figures` composes them.
"""

from __future__ import annotations

import math

import numpy as np

from models import pile
from pipeline._shared.plot import pyplot

#: the wet-extension line of Fig. 6(c): a cranberry-sized sphere (m, kg/m^3) with water bridges
WET_RADIUS_M, WET_DENSITY_KG_M3 = 0.01, 750.0


def _axes(ax, figsize: tuple[float, float]):
    """(axes, whether made here): ``ax``, or the axes of a new figure of ``figsize`` (inches)."""
    return (pyplot().subplots(figsize=figsize)[1], True) if ax is None else (ax, False)


def _to_image(u, h, bx, by, roll):
    """Image pixels (x, y) of base-frame points (u along, h above the base line through (bx, by), roll rad)."""
    c, s = math.cos(roll), math.sin(roll)
    u, h = np.asarray(u, float), np.asarray(h, float)
    return bx + u * c + h * s, by + u * s - h * c


def plot_annotated(image: np.ndarray, rows, profile: dict, m: dict, name: str, ax=None):
    """The picture with the profile, the fitted flanks (solid where fitted), the base line and the angles.

    ``image``: the measured frame in the detections' pixels; ``rows``: its
    detections (profile points and base line); ``profile``: its
    :func:`pipeline.kinds.pile.measure.measure_profile`; ``m``: the
    measurement fields (angles, errors, roll). Returns the axes (a new
    figure's when ``ax`` is None).
    """
    ax, own = _axes(ax, (8, 8 * image.shape[0] / image.shape[1] + 0.6))
    bx, by = float(rows["base_x_px"].iloc[0]), float(rows["base_y_px"].iloc[0])
    roll = math.radians(float(rows["roll_deg"].iloc[0]))
    ax.imshow(image)
    ax.plot(rows["x_px"], rows["y_px"], ".", color="yellow", ms=1.5, label="profile")
    u = rows["u_px"].to_numpy()
    ub = np.array([u.min() - 0.15 * np.ptp(u), u.max() + 0.15 * np.ptp(u)])
    ax.plot(*_to_image(ub, [0, 0], bx, by, roll), "c-", lw=1, label=f"base line (roll {m['roll_deg']:+.2f}°)")
    for side, color in (("left", "lime"), ("right", "magenta")):
        fit = profile[side]["fit"]
        for lo, hi, style in ((0.0, profile["H_px"], ":"), (fit["h_lo"], fit["h_hi"], "-")):
            hh = np.array([lo, hi])
            ax.plot(*_to_image((hh - fit["intercept"]) / fit["slope"], hh, bx, by, roll), style, color=color, lw=1.5)
        ax.plot([], [], "-", color=color, label=f"{side} flank {m[f'{side}_deg']:.2f} ± {m[f'{side}_deg_err']:.2f}°")
    ax.set_xlim(0, image.shape[1])
    ax.set_ylim(image.shape[0], 0)
    ax.set_axis_off()
    ax.legend(loc="upper left", fontsize=8, framealpha=0.8)
    ax.set_title(
        f"{name}: angle {m['angle_deg']:.2f} ± {m['angle_deg_err']:.2f}° "
        f"(stat {m['angle_deg_stat_err']:.2f}, syst {m['angle_deg_syst_err']:.2f}); "
        f"arctan(2H/D) = {m['estimators']['height']['mean_deg']:.2f}°",
        fontsize=9,
    )
    if own:
        ax.figure.tight_layout()
    return ax


def plot_angle_vs_time(series, m: dict, name: str, ax=None):
    """The mean and flank angles against time, avalanches, the settled end and the final angle.

    ``series``: the angle_vs_time table (t_s, left_deg, right_deg,
    angle_deg); ``m``: the measurement fields (final angle, avalanches,
    settled_from_s). Returns the axes (a new figure's when ``ax`` is None).
    """
    ax, own = _axes(ax, (7, 4))
    t = series["t_s"]
    ax.plot(t, series["left_deg"], ".", color="C2", ms=2, label="left flank")
    ax.plot(t, series["right_deg"], ".", color="C4", ms=2, label="right flank")
    ax.plot(t, series["angle_deg"], "-", color="k", lw=1, label="mean")
    for i, ta in enumerate(m["avalanche_times_s"]):
        ax.axvline(ta, color="C3", lw=0.8, ls="--", label="avalanche" if i == 0 else None)
    ax.axvspan(m["settled_from_s"], float(t.iloc[-1]), color="0.9", label="settled (final angle)")
    ax.axhline(m["angle_deg"], color="C0", lw=1, label=f"final {m['angle_deg']:.2f} ± {m['angle_deg_err']:.2f}°")
    ax.axhline(m["geometric_angle_deg"], color="C1", lw=1, ls=":", label="geometric 3-D")
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("flank angle (deg)")
    ax.set_title(f"{name}: {m['n_avalanches']} avalanches; maximum angle {m['max_angle_deg']:.2f}°", fontsize=9)
    ax.legend(fontsize=7, ncol=2)
    if own:
        ax.figure.tight_layout()
    return ax


def plot_models(ax=None):
    """The models against mu_s: the friction curve theta = arctan(mu_s) and the geometric lines.

    The geometric angle of equal spheres (23.8 deg,
    :func:`models.pile.geometric_angle_deg`), the 2-D disc value (30 deg)
    and the wet extension for a cranberry-sized sphere with water bridges
    (:func:`models.pile.wet_angle_deg`, inputs WET_RADIUS_M,
    WET_DENSITY_KG_M3) are horizontal lines, with the range over pocket
    orientations (19.5-35.3 deg) shaded. Returns the axes (a new figure's
    when ``ax`` is None).
    """
    ax, _ = _axes(ax, (6.4, 4.4))
    mu = np.linspace(0.0, 1.0, 200)
    ax.plot(mu, pile.friction_angle_deg(mu), "k-", label="friction: θ = arctan μ_s")
    lo, hi = pile.stability_angle_deg(0.0), pile.stability_angle_deg(60.0)
    ax.axhspan(lo, hi, color="C1", alpha=0.08, label=f"one pocket, by orientation ({lo:.1f}–{hi:.1f}°)")
    ax.axhline(
        pile.geometric_angle_deg(), color="C1", lw=1.5, label=f"geometric, spheres: {pile.geometric_angle_deg():.1f}°"
    )
    ax.axhline(
        pile.disc_angle_deg(), color="C1", lw=1, ls="--", label=f"geometric, discs (2-D): {pile.disc_angle_deg():.1f}°"
    )
    wet = pile.wet_angle_deg(WET_RADIUS_M, WET_DENSITY_KG_M3)
    ax.axhline(
        wet,
        color="C0",
        lw=1,
        ls=":",
        label=f"wet spheres, R = {WET_RADIUS_M * 100:g} cm, ρ_c = {WET_DENSITY_KG_M3:g} kg/m³, water: {wet:.1f}°",
    )
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 50)
    ax.set_xlabel("static friction coefficient μ_s")
    ax.set_ylabel("angle of repose θ (deg)")
    return ax


def plot_scenes(measurements: list[dict], ax=None):
    """Each measured scene: a band (angle +- uncertainty) with a marker at the mu_s friction alone would need.

    ``measurements``: pile measurement.json contents (``scene``,
    ``angle_deg``, ``angle_deg_err``, ``friction_coefficient_err``). Returns
    the axes (a new figure's when ``ax`` is None).
    """
    ax, _ = _axes(ax, (6.4, 4.4))
    for i, m in enumerate(measurements):
        a, e = m["angle_deg"], m["angle_deg_err"]
        color = f"C{(i % 8) + 2}" if i % 8 != 1 else "C9"
        ax.axhspan(a - e, a + e, color=color, alpha=0.25)
        ax.errorbar(
            pile.friction_coefficient(a),
            a,
            yerr=e,
            xerr=m.get("friction_coefficient_err"),
            fmt="o",
            color=color,
            ms=4,
            label=f"{m['scene']}: {a:.1f} ± {e:.1f}°",
        )
    return ax


def paper_figures(measurements: list[dict]) -> dict:
    """Fig. 6(c): angle of repose against the static friction coefficient, friction vs geometric model.

    :func:`plot_models` with the measured scenes (:func:`plot_scenes`) over it.
    """
    ax = plot_scenes(measurements, plot_models())
    ax.set_title("Fig. 6(c): angle of repose, friction vs. geometry (bands: measured scenes)", fontsize=9)
    ax.legend(fontsize=7, loc="lower right")
    ax.figure.tight_layout()
    return {"fig6c_angle_of_repose.png": ax.figure}
