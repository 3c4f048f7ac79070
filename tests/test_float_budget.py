"""A float berry's h/R error kept by source (issue 13, "honest numbers"): the terms of ``BerryFit.terms``
(:data:`pipeline.kinds.float.detect.BUDGET_TERMS`, printed by ``benchmarks/float_error_budget.py``) add up to
the quoted variance, so a budget can be read term by term."""

import math

import cv2
import numpy as np
import pytest

from pipeline.core.scene import load_scene
from pipeline.kinds.float.detect import BUDGET_TERMS, capillary_length_px, measure_frame
from pipeline.kinds.float.synth import FloatSpec, render_float

#: three berries R 7 mm (42 px): short arcs above the meniscus (h/R 0.45, 0.8) and one past its equator (1.3)
BERRIES = {"radii_m": (0.007, 0.007, 0.007), "h_over_R": (0.45, 0.8, 1.3), "contact_angles_deg": (45.0,) * 3}


def test_budget_terms_add_up_to_the_quoted_error(tmp_path):
    scene = load_scene(render_float(tmp_path / "scene", FloatSpec(seed=3, noise_sigma=1.0, **BERRIES)))
    img = cv2.imread(str(scene.media))[..., ::-1].astype(np.float32)
    _, fits, *_ = measure_frame(img, capillary_length_px(scene), scene.media)
    fits = [f for f in fits if not isinstance(f, str)]
    assert len(fits) == 3
    for fit in fits:
        assert set(fit.terms) <= set(BUDGET_TERMS)
        assert all(v >= 0 for v in fit.terms.values())
        assert math.sqrt(sum(fit.terms.values())) == pytest.approx(fit.h_over_R_err, rel=1e-9)
    # the short caps' largest term is the outline's common shift at the top (EDGE_SYST_PX in h)
    assert max(fits[0].terms, key=fits[0].terms.get) == "edge_shift"
