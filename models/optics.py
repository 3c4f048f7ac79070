"""Where a length in the picture lies: scale through a flat tank wall (paraxial flat-port refraction).

A pinhole camera images a plane at distance D (along the optical axis) at
s = f / D pixels per metre. Behind flat refracting layers (a glass wall of
thickness t and index n_g, then water of index n_w to a depth d), a point is
seen where it would be in air at the apparent distance

    D_app = D_air + t / n_g + d / n_w                                   (1)

with unit lateral magnification (paraxial optics of a flat interface: the
image of an object at depth d in a medium of index n is virtual, at depth
d / n, and upright at the same size). So a scale read off a ruler at
apparent distance D_r gives, for the berries' plane at apparent distance D_b,

    s_b = s_r D_r / D_b.                                                (2)

A ruler on the outside of the front glass of a tank 0.6 m from the lens,
berries 5 cm behind the glass: s_b / s_r = 0.6 / (0.6 + 0.0033 + 0.0375),
a 6.4 % smaller scale. Equation (1) holds for rays near the axis; at field
angle theta the water term shrinks by about (n_w^2 - 1) theta^2 / (2 n_w^2) of
itself (0.7 % of d / n_w at 10 degrees, 2.8 % at 20 degrees: 0.04 % and 0.16 %
of the scale in the example), see :func:`exact_lateral_scale`.

Lengths in metres; indices dimensionless.
"""

from __future__ import annotations

import numpy as np

from models._validate import nonnegative, positive, scalar_or_array
from models.constants import GLASS_INDEX, WATER_INDEX


def apparent_distance(air_m, glass_m=0.0, water_m=0.0, glass_index=GLASS_INDEX, water_index=WATER_INDEX):
    """Apparent distance D_app = air + glass / n_g + water / n_w of a point behind flat layers, eq. (1), m."""
    air = positive("air_m", air_m)
    glass = nonnegative("glass_m", glass_m)
    water = nonnegative("water_m", water_m)
    n_g = positive("glass_index", glass_index)
    n_w = positive("water_index", water_index)
    return scalar_or_array(air + glass / n_g + water / n_w)


def plane_scale_ratio(
    camera_to_glass_m,
    glass_thickness_m,
    berry_depth_m,
    ruler_depth_m=None,
    glass_index=GLASS_INDEX,
    water_index=WATER_INDEX,
):
    """s_berry / s_ruler of eq. (2) for a tank: berries at ``berry_depth_m`` behind the front wall, in water.

    ``ruler_depth_m`` is the ruler's depth behind the inside of the wall, in
    the water; None means a ruler on the outside of the glass (at
    ``camera_to_glass_m``). Without a wall, give ``glass_thickness_m = 0``.
    """

    def at(depth):
        return apparent_distance(camera_to_glass_m, glass_thickness_m, depth, glass_index, water_index)

    ruler = positive("camera_to_glass_m", camera_to_glass_m) if ruler_depth_m is None else at(ruler_depth_m)
    return scalar_or_array(np.asarray(ruler) / np.asarray(at(berry_depth_m)))


def exact_lateral_scale(
    camera_to_glass_m, glass_thickness_m, depth_m, field_angle_rad, glass_index=GLASS_INDEX, water_index=WATER_INDEX
):
    """Lateral offset per tan(field angle), x / tan(a), of a ray through air, glass and water (Snell's law), m.

    The ray leaves the lens at ``field_angle_rad`` (0 < a < pi/2) to the
    wall's normal and meets the plane at ``depth_m`` behind the wall at
    x = D tan(a) + t tan(a_g) + d tan(a_w), sin(a) = n_g sin(a_g) = n_w sin(a_w).
    x / tan(a) tends to the paraxial D_app of eq. (1) as a -> 0: the exact
    reference the paraxial formula is tested against.
    """
    a = positive("field_angle_rad", field_angle_rad)
    if np.any(a >= np.pi / 2):
        raise ValueError(f"field_angle_rad must be below pi/2, got {field_angle_rad!r}")
    sin_a, tan_a = np.sin(a), np.tan(a)
    x = (
        positive("camera_to_glass_m", camera_to_glass_m) * tan_a
        + nonnegative("glass_thickness_m", glass_thickness_m) * np.tan(np.arcsin(sin_a / glass_index))
        + nonnegative("depth_m", depth_m) * np.tan(np.arcsin(sin_a / water_index))
    )
    return scalar_or_array(x / tan_a)
