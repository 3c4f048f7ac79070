"""Berries crowding the water surface: the level seen between their menisci, with the menisci's doubt
(issue 13: POV-Ray float scenes 50106, 50212 and 50300 were refused, "no waterline found: only 3-9 image
columns show water away from the berries")."""

import json
import math

import numpy as np
import pytest

from models.constants import CONTACT_ANGLE_DEG, CONTACT_ANGLE_ERR_DEG
from pipeline.core.analysis import analyze
from pipeline.core.errors import CranberryError
from pipeline.kinds.float.detect import MIN_CLEAN_COLUMNS, crowded_columns
from pipeline.kinds.float.synth import FloatSpec, render_float
from tests.helpers import ROOT

ELL = 12.0  # capillary length (px)


def _regions(w, spans, h=40):
    out = []
    for lo, hi in spans:
        m = np.zeros((h, w), bool)
        m[10:30, lo : hi + 1] = True
        out.append(m)
    return out


def test_the_farthest_columns_are_fitted_with_the_neighbours_menisci_as_doubt():
    w = 300  # walls: 6 columns each side; berries over 20-100 and 150-280: the gap's middle is 25 px clear
    exclude, doubt = crowded_columns(_regions(w, [(20, 100), (150, 280)]), ELL, w, "x.png")
    kept = np.flatnonzero(~exclude)
    assert kept.tolist() == list(range(115, 136))  # the 21 columns 15 px or more from both (20 needed)
    d1, d2 = kept - 100.0, 150.0 - kept
    z_max = ELL * math.sqrt(2 * (1 - math.sin(math.radians(CONTACT_ANGLE_DEG - CONTACT_ANGLE_ERR_DEG))))
    assert z_max == pytest.approx(ELL)  # a 30 deg contact angle: a vertical wall's meniscus l_c high
    assert doubt == pytest.approx(np.mean(z_max * (np.exp(-d1 / ELL) + np.exp(-d2 / ELL))) / math.sqrt(3))
    _, wider = crowded_columns(_regions(w, [(20, 90), (160, 280)]), ELL, w, "x.png")
    assert 0 < wider < doubt  # farther from the berries, less of their menisci


def test_berries_closer_than_two_capillary_lengths_are_refused_in_one_line():
    w = 200
    with pytest.raises(CranberryError, match="crowd the surface") as err:
        crowded_columns(_regions(w, [(5, 100), (120, 194)]), ELL, w, "x.png")  # a 19 px gap: none 12 px clear of both
    assert str(err.value).startswith("x.png: ") and "\n" not in str(err.value)
    assert MIN_CLEAN_COLUMNS == 20


def _measured_against_truth(folder, out):
    m = analyze(folder, out)
    truth = json.loads((folder / "truth.json").read_text())["berries"]
    return [(b, min(truth, key=lambda t: abs(t["x_px"] - b["x_px"]))) for b in m["berries"]]


@pytest.mark.slow
def test_crowded_synthetic_berries_with_raised_menisci_are_measured_within_their_errors(tmp_path):
    # four berries 1.6 capillary lengths apart, contact angle 50 deg (menisci raised 2.7-5.8 px), the
    # outer ones 25 px from the picture's sides: no column lies 2 l_c from every berry
    ell, radii, xs, x = 2.71e-3 * 6000, (0.006, 0.0065, 0.0055, 0.006), [], 25.0
    for r in radii:
        xs.append(x + r * 6000)
        x += 2 * r * 6000 + 1.6 * ell
    spec = FloatSpec(
        seed=0,
        width=int(x + 25 - 1.6 * ell),
        radii_m=radii,
        h_over_R=(0.6, 0.8, 0.7, 0.9),
        contact_angles_deg=(50.0,) * 4,
        x_px=tuple(xs),
    )
    pairs = _measured_against_truth(render_float(tmp_path / "scene", spec), tmp_path / "out")
    assert len(pairs) == 4
    for b, t in pairs:
        assert abs(b["h_over_R"] - t["h_over_R"]) < 2 * b["h_over_R_err"]
        assert b["h_over_R_level_err"] > 0.03  # the menisci's doubt is in the level's error


@pytest.mark.slow
def test_crowded_ray_traced_berries_are_measured(tmp_path):
    # POV-Ray float 50300 (camera 1 mm above the surface, four berries 49-66 px = 3.3-4.5 l_c apart, the
    # outer ones within 1.7 l_c of the tank's sides): refused before; two berries measured, within 0.005
    pairs = _measured_against_truth(ROOT / "tests" / "data" / "float-rt-50300", tmp_path / "out")
    assert len(pairs) >= 2
    for b, t in pairs:
        assert abs(b["h_over_R"] - t["h_over_R"]) < max(0.2 * b["h_over_R_err"], 0.01)
        assert b["h_over_R_err"] < 0.12
