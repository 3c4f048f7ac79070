"""The rise kind's paper figures, checked through matplotlib's objects (not only that a file exists)."""

from __future__ import annotations

import numpy as np
import pytest

from models import rise
from pipeline.kinds.rise.figures import PAPER_CD, PAPER_RHO, RADII_M, paper_figures, plot_rise_time


def test_fig2d_is_the_exact_rise_time_solid_and_dz_over_vT_dashed():
    ax = plot_rise_time()
    lines = {ln.get_label(): ln for ln in ax.get_lines()}
    exact, approx = lines["exact, Δz = 0.5 m"], lines["Δz / v_T, Δz = 0.5 m"]
    assert exact.get_linestyle() == "-" and approx.get_linestyle() == "--"
    np.testing.assert_allclose(exact.get_ydata(), rise.rise_time(0.5, RADII_M, PAPER_RHO, PAPER_CD))
    v_t = np.asarray(rise.terminal_velocity(RADII_M, PAPER_RHO, PAPER_CD))
    np.testing.assert_allclose(approx.get_ydata(), 0.5 / v_t)
    assert np.all(exact.get_ydata() > approx.get_ydata())  # the transient only adds time
    others = [ln for label, ln in lines.items() if label not in (exact.get_label(), approx.get_label())]
    assert others and all(ln.get_linestyle() not in ("-", "--") for ln in others)  # no other curve is "dashed"
    assert ax.get_xlabel() == "berry radius R (cm)" and ax.get_ylabel() == "rise time T_R (s)"
    assert [t.get_text() for t in ax.get_legend().get_texts()] == list(lines)


def test_paper_figures_are_the_two_files_the_registry_names():
    from pipeline.kinds.rise import KIND

    figures = paper_figures([])
    assert tuple(figures) == KIND.figure_files
    (ax,) = figures["fig2d_rise_time.png"].axes
    assert any(ln.get_label() == "Δz / v_T, Δz = 0.5 m" for ln in ax.get_lines())
    # T_R for R 0.5-1 cm at 0.5 m lies in the paper's 1.25-1.69 s (for dz = 0.5 m, rho 0.7, c_D 0.4)
    exact = next(ln for ln in ax.get_lines() if ln.get_label() == "exact, Δz = 0.5 m")
    r_cm = exact.get_xdata()
    inside = (r_cm >= 0.5) & (r_cm <= 1.0)
    assert exact.get_ydata()[inside].min() == pytest.approx(1.25, abs=0.05)
    assert exact.get_ydata()[inside].max() == pytest.approx(1.69, abs=0.05)
