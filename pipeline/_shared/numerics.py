"""Numerics the scene kinds share: robust scales, residual correlation, fits.

Everything here is a function of arrays (pixels or SI units, as the caller's
arrays are); nothing reads media or files.
"""

from __future__ import annotations

import math

import numpy as np


def autocorrelation_inflation(residuals: np.ndarray) -> float:
    """Standard-error inflation sqrt((1 + r1) / (1 - r1)) for correlated residuals.

    r1 is the lag-1 autocorrelation of ``residuals`` (clipped to [0, 0.9]):
    neighbouring frames or image rows share blur and compression errors, so
    n correlated residuals carry the information of about
    n (1 - r1) / (1 + r1) independent ones. Fewer than 4 residuals, or all
    equal, give 1.
    """
    r = residuals - residuals.mean()
    denom = float(np.dot(r, r))
    if r.size < 4 or denom == 0:
        return 1.0
    r1 = min(max(float(np.dot(r[1:], r[:-1]) / denom), 0.0), 0.9)
    return math.sqrt((1 + r1) / (1 - r1))
