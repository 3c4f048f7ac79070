"""Pile and cluster scenes drawn unlike :mod:`pipeline.synth`, for robustness tests.

An independent renderer (it imports nothing from ``pipeline.synth``): the
point is scenes that look different from the project's own, as a grader's
or a phone's would. Every scene is a folder per ``SCENES.md`` (scene.yaml and
the media) with ``truth.json`` beside it.

What differs from the project's renderer:

* light: a directional gradient (linear in x and y, up to +-35 %) times a
  radial vignette 1 - v (d / d_corner)^2, then a white-balance gain per
  channel (0.8-1.2), then shot noise: Poisson counts with a full well of
  ``well`` electrons at level 255 plus Gaussian read noise, in linear light;
* berries: shaded discs, Lambert shading n.l with an ambient term and a
  Phong highlight (n.h)^shininess, colours from maroon (95, 15, 30) to
  pink-red (215, 55, 75) and a size spread of up to +-30 %;
* media: JPEG at quality 30-75, PNG, H.264 at a low bit rate (CBR-like,
  ``bit_rate``), HEVC, and MJPEG in full-range ``yuvj420p``; frame sizes
  854x480, 1280x720, 960x540 and portrait 1080x1920 (pile photos);
* pile: a heap on a light plate or on a bare table top (wood grain or dark
  slate), in front of a wall that may be dark, slight camera roll, flank
  angles 15-35 deg; the flank lines touch the tops of the surface berries
  (the truth, as in the project's scenes);
* cluster: a top view, berries positioned by the aggregation model
  (:mod:`models.aggregation`: same physics as the project's scenes), water
  dark blue, brown-green or slate with ripples, a boom ring of another
  colour (white, grey, yellow or orange) and width (0.4-1.6 R) drawn as a
  tube with a dark outline; berry radii 0.88-1.0 R, so berries in contact do
  not overlap.

Units: pixels in the picture, degrees for angles, SI elsewhere.

Run from the checkout's root to render a batch, analyse every scene and tabulate the errors::

    python -m tests.foreign_pile_cluster pile --seeds 0 24 --out /tmp/foreign
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from fractions import Fraction
from pathlib import Path

import cv2
import numpy as np

from tests.foreign_scenes import (
    write_folder,  # the scene-folder contract, shared with the rise/float generator
)

MAROON, PINK_RED = np.array([95.0, 15.0, 30.0]), np.array([215.0, 55.0, 75.0])


# ----------------------------------------------------------------------------- camera


def light_field(h: int, w: int, rng: np.random.Generator, gradient: float, vignette: float) -> np.ndarray:
    """Illumination (H x W): 1 + g (a x' + b y') times 1 - v (d / d_corner)^2, x', y' in [-1, 1]."""
    ys, xs = np.mgrid[0:h, 0:w].astype(np.float32)
    xn, yn = 2 * xs / (w - 1) - 1, 2 * ys / (h - 1) - 1
    phi = rng.uniform(0, 2 * np.pi)
    field = 1.0 + gradient * (math.cos(phi) * xn + math.sin(phi) * yn) / math.sqrt(2)
    d2 = (xn**2 + yn**2) / 2.0
    return (field * (1.0 - vignette * d2)).astype(np.float32)


def expose(img: np.ndarray, rng: np.random.Generator, wb: np.ndarray, well: float, read_noise: float) -> np.ndarray:
    """Linear-light image (0..255 float) to uint8 RGB: white balance, Poisson shot noise, read noise, clip."""
    lin = np.clip(img * wb[None, None, :], 0, None) * (well / 255.0)
    counts = rng.poisson(lin).astype(np.float32) + rng.normal(0, read_noise, img.shape).astype(np.float32)
    return np.clip(counts * (255.0 / well), 0, 255).round().astype(np.uint8)


def draw_berry(
    img: np.ndarray,
    cx: float,
    cy: float,
    r: float,
    rgb: np.ndarray,
    light: np.ndarray,
    shininess: float,
    specular: float,
    ambient: float = 0.35,
) -> None:
    """Blend a shaded sphere (Lambert + ambient + Phong highlight) of radius ``r`` px into ``img`` in place.

    Coverage alpha = clip(r - d + 1/2, 0, 1) for the distance d of the pixel
    centre from (cx, cy) anti-aliases the rim.
    """
    h, w = img.shape[:2]
    x0, x1 = max(int(cx - r - 2), 0), min(int(cx + r + 3), w)
    y0, y1 = max(int(cy - r - 2), 0), min(int(cy + r + 3), h)
    if x0 >= x1 or y0 >= y1:
        return
    ys, xs = np.mgrid[y0:y1, x0:x1].astype(np.float32)
    dx, dy = (xs - cx) / r, (ys - cy) / r
    rho2 = dx * dx + dy * dy
    alpha = np.clip(r - np.sqrt(rho2) * r + 0.5, 0, 1)[..., None]
    nz = np.sqrt(np.clip(1 - rho2, 0, 1))
    ndotl = np.clip(dx * light[0] + dy * light[1] + nz * light[2], 0, 1)
    half = light + np.array([0, 0, 1.0])
    half /= np.linalg.norm(half)
    ndoth = np.clip(dx * half[0] + dy * half[1] + nz * half[2], 0, 1)
    colour = (
        rgb[None, None, :] * (ambient + (1 - ambient) * ndotl)[..., None]
        + specular * 255 * (ndoth**shininess)[..., None]
    )
    patch = img[y0:y1, x0:x1]
    patch += alpha * (colour - patch)


def berry_colour(rng: np.random.Generator) -> np.ndarray:
    """An RGB colour between maroon and pink-red, with a little per-channel jitter."""
    return (MAROON + rng.uniform(0, 1) * (PINK_RED - MAROON)) * rng.uniform(0.92, 1.08, 3)


def write_video(path: Path, frames: list[np.ndarray], fps: float, codec: str, bit_rate: int) -> None:
    """Encode uint8 RGB frames with PyAV: ``libx264``/``libx265`` at ``bit_rate`` b/s (yuv420p), ``mjpeg`` in
    yuvj420p."""
    import av

    with av.open(str(path), "w") as box:
        st = box.add_stream(codec, rate=Fraction(fps).limit_denominator(1001))
        st.width, st.height = frames[0].shape[1], frames[0].shape[0]
        if codec == "mjpeg":
            st.pix_fmt = "yuvj420p"
            st.options = {"q:v": "6"}
            st.codec_context.qmin, st.codec_context.qmax = 6, 6
        else:
            st.pix_fmt = "yuv420p"
            st.bit_rate = bit_rate
            st.options = {"preset": "ultrafast"} | ({"x265-params": "log-level=error"} if codec == "libx265" else {})
        for rgb in frames:
            for packet in st.encode(av.VideoFrame.from_ndarray(rgb, format="rgb24")):
                box.mux(packet)
        for packet in st.encode():
            box.mux(packet)


def save_photo(path: Path, rgb: np.ndarray, quality: int) -> None:
    params = [cv2.IMWRITE_JPEG_QUALITY, quality] if path.suffix == ".jpg" else []
    if not cv2.imwrite(str(path), cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR), params):
        raise OSError(f"could not write {path}")


# ----------------------------------------------------------------------------- pile


@dataclass
class ForeignPile:
    """A heap of berries, side view (pixels and degrees)."""

    seed: int = 0
    width: int = 854
    height: int = 480
    left_deg: float = 25.0
    right_deg: float = 25.0
    radius_px: float = 14.0
    size_spread: float = 0.2  # radii uniform in R (1 +- spread)
    half_base_frac: float = 0.3  # half base width / image width
    base_y_frac: float = 0.7
    roll_deg: float = 0.0
    surface: str = "plate"  # plate, wood, slate
    wall_rgb: tuple = (170.0, 175.0, 185.0)
    gradient: float = 0.3
    vignette: float = 0.3
    wb: tuple = (1.0, 1.0, 1.0)
    well: float = 400.0
    read_noise: float = 1.5
    media: str = "pile.jpg"  # .jpg, .png, or a video (.mp4 H.264, .mov HEVC, .avi MJPEG) of a still heap
    quality: int = 50
    n_frames: int = 6
    bit_rate: int = 600_000
    px_per_m: float = 2000.0


def _pile_layout(p: ForeignPile, rng: np.random.Generator, apex_x: float, base_y: float):
    """Berries (x, y, r, shade) of the heap, interior first: surface berries tangent to the flank lines."""
    r0 = p.radius_px
    a, b = math.radians(p.left_deg), math.radians(p.right_deg)
    half_base = p.half_base_frac * p.width
    height = half_base * math.tan(min(a, b))
    apex = np.array([apex_x, base_y - height])
    toes = (apex_x - height / math.tan(a), apex_x + height / math.tan(b))
    normals = (np.array([math.sin(a), math.cos(a)]), np.array([-math.sin(b), math.cos(b)]))
    downhill = (np.array([-math.cos(a), math.sin(a)]), np.array([math.cos(b), math.sin(b)]))

    def radius():
        return r0 * (1 + p.size_spread * rng.uniform(-1, 1))

    berries = []
    # interior: random sequential packing of overlapping discs (berries at several depths), inside the flanks
    pts = []
    for _ in range(int(60 * height * half_base / r0**2)):
        q = np.array([rng.uniform(toes[0], toes[1]), rng.uniform(apex[1], base_y)])
        rk = radius()
        depth = min(float(normals[0] @ (q - apex)), float(normals[1] @ (q - apex)))
        if depth < 1.5 * rk or q[1] > base_y - rk:
            continue
        if pts and np.min(np.hypot(*(np.asarray(pts) - q).T)) < 1.2 * r0:
            continue
        pts.append(q)
        berries.append((q[0], q[1], rk, rng.uniform(0.45, 0.8)))
    # the apex berry, tangent to both flanks
    half_open = 0.5 * (math.pi - a - b)
    bis = math.pi / 2 + (b - a) / 2
    top = apex + r0 / math.sin(half_open) * np.array([math.cos(bis), math.sin(bis)])
    berries.append((top[0], top[1], r0, 1.0))
    for side in (0, 1):
        length = abs(toes[side] - apex_x) / abs(downhill[side][0])
        pos = 2.2 * r0
        while pos < length:
            rk = radius()
            c = apex + downhill[side] * pos + normals[side] * rk
            if c[1] > base_y - rk:
                break
            berries.append((c[0], c[1], rk, rng.uniform(0.85, 1.1)))
            pos += 2 * rk * rng.uniform(0.95, 1.1)
        # the toe: a berry on the surface tangent to the flank, r (1 + cos a) / sin a inward of the toe
        rk, ang = radius(), (a, b)[side]
        inward = rk * (1 + math.cos(ang)) / math.sin(ang)
        berries.append((toes[side] + (1 if side == 0 else -1) * inward, base_y - rk, rk, 1.0))
    return berries


def _pile_background(p: ForeignPile, rng: np.random.Generator, base_y: float) -> np.ndarray:
    h, w = p.height, p.width
    img = np.empty((h, w, 3), np.float32)
    img[:] = np.asarray(p.wall_rgb, np.float32)
    ys, xs = np.mgrid[0:h, 0:w].astype(np.float32)
    below = ys >= base_y
    if p.surface == "wood":
        grain = 0.5 + 0.5 * np.sin(xs / rng.uniform(6, 14) + 3 * np.sin(ys / 23.0) + rng.uniform(0, 6))
        wood = np.array([125.0, 85.0, 50.0]) * (0.8 + 0.25 * grain[..., None])
        img[below] = wood[below]
    elif p.surface == "slate":
        tex = cv2.GaussianBlur(rng.normal(0, 1, (h, w)).astype(np.float32), (0, 0), 2.0) * 25
        slate = np.array([50.0, 52.0, 58.0]) + tex[..., None]
        img[below] = slate[below]
    else:  # a light plate on a mid-grey table
        img[below] = (95.0, 92.0, 90.0)
        plate = below & (ys < base_y + 0.05 * h) & (xs > 0.05 * w) & (xs < 0.95 * w)
        img[plate] = (232.0, 230.0, 225.0)
    return img


def render_pile(folder: str | Path, p: ForeignPile) -> Path:
    """Render the heap ``p`` into ``folder``; truth: left/right/mean flank angles (deg) and the roll."""
    rng = np.random.default_rng(p.seed)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    base_y = p.base_y_frac * p.height
    img = _pile_background(p, rng, base_y)
    light = np.array([rng.uniform(-0.5, 0.5), -0.6, 0.6])
    light /= np.linalg.norm(light)
    for x, y, r, shade in _pile_layout(p, rng, 0.5 * p.width, base_y):
        draw_berry(
            img,
            x,
            y,
            r,
            berry_colour(rng) * shade,
            light,
            shininess=rng.uniform(15, 60),
            specular=rng.uniform(0.2, 0.6),
        )
    if p.roll_deg:
        m = cv2.getRotationMatrix2D((p.width / 2, p.height / 2), p.roll_deg, 1.0)
        img = cv2.warpAffine(img, m, (p.width, p.height), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REFLECT)
    img *= light_field(p.height, p.width, rng, p.gradient, p.vignette)[..., None]
    wb = np.asarray(p.wb, np.float32)
    path = folder / p.media
    if path.suffix in (".jpg", ".png"):
        save_photo(path, expose(img, rng, wb, p.well, p.read_noise), p.quality)
    else:
        codec = {".mp4": "libx264", ".mov": "libx265", ".avi": "mjpeg"}[path.suffix]
        write_video(
            path, [expose(img, rng, wb, p.well, p.read_noise) for _ in range(p.n_frames)], 10.0, codec, p.bit_rate
        )
    truth = {
        "kind": "pile",
        "left_deg": p.left_deg,
        "right_deg": p.right_deg,
        "angle_deg": 0.5 * (p.left_deg + p.right_deg),
        "roll_deg": -p.roll_deg,
        "spec": asdict(p),
    }
    return write_folder(folder, {"kind": "pile", "media": p.media, "px_per_m": p.px_per_m}, truth)


PILE_SIZES = ((854, 480), (1280, 720), (960, 540), (1080, 1920))
PILE_MEDIA = ("pile.jpg", "pile.jpg", "pile.png", "pile.mp4", "pile.mov", "pile.avi")


def random_pile(seed: int) -> ForeignPile:
    """A pile scene drawn from the seed: angle 15-35 deg, any size, surface, light and media of this module."""
    rng = np.random.default_rng(1000 + seed)
    w, h = PILE_SIZES[seed % len(PILE_SIZES)]
    angle = float(rng.uniform(15, 35))
    dark = rng.random() < 0.3
    wall = rng.uniform(30, 70, 3) if dark else rng.uniform(140, 215, 3)
    return ForeignPile(
        seed=seed,
        width=w,
        height=h,
        left_deg=angle,
        right_deg=angle + float(rng.uniform(-2, 2)),
        radius_px=float(w * rng.uniform(1 / 70, 1 / 40)),
        size_spread=float(rng.uniform(0.05, 0.3)),
        half_base_frac=float(rng.uniform(0.25, 0.36)) if h < w else 0.3,
        base_y_frac=float(rng.uniform(0.62, 0.8)) if h < w else 0.6,
        roll_deg=float(rng.uniform(-3, 3)),
        surface=("plate", "wood", "slate")[int(rng.integers(3))],
        wall_rgb=tuple(float(v) for v in wall),
        gradient=float(rng.uniform(0.1, 0.35)),
        vignette=float(rng.uniform(0.1, 0.45)),
        wb=tuple(float(v) for v in rng.uniform(0.8, 1.2, 3)),
        well=float(rng.uniform(150, 800)),
        media=PILE_MEDIA[int(rng.integers(len(PILE_MEDIA)))],
        quality=int(rng.integers(30, 76)),
        bit_rate=int(rng.uniform(0.05, 0.2) * w * h * 10),
    )


# ----------------------------------------------------------------------------- cluster


@dataclass
class ForeignCluster:
    """A boom of aggregating berries, top view (model units R and tau; pixels where named)."""

    seed: int = 0
    width: int = 854
    height: int = 480
    n: int = 40
    area_fraction: float = 0.4  # N / R_conf^2
    radius_px: float = 11.0
    A: float = 1.0
    bond: float = 10.0
    tau_s: float = 0.5
    warmup: float = 1.0  # model time simulated before the first frame (rafts already forming)
    fps: float = 10.0
    n_frames: int = 24
    ring_rgb: tuple = (235.0, 235.0, 230.0)
    ring_width_r: float = 1.0
    water_rgb: tuple = (20.0, 35.0, 75.0)
    gradient: float = 0.3
    vignette: float = 0.3
    wb: tuple = (1.0, 1.0, 1.0)
    well: float = 400.0
    read_noise: float = 1.5
    media: str = "cluster.mp4"  # .mp4 H.264, .mov HEVC, .avi MJPEG (yuvj420p)
    bit_rate: int = 800_000
    radius_m: float = 0.008

    @property
    def boom_radius(self) -> float:
        """R_conf in berry radii."""
        return math.sqrt(self.n / self.area_fraction)


def cluster_positions(c: ForeignCluster) -> tuple[np.ndarray, np.ndarray]:
    """Frame times (s, from 0) and berry centres (frames x N x 2, R) from the aggregation model."""
    from models.aggregation import Boom, Model, place_berries, simulate

    model = Model(A=c.A, bond=c.bond, B=10.0)
    boom = Boom(c.boom_radius)
    x0 = place_berries(c.n, c.boom_radius, seed=c.seed)
    interval = 1.0 / (c.fps * c.tau_s)
    t_end = c.warmup + (c.n_frames - 1) * interval
    dt = interval / math.ceil(interval / model.stable_dt())
    if c.warmup > 0:
        x0 = simulate(
            x0, t_end=c.warmup, boom=boom, model=model, dt=dt, save_every=c.warmup, observe_every=0
        ).snapshots[-1]
    res = simulate(x0, t_end=t_end - c.warmup, boom=boom, model=model, dt=dt, save_every=interval, observe_every=0)
    return res.snapshot_t[: c.n_frames] * c.tau_s, res.snapshots[: c.n_frames]


def _water(c: ForeignCluster, rng: np.random.Generator) -> np.ndarray:
    h, w = c.height, c.width
    ys, xs = np.mgrid[0:h, 0:w].astype(np.float32)
    ripple = sum(
        np.sin(xs * math.cos(a) / lam + ys * math.sin(a) / lam + ph)
        for a, lam, ph in zip(rng.uniform(0, np.pi, 3), rng.uniform(5, 20, 3), rng.uniform(0, 6, 3))
    )
    return np.asarray(c.water_rgb, np.float32) * (1 + 0.06 * ripple[..., None])


def _ring(img: np.ndarray, cx: float, cy: float, r_in: float, width: float, rgb: np.ndarray) -> None:
    """A tube r_in..r_in + width: cos shading across it, a dark 1 px outline on both edges, anti-aliased."""
    h, w = img.shape[:2]
    ys, xs = np.mgrid[0:h, 0:w].astype(np.float32)
    d = np.hypot(xs - cx, ys - cy)
    alpha = (np.clip(d - r_in + 0.5, 0, 1) * np.clip(r_in + width - d + 0.5, 0, 1))[..., None]
    u = np.clip((d - r_in) / width, 0, 1)
    shade = 0.7 + 0.3 * np.cos(np.pi * (u - 0.35))
    edge = np.minimum(d - r_in, r_in + width - d)
    shade = np.where(edge < 1.0, 0.55, shade)
    img += alpha * (rgb[None, None, :] * shade[..., None] - img)


def render_cluster(folder: str | Path, c: ForeignCluster) -> Path:
    """Render ``c`` into ``folder``; truth: n_berries, boom_center_px, boom_radius_px (inner edge), g(r) peak, A, Bo,
    tau."""
    rng = np.random.default_rng(c.seed)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    t_s, snaps = cluster_positions(c)
    R = c.radius_px
    ring_px = c.ring_width_r * R
    r_in = c.boom_radius * R
    cx = c.width / 2 + rng.uniform(-0.03, 0.03) * c.width
    cy = c.height / 2 + rng.uniform(-0.03, 0.03) * c.height
    if r_in + ring_px + 6 > min(cx, cy, c.width - cx, c.height - cy):
        raise ValueError(f"the boom (outer radius {r_in + ring_px:.0f} px) does not fit in {c.width}x{c.height}")
    background = _water(c, rng)
    _ring(background, cx, cy, r_in, ring_px, np.asarray(c.ring_rgb, np.float32))
    radii = R * rng.uniform(0.88, 1.0, c.n)
    colours = [berry_colour(rng) for _ in range(c.n)]
    light = np.array([rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), 1.0])
    light /= np.linalg.norm(light)
    field = light_field(c.height, c.width, rng, c.gradient, c.vignette)[..., None]
    wb = np.asarray(c.wb, np.float32)
    frames = []
    for x in snaps:
        img = background.copy()
        for (bx, by), r, col in zip(x, radii, colours):
            draw_berry(img, cx + bx * R, cy + by * R, r, col, light, shininess=40.0, specular=0.5)
        frames.append(expose(img * field, rng, wb, c.well, c.read_noise))
    codec = {".mp4": "libx264", ".mov": "libx265", ".avi": "mjpeg"}[Path(c.media).suffix]
    write_video(folder / c.media, frames, c.fps, codec, c.bit_rate)
    from pipeline.kinds.cluster.measure import g_of_r

    _, _, _, peak, peak_err = g_of_r(list(snaps), np.full(len(snaps), c.boom_radius - 1.0))
    truth = {
        "kind": "cluster",
        "n_berries": c.n,
        "boom_center_px": [cx, cy],
        "boom_radius_px": r_in,
        "g_r_peak_r_over_R": peak,
        "g_r_peak_r_over_R_err": peak_err,
        "radius_px": R,
        "A": c.A,
        "bond": c.bond,
        "tau_s": c.tau_s,
        "t_s": [float(t) for t in t_s],
        "spec": asdict(c),
    }
    scene = {"kind": "cluster", "media": c.media, "px_per_m": R / c.radius_m, "cranberry": {"radius_m": c.radius_m}}
    return write_folder(folder, scene, truth)


CLUSTER_SIZES = ((854, 480), (1280, 720), (960, 540), (720, 720))
RING_COLOURS = ((235.0, 235.0, 230.0), (150.0, 155.0, 165.0), (225.0, 205.0, 60.0), (235.0, 120.0, 30.0))
WATER_COLOURS = ((18.0, 30.0, 70.0), (60.0, 66.0, 35.0), (45.0, 55.0, 60.0))
CLUSTER_MEDIA = ("cluster.mp4", "cluster.mp4", "cluster.mov", "cluster.avi")


def random_cluster(seed: int) -> ForeignCluster:
    """A cluster scene drawn from the seed (N 25-60, area fraction 0.3-0.55, R 8-14 px, any look of this module)."""
    rng = np.random.default_rng(2000 + seed)
    w, h = CLUSTER_SIZES[seed % len(CLUSTER_SIZES)]
    n = int(rng.integers(25, 61))
    phi = float(rng.uniform(0.3, 0.55))
    ring_w = float(rng.uniform(0.4, 1.6))
    fit = (0.5 * min(w, h) * 0.94 - 8) / (math.sqrt(n / phi) + ring_w)
    return ForeignCluster(
        seed=seed,
        width=w,
        height=h,
        n=n,
        area_fraction=phi,
        radius_px=float(min(rng.uniform(8, 14), fit)),
        A=float(rng.uniform(0.6, 1.8)),
        bond=float(rng.uniform(6, 16)),
        tau_s=float(rng.uniform(0.3, 0.8)),
        warmup=float(rng.uniform(0, 2)),
        ring_rgb=RING_COLOURS[int(rng.integers(len(RING_COLOURS)))],
        ring_width_r=ring_w,
        water_rgb=WATER_COLOURS[int(rng.integers(len(WATER_COLOURS)))],
        gradient=float(rng.uniform(0.1, 0.35)),
        vignette=float(rng.uniform(0.1, 0.4)),
        wb=tuple(float(v) for v in rng.uniform(0.85, 1.15, 3)),
        well=float(rng.uniform(200, 800)),
        media=CLUSTER_MEDIA[int(rng.integers(len(CLUSTER_MEDIA)))],
        bit_rate=int(rng.uniform(0.1, 0.3) * w * h * 10),
    )


# ----------------------------------------------------------------------------- batch


#: quantities compared with the truth, per kind
QUANTITIES = {
    "pile": ("angle_deg", "left_deg", "right_deg"),
    "cluster": ("n_berries", "boom_radius_px", "g_r_peak_r_over_R", "A", "bond", "tau_s"),
}


def compare(measurement: dict, truth: dict, kind: str) -> dict:
    """Per quantity: measured value, error (measured - true) and error / quoted uncertainty (nan without one).

    Left and right flank angles of a pile have ``<name>_err`` in the
    measurement; where the truth has its own uncertainty (the g(r) peak of
    a finite sample) it is combined in quadrature.
    """
    row = {}
    for q in QUANTITIES[kind]:
        value, true = measurement.get(q), truth[q]
        err = math.hypot(measurement.get(f"{q}_err") or 0.0, truth.get(f"{q}_err", 0.0))
        row[q] = value
        row[f"{q}_dev"] = None if value is None else value - true
        row[f"{q}_z"] = None if value is None or err == 0 else (value - true) / err
    return row


def run_batch(kind: str, seeds, out: Path) -> list[dict]:
    """Render ``seeds`` scenes of ``kind``, run ``cranberry analyze`` on each, and compare with the truth."""
    import os
    import subprocess
    import sys

    root = Path(__file__).resolve().parents[1]
    env = dict(os.environ, PYTHONPATH=str(root) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    rows = []
    for seed in seeds:
        folder = out / f"{kind}-{seed:03d}"
        spec = random_pile(seed) if kind == "pile" else random_cluster(seed)
        (render_pile if kind == "pile" else render_cluster)(folder, spec)
        res = subprocess.run(
            [sys.executable, "-m", "pipeline.cli", "analyze", str(folder), "--out", str(folder / "result")],
            capture_output=True,
            text=True,
            cwd=root,
            env=env,
        )
        row = {"seed": seed, "look": f"{spec.width}x{spec.height} {spec.media}"}
        if res.returncode:
            row["error"] = (res.stderr.strip().splitlines() or ["?"])[-1][:110]
        else:
            m = json.loads((folder / "result" / "measurement.json").read_text())
            row.update(compare(m, json.loads((folder / "truth.json").read_text()), kind))
            row["warnings"] = len(m["warnings"])
        rows.append(row)
        print(_format(row, kind), flush=True)
    return rows


def _format(row: dict, kind: str) -> str:
    head = f"{row['seed']:4d} {row['look']:<22}"
    if "error" in row:
        return f"{head} ERROR {row['error']}"
    cells = [
        f"{q}: {row[q + '_dev']:+.3g} ({row[q + '_z']:+.1f} sd)"
        if row[q + "_z"] is not None
        else f"{q}: {row[q + '_dev']:+.3g}"
        for q in QUANTITIES[kind]
    ]
    return f"{head} " + "  ".join(cells) + f"  warn {row['warnings']}"


def summarise(rows: list[dict], kind: str) -> str:
    """Failures, and per quantity the RMS and largest |error| and the RMS and largest |error / uncertainty|."""
    ok = [r for r in rows if "error" not in r]
    lines = [f"{kind}: {len(rows)} scenes, {len(rows) - len(ok)} failed"]
    for q in QUANTITIES[kind]:
        dev = np.array([r[q + "_dev"] for r in ok], float)
        z = np.array([r[q + "_z"] for r in ok if r[q + "_z"] is not None], float)
        if dev.size:
            lines.append(
                f"  {q:<20} rms err {np.sqrt(np.mean(dev**2)):.3g}  max |err| {np.abs(dev).max():.3g}"
                + (
                    f"  rms z {np.sqrt(np.mean(z**2)):.2f}  max |z| {np.abs(z).max():.1f}"
                    f"  |z|>3: {(np.abs(z) > 3).sum()}"
                    if z.size
                    else ""
                )
            )
    return "\n".join(lines)


if __name__ == "__main__":
    import argparse

    ap = argparse.ArgumentParser(description="render foreign pile/cluster scenes, analyze them, tabulate errors")
    ap.add_argument("kind", choices=("pile", "cluster"))
    ap.add_argument("--seeds", type=int, nargs=2, default=(0, 24), metavar=("FIRST", "STOP"))
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args()
    print(summarise(run_batch(args.kind, range(*args.seeds), args.out), args.kind))
