"""Float figures: the annotated side view of one scene, and the paper's Fig. 3(c)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from models import floating
from pipeline._shared.plot import pyplot, save_figure
from pipeline.core.media import Media

#: Fig. 3(c) surface-tension curves: a typical berry radius and contact angles (deg)
CURVE_RADIUS_M = 0.007
CURVE_CONTACT_ANGLES_DEG = (70.0, 90.0, 110.0)


def plot_annotated(path: Path, scene, berries: list[dict]) -> Path:
    """The first frame with the fitted waterline, each fitted circle and the meniscus band left out."""
    plt = pyplot()
    frame = next(iter(Media(scene.media, scene.frame_rate)))
    img = frame.rgb()
    h, w = img.shape[:2]
    fig, ax = plt.subplots(figsize=(min(12.0, 2.0 + w / 100), min(8.0, 1.0 + h / 100)))
    ax.imshow(img)
    xs = np.array([0.0, w - 1.0])
    if berries:
        b0 = berries[0]
        ax.plot(xs, b0["waterline_y_px"] + b0["waterline_slope"] * (xs - b0["x_px"]), "-", color="lime", lw=1,
                label="undisturbed waterline (fit)")
    t = np.linspace(0, 2 * np.pi, 361)
    for i, b in enumerate(berries, start=1):
        color = "orange" if b["warnings"] else "yellow"
        ax.plot(b["x_px"] + b["radius_px"] * np.cos(t), b["y_px"] + b["radius_px"] * np.sin(t), "-", color=color, lw=1)
        ax.plot([b["x_px"]], [b["y_px"]], "+", color=color, ms=6)
        band_y = b["waterline_y_px"] - b["band_px"]
        ax.plot([b["x_px"] - b["radius_px"], b["x_px"] + b["radius_px"]], [band_y, band_y], ":", color="cyan", lw=0.8)
        ax.annotate(f"{i}: h/R = {b['h_over_R']:.3f} ± {b['h_over_R_err']:.3f}\nR = {b['radius_m'] * 1e3:.2f} mm",
                    (b["x_px"], b["y_px"] - b["radius_px"] - 4), ha="center", va="bottom", color="white", fontsize=7,
                    bbox={"facecolor": "black", "alpha": 0.5, "pad": 1.5, "lw": 0})
    ax.plot([], [], ":", color="cyan", label="top of the meniscus band (left out of the fit)")
    ax.plot([], [], "-", color="yellow", label="geometric circle fit")
    ax.set_xlim(0, w)
    ax.set_ylim(h, 0)
    ax.legend(fontsize=7, loc="upper right")
    ax.set_title(f"{scene.name}: float", fontsize=9)
    fig.tight_layout()
    return save_figure(fig, path)


def _curves():
    rho = np.linspace(0.0, 1.0, 401)
    cubic = floating.cap_height_ratio(rho)
    grid = np.linspace(0.04, 0.96, 16)
    st = {theta: np.array([floating.cap_height_ratio_surface_tension(CURVE_RADIUS_M, r, theta) for r in grid])
          for theta in CURVE_CONTACT_ANGLES_DEG}
    return rho, cubic, grid, st


def paper_figures(measurements: list[dict]) -> dict:
    """Fig. 3(c): h/R against rho_c/rho_f (cubic, and with surface tension), inset 0.6-0.9, berries overlaid.

    Measured berries are placed at their surface-tension density ratio (the
    cubic's would put them on the cubic by construction), with its error
    (h/R, R and the assumed contact-angle range) as the horizontal bar.
    """
    plt = pyplot()
    rho, cubic, grid, st = _curves()
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    inset = ax.inset_axes([0.56, 0.52, 0.41, 0.44])
    styles = dict(zip(CURVE_CONTACT_ANGLES_DEG, ("C0--", "C2-.", "C1:")))
    for a in (ax, inset):
        a.plot(rho, cubic, "k-", lw=1.5, label="buoyancy only (paper's cubic)")
        for theta, values in st.items():
            a.plot(grid, values, styles[theta], lw=1,
                   label=f"with surface tension, R = {CURVE_RADIUS_M * 1e3:g} mm, θ = {theta:g}°")
    n_plotted = 0
    for m in measurements:
        for b in m.get("berries", []):
            x, xe = b.get("density_ratio_surface_tension"), b.get("density_ratio_surface_tension_err")
            if x is None or b.get("h_over_R") is None:
                continue
            for a in (ax, inset):
                a.errorbar(x, b["h_over_R"], xerr=xe, yerr=b["h_over_R_err"], fmt="o", color="C3", ms=4,
                           mfc="none", elinewidth=0.8, label="measured berries" if n_plotted == 0 and a is ax else None)
            n_plotted += 1
    ax.set_xlim(0, 1.15)
    ax.set_ylim(0, 2)
    ax.set_xlabel("density ratio ρ_c/ρ_f")
    ax.set_ylabel("cap height above the water h/R")
    ax.set_title("Fig. 3(c): floating height against density", fontsize=9)
    ax.legend(fontsize=6.5, loc="lower left")
    inset.set_xlim(0.6, 0.9)
    inset.set_ylim(0.3, 1.0)
    inset.tick_params(labelsize=6)
    inset.set_title("cranberries: 0.6-0.9", fontsize=7)
    ax.indicate_inset_zoom(inset, edgecolor="0.5")
    fig.tight_layout()
    return {"fig3c_cap_height.png": fig}
