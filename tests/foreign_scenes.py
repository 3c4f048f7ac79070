"""Rise and float scenes that look unlike the project's own renderer, with known truth.

An independent helper for robustness tests (it does not use ``pipeline.synth``):
it draws and encodes scene folders per ``shared/SCENES.md`` (``scene.yaml``,
the media, and ``truth.json`` beside them) with what phones and labs do and
the project's renderer does not: directional (gradient) light and
vignetting, warm or cool white balance, photon shot noise and
salt-and-pepper pixels, auto-exposure flicker, textured, white or dark
backgrounds, maroon or pinkish berries, tiny (R ~ 5 px) and large
(R ~ 60 px) berries, low-bitrate H.264, HEVC, VP9 and MJPEG, full-range
``yuvj420p`` and 10-bit video, odd and portrait frame sizes (stored
landscape with a display rotation, as phones write them), 25 to 59.94 fps
with container time bases of 1/600 s (iPhone) or 1/1000 s (Android,
Matroska) so that timestamps carry rounding jitter.

Physics of the truth (SI units):

* rise: a berry at rest until release at t0, then
  z(t) = v_T tau ln cosh((t - t0) / tau) with
  v_T = sqrt(8 g R (1 - rho) / (3 c_D)) and tau = v_T (rho + 1/2) / ((1 - rho) g)
  (quadratic drag and added mass 1/2; ``models.rise``); approaching its
  resting height at the surface it decelerates as
  z = z_a + (v_a / k)(1 - exp(-k s)) (s: time since reaching z_a, k = 2 v_a / R:
  it comes to rest half a radius higher), which keeps the velocity continuous.
  The truth is evaluated at the stored (rounded) presentation times.
* float: each berry's centre lies (h/R - 1) R above a flat waterline,
  measured perpendicular to it (the camera may be tilted), as the project
  defines h: the cap height above the flat far-field level (contact angle
  such that the meniscus is flat, so the pure-buoyancy cubic
  rho_c/rho_f = (2 - h/R)^2 (1 + h/R) / 4 is exact, ``models.floating``).
  The level y = y_c + tan(tilt) (x - W/2) (pixel centres at integers) is in
  ``truth.json`` as ``waterline_y_px_at_center`` and ``waterline_slope``; the
  batch table's ``wl_err_px`` is the measured level at each berry minus it.

Run as a script to render a batch, analyse every scene with ``cranberry analyze`` and
tabulate the errors::

    python -m tests.foreign_scenes rise --n 30 --out /tmp/foreign
    python -m tests.foreign_scenes float --n 30 --out /tmp/foreign
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
from dataclasses import asdict, dataclass, field
from fractions import Fraction
from pathlib import Path

import cv2
import numpy as np
import yaml

G = 9.81

#: media suffix and PyAV encoder options per codec name used here
CODECS = {
    "h264": (".mp4", "libx264"),
    "hevc": (".mov", "libx265"),
    "vp9": (".webm", "libvpx-vp9"),
    "mjpeg": (".avi", "mjpeg"),
}


# --------------------------------------------------------------------------- looks
@dataclass
class Look:
    """How the camera and the set look: light, colour, noise (8-bit levels where named)."""

    light_angle_deg: float = 30.0  # direction the light falls off towards
    light_gradient: float = 0.4  # relative brightness change across the frame along that direction
    vignette: float = 0.3  # relative fall-off at the corners (cos^4-like)
    white_balance: float = 0.0  # > 0 warm (more red, less blue), < 0 cool
    exposure: float = 1.0  # overall gain
    flicker: float = 0.0  # relative frame-to-frame gain change (auto exposure, mains light)
    photons_per_level: float = 4.0  # shot noise: variance = level / photons_per_level
    read_noise: float = 1.0
    salt_pepper: float = 0.0  # fraction of pixels stuck at 0 or 255
    background: str = "water"  # water | white | dark | texture
    berry_rgb: tuple[float, float, float] = (150.0, 20.0, 35.0)
    blur_px: float = 0.6


def _illumination(h: int, w: int, look: Look) -> np.ndarray:
    """Multiplicative light field (H x W): a linear gradient at ``light_angle_deg`` times a vignette."""
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    a = math.radians(look.light_angle_deg)
    u = ((xx - w / 2) * math.cos(a) + (yy - h / 2) * math.sin(a)) / max(h, w)
    field_ = 1.0 - look.light_gradient * u
    r2 = ((xx - w / 2) ** 2 + (yy - h / 2) ** 2) / ((w / 2) ** 2 + (h / 2) ** 2)
    return field_ * (1.0 - look.vignette * r2**2)


def _backdrop(h: int, w: int, look: Look, water: bool, rng: np.random.Generator) -> np.ndarray:
    """Backdrop colour (H x W x 3 float32) before light, white balance and noise."""
    if look.background == "white":
        base = np.array([200.0, 214.0, 222.0] if water else [235.0, 235.0, 235.0])
    elif look.background == "dark":
        base = np.array([30.0, 38.0, 45.0] if water else [28.0, 28.0, 32.0])
    elif look.background == "texture":
        base = np.array([120.0, 135.0, 125.0] if water else [170.0, 160.0, 140.0])
    else:
        base = np.array([60.0, 120.0, 145.0] if water else [200.0, 205.0, 210.0])
    img = np.broadcast_to(base.astype(np.float32), (h, w, 3)).copy()
    if look.background == "texture":  # blotchy brightness (mildly coloured) plus a tile grid
        coarse = rng.normal(0, 1, (max(h // 24, 2), max(w // 24, 2), 4)).astype(np.float32)
        blot = cv2.resize(coarse, (w, h), interpolation=cv2.INTER_CUBIC)
        img *= 1.0 + 0.18 * blot[..., 3:]
        img += 5.0 * blot[..., :3]
        yy, xx = np.mgrid[0:h, 0:w]
        img[(yy % 47 < 2) | (xx % 53 < 2)] *= 0.7
    return img


def _white_balance(img: np.ndarray, wb: float) -> np.ndarray:
    return img * np.array([1.0 + wb, 1.0, 1.0 - wb], np.float32)


def _sensor(img: np.ndarray, look: Look, gain: float, rng: np.random.Generator) -> np.ndarray:
    """Expose: gain, shot noise (Gaussian approximation of Poisson), read noise, salt and pepper; uint8."""
    signal = np.clip(img * gain, 0.0, None)
    noise = rng.standard_normal(signal.shape, dtype=np.float32)
    out = signal + noise * np.sqrt(signal / look.photons_per_level + look.read_noise**2)
    out = np.clip(out + 0.5, 0, 255).astype(np.uint8)
    if look.salt_pepper > 0:
        hit = rng.random(out.shape[:2]) < look.salt_pepper
        out[hit] = np.where(rng.random(int(hit.sum())) < 0.5, 0, 255).astype(np.uint8)[:, None]
    return out


def _ball(h: int, w: int, cx: float, cy: float, r: float, color, light_dir=(-0.4, -0.6), sub: int = 4):
    """Shaded sphere patch: (x0, y0, rgb, coverage) with supersampled coverage and a highlight."""
    x0, y0 = max(int(cx - r - 2), 0), max(int(cy - r - 2), 0)
    x1, y1 = min(int(cx + r + 3), w), min(int(cy + r + 3), h)
    if x1 <= x0 or y1 <= y0:
        return None
    off = (np.arange(sub) + 0.5) / sub - 0.5
    yy, xx = np.mgrid[y0:y1, x0:x1].astype(np.float32)
    cover = np.zeros(yy.shape, np.float32)
    for oy in off:
        for ox in off:
            cover += (xx + ox - cx) ** 2 + (yy + oy - cy) ** 2 <= r * r
    cover /= sub * sub
    nx, ny = (xx - cx) / r, (yy - cy) / r
    nz = np.sqrt(np.clip(1.0 - nx * nx - ny * ny, 0.0, 1.0))
    lx, ly = light_dir
    lz = math.sqrt(max(1.0 - lx * lx - ly * ly, 0.0))
    lam = np.clip(nx * lx + ny * ly + nz * lz, 0.0, 1.0)
    shade = 0.35 + 0.75 * lam
    spec = np.clip(nx * lx + ny * ly + nz * lz, 0, 1) ** 40 * 160.0
    rgb = np.asarray(color, np.float32) * shade[..., None] + spec[..., None]
    return x0, y0, rgb, cover


def _composite(img: np.ndarray, ball) -> None:
    if ball is None:
        return
    x0, y0, rgb, cover = ball
    h, w = cover.shape
    a = cover[..., None]
    img[y0 : y0 + h, x0 : x0 + w] += a * (rgb - img[y0 : y0 + h, x0 : x0 + w])


# --------------------------------------------------------------------------- encoding
@dataclass
class Encoding:
    """Container, codec and stream quirks."""

    codec: str = "h264"  # key of CODECS
    pix_fmt: str = "yuv420p"  # yuv420p, yuvj420p, yuv420p10le, yuvj422p (mjpeg) ...
    bit_rate: int = 0  # bits/s; 0: crf
    crf: int = 23
    time_base: int = 600  # ticks per second of the stream time base
    rotation_deg: int = 0  # display rotation; frames are stored rotated back


def write_video(path: Path, frames, times: np.ndarray, fps: float, enc: Encoding) -> np.ndarray:
    """Encode upright RGB ``frames`` at ``times`` (s); returns the stored times (pts rounded to the time base)."""
    import av

    rate = Fraction(fps).limit_denominator(1001)
    tb = stream_time_base(enc, fps)
    ticks = np.round(np.asarray(times) / float(tb)).astype(np.int64)
    if np.any(np.diff(ticks) <= 0):
        raise ValueError("times collapse on the time base")
    container = av.open(str(path), "w")
    stream = container.add_stream(CODECS[enc.codec][1], rate=rate)
    stream.pix_fmt = enc.pix_fmt
    stream.time_base = tb
    stream.codec_context.time_base = tb
    opts = {}
    if enc.codec in ("h264", "hevc"):
        opts["preset"] = "veryfast"
        if not enc.bit_rate:
            opts["crf"] = str(enc.crf)
        if enc.codec == "hevc":
            opts["x265-params"] = "log-level=error"
    if enc.codec == "vp9":
        opts.update({"deadline": "realtime", "cpu-used": "8"})
        if not enc.bit_rate:
            opts.update({"crf": str(enc.crf), "b": "0"})
    if enc.codec == "mjpeg":
        opts["q:v"] = str(max(enc.crf // 4, 2))
    if enc.bit_rate:
        stream.bit_rate = enc.bit_rate
    stream.options = opts
    if enc.rotation_deg:
        stream.set_display_rotation(enc.rotation_deg)
    opened = False
    for img, pts in zip(frames, ticks):
        img = np.ascontiguousarray(np.rot90(img, -(enc.rotation_deg // 90)) if enc.rotation_deg else img)
        if not opened:
            stream.height, stream.width = img.shape[:2]
            opened = True
        frame = av.VideoFrame.from_ndarray(img, format="rgb24")
        frame.pts, frame.time_base = int(pts), tb
        for packet in stream.encode(frame):
            container.mux(packet)
    for packet in stream.encode():
        container.mux(packet)
    container.close()
    return ticks * float(tb)


def stream_time_base(enc: Encoding, fps: float) -> Fraction:
    """1 / ``enc.time_base`` s; AVI (MJPEG) counts frames, so there it is the frame interval."""
    if CODECS[enc.codec][0] == ".avi":
        return 1 / Fraction(fps).limit_denominator(1001)
    return Fraction(1, enc.time_base)


def write_folder(folder: Path, scene: dict, truth: dict) -> Path:
    """Write ``scene.yaml`` (per SCENES.md) and ``truth.json`` into ``folder``; returns the folder."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "scene.yaml").write_text(yaml.safe_dump(scene, sort_keys=False))
    (folder / "truth.json").write_text(json.dumps(truth, indent=1))
    return folder


# --------------------------------------------------------------------------- rise
def terminal_velocity(radius_m: float, rho: float, cd: float) -> float:
    """v_T = sqrt(8 g R (1 - rho) / (3 c_D)), m/s."""
    return math.sqrt(8 * G * radius_m * (1 - rho) / (3 * cd))


def transient_time(radius_m: float, rho: float, cd: float) -> float:
    """tau = v_T (rho + 1/2) / ((1 - rho) g), s."""
    return terminal_velocity(radius_m, rho, cd) * (rho + 0.5) / ((1 - rho) * G)


@dataclass
class RiseScene:
    """A foreign rise scene (SI units; pixels where named; y of the image grows downward)."""

    seed: int = 0
    width: int = 360
    height: int = 640
    fps: float = 30.0
    duration_s: float | None = None  # default: ``after_rest_s`` after the berry comes to rest
    after_rest_s: float = 0.4
    px_per_m: float = 2500.0
    radius_m: float = 0.007
    density_ratio: float = 0.8
    drag_coefficient: float = 0.45
    release_s: float = 0.2  # at rest until then
    start_y_px: float | None = None  # default: 3 R above the bottom
    rest_y_px: float = 60.0  # centre height when at rest at the surface (may be < R: cut by the top)
    drift_px_s: float = 0.0
    shutter: float = 0.5  # exposure fraction of the frame interval (motion blur)
    look: Look = field(default_factory=Look)
    enc: Encoding = field(default_factory=Encoding)

    @property
    def v_T(self) -> float:
        return terminal_velocity(self.radius_m, self.density_ratio, self.drag_coefficient)

    @property
    def tau(self) -> float:
        return transient_time(self.radius_m, self.density_ratio, self.drag_coefficient)


def rise_height(spec: RiseScene, t: np.ndarray) -> np.ndarray:
    """Height above the release point (m) at times ``t`` (s): model rise, then the stop at the surface."""
    v, tau, r = spec.v_T, spec.tau, spec.radius_m
    start_y = spec.start_y_px if spec.start_y_px is not None else spec.height - 3 * r * spec.px_per_m
    z_rest = (start_y - spec.rest_y_px) / spec.px_per_m
    s = np.clip(np.asarray(t, float) - spec.release_s, 0.0, None)
    z = v * tau * (np.abs(s / tau) + np.log1p(np.exp(-2 * np.abs(s / tau))) - math.log(2.0))
    # decelerate over the last R/2: z_a = z_rest - v_a / k with k = 2 v_a / R
    s_a = tau * math.acosh(math.exp(min((z_rest - 0.5 * r) / (v * tau), 700.0)))
    v_a = v * math.tanh(s_a / tau)
    k = 2 * v_a / r
    z_a = z_rest - v_a / k
    late = s > s_a
    z = np.where(late, z_a + (v_a / k) * (1 - np.exp(-k * (s - s_a))), z)
    return z


def render_rise(folder: str | Path, spec: RiseScene) -> Path:
    """Render ``spec`` into ``folder`` (scene.yaml, video, truth.json); returns the folder."""
    rng = np.random.default_rng(spec.seed)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    h, w, s = spec.height, spec.width, spec.px_per_m
    r_px = spec.radius_m * s
    start_y = spec.start_y_px if spec.start_y_px is not None else h - 3 * r_px
    z_rest = (start_y - spec.rest_y_px) / s
    t_rest = spec.release_s + spec.tau * math.acosh(math.exp(min(z_rest / (spec.v_T * spec.tau), 700.0)))
    duration = spec.duration_s or t_rest + spec.after_rest_s
    n = int(duration * spec.fps)
    times = np.arange(n) / spec.fps
    light = _illumination(h, w, spec.look)[..., None]
    back = _white_balance(_backdrop(h, w, spec.look, True, rng), spec.look.white_balance)
    berry = np.asarray(spec.look.berry_rgb, np.float32) * np.array(
        [1 + spec.look.white_balance, 1, 1 - spec.look.white_balance], np.float32
    )
    suffix = CODECS[spec.enc.codec][0]
    tb = float(stream_time_base(spec.enc, spec.fps))
    ticks = np.round(times / tb) * tb

    def frames():
        for ti in ticks:
            img = back.copy()
            # motion blur: the berry integrated over the open shutter (in a crop around its path)
            z_sub = rise_height(spec, ti + np.linspace(-0.5, 0.5, 9) * spec.shutter / spec.fps)
            cx, ys = w / 2 + spec.drift_px_s * ti, start_y - z_sub * s
            bx0, by0 = max(int(cx - r_px - 3), 0), max(int(ys.min() - r_px - 3), 0)
            bx1, by1 = min(int(cx + r_px + 4), w), min(int(ys.max() + r_px + 4), h)
            if bx1 > bx0 and by1 > by0:
                crop = back[by0:by1, bx0:bx1]
                acc = np.zeros_like(crop)
                for y in ys:
                    layer = crop.copy()
                    _composite(layer, _ball(by1 - by0, bx1 - bx0, cx - bx0, y - by0, r_px, berry))
                    acc += layer
                img[by0:by1, bx0:bx1] = acc / ys.size
            if spec.look.blur_px > 0:
                img = cv2.GaussianBlur(img, (0, 0), spec.look.blur_px)
            gain = spec.look.exposure * (1 + spec.look.flicker * rng.uniform(-1, 1))
            yield _sensor(img * light, spec.look, gain, rng)

    stored = write_video(folder / f"rise{suffix}", frames(), times, spec.fps, spec.enc)
    scene = {"kind": "rise", "media": f"rise{suffix}", "px_per_m": float(s)}
    truth = {
        "kind": "rise",
        "v_T_m_s": spec.v_T,
        "tau_s_s": spec.tau,
        "radius_m": spec.radius_m,
        "density_ratio": spec.density_ratio,
        "n_frames": int(stored.size),
        "spec": asdict(spec),
    }
    return write_folder(folder, scene, truth)


# --------------------------------------------------------------------------- float
def cap_density_ratio(h_over_R: float) -> float:
    """rho_c/rho_f = (2 - h/R)^2 (1 + h/R) / 4 (pure buoyancy, flat meniscus)."""
    return (2 - h_over_R) ** 2 * (1 + h_over_R) / 4


@dataclass
class FloatScene:
    """A foreign float scene: berries on a flat waterline seen from the side (pixels, SI units)."""

    seed: int = 0
    width: int = 854
    height: int = 480
    px_per_m: float = 5000.0
    radii_px: tuple[float, ...] = (30.0, 40.0)
    h_over_R: tuple[float, ...] = (0.6, 1.1)
    x_px: tuple[float, ...] = ()  # default: evenly spaced
    waterline_y_px: float = 260.0
    tilt_deg: float = 0.0
    underwater: float = 0.5  # how much of the berry shows through the water (0: hidden)
    look: Look = field(default_factory=Look)
    media: str = "float.jpg"  # .png, .jpg or a video suffix
    jpeg_quality: int = 75
    n_frames: int = 4
    fps: float = 30.0
    enc: Encoding = field(default_factory=Encoding)


def render_float(folder: str | Path, spec: FloatScene) -> Path:
    """Render ``spec`` into ``folder`` (scene.yaml, image or video, truth.json); returns the folder."""
    rng = np.random.default_rng(spec.seed)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    h, w = spec.height, spec.width
    n = len(spec.radii_px)
    xs = spec.x_px or tuple((i + 0.5) * w / n for i in range(n))
    slope = math.tan(math.radians(spec.tilt_deg))
    ca, sa = math.cos(math.radians(spec.tilt_deg)), math.sin(math.radians(spec.tilt_deg))
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    level = spec.waterline_y_px + slope * (xx - w / 2)
    # water coverage with an anti-aliased edge (distance perpendicular to the tilted line)
    wet = np.clip((yy - level) * ca + 0.5, 0, 1)[..., None]
    air = _backdrop(h, w, spec.look, False, rng)
    wat = _backdrop(h, w, spec.look, True, rng)
    wb = np.array([1 + spec.look.white_balance, 1, 1 - spec.look.white_balance], np.float32)
    berries = []
    for x, r, hr in zip(xs, spec.radii_px, spec.h_over_R):
        y_w = spec.waterline_y_px + slope * (x - w / 2)
        cx, cy = x + (hr - 1) * r * sa, y_w - (hr - 1) * r * ca
        color = np.asarray(spec.look.berry_rgb, np.float32) * rng.uniform(0.85, 1.1)
        ball = _ball(h, w, cx, cy, r, color)
        _composite(air, ball)
        if ball is not None and spec.underwater > 0:
            x0, y0, rgb, cover = ball
            seen = (
                x0,
                y0,
                spec.underwater * rgb + (1 - spec.underwater) * wat[y0 : y0 + cover.shape[0], x0 : x0 + cover.shape[1]],
                cover,
            )
            _composite(wat, seen)
        berries.append(
            {
                "x_px": cx,
                "y_px": cy,
                "radius_px": r,
                "radius_m": r / spec.px_per_m,
                "h_over_R": hr,
                "density_ratio": cap_density_ratio(hr),
            }
        )
    img = (air * (1 - wet) + wat * wet) * wb
    if spec.look.blur_px > 0:
        img = cv2.GaussianBlur(img, (0, 0), spec.look.blur_px)
    img = img * _illumination(h, w, spec.look)[..., None]
    path = folder / spec.media
    suffix = path.suffix.lower()
    if suffix in (".png", ".jpg", ".jpeg"):
        out = _sensor(img, spec.look, spec.look.exposure, rng)
        params = [cv2.IMWRITE_JPEG_QUALITY, spec.jpeg_quality] if suffix != ".png" else []
        cv2.imwrite(str(path), cv2.cvtColor(out, cv2.COLOR_RGB2BGR), params)
    else:
        frames = (
            _sensor(img, spec.look, spec.look.exposure * (1 + spec.look.flicker * rng.uniform(-1, 1)), rng)
            for _ in range(spec.n_frames)
        )
        write_video(path, frames, np.arange(spec.n_frames) / spec.fps, spec.fps, spec.enc)
    berries.sort(key=lambda b: b["x_px"])
    scene = {"kind": "float", "media": spec.media, "px_per_m": float(spec.px_per_m)}
    truth = {
        "kind": "float",
        "berries": berries,
        "h_over_R_mean": float(np.mean(spec.h_over_R)),
        "n_berries": n,
        "waterline_y_px_at_center": spec.waterline_y_px,
        "waterline_slope": slope,
        "spec": asdict(spec),
    }
    return write_folder(folder, scene, truth)


# --------------------------------------------------------------------------- random batches
BERRY_COLORS = {
    "red": (150.0, 20.0, 35.0),
    "maroon": (85.0, 12.0, 25.0),
    "pink": (215.0, 95.0, 115.0),
    "crimson": (190.0, 25.0, 45.0),
}


def random_look(rng: np.random.Generator) -> Look:
    return Look(
        light_angle_deg=float(rng.uniform(0, 360)),
        light_gradient=float(rng.uniform(0.0, 0.6)),
        vignette=float(rng.uniform(0.0, 0.5)),
        white_balance=float(rng.uniform(-0.15, 0.15)),
        exposure=float(rng.uniform(0.6, 1.15)),
        flicker=float(rng.choice([0.0, 0.03, 0.08])),
        photons_per_level=float(rng.uniform(0.7, 6.0)),
        read_noise=float(rng.uniform(0.5, 3.0)),
        salt_pepper=float(rng.choice([0.0, 0.0, 0.001, 0.004])),
        background=str(rng.choice(["water", "white", "dark", "texture"])),
        berry_rgb=BERRY_COLORS[str(rng.choice(list(BERRY_COLORS)))],
        blur_px=float(rng.uniform(0.3, 1.2)),
    )


def random_encoding(rng: np.random.Generator, pixels: int, fps: float) -> Encoding:
    codec = str(rng.choice(["h264", "h264", "h264", "hevc", "vp9", "mjpeg"]))
    pix = {
        "h264": ["yuv420p", "yuvj420p", "yuv420p10le"],
        "hevc": ["yuv420p", "yuv420p10le"],
        "vp9": ["yuv420p"],
        "mjpeg": ["yuvj420p", "yuvj422p"],
    }[codec]
    low = rng.random() < 0.4  # low bit rate: about 0.05 bit per pixel and frame
    return Encoding(
        codec=codec,
        pix_fmt=str(rng.choice(pix)),
        bit_rate=int(0.05 * pixels * fps) if low and codec != "mjpeg" else 0,
        crf=int(rng.integers(20, 34)),
        time_base=int(rng.choice([600, 1000, 90000])),
    )


RISE_SIZES = [(360, 640), (480, 854), (720, 1280), (320, 576), (1080, 1920)]


def random_rise(seed: int) -> RiseScene:
    """A random foreign rise scene: sizes, frame rates, berries, looks and codecs drawn from the seed."""
    rng = np.random.default_rng(seed)
    w, h = RISE_SIZES[int(rng.choice(len(RISE_SIZES), p=[0.3, 0.25, 0.2, 0.15, 0.1]))]
    fps = float(rng.choice([25.0, 30.0, 30000 / 1001, 50.0, 60000 / 1001]))
    radius_m = float(rng.uniform(0.005, 0.0095))
    rho = float(rng.uniform(0.55, 0.92))
    size = str(rng.choice(["small", "normal", "normal", "large"]))
    r_px = {"small": rng.uniform(5, 8), "normal": rng.uniform(10, 25), "large": rng.uniform(45, 62)}[size]
    r_px = min(r_px, w / 8)
    s = float(r_px / radius_m)
    rest_y = float(rng.choice([rng.uniform(2 * r_px, 0.2 * h), rng.uniform(0.2 * r_px, 0.8 * r_px)], p=[0.8, 0.2]))
    spec = RiseScene(
        seed=seed,
        width=w,
        height=h,
        fps=fps,
        px_per_m=s,
        radius_m=radius_m,
        density_ratio=rho,
        drag_coefficient=float(rng.uniform(0.38, 0.55)),
        release_s=float(rng.uniform(0.1, 0.4)),
        rest_y_px=rest_y,
        drift_px_s=float(rng.uniform(-30, 30)),
        shutter=float(rng.uniform(0.1, 1.0)),
        look=random_look(rng),
    )
    spec.enc = random_encoding(rng, w * h, fps)
    # phones store portrait video landscape with a display matrix (MP4/MOV only)
    portrait = h > w and rng.random() < 0.5 and spec.enc.codec in ("h264", "hevc")
    spec.enc.rotation_deg = int(rng.choice([90, 270])) if portrait else 0
    return spec


def random_float(seed: int) -> FloatScene:
    """A random foreign float scene: 1-4 berries, sizes, cap heights, looks and media drawn from the seed."""
    rng = np.random.default_rng(seed)
    w, h = [(854, 480), (1280, 720), (640, 360), (720, 1280), (1000, 562)][int(rng.integers(0, 5))]
    n = int(rng.integers(1, 5))
    size = str(rng.choice(["small", "normal", "normal", "large"]))
    lo, hi = {"small": (6, 10), "normal": (15, 40), "large": (45, 62)}[size]
    radii = rng.uniform(lo, hi, n)
    radii = np.minimum(radii, w / (2.6 * n) - 8)
    slots = np.linspace(0, w, n + 1)
    xs = tuple(float(rng.uniform(a + 1.3 * r + 6, b - 1.3 * r - 6)) for a, b, r in zip(slots[:-1], slots[1:], radii))
    media = str(rng.choice(["float.jpg", "float.png", "float.mp4", "float.avi"]))
    spec = FloatScene(
        seed=seed,
        width=w,
        height=h,
        px_per_m=float(rng.uniform(2000, 8000)),
        radii_px=tuple(float(r) for r in radii),
        h_over_R=tuple(float(x) for x in rng.uniform(0.25, 1.6, n)),
        x_px=xs,
        waterline_y_px=float(rng.uniform(0.4, 0.7) * h),
        tilt_deg=float(rng.uniform(-1.5, 1.5)),
        underwater=float(rng.choice([0.0, 0.3, 0.6])),
        look=random_look(rng),
        media=media,
        jpeg_quality=int(rng.integers(55, 95)),
        n_frames=int(rng.integers(2, 6)),
    )
    spec.look.flicker = min(spec.look.flicker, 0.03)
    if media == "float.avi":
        spec.enc = Encoding(codec="mjpeg", pix_fmt="yuvj420p", crf=int(rng.integers(8, 24)))
    elif media == "float.mp4":
        spec.enc = random_encoding(rng, w * h, 30.0)
        spec.enc.codec = "h264"
        spec.enc.pix_fmt = str(rng.choice(["yuv420p", "yuvj420p", "yuv420p10le"]))
    return spec


# --------------------------------------------------------------------------- batch driver
def _analyze(folder: Path, out: Path) -> tuple[dict | None, str]:
    """``cranberry analyze`` (as ``python -m pipeline.cli``, on this checkout); (measurement, '') or (None, error)."""
    root = Path(__file__).resolve().parents[1]
    env = dict(os.environ, PYTHONPATH=str(root) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.run(
        [sys.executable, "-m", "pipeline.cli", "analyze", str(folder), "--out", str(out)],
        capture_output=True,
        text=True,
        env=env,
        cwd=root,
    )
    if proc.returncode != 0:
        return None, (proc.stderr.strip().splitlines() or ["?"])[-1]
    return json.loads((out / "measurement.json").read_text()), ""


def _describe(spec) -> str:
    look, enc = spec.look, getattr(spec, "enc", None)
    col = next((k for k, v in BERRY_COLORS.items() if tuple(v) == tuple(look.berry_rgb)), "?")
    parts = [f"{spec.width}x{spec.height}", look.background, col]
    if isinstance(spec, RiseScene):
        parts += [f"{spec.fps:.2f}fps", f"R{spec.radius_m * spec.px_per_m:.0f}px", f"rest{spec.rest_y_px:.0f}"]
    else:
        parts += [spec.media, "R" + "/".join(f"{r:.0f}" for r in spec.radii_px)]
    if enc is not None and (isinstance(spec, RiseScene) or not spec.media.endswith((".jpg", ".png"))):
        parts += [
            enc.codec,
            enc.pix_fmt,
            f"br{enc.bit_rate // 1000}k" if enc.bit_rate else f"crf{enc.crf}",
            f"rot{enc.rotation_deg}" if enc.rotation_deg else "",
        ]
    return " ".join(p for p in parts if p)


def run_batch(kind: str, seeds, root: Path) -> list[dict]:
    """Render and analyse one scene per seed; one row per scene (rise) or berry (float)."""
    rows = []
    for seed in seeds:
        spec = random_rise(seed) if kind == "rise" else random_float(seed)
        folder = (render_rise if kind == "rise" else render_float)(root / f"{kind}-{seed}", spec)
        truth = json.loads((folder / "truth.json").read_text())
        m, err = _analyze(folder, root / f"{kind}-{seed}-out")
        base = {"seed": seed, "scene": _describe(spec), "error": err}
        if kind == "rise":
            row = dict(base)
            for q, tq in (("v_T_m_s", "v_T_m_s"), ("tau_s_s", "tau_s_s"), ("density_ratio", "density_ratio")):
                if m is not None:
                    row[q + "_rel"] = m[q] / truth[tq] - 1
                    row[q + "_z"] = (m[q] - truth[tq]) / m[q + "_err"] if m[q + "_err"] else math.inf
            rows.append(row)
        elif m is None:
            rows.append(base)
        else:
            found = m["berries"]
            if len(found) != len(truth["berries"]):
                base["error"] = f"{len(found)} berries measured of {len(truth['berries'])}"
            for tb in truth["berries"]:
                row = dict(base)
                b = min(found, key=lambda b: abs(b["x_px"] - tb["x_px"])) if found else None
                if b is not None and abs(b["x_px"] - tb["x_px"]) < tb["radius_px"]:
                    row["R_px"] = tb["radius_px"]
                    # the flat level y = y_c + slope (x - W/2), at the berry's fitted centre
                    row["wl_err_px"] = b["waterline_y_px"] - (
                        truth["waterline_y_px_at_center"]
                        + truth["waterline_slope"] * (b["x_px"] - truth["spec"]["width"] / 2)
                    )
                    row["hR_err"] = b["h_over_R"] - tb["h_over_R"]
                    row["hR_z"] = row["hR_err"] / b["h_over_R_err"]
                    if b["density_ratio"] is not None:
                        row["rho_err"] = b["density_ratio"] - tb["density_ratio"]
                        row["rho_z"] = row["rho_err"] / b["density_ratio_err"] if b["density_ratio_err"] else math.inf
                else:
                    row["error"] = row["error"] or "berry not measured"
                rows.append(row)
        print(json.dumps({k: (round(v, 4) if isinstance(v, float) else v) for k, v in rows[-1].items()}), flush=True)
    return rows


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("kind", choices=["rise", "float"])
    ap.add_argument("--n", type=int, default=30)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=Path("/tmp/foreign"))
    args = ap.parse_args(argv)
    import pandas as pd

    rows = run_batch(args.kind, range(args.first_seed, args.first_seed + args.n), args.out)
    table = pd.DataFrame(rows)
    pd.set_option("display.width", 250, "display.max_columns", 30, "display.max_colwidth", 70)
    print(table.to_string(float_format=lambda v: f"{v:.4f}"))
    ok = table[table["error"] == ""]
    print(f"\n{len(table) - len(ok)} of {len(table)} rows failed")
    for col in [c for c in table.columns if c.endswith(("_rel", "_err", "_z")) and c in ok]:
        v = ok[col].dropna().to_numpy(float)
        if v.size:
            print(
                f"{col:>18}: median |.| {np.median(np.abs(v)):.4f}  max |.| {np.max(np.abs(v)):.4f}  "
                f"rms {np.sqrt(np.mean(v**2)):.4f}"
                + (f"  frac |z|>3 {np.mean(np.abs(v) > 3):.2f}" if col.endswith("_z") else "")
            )
    table.to_csv(args.out / f"{args.kind}-table.csv", index=False)


if __name__ == "__main__":
    sys.exit(main())
