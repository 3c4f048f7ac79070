"""The cluster scene: many berries inside a boom, top view (paper Sec. IV).

Modules: ``detect`` (berry centres and the boom per frame), ``measure``
(tracks, g(r), clusters), ``fit`` (the N-body model of
:mod:`models.aggregation` against the observables), ``figures`` (g(r), fit
parameters, the paper's Fig. 5), ``synth`` (rendered rafts with known truth).
"""

from __future__ import annotations

from pipeline.core.kind import Kind, Stages

#: folders in a scene's results folder: the model sweep's start, written by the track step
#: (``sim/init.csv``, ``sim/args.txt``: :func:`~pipeline.kinds.cluster.fit.setup_outputs`), and the sweep's
#: points (``sweep/<point>/``) with their table ``sweep/sweep.csv`` (rules/cluster.smk)
SIM_DIR, SWEEP_DIR = "sim", "sweep"


def stages() -> Stages:
    """The cluster stage functions: each imports its module (detect, fit, synth, figures) when first used."""
    return Stages(__name__)


KIND = Kind(
    name="cluster",
    stages=stages,
    quantities=("g_r_peak_r_over_R", "n_berries", "boom_radius_px", "A", "bond", "tau_s"),
    figure_files=("fig5_g_r.png", "fig5_fit_parameters.png"),
    rules=("track_cluster", "cluster_simulate", "cluster_sweep", "analyze"),
    needs_video=True,
    detection_columns=("x_px", "y_px", "r_px", "boom_cx_px", "boom_cy_px", "boom_r_px"),
)
