"""Camera model of the validation scenes: pinhole + flat refracting slabs + barrel distortion.

Conventions (shared with :mod:`validation.povray_scenes`):

* World coordinates in metres, POV-Ray's left-handed frame: x to the right,
  y up, z away from the camera. The water surface (far from the walls) is
  y = 0; in tank scenes the outer face of the front glass is z = 0.
* Image coordinates in pixels, origin at the top-left corner, x right, y
  down, **pixel centres at integer coordinates** (the pipeline's convention:
  pixel (i, j) covers [i - 1/2, i + 1/2] x [j - 1/2, j + 1/2]).
* "Undistorted" = the ideal pinhole image POV-Ray renders (cropped by the
  render margin); "delivered" = the media file: the render warped by the
  barrel model :meth:`Camera.undistort`. Truth in pixels refers to the
  delivered image unless its key says ``undistorted``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

N_WATER = 1.333
N_GLASS = 1.5


def _unit(v) -> np.ndarray:
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


@dataclass(frozen=True)
class Camera:
    """A pinhole camera at ``location`` looking along ``forward`` with image-up ``up``.

    ``width`` x ``height`` is the delivered picture; the render is larger by
    ``margin`` px on every side so that the barrel warp never samples outside
    it. ``f_px``: focal length in pixels; ``k1``: barrel coefficient (radius
    normalised by the delivered half-diagonal).
    """

    location: tuple[float, float, float]
    width: int
    height: int
    f_px: float
    forward: tuple[float, float, float] = (0.0, 0.0, 1.0)
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)
    k1: float = 0.0
    margin: int = 0

    # -- frame ---------------------------------------------------------------------------------------
    def basis(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(right, up, forward) unit vectors, orthonormal, left-handed as POV-Ray's."""
        f = _unit(self.forward)
        u = _unit(np.asarray(self.up, float) - np.dot(self.up, f) * f)
        r = np.cross(u, f)  # left-handed: right = up x forward (x = y x z in POV's frame)
        return r, u, f

    @property
    def render_size(self) -> tuple[int, int]:
        return self.width + 2 * self.margin, self.height + 2 * self.margin

    @property
    def centre(self) -> tuple[float, float]:
        """Principal point of the delivered image (pixel-centre coordinates)."""
        return (self.width - 1) / 2.0, (self.height - 1) / 2.0

    def pov_camera(self) -> str:
        w, h = self.render_size
        r, u, f = self.basis()
        d = self.f_px / h  # POV: up length 1, right length w/h, pixel u = w/2 + d h X/Z
        v3 = "<{:.9f},{:.9f},{:.9f}>".format
        return (
            f"camera {{ perspective location {v3(*self.location)} right {v3(*(r * w / h))} "
            f"up {v3(*u)} direction {v3(*(f * d))} }}"
        )

    # -- pixels --------------------------------------------------------------------------------------
    def _pixel(self, d_world: np.ndarray) -> np.ndarray:
        r, u, f = self.basis()
        cx, cy = self.centre
        z = d_world @ f
        return np.stack([cx + self.f_px * (d_world @ r) / z, cy - self.f_px * (d_world @ u) / z], axis=-1)

    def distort(self, pu) -> np.ndarray:
        """Undistorted -> delivered pixel coordinates (inverse of :meth:`undistort`, by Newton)."""
        pu = np.asarray(pu, float)
        if not self.k1:
            return pu
        c = np.asarray(self.centre)
        rn = math.hypot(*c)
        d = pu - c
        ru = np.hypot(d[..., 0], d[..., 1]) / rn
        rd = ru.copy()
        for _ in range(30):
            rd = rd - (rd * (1 + self.k1 * rd**2) - ru) / (1 + 3 * self.k1 * rd**2)
        scale = np.where(ru > 0, rd / np.where(ru > 0, ru, 1.0), 1.0)
        return c + d * scale[..., None]

    def undistort(self, pd) -> np.ndarray:
        """Delivered -> undistorted: p_u = c + (p_d - c)(1 + k1 |p_d - c|^2 / r_n^2), r_n the half-diagonal (k1 > 0: barrel)."""
        pd = np.asarray(pd, float)
        c = np.asarray(self.centre)
        rn = math.hypot(*c)
        d = pd - c
        r2 = (d[..., 0] ** 2 + d[..., 1] ** 2) / rn**2
        return c + d * (1 + self.k1 * r2)[..., None]

    def warp(self, rendered: np.ndarray) -> np.ndarray:
        """The delivered image from a render of :attr:`render_size` (OpenCV remap, bilinear)."""
        import cv2

        yy, xx = np.mgrid[0 : self.height, 0 : self.width].astype(np.float64)
        pu = self.undistort(np.stack([xx, yy], axis=-1)) + self.margin
        return cv2.remap(
            rendered,
            pu[..., 0].astype(np.float32),
            pu[..., 1].astype(np.float32),
            interpolation=cv2.INTER_LINEAR,
            borderMode=cv2.BORDER_REPLICATE,
        )

    # -- projection through flat slabs ---------------------------------------------------------------
    def air_direction(self, p, layers=(), normal=(0.0, 0.0, 1.0)) -> np.ndarray:
        """World direction of the camera ray (in air) that reaches ``p`` through ``layers``.

        ``layers`` = [(thickness_m, n), ...]: flat refracting slabs perpendicular
        to ``normal`` (pointing from the camera towards the point) that lie
        between the camera's medium (air) and the point; the rest of the way is
        air. The ray keeps its azimuth about ``normal``, so one root gives it:
        rho = z_air tan(theta) + sum_i t_i tan(theta_i), sin(theta) = n_i sin(theta_i).
        """
        n = _unit(normal)
        d = np.asarray(p, float) - np.asarray(self.location, float)
        zc = float(d @ n)
        lat = d - zc * n
        rho = float(np.linalg.norm(lat))
        if rho < 1e-12 or not layers:
            return d / np.linalg.norm(d)
        z_air = zc - sum(t for t, _ in layers)

        def miss(s):
            return (
                z_air * s / math.sqrt(1 - s * s)
                + sum(t * (s / m) / math.sqrt(1 - (s / m) ** 2) for t, m in layers)
                - rho
            )

        s = brentq(miss, 0.0, 1 - 1e-12, xtol=1e-15)
        return n + lat / rho * (s / math.sqrt(1 - s * s))

    def project(self, points, layers=(), normal=(0.0, 0.0, 1.0)) -> tuple[np.ndarray, np.ndarray]:
        """(undistorted, delivered) pixel coordinates of world point(s) seen through ``layers``."""
        pts = np.atleast_2d(np.asarray(points, float))
        dirs = np.array([self.air_direction(p, layers, normal) for p in pts])
        pu = self._pixel(dirs)
        pdl = self.distort(pu)
        if np.ndim(points) == 1:
            return pu[0], pdl[0]
        return pu, pdl

    def sphere_outline_centre(self, centre, radius) -> tuple[np.ndarray, float]:
        """Centre and mean radius (undistorted px) of the image of a sphere seen directly (no refraction).

        A sphere's outline is the section of its tangent cone: an ellipse whose
        centre lies off the projected centre by a second-order amount; both ends
        of its major axis (angles theta +- alpha from the axis, in the plane of
        the axis and the centre) are projected and averaged.
        """
        r_, u_, f_ = self.basis()
        d = np.asarray(centre, float) - np.asarray(self.location, float)
        dist = float(np.linalg.norm(d))
        alpha = math.asin(radius / dist)
        e = d / dist
        lat = e - (e @ f_) * f_
        if np.linalg.norm(lat) < 1e-12:
            lat = r_.copy()
        side = _unit(lat - (lat @ e) * e)
        ends = [math.cos(alpha) * e + s * math.sin(alpha) * side for s in (1, -1)]
        side2 = np.cross(e, side)
        ends2 = [math.cos(alpha) * e + s * math.sin(alpha) * side2 for s in (1, -1)]
        pe = self._pixel(np.array(ends + ends2))
        c = pe[:2].mean(axis=0)
        rad = 0.25 * (np.linalg.norm(pe[0] - pe[1]) + np.linalg.norm(pe[2] - pe[3]))
        return c, rad
