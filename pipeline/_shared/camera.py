"""Camera effects shared by every renderer: shaded spheres, noise, encoding.

Images are float32 RGB in [0, 255] until :func:`to_uint8`. Distances are in
pixels, origin at the top-left corner, x right, y down.
"""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import numpy as np

from pipeline.core.atomic import atomic_path

#: unit vector towards the light (x right, y down, z towards the camera)
DEFAULT_LIGHT = np.array([-0.45, -0.55, 0.70]) / np.linalg.norm([-0.45, -0.55, 0.70])
CRANBERRY_RGB = np.array([150.0, 18.0, 30.0])


def sphere_patch(
    cx: float,
    cy: float,
    r: float,
    x0: int,
    y0: int,
    w: int,
    h: int,
    color=CRANBERRY_RGB,
    light=DEFAULT_LIGHT,
    ambient: float = 0.35,
    specular: float = 0.8,
    shininess: float = 40.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Colour and coverage of a Lambert + Phong shaded sphere over a pixel patch.

    Returns ``(rgb, alpha)`` for the patch with top-left pixel ``(x0, y0)``
    and size ``w`` x ``h``: ``alpha`` is the anti-aliased disc coverage
    clip(r + 1/2 - d, 0, 1) (d: distance of the pixel centre from (cx, cy)).
    """
    ys, xs = np.mgrid[y0 : y0 + h, x0 : x0 + w].astype(np.float32)
    nx, ny = (xs - cx) / r, (ys - cy) / r
    d = np.hypot(nx, ny) * r
    alpha = np.clip(r + 0.5 - d, 0.0, 1.0)
    nz = np.sqrt(np.clip(1.0 - nx * nx - ny * ny, 0.0, 1.0))
    lambert = np.clip(nx * light[0] + ny * light[1] + nz * light[2], 0.0, 1.0)
    # Phong: reflect the light about the normal, view direction is +z
    refl_z = 2.0 * lambert * nz - light[2]
    spec = specular * np.clip(refl_z, 0.0, 1.0) ** shininess
    rgb = np.asarray(color, np.float32) * (ambient + (1.0 - ambient) * lambert)[..., None]
    rgb += 255.0 * spec[..., None]
    return rgb, alpha


def draw_sphere(canvas: np.ndarray, cx: float, cy: float, r: float, **shading) -> None:
    """Composite a shaded sphere onto ``canvas`` (H x W x 3 float32) in place."""
    h, w = canvas.shape[:2]
    x0, y0 = max(int(np.floor(cx - r - 2)), 0), max(int(np.floor(cy - r - 2)), 0)
    x1, y1 = min(int(np.ceil(cx + r + 2)), w), min(int(np.ceil(cy + r + 2)), h)
    if x1 <= x0 or y1 <= y0:
        return
    rgb, alpha = sphere_patch(cx, cy, r, x0, y0, x1 - x0, y1 - y0, **shading)
    patch = canvas[y0:y1, x0:x1]
    patch += alpha[..., None] * (rgb - patch)


def draw_blurred_sphere(canvas: np.ndarray, path_xy: np.ndarray, r: float, **shading) -> None:
    """Motion blur: the average of the sphere drawn at each point of ``path_xy`` (K x 2)."""
    h, w = canvas.shape[:2]
    x0 = max(int(np.floor(path_xy[:, 0].min() - r - 2)), 0)
    y0 = max(int(np.floor(path_xy[:, 1].min() - r - 2)), 0)
    x1 = min(int(np.ceil(path_xy[:, 0].max() + r + 2)), w)
    y1 = min(int(np.ceil(path_xy[:, 1].max() + r + 2)), h)
    if x1 <= x0 or y1 <= y0:
        return
    base = canvas[y0:y1, x0:x1].copy()
    acc = np.zeros_like(base)
    for cx, cy in path_xy:
        rgb, alpha = sphere_patch(cx, cy, r, x0, y0, x1 - x0, y1 - y0, **shading)
        acc += base + alpha[..., None] * (rgb - base)
    canvas[y0:y1, x0:x1] = acc / len(path_xy)


def lighting_field(h: int, w: int, strength: float, rng: np.random.Generator) -> np.ndarray:
    """A smooth multiplicative illumination field (uneven light), mean about 1."""
    ys, xs = np.mgrid[0:h, 0:w].astype(np.float32)
    ax, ay = rng.uniform(-1, 1, 2)
    cx, cy = rng.uniform(0.2, 0.8) * w, rng.uniform(0.2, 0.8) * h
    vignette = 1.0 - 0.5 * (((xs - cx) / w) ** 2 + ((ys - cy) / h) ** 2)
    ramp = 1.0 + 0.5 * (ax * (xs / w - 0.5) + ay * (ys / h - 0.5))
    field = vignette * ramp
    return (1.0 + strength * (field / field.mean() - 1.0)).astype(np.float32)


class NoiseBank:
    """Gaussian sensor noise for many frames at the cost of a few.

    Holds ``n`` noise fields slightly larger than the frame; each
    :meth:`sample` is a randomly offset window of a random field, so
    successive frames get different (if not fully independent) noise at the
    price of a slice. sigma in 8-bit levels.
    """

    def __init__(self, rng: np.random.Generator, shape: tuple[int, ...], sigma: float, n: int = 4, margin: int = 48):
        self.rng, self.shape, self.margin = rng, shape, margin
        padded = (n, shape[0] + margin, shape[1] + margin, *shape[2:])
        self.fields = sigma * rng.standard_normal(padded, dtype=np.float32)

    def sample(self) -> np.ndarray:
        i = int(self.rng.integers(len(self.fields)))
        dy, dx = (int(v) for v in self.rng.integers(0, self.margin, 2))
        return self.fields[i, dy : dy + self.shape[0], dx : dx + self.shape[1]]


def to_uint8(
    img: np.ndarray,
    rng: np.random.Generator,
    noise_sigma: float = 0.0,
    gain: float = 1.0,
    bank: NoiseBank | None = None,
) -> np.ndarray:
    """Apply exposure gain and Gaussian sensor noise (sigma in 8-bit levels), clip to uint8.

    With ``bank`` the noise comes from it (fast, for videos) and ``noise_sigma`` is ignored.
    """
    out = img * gain
    if bank is not None:
        out += bank.sample()
    elif noise_sigma > 0:
        out += noise_sigma * rng.standard_normal(img.shape, dtype=np.float32)
    return np.clip(out + 0.5, 0, 255).astype(np.uint8)


class VideoWriter:
    """Encode RGB frames with explicit timestamps (so VFR and drops are real).

    Parameters
    ----------
    path : output file (.mp4 or .mov), written atomically on :meth:`close`
    fps : nominal frame rate written to the stream
    codec : ``"libx264"`` (H.264) or ``"libx265"`` (HEVC)
    crf : constant rate factor (lower is better quality)
    rotation_deg : display rotation stored as metadata; frames passed to
        :meth:`write` are upright, and are stored rotated so that a player
        applying the metadata shows them upright again.
    """

    TIME_BASE = Fraction(1, 90000)

    def __init__(self, path: str | Path, fps: float, codec: str = "libx264", crf: int = 20, rotation_deg: int = 0):
        import av

        self.path = Path(path)
        self._atomic = atomic_path(self.path)
        tmp = self._atomic.__enter__()
        self._container = av.open(str(tmp), "w")
        self._stream = self._container.add_stream(codec, rate=Fraction(fps).limit_denominator(1001))
        self._stream.pix_fmt = "yuv420p"
        self._stream.time_base = self.TIME_BASE
        self._stream.codec_context.time_base = self.TIME_BASE
        opts = {"crf": str(crf), "preset": "veryfast"}
        if codec == "libx265":
            opts["x265-params"] = "log-level=error"
        self._stream.options = opts
        self._rotation = rotation_deg % 360
        if self._rotation:
            self._stream.set_display_rotation(self._rotation)
        self._opened = False
        self._last_pts = -1

    def write(self, rgb: np.ndarray, t_s: float) -> None:
        import av

        img = np.ascontiguousarray(np.rot90(rgb, -self._rotation // 90) if self._rotation else rgb)
        if not self._opened:
            self._stream.height, self._stream.width = img.shape[:2]
            self._opened = True
        frame = av.VideoFrame.from_ndarray(img, format="rgb24")
        pts = int(round(t_s / self.TIME_BASE))
        if pts <= self._last_pts:
            raise ValueError(f"timestamps must increase: {t_s} s after pts {self._last_pts}")
        frame.pts, frame.time_base, self._last_pts = pts, self.TIME_BASE, pts
        for packet in self._stream.encode(frame):
            self._container.mux(packet)

    def close(self) -> None:
        for packet in self._stream.encode():
            self._container.mux(packet)
        self._container.close()
        self._atomic.__exit__(None, None, None)

    def __enter__(self) -> VideoWriter:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.close()
        else:
            self._container.close()
            self._atomic.__exit__(exc_type, exc, tb)
