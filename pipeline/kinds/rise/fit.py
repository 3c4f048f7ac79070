"""Rise scenes: fit the height track against the rise model of :mod:`models.rise`.

Two fits, both reported:

* the full model (lmfit, least squares)
  z(t) = z0 + v_T tau_s ln cosh(max(t - t0, 0) / tau_s),
  release from rest at t0 (the berry is still before t0); its standard
  errors are lmfit's (covariance scaled by the reduced chi-square, i.e. by
  the residual scatter), inflated by sqrt((1 + r1) / (1 - r1)) for the
  lag-1 autocorrelation r1 of the residuals (neighbouring frames share blur
  and compression errors), and replaced by a delete-one-block jackknife
  where that is larger (slowly varying errors: light, lens, refraction);
* the paper's linear fit z = z0 + v_T t on the terminal window t - t0 > 3 tau_s
  (where v > 0.995 v_T; the slope is biased low by at most 0.5 %: the bias is
  measured by the same line through the fitted model, reported as
  ``v_T_linear_bias_m_s`` and included in ``v_T_linear_m_s_err``).

A berry already rising at its terminal velocity in the first frame (the
fitted release more than IN_VIEW_FRACTION of the transient before it) gets
v_T from a line over the whole clip and tau_s from the model; the end of a
transient before the clip (97 % of v_T in the first frame: the line 0.3 %
low) is measured by the same line through the model with that tau_s fitted
to the clip (:func:`_terminal_bias`) and included in ``v_T_m_s_err``.

Both fits' errors carry systematic floors of the tracking, added in quadrature:
v_T (either fit) +- :data:`V_T_SYST_REL` v_T and tau_s +- :data:`TAU_SYST_REL` tau_s,
relative. They were set on the coverage benchmark's floor split
(``benchmarks/bench_coverage.py --split floor``: 20 random synthetic scenes, seeds
30000-30019, 60-240 fps, blur, noise, dropped frames, H.264/HEVC) as the floor that
makes the rms of (measured - truth) / error 1 there (3.2e-4, 3.3e-4 for the linear fit,
4.3e-3), and are checked on other seeds (the check split, 20000 + i); the statistical
errors alone gave rms z 1.59 (v_T) and 1.51 (tau_s), 85 % and 79 % of |z| <= 2, on the floor split.

From (v_T, tau_s) follow the density ratio rho = (k - 1/2) / (k + 1),
k = g tau_s / v_T, and c_D = 8 g R (1 - rho) / (3 v_T^2)
(:func:`models.rise.density_ratio_from_rise`); a density ratio given in
scene.yaml is used instead when present. The bobbing at the surface after the
rise is measured and set against :mod:`models.bobbing` by
:mod:`pipeline.kinds.rise.bobbing` (the ``bob_*`` fields). When the berry is already at
terminal velocity in the first frame, tau_s cannot be measured: it is
inferred from the model (with the scene's density ratio, or c_D = 0.4 +- 0.1),
and a warning says so.
"""

from __future__ import annotations

import math
from functools import partial
from pathlib import Path

import lmfit
import numpy as np
from numpy.polynomial import Polynomial

from models import rise
from pipeline._shared.annotate import ANNOTATED
from pipeline._shared.numerics import autocorrelation_inflation, block_jackknife
from pipeline._shared.plausible import radius_warning
from pipeline.core.detections import Detections
from pipeline.core.errors import CranberryError
from pipeline.core.kind import Analysis
from pipeline.core.scene import Scene
from pipeline.kinds.rise.annotate import annotated_video
from pipeline.kinds.rise.bobbing import measure_bobbing
from pipeline.kinds.rise.distortion import lens_shifts
from pipeline.kinds.rise.figures import plot_fit
from pipeline.kinds.rise.measure import measure

TERMINAL_WINDOW_TAUS = 3.0
#: the transient counts as "in view" when the first fitted frame is slower than this fraction of v_T
IN_VIEW_FRACTION = 0.95
ASSUMED_CD, ASSUMED_CD_ERR = 0.4, 0.1
#: relative systematic floors of v_T and tau_s (module docstring: set on the coverage benchmark's floor split)
V_T_SYST_REL, TAU_SYST_REL = 3.3e-4, 4.4e-3
#: density ratios and drag coefficients a rising berry may have; its v_T lies between theirs
PLAUSIBLE_DENSITY_RATIO = (0.3, 0.98)
PLAUSIBLE_CD = (0.1, 1.5)
#: the largest g tau_s / v_T a fit may give: k = (rho + 1/2) / (1 - rho) (the paper's tau_s with added mass)
#: is 1e6 at rho = 1 - 1.5e-6, a berry no rise video can tell from water (and rho rounds to 1 near k = 1e16)
MAX_G_TAU_OVER_V = 1e6
#: silhouette radii needed for the edge radius
MIN_EDGE_FRAMES = 3
#: the edge radius's offset common to all frames, in units of its frame-to-frame spread (set on the
#: coverage benchmark's floor split: :func:`measured_radius`)
EDGE_COMMON_SPREAD = 2.0
#: a warning names the lens's distortion where its shift of v_T is more than this share of v_T's error
LENS_WARN_SHARE = 0.7
#: relative difference allowed between a berry's silhouette radius and its caliper radius (shape)
RADIUS_SHAPE_REL = 0.03


def z_model(t, z0, t0, v_T, tau):
    """Height (m) of a berry released from rest at t0: z0 + v_T tau ln cosh(max(t - t0, 0) / tau)."""
    s = np.clip(np.asarray(t) - t0, 0.0, None)
    return z0 + v_T * tau * np.asarray(rise.log_cosh(s / tau))


def measured_radius(track, r_moment_m: np.ndarray, scene: Scene) -> tuple[float, float, str, float]:
    """(radius, standard error without the scale's, "edge" or "moment", median moment radius) in metres.

    The silhouette radius (:mod:`pipeline.kinds.rise.edge`) is the median of
    the fitted frames that have one (at least MIN_EDGE_FRAMES), and its error
    is estimated from their spread s (standard deviation, px) over the n
    frames: sigma_R = s sqrt(1/n + k^2), k = EDGE_COMMON_SPREAD (the scale's
    own uncertainty, common to every length of the scene, is left to the
    caller: :func:`analyze` adds it once). The s / sqrt(n) of independent frames is not
    all: the edge sits 0.05-0.25 px inside the true outline in every frame
    alike (H.264 and 4:2:0 chroma blur the curved outline, the light and the
    background shift the half-way level), and that common offset grows with
    the frame-to-frame scatter the same effects cause. k = 2.0 makes the rms
    of (R - truth) / sigma_R 1.01 (95 % of |z| <= 2) on the coverage
    benchmark's floor split (``benchmarks/bench_coverage.py --kinds rise
    --split floor --n 20``, seeds 30000-30019; a fixed 0.3 px of edge location
    and the frames at the surface too gave rms z 0.38 there). Without enough
    edges, the moment radius of the fitted frames (spread / sqrt(n) and half a
    pixel).
    """
    s = scene.px_per_m
    moment = float(np.median(r_moment_m))
    edges = track.edge_radii_px
    if edges.size >= MIN_EDGE_FRAMES:
        radius = float(np.median(edges)) / s
        err = float(np.std(edges, ddof=1)) * math.sqrt(1.0 / edges.size + EDGE_COMMON_SPREAD**2) / s
        source = "edge"
    else:
        radius, source = moment, "moment"
        err = math.hypot(float(np.std(r_moment_m)) / math.sqrt(r_moment_m.size), 0.5 / s)
    return radius, err, source, moment


def berry_scale_check(
    v_t: float, v_err: float, measured: float, measured_err: float, caliper: float, scale_rel_err: float = 0.0
) -> tuple[dict, list[str]]:
    """The berry as its own ruler: v_T on the scale R_px / R_caliper, and a warning when the scales disagree.

    ``v_err`` and ``measured_err`` are the standard errors of v_T (m/s) and of
    the measured radius (m) without the scale's relative uncertainty
    ``scale_rel_err``, which both share. v_T scales as 1 / (px per m), so on
    the berry's own scale v_T' = v_T R_caliper / R_measured, in which the
    scale cancels: sigma(v_T') / v_T' = sqrt((v_err / v_T)^2 +
    (measured_err / R_measured)^2 + RADIUS_SHAPE_REL^2). The two scales
    disagree when |R_measured / R_caliper - 1| exceeds 2 standard
    uncertainties, those of the measured radius (the scale's included) and
    RADIUS_SHAPE_REL (a berry is not a perfect sphere: its silhouette radius
    and its caliper reading differ by a few per cent).
    """
    ratio = measured / caliper
    with_scale = math.hypot(measured_err, measured * scale_rel_err)
    sigma = math.hypot(with_scale / caliper, RADIUS_SHAPE_REL)
    v_b = v_t / ratio
    fields = {
        "radius_measured_m": measured,
        "radius_measured_m_err": with_scale,
        "scale_ratio_berry_over_given": ratio,
        "scale_ratio_berry_over_given_err": sigma,
        "v_T_berry_scale_m_s": v_b,
        "v_T_berry_scale_m_s_err": abs(v_b) * math.hypot(v_err / v_t, measured_err / measured, RADIUS_SHAPE_REL),
    }
    warnings = []
    if abs(ratio - 1.0) > 2.0 * sigma:
        warnings.append(
            f"the measured radius ({measured * 1e3:.2f} +- {with_scale * 1e3:.2f} mm) differs from "
            f"cranberry.radius_m ({caliper * 1e3:.2f} mm) by {100 * (ratio - 1):+.1f} %: the scale is "
            "probably not in the berry's plane (a ruler on the front glass, or at another depth?); on "
            f"the berry's own scale v_T = {v_b:.4g} m/s (v_T_berry_scale_m_s); give 'optics' in "
            "scene.yaml to correct the ruler's scale"
        )
    return fields, warnings


def plausibility_warnings(v_t: float, radius_m: float, radius_given: bool) -> list[str]:
    """Warnings for a radius outside PLAUSIBLE_RADIUS_M and a v_T no rising berry of that radius reaches.

    The v_T bounds are :func:`models.rise.terminal_velocity` at the extremes
    of PLAUSIBLE_DENSITY_RATIO and PLAUSIBLE_CD. A radius a typing slip of
    the scale explains (:data:`pipeline._shared.plausible.SCALE_SLIPS`) names it.
    """
    out = []
    if not radius_given and radius_warning(radius_m):
        out.append(radius_warning(radius_m))
    v_lo = float(rise.terminal_velocity(radius_m, PLAUSIBLE_DENSITY_RATIO[1], PLAUSIBLE_CD[1]))
    v_hi = float(rise.terminal_velocity(radius_m, PLAUSIBLE_DENSITY_RATIO[0], PLAUSIBLE_CD[0]))
    if not v_lo <= v_t <= v_hi:
        out.append(
            f"v_T = {v_t:.3g} m/s is outside the {v_lo:.2g}-{v_hi:.2g} m/s a berry of radius "
            f"{radius_m * 1e3:.3g} mm rises at (density ratio {PLAUSIBLE_DENSITY_RATIO[0]:g}-"
            f"{PLAUSIBLE_DENSITY_RATIO[1]:g}, c_D {PLAUSIBLE_CD[0]:g}-{PLAUSIBLE_CD[1]:g}): "
            "check px_per_m and frame_rate"
        )
    return out


def _linear_fit(t: np.ndarray, z: np.ndarray) -> tuple[float, float, float, np.ndarray]:
    """Least-squares line; slope, its inflated standard error, intercept, residuals."""
    a = np.column_stack([t - t.mean(), np.ones_like(t)])
    coef, *_ = np.linalg.lstsq(a, z, rcond=None)
    res = z - a @ coef
    dof = max(t.size - 2, 1)
    se = math.sqrt(float(res @ res) / dof / float(((t - t.mean()) ** 2).sum()))
    return float(coef[0]), se * autocorrelation_inflation(res), float(coef[1] - coef[0] * t.mean()), res


def _terminal_bias(t: np.ndarray, z: np.ndarray, result: lmfit.model.ModelResult, tau: float) -> float:
    """Slope of the least-squares line through :func:`z_model` fitted with tau_s held at ``tau`` (s), minus
    that model's v_T (m/s): what a line over the clip misses of the end of a transient (0 for a berry long at
    terminal velocity: the fitted release then lies far before the clip)."""
    params = result.params.copy()
    params["tau"].set(value=tau, vary=False)
    refit = result.model.fit(z, params, t=t)
    return _linear_fit(t, refit.eval(t=t))[0] - refit.params["v_T"].value


def _terminal_line(t: np.ndarray, z: np.ndarray, t0: float, tau: float) -> float:
    """Slope (m/s) of the paper's line over the terminal window t - t0 > TERMINAL_WINDOW_TAUS tau_s, NaN
    with fewer than 5 points in it."""
    window = t - t0 > TERMINAL_WINDOW_TAUS * tau
    return _linear_fit(t[window], z[window])[0] if window.sum() >= 5 else math.nan


def fit_full(t: np.ndarray, z: np.ndarray) -> lmfit.model.ModelResult:
    """Fit :func:`z_model`, from several starting points; the best chi-square wins."""
    n = t.size
    v0, _, _, res = _linear_fit(t[n // 2 :], z[n // 2 :])
    v0 = max(v0, 1e-4)
    noise = max(float(np.std(res)), 1e-7)
    moving = np.flatnonzero(z - z[0] > 5 * noise)
    t_move = float(t[moving[0]]) if moving.size else float(t[0])
    model = lmfit.Model(z_model)
    best = None
    for tau0 in (0.03, 0.1, 0.3):
        params = model.make_params(z0=float(z[0]), t0=t_move - 0.3 * tau0, v_T=v0, tau=tau0)
        params["v_T"].set(min=1e-6)
        params["tau"].set(min=1e-4, max=20.0)
        params["t0"].set(min=float(t[0]) - 20.0, max=float(t[-1]))
        result = model.fit(z, params, t=t)
        if best is None or result.chisqr < best.chisqr:
            best = result
    return best


def analyze(scene: Scene, detections: Detections, out_dir: Path, progress: bool = False) -> Analysis:
    """Measurement fields of the rise, with ``track.csv``, the ``fit.png`` of the fitted curve and the
    annotated video (:mod:`pipeline.kinds.rise.annotate`)."""
    track = measure(scene, detections)
    fit = track.fit
    t, z = fit["t_s"].to_numpy(), fit["z_m"].to_numpy()
    warnings = detections.warnings
    result = fit_full(t, z)
    p = result.params
    inflate = autocorrelation_inflation(result.residual)
    v_t, t0, tau = p["v_T"].value, p["t0"].value, p["tau"].value
    in_view = math.tanh(max(t[0] - t0, 0.0) / tau) < IN_VIEW_FRACTION
    out: dict = {}

    # the scale's relative uncertainty is common to every length and speed of the scene: each error below
    # is first without it (``own``), and it is added once per quantity, with its sign where two combine
    rel = scene.scale_rel_err
    # radius: given (a caliper), or measured on the silhouette (the moment radius where too few edges)
    measured, measured_err, radius_source, moment = measured_radius(track, fit["r_m"].to_numpy(), scene)
    radius_scaled = scene.cranberry.radius_m is None  # a measured radius is on the scale, a caliper's is not
    if not radius_scaled:
        radius, radius_own_err = scene.cranberry.radius_m, 0.0
    else:
        # a berry is no sphere: its silhouette radius from one side differs from its smallest semi-axis by
        # a few per cent (the POV-Ray berry, 1.05 R wide and turned about the vertical, gave +3.4-3.8 %,
        # 0.3 px, with a frame spread of 0.05 px); RADIUS_SHAPE_REL keeps the quoted radius honest for it
        radius, radius_own_err = measured, math.hypot(measured_err, RADIUS_SHAPE_REL * measured)

    def refit(tt, zz):
        """(v_T, tau_s, the paper's line's v_T or NaN) of the same fits on another track: the model's (started
        at the clip's best fit), or the line's over the clip with tau_s kept."""
        if not in_view:
            return _linear_fit(tt, zz)[0], tau, math.nan
        p2 = result.model.fit(zz, result.params.copy(), t=tt).params  # from the clip's own best fit
        return p2["v_T"].value, p2["tau"].value, _terminal_line(tt, zz, p2["t0"].value, p2["tau"].value)

    # an uncalibrated lens's distortion, between the ruler and the track: one standard uncertainty of each
    lens = lens_shifts(scene, detections, (v_t, tau, _terminal_line(t, z, t0, tau)), track.radius_px, refit)
    lens_v, lens_tau, lens_line, lens_r = (
        (lens["v_T"], lens["tau_s"], lens["v_T_linear"], lens["radius"]) if lens else (0.0, 0.0, 0.0, 0.0)
    )
    if radius_scaled:
        radius_own_err = math.hypot(radius_own_err, lens_r * radius)
    radius_err = math.hypot(radius_own_err, radius * rel) if radius_scaled else 0.0

    # the paper's linear fit on the terminal window
    term = t - t0 > TERMINAL_WINDOW_TAUS * tau
    if term.sum() >= 5:
        v_lin, v_lin_err, _, _ = _linear_fit(t[term], z[term])
        # the window's speed is still below v_T by up to 0.5 %: the same line through the fitted
        # model measures that bias, which goes into the uncertainty (the value stays the paper's)
        bias = _linear_fit(t[term], result.eval(t=t[term]))[0] - v_t
        out.update(
            v_T_linear_m_s=v_lin,
            v_T_linear_m_s_err=math.hypot(v_lin_err, bias, v_lin * rel, v_lin * V_T_SYST_REL, v_lin * lens_line),
            v_T_linear_bias_m_s=bias,
        )
    else:
        warnings.append(
            f"fewer than 5 frames in the terminal window (t - t0 > {TERMINAL_WINDOW_TAUS:g} tau_s): no linear fit"
        )

    rho_known = scene.cranberry.density_ratio
    if in_view and p["v_T"].stderr is not None and p["tau"].stderr is not None:
        v_err, tau_err = p["v_T"].stderr * inflate, p["tau"].stderr * inflate
        cov = (
            np.array(result.covar)[np.ix_([2, 3], [2, 3])] * inflate**2
            if result.covar is not None
            else np.diag([v_err**2, tau_err**2])
        )
        # slowly varying errors (lighting, lens) are invisible to the residual scatter: a block
        # jackknife sees them; the larger of the two estimates is kept
        jack = block_jackknife(t, z, result, lambda p: [p["v_T"].value, p["tau"].value])
        scale = np.sqrt(np.maximum(np.diag(jack) / np.diag(cov), 1.0))
        cov = cov * np.outer(scale, scale)
        cov += np.diag([(v_t * V_T_SYST_REL) ** 2, (tau * TAU_SYST_REL) ** 2])  # the tracking's floors
        shift = np.array([v_t * lens_v, tau * lens_tau])
        cov += np.outer(shift, shift)  # the lens moves both together
        v_own_err, tau_err = float(np.sqrt(cov[0, 0])), float(np.sqrt(cov[1, 1]))
        v_err = math.hypot(v_own_err, v_t * rel)  # v_T in m/s scales as 1 / px_per_m; tau_s in s does not
        k = rise.STANDARD_GRAVITY * tau / v_t
        if rho_known is None and not rise.ADDED_MASS_COEFFICIENT < k < MAX_G_TAU_OVER_V:
            why = "<= 1/2" if k <= rise.ADDED_MASS_COEFFICIENT else f">= {MAX_G_TAU_OVER_V:g}"
            raise CranberryError(
                f"the fitted rise (v_T = {v_t:.3g} m/s, tau_s = {tau:.3g} s, g tau_s / v_T = {k:.2g} {why}) is "
                "impossible for a berry lighter than water: check 'px_per_m' (pixels per metre) and "
                "'frame_rate' (a slow-motion file's capture rate)",
                scene.yaml_path,
            )
        rho, rho_err, cd, cd_err = _infer(v_t, tau, cov, radius, radius_own_err, radius_scaled, rel, rho_known)
        rho_own_err = _infer(v_t, tau, cov, radius, radius_own_err, radius_scaled, 0.0, rho_known)[1]
        tau_source = "fit"
        curve = partial(z_model, **result.best_values)  # z_m of t_s, drawn in fit.png
    else:
        # terminal from the first frame: v_T from a line, tau_s from the model
        v_t, v_own_err, z_at_0, _ = _linear_fit(t, z)
        v_own_err = math.hypot(v_own_err, v_t * V_T_SYST_REL, v_t * lens_v)
        v_err = math.hypot(v_own_err, v_t * rel)
        curve = Polynomial([z_at_0, v_t])
        if rho_known is not None:
            rho, rho_err, rho_own_err = rho_known, 0.0, 0.0
            cd = float(rise.drag_coefficient_from_rise(v_t, radius, rho))
            # c_D ~ R / v_T^2: the scale's part is rel (a measured R shares it) or 2 rel (a caliper's R)
            cd_scale = (1.0 if radius_scaled else 2.0) * rel
            cd_err = cd * math.hypot(2 * v_own_err / v_t, radius_own_err / radius, cd_scale)
            tau = v_t * (rho + rise.ADDED_MASS_COEFFICIENT) / ((1 - rho) * rise.STANDARD_GRAVITY)
            tau_err = tau * v_err / v_t
        else:
            cd, cd_err = ASSUMED_CD, ASSUMED_CD_ERR
            (rho, tau), (rho_err, tau_err), rho_own_err = assumed_drag_rise(
                v_t, v_own_err, radius, radius_own_err, radius_scaled, rel, scene
            )
        # the clip may still hold the end of the transient (a berry at 97 % of v_T in its first frame: the
        # line 0.3 % low): the model with that tau_s, fitted, measures the line's bias, an uncertainty of v_T
        bias = _terminal_bias(t, z, result, tau)
        v_own_err = math.hypot(v_own_err, bias)
        v_err = math.hypot(v_own_err, v_t * rel)
        t0 = math.nan
        tau_source = "model"
        warnings.append(
            "the berry is already at terminal velocity in the first frame: tau_s is inferred "
            "from the model, not measured"
        )
    warnings.extend(plausibility_warnings(v_t, radius, scene.cranberry.radius_m is not None))
    if lens and abs(lens_v) * v_t > LENS_WARN_SHARE * v_err:
        warnings.append(
            f"an uncalibrated lens's distortion ({100 * lens['k1']:g} % at the picture's corners) may move v_T by "
            f"{100 * abs(lens_v):.2f} %, most of its error (+- {100 * v_err / v_t:.2f} %): calibrate the lens "
            "('cranberry calibrate-lens', then 'camera:' in scene.yaml), or film the rise in the middle of the "
            "picture with the ruler beside it"
        )

    def rho_at(v, r):
        """rho with v_T and R moved by the scale: given, from (v_T, tau_s) (tau_s in s has no scale), or at
        the assumed c_D; 0 where none is positive (the bobbing model clips rho into (0, 1))."""
        if rho_known is not None:
            return rho
        try:
            return float(
                rise.density_ratio_from_rise(v, tau) if tau_source == "fit" else _terminal_model(v, r, ASSUMED_CD)[0]
            )
        except ValueError:
            return 0.0

    # the scale moves v_T and a measured R together, and with them the density ratio: one shift of the pair
    at_scale = [(radius * f if radius_scaled else radius, f) for f in (1.0 + rel, 1.0 - rel)] if rel > 0 else []
    scaled = [(r, rho_at(v_t * f, r)) for r, f in at_scale]
    out.update(measure_bobbing(track.table, track.t_arrival_s, radius, radius_own_err, rho, rho_own_err, scaled))
    if scene.cranberry.radius_m is not None:
        check, notes = berry_scale_check(v_t, v_own_err, measured, measured_err, scene.cranberry.radius_m, rel)
        out.update(check)
        warnings.extend(notes)
    fitted = tau_source == "fit"
    sources = {  # where each summary quantity comes from (summary.csv scores only what the video measured)
        "tau_s_s": "measured" if fitted else "model",
        "radius_m": "given" if scene.cranberry.radius_m is not None else "measured",
        "density_ratio": "given" if rho_known is not None else ("measured" if fitted else "model"),
        "drag_coefficient": "measured" if fitted or rho_known is not None else "assumed",
    }
    out = {
        "v_T_m_s": v_t,
        "v_T_m_s_err": v_err,
        "tau_s_s": tau,
        "tau_s_s_err": tau_err,
        "tau_s_source": tau_source,
        "sources": sources,
        "radius_m": radius,
        "radius_m_err": radius_err,
        "radius_source": "given" if scene.cranberry.radius_m is not None else radius_source,
        "radius_moment_m": moment,
        "scale_rel_err": scene.scale_rel_err,
        "scale_correction": scene.scale_correction,
        "lens_distortion_rel": lens,
        "density_ratio": rho,
        "density_ratio_err": rho_err,
        "drag_coefficient": cd,
        "drag_coefficient_err": cd_err,
        "release_time_s": t0,
        "transient_in_view": bool(in_view),
        **out,
        "fit_window_s": [float(t[0]), float(t[-1])],
        "n_fit_points": int(t.size),
        "residual_rms_m": float(np.sqrt(np.mean(result.residual**2))),
        "arrived_at_surface_s": track.t_arrival_s,
        "track_csv": "track.csv",
        "figures": ["fit.png", "tracking.png"],
    }
    table = track.table[["t_s", "x_m", "z_m", "r_m", "usable", "in_fit"]]
    video = annotated_video(scene, detections.table, track.table, curve, (float(t[0]), float(t[-1])))
    return Analysis(
        fields=out,
        outputs={"track.csv": table, "fit.png": partial(plot_fit, scene.name, table, curve, out), ANNOTATED: video},
    )


def _terminal_model(v_t: float, radius_m: float, cd: float) -> np.ndarray:
    """(density ratio, tau_s in s) of a berry rising at v_T (m/s) with drag coefficient c_D:
    rho = 1 - 3 c_D v_T^2 / (8 g R), tau_s = v_T (rho + 1/2) / ((1 - rho) g) (:mod:`models.rise`)."""
    rho = float(rise.density_ratio_from_terminal(v_t, radius_m, cd))
    return np.array([rho, float(rise.transient_time(radius_m, rho, cd))])


def _half_difference(f, lo: tuple, hi: tuple, centre: np.ndarray) -> np.ndarray:
    """|f(*hi) - f(*lo)| / 2, or the one side's |f - centre| where f has no value (ValueError) on the other."""
    values = []
    for args in (lo, hi):
        try:
            values.append(f(*args))
        except ValueError:
            values.append(None)
    if values[0] is not None and values[1] is not None:
        return np.abs(values[1] - values[0]) / 2
    one = values[0] if values[0] is not None else values[1]
    return np.abs(one - centre) if one is not None else np.full_like(centre, np.inf)


def assumed_drag_rise(v_t, v_err, radius, radius_err, radius_scaled, scale_rel_err, scene):
    """((rho, tau_s), (their errors), rho's error without the scale's) of a berry at terminal velocity from
    the first frame, at the assumed c_D = ASSUMED_CD +- ASSUMED_CD_ERR (:func:`_terminal_model`).

    ``v_err`` and ``radius_err`` (m/s, m) leave out the scale's relative error ``scale_rel_err``. Each
    independent input moves rho and tau_s together; half the difference at +- its error, added in quadrature:
    c_D's spread, v_T's own error, R's own error, and the scale, which divides v_T and (a measured R,
    ``radius_scaled``) R alike. To first order 1 - rho ~ c_D v_T^2 / R carries the scale's error once with a
    measured R and twice with a caliper's, and tau_s in s carries |1 - c| or |1 - 2 c| of it,
    c = 3 / (2 rho + 1). A v_T too fast for a berry at c_D (rho <= 0) is a one-line error naming the scale.
    """
    cd, cd_err = ASSUMED_CD, ASSUMED_CD_ERR
    try:
        centre = _terminal_model(v_t, radius, cd)
    except ValueError:
        # rho = 1 - 3 c_D v_T^2 / (8 g R) at or below 0 (too fast), or so near 1 that it rounds to it (too slow)
        fast = 3.0 * cd * v_t**2 / (8.0 * rise.STANDARD_GRAVITY * radius) >= 1.0
        what = "too fast" if fast else "too slow"
        rho = "density ratio <= 0" if fast else "density ratio indistinguishable from 1: it would barely rise"
        raise CranberryError(
            f"v_T = {v_t:.3g} m/s is {what} for a berry of radius {radius * 1e3:.3g} mm at the assumed c_D = "
            f"{cd:g} ({rho}): check 'px_per_m' (pixels per metre), 'frame_rate' and 'cranberry.radius_m' (metres)",
            scene.yaml_path,
        ) from None
    f = _terminal_model
    r_s = radius * scale_rel_err if radius_scaled else 0.0
    own = [
        _half_difference(f, (v_t, radius, cd - cd_err), (v_t, radius, cd + cd_err), centre),
        _half_difference(f, (v_t - v_err, radius, cd), (v_t + v_err, radius, cd), centre),
        _half_difference(f, (v_t, radius - radius_err, cd), (v_t, radius + radius_err, cd), centre),
    ]
    rel = scale_rel_err
    scale = _half_difference(f, (v_t * (1 - rel), radius - r_s, cd), (v_t * (1 + rel), radius + r_s, cd), centre)
    own_err = np.sqrt(sum(d**2 for d in own))
    err = np.hypot(own_err, scale)
    return (float(centre[0]), float(centre[1])), (float(err[0]), float(err[1])), float(own_err[0])


def _infer(v_t, tau, cov, radius, radius_err, radius_scaled, scale_rel_err, rho_known, n=4000, seed=0):
    """Density ratio and c_D with standard errors by Monte Carlo over (v_T, tau_s, R) and the scale.

    ``cov`` (v_T, tau_s) and ``radius_err`` leave out the scale's relative uncertainty
    ``scale_rel_err``: one draw of it multiplies v_T and, when ``radius_scaled`` (a measured
    radius, not a caliper's), R alike, so c_D = 8 g R (1 - rho) / (3 v_T^2) carries it as the formula
    does (a relative rel / (k + 1) for a measured R and a fitted rho, k = g tau_s / v_T; rel for a given
    rho), not as if R and v_T drew it apart (sqrt(1 + (2 - k / (k + 1))^2) rel).
    """
    rng = np.random.default_rng(seed)
    samples = rng.multivariate_normal([v_t, tau], cov, n)
    r = radius + radius_err * rng.standard_normal(n)
    scale = 1.0 + scale_rel_err * rng.standard_normal(n)  # lengths are px / px_per_m: common to v_T and R
    samples[:, 0] *= scale
    if radius_scaled:
        r *= scale
    # keep the physical draws: v_T > 0, R > 0 and g tau_s / v_T > 1/2 (a positive density ratio)
    ok = (
        (samples[:, 0] > 0)
        & (r > 0)
        & (rise.STANDARD_GRAVITY * samples[:, 1] / samples[:, 0] > rise.ADDED_MASS_COEFFICIENT)
    )
    vs, taus, r = samples[ok, 0], samples[ok, 1], r[ok]
    if rho_known is not None:
        rho, rho_err = float(rho_known), 0.0
        cds = rise.drag_coefficient_from_rise(vs, r, rho)
    else:
        rho = float(rise.density_ratio_from_rise(v_t, tau))
        rhos = rise.density_ratio_from_rise(vs, taus)
        rho_err = float(np.std(rhos))
        cds = rise.drag_coefficient_from_rise(vs, r, rhos)
    cd = float(rise.drag_coefficient_from_rise(v_t, radius, rho))
    return rho, rho_err, cd, float(np.std(cds))
