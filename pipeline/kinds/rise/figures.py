"""Rise figures: the fit of one scene, and the paper's Fig. 2(c, d)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from models import rise
from pipeline._shared.plot import pyplot, save_figure


def plot_fit(path: Path, name: str, track, m: dict) -> Path:
    """z(t) with the model fit and the terminal-window line, and the residuals (mm)."""
    plt = pyplot()
    table = track.table
    usable = table[table["usable"]]
    fit = track.fit
    fig, (ax, axr) = plt.subplots(2, 1, figsize=(7, 6), sharex=True, gridspec_kw={"height_ratios": [3, 1]})
    ax.plot(usable["t_s"], usable["z_m"] * 100, ".", color="0.7", ms=3, label="track (left out of the fit)")
    ax.plot(fit["t_s"], fit["z_m"] * 100, ".", color="C3", ms=3, label="fitted frames")
    t = fit["t_s"].to_numpy()
    if m["tau_s_source"] == "fit":
        from pipeline.kinds.rise.fit import fit_full

        res = fit_full(t, fit["z_m"].to_numpy())
        tt = np.linspace(t[0], t[-1], 400)
        ax.plot(tt, res.eval(t=tt) * 100, "k-", lw=1,
                label=f"model: v_T = {m['v_T_m_s']:.4f} ± {m['v_T_m_s_err']:.4f} m/s, "
                      f"τ_s = {m['tau_s_s'] * 1e3:.1f} ± {m['tau_s_s_err'] * 1e3:.1f} ms")
        resid = fit["z_m"].to_numpy() - res.eval(t=t)
    else:
        coef = np.polyfit(t, fit["z_m"].to_numpy(), 1)
        ax.plot(t, np.polyval(coef, t) * 100, "k-", lw=1, label=f"line: v_T = {m['v_T_m_s']:.4f} m/s (terminal throughout)")
        resid = fit["z_m"].to_numpy() - np.polyval(coef, t)
    if "v_T_linear_m_s" in m:
        ax.plot([], [], " ", label=f"paper's linear fit (t - t0 > 3 τ_s): v_T = {m['v_T_linear_m_s']:.4f} m/s")
    if m.get("arrived_at_surface_s") is not None:
        ax.axvline(m["arrived_at_surface_s"], color="C0", ls=":", label="at the surface")
    ax.set_ylabel("height risen z (cm)")
    ax.set_title(f"{name}: rise")
    ax.legend(fontsize=7, loc="upper left")
    axr.plot(t, resid * 1e3, ".", color="C3", ms=3)
    axr.axhline(0, color="k", lw=0.5)
    axr.set_xlabel("time t (s)")
    axr.set_ylabel("residual (mm)")
    fig.tight_layout()
    return save_figure(fig, path)


def paper_figures(measurements: list[dict]) -> dict:
    """Fig. 2(c): v_T and tau_s against R; Fig. 2(d): rise time T_R against R for several depths.

    rho_c/rho_f = 0.7 and c_D = 0.4 as in the paper; measured scenes are
    overlaid at their radius (their own density ratio differs, so they are
    marked, not expected to fall on the curve).
    """
    plt = pyplot()
    radius = np.linspace(0.003, 0.012, 200)
    rho, cd = 0.7, 0.4
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(10, 4.2))
    ax.plot(radius * 100, rise.terminal_velocity(radius, rho, cd), "C3-", label="model")
    ax.set_ylabel("terminal velocity v_T (m/s)")
    ax2.plot(radius * 100, rise.transient_time(radius, rho, cd) * 1e3, "C0-", label="model")
    ax2.set_ylabel("transient time τ_s (ms)")
    for m in measurements:
        # rescale each berry to rho = 0.7 with its own fitted density ratio (same c_D):
        # v_T ~ sqrt(1 - rho), tau_s ~ v_T (rho + 1/2) / (1 - rho)
        r_m, rho_m = m["radius_m"] * 100, m["density_ratio"]
        sv = np.sqrt((1 - rho) / (1 - rho_m))
        st = sv * ((rho + 0.5) / (1 - rho)) / ((rho_m + 0.5) / (1 - rho_m))
        ax.errorbar(r_m, m["v_T_m_s"] * sv, yerr=m["v_T_m_s_err"] * sv, xerr=m["radius_m_err"] * 100,
                    fmt="o", color="C3", ms=4)
        if m.get("tau_s_source") == "fit":
            ax2.errorbar(r_m, m["tau_s_s"] * st * 1e3, yerr=m["tau_s_s_err"] * st * 1e3,
                         xerr=m["radius_m_err"] * 100, fmt="s", color="C0", ms=4)
    for a in (ax, ax2):
        a.axvspan(0.5, 1.0, color="0.92", zorder=-1)
        a.set_xlabel("berry radius R (cm)")
        a.plot([], [], "ko", ms=4, label="measured scenes, rescaled to ρ_c/ρ_f = 0.7")
        a.legend(fontsize=8, loc="upper left")
    fig.suptitle("Fig. 2(c): ρ_c/ρ_f = 0.7, c_D = 0.4 (markers rescaled with each berry's fitted density ratio)",
                 fontsize=10)
    fig.tight_layout()
    figures = {"fig2c_terminal_velocity.png": fig}

    fig, ax = plt.subplots(figsize=(6, 4.2))
    for depth, style in ((0.25, ":"), (0.5, "-"), (1.0, "--")):
        ax.plot(radius * 100, rise.rise_time(depth, radius, rho, cd), "k" + style, label=f"depth {depth:g} m")
    ax.axvspan(0.5, 1.0, color="0.92", zorder=-1)
    ax.set_xlabel("berry radius R (cm)")
    ax.set_ylabel("rise time T_R (s)")
    ax.set_title("Fig. 2(d): time to rise from rest, ρ_c/ρ_f = 0.7, c_D = 0.4", fontsize=9)
    ax.legend()
    fig.tight_layout()
    figures["fig2d_rise_time.png"] = fig
    return figures
