"""The rise scene: one berry rising through water (paper Sec. II).

Modules: ``detect`` (the berry frame by frame: ``blob``, ``contact_sheet``),
``measure`` (track -> z(t) in metres), ``fit`` (v = v_T tanh(t/tau_s) against
:mod:`models.rise`), ``bobbing`` (the bobbing at the surface against :mod:`models.bobbing`),
``figures`` (the fit, the paper's Fig. 2(c, d) and v_T, tau_s against R),
``synth`` (rendered rise videos with known truth).
"""

from __future__ import annotations

from pipeline.core.kind import Kind, Stages


def stages() -> Stages:
    """The rise stage functions: each imports its module (detect, fit, synth, figures) when first used."""
    return Stages(__name__)


KIND = Kind(
    name="rise",
    stages=stages,
    quantities=("v_T_m_s", "tau_s_s", "radius_m", "v_T_linear_m_s", "density_ratio", "drag_coefficient"),
    figure_files=("fig2c_trajectory.png", "fig2d_rise_time.png", "rise_terminal_velocity_vs_radius.png"),
    figure_inputs=("track_csv",),
    needs_video=True,
    detection_columns=("found", "x_px", "y_px", "r_px"),
)
