"""Rise scenes: the berry bobbing at the surface, measured and set against :mod:`models.bobbing`.

After the berry arrives at the surface (``RiseTrack.t_arrival_s``; for a
berry still bobbing when the video ends, its highest point) its height
is fitted from the first crest on (the arrival swing before it is of order R,
not a small oscillation) with a free decay

    z(s) = z_rest + A exp(-s / tau_d) cos(omega_d s + phi),   s = t - t_crest,

by least squares (lmfit, from several starting frequencies; the best
chi-square wins). Standard errors are lmfit's (covariance scaled by the
residual scatter) inflated for the lag-1 autocorrelation of the residuals, or
those of a delete-one-block jackknife where larger (a detection bias that
depends on the height: a berry partly out of the water looks different).
Reported: the observed frequency f = omega_d / 2 pi, the decay time tau_d,
the natural frequency omega_0 = sqrt(omega_d^2 + 1/tau_d^2) and the damping
ratio z = 1 / (tau_d omega_0) (errors propagated through the fit's
covariance), against the model's omega_0 and z at the berry's measured radius
and density ratio. A value is null, with ``bob_note`` saying why, when the
video does not show the bobbing well enough: no rest at the surface, under
``MIN_PERIODS`` periods after the first crest, under ``MIN_FRAMES_PER_PERIOD``
frames per period, an amplitude under ``MIN_SNR`` times the residual scatter,
or (the damping alone) a decay that the window does not resolve (the damping
ratio's error as large as its value). ``bob_fit`` holds the fitted curve's
parameters (``t_crest_s`` and those of :func:`decay`, SI units) for the figure.
"""

from __future__ import annotations

import math

import lmfit
import numpy as np
import pandas as pd

from models import bobbing
from pipeline._shared.numerics import autocorrelation_inflation, block_jackknife

MIN_PERIODS = 1.0
MIN_FRAMES_PER_PERIOD = 6.0
MIN_SNR = 5.0
KEYS = (
    "bob_frequency_hz",
    "bob_natural_frequency_hz",
    "bob_damping_ratio",
    "bob_decay_time_s",
)


def decay(t, z_rest, amplitude, tau_d, omega_d, phase):
    """Free decay z_rest + A exp(-t / tau_d) cos(omega_d t + phase) (m; t in s from the first crest)."""
    return z_rest + amplitude * np.exp(-t / tau_d) * np.cos(omega_d * t + phase)


def derived(params) -> np.ndarray:
    """(f_d in Hz, f_0 in Hz, damping ratio, tau_d in s) of fitted :func:`decay` Parameters.

    f_d = omega_d / 2 pi, omega_0 = sqrt(omega_d^2 + 1 / tau_d^2), z = 1 / (tau_d omega_0).
    """
    w_d, tau_d = params["omega_d"].value, params["tau_d"].value
    w0 = math.hypot(w_d, 1.0 / tau_d)
    return np.array([w_d / (2 * math.pi), w0 / (2 * math.pi), 1.0 / (tau_d * w0), tau_d])


def _model(radius_m: float, rho: float, u: float = 0.0) -> np.ndarray:
    """(f_0 in Hz, damping ratio, C_m) of :mod:`models.bobbing`, rho clipped into (0, 1)."""
    rho = min(max(rho, 1e-6), 1 - 1e-6)
    return np.array(
        [
            float(bobbing.natural_frequency(radius_m, rho)) / (2 * math.pi),
            float(bobbing.damping_ratio(radius_m, rho, u)),
            float(bobbing.added_mass_coefficient(radius_m, rho)),
        ]
    )


def model_prediction(radius_m: float, radius_err: float, rho: float, rho_err: float, scaled=()) -> dict:
    """The model's omega_0 (as Hz) and damping ratio at (R, rho); errors by central differences over R and rho.

    ``radius_err`` and ``rho_err`` are their own errors, without the scene's scale's; ``scaled`` holds the
    two (R, rho) at the scale +- its error (the scale moves a measured R and, through v_T, rho together), whose
    half difference is added in quadrature (none: an exact scale).
    """
    f0, z0, cm = _model(radius_m, rho)
    d_r = (_model(radius_m + radius_err, rho) - _model(radius_m - radius_err, rho)) / 2
    d_rho = (_model(radius_m, rho + rho_err) - _model(radius_m, rho - rho_err)) / 2
    d_s = (_model(*scaled[0]) - _model(*scaled[1])) / 2 if scaled else np.zeros(3)
    return {
        "bob_model_natural_frequency_hz": f0,
        "bob_model_natural_frequency_hz_err": math.hypot(d_r[0], d_rho[0], d_s[0]),
        "bob_model_frequency_hz": f0 * math.sqrt(max(1.0 - z0**2, 0.0)),
        "bob_model_damping_ratio": z0,
        "bob_model_damping_ratio_err": math.hypot(d_r[1], d_rho[1], d_s[1]),
        "bob_model_added_mass_coefficient": cm,
    }


def _null(note: str, model: dict) -> dict:
    out = {k: None for k in KEYS} | {f"{k}_err": None for k in KEYS}
    empty = {"bob_window_s": None, "bob_n_points": 0, "bob_residual_rms_m": None, "bob_fit": None}
    return out | empty | {"bob_note": note, "bob_model_damping_ratio_drag": None} | model


def _fit(t: np.ndarray, z: np.ndarray, omega_guess: float, zeta_guess: float) -> lmfit.model.ModelResult:
    model = lmfit.Model(decay)
    z_rest = float(np.median(z))
    best = None
    for w in (omega_guess, 0.7 * omega_guess, 1.4 * omega_guess):
        params = model.make_params(
            z_rest=z_rest, amplitude=float(z[0] - z_rest), tau_d=1.0 / max(zeta_guess * w, 1e-3), omega_d=w, phase=0.0
        )
        params["tau_d"].set(min=1e-3, max=1e3)
        params["omega_d"].set(min=0.2 * omega_guess, max=5.0 * omega_guess)
        params["amplitude"].set(min=0.0)
        result = model.fit(z, params, t=t)
        if best is None or result.chisqr < best.chisqr:
            best = result
    return best


def measure_bobbing(
    table: pd.DataFrame,
    t_arrival: float | None,
    radius_m: float,
    radius_err: float,
    rho: float,
    rho_err: float,
    scaled=(),
) -> dict:
    """The ``bob_*`` measurement fields (module docstring) from the rise track ``table`` (t_s, z_m, usable);
    ``radius_err``, ``rho_err`` and ``scaled`` as in :func:`model_prediction`."""
    model = model_prediction(radius_m, radius_err, rho, rho_err, scaled)
    omega_m = 2 * math.pi * model["bob_model_frequency_hz"]
    if not omega_m > 0:
        zeta = model["bob_model_damping_ratio"]
        return _null(
            f"the model's bobbing is overdamped (damping ratio {zeta:.3g} >= 1): no oscillation to measure", model
        )
    period_m = 2 * math.pi / omega_m
    use = table[table["usable"]]
    if t_arrival is None:  # not at rest by the end: the first crest is the highest point, if the berry got there
        t_arrival = float(use["t_s"].iloc[int(np.argmax(use["z_m"].to_numpy()))])
    use = use[use["t_s"] >= t_arrival]
    t, z = use["t_s"].to_numpy(), use["z_m"].to_numpy()
    first = t <= t_arrival + 0.75 * period_m
    if t.size < 4 or not first.any():
        return _null(f"only {t.size} usable frames after the berry reaches the surface: no bobbing to measure", model)
    crest = int(np.argmax(np.where(first, z, -np.inf)))
    t, z = t[crest:] - t[crest], z[crest:]
    span = float(t[-1]) if t.size else 0.0
    frames_per_period = (t.size - 1) / span * period_m if span > 0 else 0.0
    if frames_per_period < MIN_FRAMES_PER_PERIOD:
        return _null(
            f"{frames_per_period:.1f} frames per bobbing period (the model's {period_m * 1e3:.0f} ms): "
            f"not resolved (need {MIN_FRAMES_PER_PERIOD:g})",
            model,
        )
    if span < MIN_PERIODS * period_m:
        return _null(
            f"the video ends {span:.2f} s after the first crest at the surface, under {MIN_PERIODS:g} x the "
            f"model's bobbing period of {period_m * 1e3:.0f} ms: too short to measure the bobbing",
            model,
        )
    result = _fit(t, z, omega_m, model["bob_model_damping_ratio"])
    p = result.params
    noise = float(np.std(result.residual))
    window = [float(t[0] + use["t_s"].iloc[crest]), float(t[-1] + use["t_s"].iloc[crest])]
    if p["amplitude"].value < MIN_SNR * noise or p["omega_d"].stderr is None or p["tau_d"].stderr is None:
        return _null(
            f"no oscillation resolved at the surface (amplitude {p['amplitude'].value * 1e3:.2f} mm against "
            f"{noise * 1e3:.2f} mm scatter)",
            model,
        )
    if span * p["omega_d"].value < MIN_PERIODS * 2 * math.pi:
        return _null(f"the fit window is under {MIN_PERIODS:g} x the fitted bobbing period", model)
    # lmfit's covariance of (omega_d, tau_d), inflated for correlated residuals, through derived();
    # a block jackknife sees a detection bias that depends on the height; the larger error is kept
    inflate = autocorrelation_inflation(result.residual)
    names = list(result.var_names)
    idx = [names.index("omega_d"), names.index("tau_d")]
    cov = np.asarray(result.covar)[np.ix_(idx, idx)] * inflate**2
    w_d, tau_d = p["omega_d"].value, p["tau_d"].value
    gamma = 1.0 / tau_d
    w0 = math.hypot(w_d, gamma)
    grad = np.array(  # d(f_d, f_0, zeta, tau_d) / d(omega_d, tau_d)
        [
            [1 / (2 * math.pi), 0.0],
            [w_d / w0 / (2 * math.pi), -(gamma**3) / w0 / (2 * math.pi)],
            [-gamma * w_d / w0**3, -(gamma**2) * w_d**2 / w0**3],
            [0.0, 1.0],
        ]
    )
    err = np.sqrt(np.maximum(np.diag(grad @ cov @ grad.T), np.diag(block_jackknife(t, z, result, derived))))
    out = {"bob_note": None, "bob_window_s": window, "bob_n_points": int(t.size)}
    for key, value, e in zip(KEYS, derived(p), err):
        out[key], out[f"{key}_err"] = float(value), float(e)
    u0 = p["amplitude"].value * w0  # velocity amplitude at the first crest
    out["bob_residual_rms_m"] = noise
    out["bob_fit"] = {"t_crest_s": window[0], **{k: float(v) for k, v in result.best_values.items()}}
    out |= model
    out["bob_model_damping_ratio_drag"] = float(_model(radius_m, rho, u0)[1])
    if out["bob_damping_ratio_err"] >= out["bob_damping_ratio"]:
        note = (
            f"the decay is not resolved in {span:.2f} s (damping ratio {out['bob_damping_ratio']:.3g} +- "
            f"{out['bob_damping_ratio_err']:.2g}): damping ratio and decay time left out"
        )
        out.update({k: None for k in ("bob_damping_ratio", "bob_damping_ratio_err", "bob_decay_time_s")})
        out.update(bob_decay_time_s_err=None, bob_note=note)
    return out
