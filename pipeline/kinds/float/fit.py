"""Float scenes: each berry's cap height h/R against buoyancy, with and without surface tension.

Per berry (left to right):

* ``density_ratio`` = (2 - h/R)^2 (1 + h/R) / 4, the paper's pure-buoyancy
  cubic (:func:`models.floating.density_ratio_from_cap`), with
  ``density_ratio_err`` propagated through the cubic itself
  (:func:`models.floating.density_ratio_error`: half the wider side of the
  image of h/R +- 2 errors, |d rho / d(h/R)| * h_over_R_err for a small error;
  the cubic is flat at h/R = 0 and 2, where the linear step misses most of it);
* ``density_ratio_surface_tension``: the force balance with meniscus and
  contact-line force at the berry's Bond number and the scene's water
  temperature (:func:`models.floating.density_ratio_surface_tension`), for
  the berry's contact angle: measured where its raised meniscus is seen
  beside it (:mod:`pipeline.kinds.float.contact`, ``contact_angle_source``
  ``measured``), otherwise the default ``CONTACT_ANGLE_DEG`` +-
  ``CONTACT_ANGLE_ERR_DEG`` (:mod:`models.constants`: 45 +- 15 deg, the range
  in which the meniscus is raised and pulls the berry down, as the paper
  says, over its density ratios 0.6-0.9; ``assumed``, with
  ``contact_angle_note`` saying why none was measured; a warning where the
  default would raise a meniscus the view shows and none is seen). Its error
  adds in quadrature the propagated h/R and R errors and half the spread of
  the density at the contact angle +- its error. The scene's ``contact_angle_deg(_err)`` is the mean
  of the measured angles (:func:`scene_contact_angle`) or the default, and
  ``sources`` says which.

Each radius in metres also carries the scale's relative uncertainty (``scale_rel_err``:
the ``reference`` reading and ``optics``; h/R, a ratio, does not), and so does a measured contact angle:
the meniscus is fitted in capillary lengths in px, which the scale sets (``contact_angle_scale_deg``, the
angle's change per unit relative scale error, times ``scale_rel_err``, in quadrature with its error). Each radius carries a systematic floor of :data:`RADIUS_SYST_PX` in quadrature with the
circle fit's own error (which sees only the outline points' scatter): set on the coverage
benchmark's floor split (``benchmarks/bench_coverage.py --split floor``, seeds 30000-30018,
63 berries) as the floor that makes the rms of (measured - truth) / error 1 there; the fit's
error alone gave rms z 2.2 with 54 % of |z| <= 2.

``h_over_R_mean`` is the mean over the berries measured whole as floating
spheres (not cut by the image edge, h/R in [0, 2], a good circle fit; each
berry's ``in_h_over_R_mean``, their number ``h_over_R_mean_n``): a mean over
those berries, not over the scene's others (a cap too low to show above the
surface band is not measured; the warnings list the red regions that could
not be, on the ray-traced scenes most of them no berry). Its uncertainty
(:func:`mean_h_over_R`) counts the level's error once: the waterline (its fit
and, with the camera off level, the band it lies in) is common to all
berries, so that part of the h/R errors, ``h_over_R_level_err`` =
sigma_level cos(slope) / R, adds linearly, the rest in quadrature; the
berries differ in density, so their spread is no measurement error.

The stage writes nothing: it returns ``berries.csv`` (one row per berry, the
fields above less the warnings) and ``annotated.png`` (the first frame with
the fits, :func:`pipeline.kinds.float.figures.plot_annotated`) as outputs.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from models import floating
from models.constants import CONTACT_ANGLE_DEG, CONTACT_ANGLE_ERR_DEG
from pipeline._shared.plausible import radius_warning
from pipeline.core.detections import Detections
from pipeline.core.kind import Analysis
from pipeline.core.media import Media
from pipeline.core.scene import Scene
from pipeline.kinds.float import contact
from pipeline.kinds.float.detect import LEVEL_BAND_MAX_L, OBLONG_REL, off_level_err_px
from pipeline.kinds.float.figures import plot_annotated
from pipeline.kinds.float.measure import measure

#: a circle fit with a larger rms distance (px) than this gets a warning: not round, or touching berries
POOR_FIT_RMS_PX = 0.5
#: systematic floor of a berry's fitted radius (px; module docstring)
RADIUS_SYST_PX = 0.042


def surface_tension_density(
    h_over_R: float,
    h_err: float,
    radius_m: float,
    radius_err: float,
    temperature_c: float,
    theta: float,
    theta_err: float,
) -> tuple[float, float]:
    """(rho, rho_err) from h/R with the surface-tension balance at contact angle ``theta`` +- ``theta_err`` (deg).

    ValueError if there is no equilibrium (module docstring).
    """

    def rho(x, r, t):
        return float(
            floating.density_ratio_surface_tension(min(max(x, 0.0), 2.0), r, min(max(t, 1.0), 179.0), temperature_c)
        )

    centre = rho(h_over_R, radius_m, theta)
    d_h = (rho(h_over_R + h_err, radius_m, theta) - rho(h_over_R - h_err, radius_m, theta)) / 2
    d_r = 0.0
    if radius_err > 0:
        d_r = (
            rho(h_over_R, radius_m + radius_err, theta)
            - rho(h_over_R, max(radius_m - radius_err, 0.5 * radius_m), theta)
        ) / 2
    d_t = (rho(h_over_R, radius_m, theta + theta_err) - rho(h_over_R, radius_m, theta - theta_err)) / 2
    return centre, math.sqrt(d_h**2 + d_r**2 + d_t**2)


def mean_h_over_R(h_over_R: np.ndarray, err: np.ndarray, level_err: np.ndarray) -> tuple[float, float]:
    """The mean of n berries' h/R and its error: sigma^2 = sum(err_i^2 - l_i^2) / n^2 + (sum l_i / n)^2.

    ``level_err`` l_i is the part of berry i's error ``err`` that is the level's
    (sigma_level cos(slope) / R_i): the same waterline for all berries, fully
    correlated; the rest (outline, R, edge floor) independent.
    """
    n = h_over_R.size
    own2 = np.maximum(err**2 - level_err**2, 0.0)
    return float(np.mean(h_over_R)), float(math.sqrt(np.sum(own2) / n**2 + np.mean(level_err) ** 2))


def unseen_meniscus_warning(h_over_R: float, radius_px: float, ell_px: float, cover_px: float) -> list[str]:
    """A warning when the default contact angle predicts a raised meniscus that the side view would show
    (above what hides it, ``cover_px``: a surface line, a wall band), and none is seen."""
    if not (0.0 < h_over_R < 2.0 and math.isfinite(ell_px) and math.isfinite(cover_px)):
        return []
    try:
        expected = contact.expected_rise(CONTACT_ANGLE_DEG, h_over_R, radius_px, ell_px)
    except ValueError:
        return []
    if expected < max(cover_px, 0.0) + contact.MIN_FLOORS * contact.FLOOR_PX:
        return []
    return [
        f"no raised meniscus is seen beside it, where the default contact angle {CONTACT_ANGLE_DEG:g} deg would raise "
        f"one {expected:.1f} px high: its skin is probably less wetted (a larger contact angle; at "
        f"{180.0 - math.degrees(math.acos(h_over_R - 1.0)):.0f} deg or more the meniscus is depressed), and "
        "density_ratio_surface_tension at the default too low"
    ]


def scene_contact_angle(berries: list[dict]) -> tuple[float, float, str]:
    """(theta, error, source) of the scene: the berries' measured angles or the default (``assumed``).

    The inverse-variance mean of the measured angles, its error scaled by
    sqrt(chi^2 / dof) where the berries scatter more than their errors say.
    """
    measured = [
        (b["contact_angle_deg"], b["contact_angle_deg_err"]) for b in berries if b["contact_angle_source"] == "measured"
    ]
    if not measured:
        return CONTACT_ANGLE_DEG, CONTACT_ANGLE_ERR_DEG, "assumed"
    t, e = np.array(measured).T
    w = 1.0 / e**2
    mean = float(np.sum(w * t) / np.sum(w))
    chi2 = float(np.sum(w * (t - mean) ** 2)) / max(t.size - 1, 1)
    return mean, float(np.sqrt(1.0 / np.sum(w)) * max(1.0, math.sqrt(chi2))), "measured"


def annotated_figure(scene: Scene, berries: list[dict]):
    """The scene's first frame with ``berries`` drawn on it (a Figure); reads the frame when called."""
    frame = next(iter(Media(scene.media, scene.frame_rate)))
    ax = plot_annotated(frame.rgb(), berries, title=f"{scene.name}: float")
    ax.figure.tight_layout()
    return ax.figure


def analyze(scene: Scene, detections: Detections, out_dir: Path, progress: bool = False) -> Analysis:
    berries = measure(scene, detections)
    warnings = detections.warnings
    ell_px = float(detections.meta.get("capillary_length_px", math.inf))
    out_berries = []
    for i, b in enumerate(berries, start=1):
        notes = []
        hr, hr_err = b["h_over_R"], b["h_over_R_err"]
        r_px_err = math.hypot(b["radius_px_err"], RADIUS_SYST_PX)
        rv = b["radius_vertical_px"]
        # radius_m is the R that h/R is in: the vertical semi-axis where it is used, else the cap's circle
        r_used, r_used_err = b["radius_px"], r_px_err
        if math.isfinite(rv):
            r_used, r_used_err = rv, math.hypot(b["radius_vertical_err_px"], RADIUS_SYST_PX)
        radius_m = r_used / scene.px_per_m
        radius_err = math.hypot(r_used_err / scene.px_per_m, radius_m * scene.scale_rel_err)  # the scale's too
        if b["cut_by_edge"]:
            notes.append("cut by the image edge: fitted on the visible arc only, left out of h_over_R_mean")
        if b["thin_cap"]:
            notes.append(
                f"R poorly constrained by the short arc of the cap above the waterline (R = {b['radius_px']:.1f} "
                f"+- {r_px_err:.1f} px); "
                + (
                    f"h/R is in the vertical semi-axis instead ({rv:.1f} px, top to the bottom seen through the water)"
                    if math.isfinite(rv)
                    else f"h/R carries it: {hr:.3f} +- {hr_err:.3f} (film the berry's whole cap and its bottom "
                    "through the water, camera level with the surface)"
                )
            )
        if math.isfinite(rv) and not b["thin_cap"] and abs(rv / b["radius_px"] - 1) > OBLONG_REL:
            notes.append(
                f"oblong: its vertical semi-axis ({rv:.1f} px, top to the bottom seen through the water) "
                f"differs from the cap's circle ({b['radius_px']:.1f} px) by {100 * (rv / b['radius_px'] - 1):+.0f} %; "
                "h/R is in the vertical semi-axis"
            )
        if b["rms_px"] > POOR_FIT_RMS_PX:
            notes.append(
                f"poor circle fit (rms {b['rms_px']:.2f} px over {b['n_points']} outline points): "
                "not round, or touching another berry? Left out of h_over_R_mean"
            )
        rho = rho_err = rho_st = rho_st_err = None
        if math.isfinite(b["contact_angle_deg"]):
            # the meniscus was fitted in capillary lengths in px, which the scale sets: its error moves theta
            scale_part = b.get("contact_angle_scale_deg", 0.0) * scene.scale_rel_err
            theta, theta_source = b["contact_angle_deg"], "measured"
            theta_err = math.hypot(b["contact_angle_err_deg"], scale_part if math.isfinite(scale_part) else 0.0)
        else:
            theta, theta_err, theta_source = CONTACT_ANGLE_DEG, CONTACT_ANGLE_ERR_DEG, "assumed"
        if theta_source == "assumed" and b["contact_angle_note"].startswith("no raised meniscus"):
            notes.extend(unseen_meniscus_warning(hr, b["radius_px"], ell_px, b["meniscus_cover_px"]))
        if 0.0 <= hr <= 2.0:
            rho = float(floating.density_ratio_from_cap(hr))
            rho_err = float(floating.density_ratio_error(hr, hr_err))
            try:
                rho_st, rho_st_err = surface_tension_density(
                    hr, hr_err, radius_m, radius_err, scene.water_temperature_c, theta, theta_err
                )
            except ValueError as exc:
                notes.append(f"no surface-tension equilibrium: {exc}")
            if rho_st is not None and rho_st <= 0:
                notes.append(
                    f"with surface tension at contact angle {theta:.3g} deg ({theta_source}) this h/R needs "
                    f"rho_c/rho_f = {rho_st:.3f} <= 0: the berry's contact angle must differ; "
                    "density_ratio_surface_tension left out"
                )
                rho_st = rho_st_err = None
        else:
            notes.append(f"h/R = {hr:.3f} outside [0, 2]: no density ratio (not floating as a sphere?)")
        warnings.extend(f"berry {i} (x = {b['x_px']:.0f} px): {n}" for n in notes)
        out_berries.append(
            {
                "x_px": b["x_px"],
                "y_px": b["y_px"],
                "radius_px": b["radius_px"],
                "radius_px_err": r_px_err,
                "radius_m": radius_m,
                "radius_m_err": radius_err,
                "h_over_R": hr,
                "h_over_R_err": hr_err,
                "density_ratio": rho,
                "density_ratio_err": rho_err,
                "density_ratio_surface_tension": rho_st,
                "density_ratio_surface_tension_err": rho_st_err,
                "waterline_y_px": b["waterline_y_px"],
                "waterline_err_px": b["waterline_err_px"],
                "h_over_R_level_err": b["h_over_R_level_err"],
                "waterline_slope": b["waterline_slope"],
                "n_frames": b["n_frames"],
                "n_points": b["n_points"],
                "arc_deg": b["arc_deg"],
                "band_px": b["band_px"],
                "rms_px": b["rms_px"],
                "cut_by_edge": b["cut_by_edge"],
                "radius_vertical_px": b["radius_vertical_px"],
                "radius_vertical_px_err": b["radius_vertical_err_px"],
                "contact_angle_deg": theta,
                "contact_angle_deg_err": theta_err,
                "contact_angle_source": theta_source,
                "contact_angle_note": b["contact_angle_note"] or None,
                "warnings": notes,
            }
        )
    if out_berries:  # the scale is the scene's: one warning on the berries' median radius
        slip = radius_warning(float(np.median([b["radius_m"] for b in out_berries])), "the berries' median radius")
        warnings.extend([slip] if slip else [])
    band = float(detections.table["surface_band_px"].median()) if "surface_band_px" in detections.table else 0.0
    level_err = off_level_err_px(band, ell_px)
    if band > math.sqrt(2.0) * ell_px:
        warnings.append(
            f"the water surface is seen as a band {band:.0f} px tall, taller than any meniscus on the "
            f"glass ({math.sqrt(2.0) * ell_px:.0f} px): the camera is above or below the surface, so the "
            f"level at each berry is uncertain by {level_err:.0f} px (in the h/R errors); "
            "film with the camera level with the water surface"
        )
    elif level_err > 0:
        warnings.append(
            f"the water surface is seen as a band {band:.0f} px tall, taller than the glass meniscus a camera "
            f"level with the surface sees ({LEVEL_BAND_MAX_L * ell_px:.0f} px) though no taller than a wetting "
            f"glass can raise one ({math.sqrt(2.0) * ell_px:.0f} px): the camera may be above or below the "
            f"surface, so the level at each berry is uncertain by {level_err:.1f} px (in the h/R errors); "
            "film with the camera level with the water surface"
        )
    # the mean is of the berries measured as floating spheres: whole, h/R in [0, 2], a good circle fit
    for b in out_berries:
        b["in_h_over_R_mean"] = bool(
            not b["cut_by_edge"] and 0.0 <= b["h_over_R"] <= 2.0 and b["rms_px"] <= POOR_FIT_RMS_PX
        )
    whole = [b for b in out_berries if b["in_h_over_R_mean"]]
    if whole:
        hr_mean, hr_mean_err = mean_h_over_R(
            *(np.array([b[k] for b in whole]) for k in ("h_over_R", "h_over_R_err", "h_over_R_level_err"))
        )
    else:
        hr_mean = hr_mean_err = None
        warnings.append(
            "no berry is measured whole as a floating sphere (cut by the image edge, h/R outside "
            "[0, 2] or a poor circle fit): no h_over_R_mean"
        )
    theta, theta_err, theta_source = scene_contact_angle(out_berries)
    table = pd.DataFrame([{k: v for k, v in b.items() if k != "warnings"} for b in out_berries])
    return Analysis(
        fields={
            "berries": out_berries,
            "n_berries": len(out_berries),
            "h_over_R_mean": hr_mean,
            "h_over_R_mean_err": hr_mean_err,
            "h_over_R_mean_n": len(whole),
            "contact_angle_assumed_deg": CONTACT_ANGLE_DEG,
            "contact_angle_assumed_deg_err": CONTACT_ANGLE_ERR_DEG,
            "contact_angle_deg": theta,
            "contact_angle_deg_err": theta_err,
            "sources": {"h_over_R_mean": "measured", "contact_angle_deg": theta_source},
            "water_temperature_c": scene.water_temperature_c,
            "scale_rel_err": scene.scale_rel_err,
            "regions_left_out": list(detections.meta.get("regions_left_out", [])),
            "berries_csv": "berries.csv",
            "figures": ["annotated.png"],
        },
        outputs={"berries.csv": table, "annotated.png": lambda: annotated_figure(scene, out_berries)},
    )
