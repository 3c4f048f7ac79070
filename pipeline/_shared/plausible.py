"""What a berry's size on the scene's scale says about that scale: a radius no cranberry has is a slip.

Shared by the kinds that measure a berry's radius in metres (rise, float).
"""

from __future__ import annotations

from models.constants import PLAUSIBLE_RADIUS_M

#: typing slips of the scale and their factors (the measured size is this many times too large)
SCALE_SLIPS = {
    "px_per_m 10 times too small (a digit dropped?)": 10.0,
    "px_per_m 10 times too large (a digit added?)": 0.1,
    "pixels per cm typed as px_per_m": 100.0,
    "pixels per mm typed as px_per_m": 1000.0,
    "px_per_m 100 times too large (per m typed as per cm?)": 0.01,
}


def radius_warning(radius_m: float, what: str = "the berry's radius") -> str | None:
    """A warning when ``radius_m`` (m) lies outside :data:`~models.constants.PLAUSIBLE_RADIUS_M`, naming the
    typing slip of the scale (:data:`SCALE_SLIPS`) that would explain it; None for a cranberry's radius."""
    lo, hi = PLAUSIBLE_RADIUS_M
    if lo <= radius_m <= hi:
        return None
    slip = next((name for name, factor in SCALE_SLIPS.items() if lo <= radius_m / factor <= hi), None)
    return (
        f"{what} comes out {radius_m * 1e3:.3g} mm, outside the {lo * 1e3:g}-{hi * 1e3:g} mm of a cranberry: "
        "check the scale" + (f" ({slip}?)" if slip else "")
    )
