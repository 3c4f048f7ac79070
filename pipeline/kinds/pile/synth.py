"""Render pile scenes: side views of heaps of shaded berries on a plate.

A heap is laid out in the plate's frame (x along the plate, y down): berries
tangent to the two flank lines at the chosen angles (left and right may
differ), a berry in the apex pocket, a bottom row on the plate and a
jittered lattice of darker berries inside; radii are drawn uniformly from
R (1 +- spread). The flank lines are the truth: the berry tops touch them.
The plate is a light slab on a table before a wall; the whole picture is
rolled by a small camera angle, lit unevenly, noised and saved as a photo
(JPEG/PNG) or, for a growing heap, as a video (H.264).

Growing heap: berries are dropped one at a time on the apex (free fall drawn
with motion blur); each landing steepens the heap by ``step_deg`` at a
silhouette area growing by one berry, until the angle passes the maximum
angle of stability, when an avalanche (``avalanche_s`` long) brings it back
to the angle of repose. The truth holds the angle against time, the number
of avalanches and the settled final angle.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

import cv2
import numpy as np

from pipeline._shared.camera import (
    CRANBERRY_RGB,
    VideoWriter,
    draw_blurred_sphere,
    draw_sphere,
    lighting_field,
    to_uint8,
)
from pipeline._shared.scenefolder import write_scene_folder
from pipeline.core.atomic import atomic_path


@dataclass
class PileSpec:
    """Parameters of a synthetic pile scene (degrees, pixels where named, SI otherwise)."""

    seed: int = 0
    width: int = 640
    height: int = 400
    px_per_m: float = 1100.0
    radius_m: float = 0.0055
    size_spread: float = 0.15  # radii uniform in R (1 +- spread)
    left_deg: float = 30.0
    right_deg: float = 30.0
    height_px: float | None = None  # heap height above the plate (photo; start of a video)
    half_base_frac: float = 0.33  # default height: the half base width as a fraction of the width
    apex_x_frac: float = 0.5
    base_y_frac: float = 0.72  # plate top, fraction of the height
    roll_deg: float = 0.0  # camera roll (the picture is rotated by this)
    surface_jitter: float = 0.1  # inward jitter of the surface berries, in radii
    loose_berries: int = 1  # berries lying on the plate beyond each toe
    noise_sigma: float = 2.0
    uneven_light: float = 0.3
    gain: float = 1.0
    berry_rgb: tuple = tuple(CRANBERRY_RGB.tolist())
    wall_rgb: tuple = (196.0, 202.0, 210.0)
    plate_rgb: tuple = (228.0, 228.0, 222.0)
    table_rgb: tuple = (120.0, 118.0, 128.0)
    n_piles: int = 1  # 0: an empty plate, 2: a second heap beside the first (error cases)
    media: str = "pile.jpg"  # .jpg/.png photo, .mp4 video of a growing heap
    jpeg_quality: int = 92
    # growing heap (video)
    fps: float = 15.0
    n_drops: int = 14
    drop_interval_s: float = 0.5
    step_deg: float = 0.6  # steepening per landed berry
    max_angle_deg: float | None = None  # maximum angle of stability (default: angle + 2.4)
    exposure_s: float = 0.004  # shutter time (motion blur of a falling berry)
    avalanche_delay_s: float = 0.15  # the over-steep heap holds this long before it avalanches
    avalanche_s: float = 0.3
    settle_s: float = 1.2  # still frames at the end
    crf: int = 23

    @property
    def radius_px(self) -> float:
        return self.radius_m * self.px_per_m

    @property
    def heap_height_px(self) -> float:
        if self.height_px is not None:
            return self.height_px
        return self.half_base_frac * self.width * np.tan(np.radians(min(self.left_deg, self.right_deg)))


def _flank_normals(left: float, right: float) -> tuple[np.ndarray, np.ndarray]:
    """Inward unit normals of the left and right flank lines (y down)."""
    a, b = np.radians(left), np.radians(right)
    return np.array([np.sin(a), np.cos(a)]), np.array([-np.sin(b), np.cos(b)])


def _downhill(left: float, right: float) -> tuple[np.ndarray, np.ndarray]:
    """Unit vectors down the left and right flanks (y down)."""
    a, b = np.radians(left), np.radians(right)
    return np.array([-np.cos(a), np.sin(a)]), np.array([np.cos(b), np.sin(b)])


def heap_layout(
    spec: PileSpec, apex_x: float, base_y: float, height: float, left: float, right: float, rng: np.random.Generator
) -> list[tuple[float, float, float, float]]:
    """Berries ``(x, y, r, shade)`` of one heap, back to front, in the plate frame (px).

    ``rng`` should be seeded identically for every frame of a video, so the
    berries keep their sizes and shades while the heap grows.
    """
    parts = heap_parts(spec, apex_x, base_y, height, left, right, rng)
    return parts["inside"] + parts["surface"] + parts["loose"]


def heap_parts(
    spec: PileSpec, apex_x: float, base_y: float, height: float, left: float, right: float, rng: np.random.Generator
) -> dict[str, list]:
    """:func:`heap_layout`'s berries by part: ``inside``, ``surface`` (the apex berry, then each flank's from
    the apex down, the last ones on the plate), ``loose`` (beyond the toes); and ``flank_side`` (per surface
    berry: 0 left, 1 right, -1 the apex berry; ``on_plate``: pushed down onto the plate)."""
    r0, s = spec.radius_px, spec.size_spread
    apex = np.array([apex_x, base_y - height])
    a, b = np.radians(left), np.radians(right)
    dirs = _downhill(left, right)
    normals = _flank_normals(left, right)
    toes = (apex_x - height / np.tan(a), apex_x + height / np.tan(b))
    draws = rng.random((4096, 4))  # fixed per-index draws: radius, jitter, shade, lattice jitter
    radius = r0 * (1 + s * (2 * draws[:, 0] - 1))
    shade = 0.8 + 0.35 * draws[:, 2]
    inside, surface = [], []
    # interior: a jittered triangular lattice anchored at the apex, kept well inside the flanks
    step = 1.75 * r0
    n = 0
    for row in range(int(height / (0.87 * step)) + 2):
        y = base_y - r0 - row * 0.87 * step
        for col in range(-60, 61):
            x = apex_x + (col + 0.5 * (row % 2)) * step
            n += 1
            k = n % draws.shape[0]
            p = np.array([x, y]) + (draws[k, 3] - 0.5) * 0.5 * r0
            depth = min(float(normals[0] @ (p - apex)), float(normals[1] @ (p - apex)))
            if depth > 1.3 * radius[k] and p[1] <= base_y - radius[k]:
                inside.append((p[0], p[1], radius[k], 0.55 + 0.3 * draws[k, 2]))
    # surface berries tangent to each flank, from the apex pocket down to the plate
    half_open = 0.5 * (np.pi - a - b)
    top = apex + r0 / np.sin(half_open) * np.array([np.cos(np.pi / 2 + (b - a) / 2), np.sin(np.pi / 2 + (b - a) / 2)])
    surface.append((top[0], top[1], r0, shade[0]))
    flank_side, on_plate = [-1], [False]
    k = 1
    for side in (0, 1):
        length = abs(toes[side] - apex_x) / abs(dirs[side][0])
        pos = 2.0 * r0
        while pos < length:
            rk = radius[k]
            c = apex + dirs[side] * pos + normals[side] * rk * (1 + spec.surface_jitter * draws[k, 1])
            flank_side.append(side)
            on_plate.append(bool(c[1] > base_y - rk))
            if on_plate[-1]:
                c[1] = base_y - rk
                c[0] += (-1 if side == 0 else 1) * 0.3 * rk
            surface.append((c[0], c[1], rk, shade[k]))
            pos += 2 * rk * (0.92 + 0.08 * draws[k, 3])
            k += 1
    # loose berries on the plate beyond the toes
    loose = []
    for side, sign in ((0, -1), (1, 1)):
        for j in range(spec.loose_berries):
            rk = radius[k]
            x = toes[side] + sign * (2.2 + 2.5 * j + draws[k, 1]) * r0
            loose.append((x, base_y - rk, rk, shade[k]))
            k += 1
    return {"inside": inside, "surface": surface, "loose": loose, "flank_side": flank_side, "on_plate": on_plate}


def outline_truth(parts: dict, base_y: float, left: float, right: float) -> dict:
    """The heap's outline as :mod:`pipeline.kinds.pile.detect` and ``measure`` define it, from the berries (px).

    The silhouette is the heap's berries and every loose berry whose gap g
    to them is at most its own radius r (the detector's joining rule:
    :func:`pipeline.kinds.pile.detect._heap_region`). ``height_px``: its highest point
    above the plate's drawn top edge (:func:`_canvas` fills the plate from
    pixel row round(base_y), whose top lies at round(base_y) - 1/2 in the
    pixel-centre coordinates the berries are drawn in): max(round(base_y) -
    1/2 - y + r); ``base_diameter_px``: its extent
    along the plate, max(x + r) - min(x - r) (toe to toe); ``radius_px``: half
    the median spacing along the flank of adjacent surface berries tangent to
    the flank (the detector's berry radius: half the spacing of adjacent
    tops), the toe berries pushed onto the plate left out; ``mean_radius_px``:
    the surface berries' mean radius.
    """
    heap = np.array([b[:3] for b in parts["inside"] + parts["surface"]])
    for x, y, r, _ in parts["loose"]:
        gap = float(np.min(np.hypot(heap[:, 0] - x, heap[:, 1] - y) - heap[:, 2])) - r
        if gap <= r:
            heap = np.vstack([heap, [x, y, r]])
    dirs = _downhill(left, right)
    spacing = []
    surface = np.array([b[:3] for b in parts["surface"]])
    for side in (0, 1):
        sel = [i for i, (s, p) in enumerate(zip(parts["flank_side"], parts["on_plate"])) if s == side and not p]
        spacing += list(np.abs(np.diff(surface[sel, :2] @ dirs[side])))
    return {
        "height_px": float(np.max(round(base_y) - 0.5 - heap[:, 1] + heap[:, 2])),
        "base_diameter_px": float(np.max(heap[:, 0] + heap[:, 2]) - np.min(heap[:, 0] - heap[:, 2])),
        "radius_px": 0.5 * float(np.median(spacing)),
        "mean_radius_px": float(np.mean(surface[:, 2])),
    }


def _canvas(spec: PileSpec, base_y: float, rng: np.random.Generator) -> np.ndarray:
    """Wall, table and the plate (a slab whose top edge is the base line), before the roll."""
    h, w = spec.height, spec.width
    ys = np.arange(h, dtype=np.float32)[:, None, None]
    wall = np.asarray(spec.wall_rgb, np.float32) * (1.0 - 0.15 * ys / h)
    table = np.asarray(spec.table_rgb, np.float32) * np.ones_like(ys)
    thickness = 0.06 * h
    img = np.where(ys < base_y + 0.5 * thickness, wall, table) * np.ones((1, w, 1), np.float32)
    x0, x1 = int(0.04 * w), int(0.96 * w)
    rows = slice(int(round(base_y)), int(round(base_y + thickness)))
    img[rows, x0:x1] = np.asarray(spec.plate_rgb, np.float32)
    img[int(round(base_y + thickness)) - 2 : int(round(base_y + thickness)), x0:x1] *= 0.7  # rim shadow
    return img * lighting_field(h, w, spec.uneven_light, rng)[..., None]


def _draw_heap(img: np.ndarray, berries, rgb) -> None:
    for x, y, r, shade in berries:
        draw_sphere(img, x, y, r, color=np.asarray(rgb) * shade)


def _roll(img: np.ndarray, roll_deg: float) -> np.ndarray:
    """Rotate the picture by ``roll_deg`` (counter-clockwise on screen) about its centre."""
    if not roll_deg:
        return img
    h, w = img.shape[:2]
    m = cv2.getRotationMatrix2D((w / 2.0, h / 2.0), roll_deg, 1.0)
    return cv2.warpAffine(img, m, (w, h), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)


def _heaps(spec: PileSpec):
    """(apex_x, layout rng seed) of each heap."""
    w = spec.width
    if spec.n_piles == 0:
        return []
    if spec.n_piles == 1:
        return [(spec.apex_x_frac * w, spec.seed)]
    return [(0.27 * w, spec.seed), (0.73 * w, spec.seed + 7)]


def render_photo(spec: PileSpec, base_y: float, rng: np.random.Generator) -> np.ndarray:
    """The photo (H x W x 3 uint8) of ``spec``'s heaps on the plate whose top edge is at ``base_y`` before the roll."""
    img = _canvas(spec, base_y, rng)
    for apex_x, seed in _heaps(spec):
        berries = heap_layout(
            spec, apex_x, base_y, spec.heap_height_px, spec.left_deg, spec.right_deg, np.random.default_rng(seed)
        )
        _draw_heap(img, berries, spec.berry_rgb)
    return to_uint8(_roll(img, spec.roll_deg), rng, spec.noise_sigma, spec.gain)


def growth_history(spec: PileSpec) -> dict:
    """The growing heap's state against time: arrays t_s, angle_deg, area_px2 and the events.

    Each drop lands at ``t_k = (k + 1) drop_interval`` and adds one berry's
    silhouette (pi R^2 / packing 0.8) and ``step_deg``; when the angle passes
    the maximum, it holds for ``avalanche_delay_s`` and an avalanche brings
    it back to the angle of repose (``left_deg``) linearly over
    ``avalanche_s``, at constant area (before the next drop lands).
    """
    if spec.avalanche_delay_s + spec.avalanche_s > spec.drop_interval_s:
        raise ValueError("avalanche_delay_s + avalanche_s must not exceed drop_interval_s")
    repose = spec.left_deg
    top = spec.max_angle_deg if spec.max_angle_deg is not None else repose + 2.4
    area0 = spec.heap_height_px**2 / np.tan(np.radians(repose))
    per_berry = np.pi * spec.radius_px**2 / 0.8
    duration = (spec.n_drops + 1) * spec.drop_interval_s + spec.avalanche_delay_s + spec.avalanche_s + spec.settle_s
    t = np.arange(int(duration * spec.fps)) / spec.fps
    angle = np.full(t.size, repose)
    area = np.full(t.size, area0)
    theta, a, events = repose, area0, []
    for k in range(spec.n_drops):
        t_land = (k + 1) * spec.drop_interval_s
        after = t >= t_land
        theta, a = theta + spec.step_deg, a + per_berry
        angle[after], area[after] = theta, a
        if theta > top:
            t_start = t_land + spec.avalanche_delay_s
            ramp = np.clip((t[after] - t_start) / spec.avalanche_s, 0, 1)
            angle[after] = theta + (repose - theta) * ramp
            events.append((t_start, t_start + spec.avalanche_s))
            theta = repose
    return {
        "t_s": t,
        "angle_deg": angle,
        "area_px2": area,
        "avalanches": events,
        "drops_s": [(k + 1) * spec.drop_interval_s for k in range(spec.n_drops)],
    }


def render_video(spec: PileSpec, base_y: float, path: Path, rng: np.random.Generator) -> dict:
    """Encode the growing heap of :func:`growth_history` into ``path``; return that history."""
    history = growth_history(spec)
    bg = _canvas(spec, base_y, rng)
    apex_x = spec.apex_x_frac * spec.width
    fall_s = 0.2
    g_px = 9.81 * spec.px_per_m
    delta = spec.right_deg - spec.left_deg
    with VideoWriter(path, spec.fps, crf=spec.crf) as writer:
        for t, theta, area in zip(history["t_s"], history["angle_deg"], history["area_px2"]):
            height = np.sqrt(area * np.tan(np.radians(theta)))
            img = bg.copy()
            _draw_heap(
                img,
                heap_layout(spec, apex_x, base_y, height, theta, theta + delta, np.random.default_rng(spec.seed)),
                spec.berry_rgb,
            )
            # a berry in flight towards the apex
            for t_land in history["drops_s"]:
                if t_land - fall_s <= t < t_land:
                    since = fall_s - (t_land - t) + np.linspace(0.0, spec.exposure_s, 6)
                    ys = base_y - height - spec.radius_px - 0.5 * g_px * (fall_s**2 - since**2)
                    draw_blurred_sphere(
                        img,
                        np.column_stack([np.full(ys.size, apex_x), ys]),
                        spec.radius_px,
                        color=np.asarray(spec.berry_rgb),
                    )
            writer.write(to_uint8(_roll(img, spec.roll_deg), rng, spec.noise_sigma, spec.gain), float(t))
    return history


def render_pile(folder: str | Path, spec: PileSpec) -> Path:
    """Render ``spec`` into a scene folder with ``scene.yaml``, the media and ``truth.json``."""
    rng = np.random.default_rng(spec.seed)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    base_y = spec.base_y_frac * spec.height
    truth = {
        "kind": "pile",
        "left_deg": spec.left_deg,
        "right_deg": spec.right_deg,
        "angle_deg": 0.5 * (spec.left_deg + spec.right_deg),
        "roll_deg": -spec.roll_deg,  # the plate's inclination atan(dy/dx) in the picture
        "radius_m": spec.radius_m,
        "size_spread": spec.size_spread,
    }
    if spec.media.endswith(".mp4"):
        history = render_video(spec, base_y, folder / spec.media, rng)
        final = float(history["angle_deg"][-1])
        delta = spec.right_deg - spec.left_deg
        truth.update(
            left_deg=final,
            right_deg=final + delta,
            angle_deg=final + 0.5 * delta,
            n_avalanches=len(history["avalanches"]),
            avalanche_times_s=[a for a, _ in history["avalanches"]],
            max_angle_deg=float(history["angle_deg"].max()),
            n_frames=int(history["t_s"].size),
            angle_vs_time={
                "t_s": history["t_s"][::3].tolist(),
                "angle_deg": (history["angle_deg"][::3] + 0.5 * delta).tolist(),
            },
        )
    else:
        img = render_photo(spec, base_y, rng)
        bgr = cv2.cvtColor(img, cv2.COLOR_RGB2BGR)
        with atomic_path(folder / spec.media) as tmp:
            params = [cv2.IMWRITE_JPEG_QUALITY, spec.jpeg_quality] if spec.media.endswith(".jpg") else []
            if not cv2.imwrite(str(tmp), bgr, params):
                raise OSError(f"could not write {tmp}")
    if spec.n_piles == 1:  # the outline of the (final) heap, in the detector's terms
        left = truth["left_deg"]
        right = truth["right_deg"]
        height = (
            float(np.sqrt(history["area_px2"][-1] * np.tan(np.radians(left))))
            if spec.media.endswith(".mp4")
            else spec.heap_height_px
        )
        apex_x = spec.apex_x_frac * spec.width
        parts = heap_parts(spec, apex_x, base_y, height, left, right, np.random.default_rng(spec.seed))
        outline = outline_truth(parts, base_y, left, right)
        truth.update(outline, height_m=outline["height_px"] / spec.px_per_m)
        truth["base_diameter_m"] = outline["base_diameter_px"] / spec.px_per_m
    truth["spec"] = asdict(spec)
    scene = {
        "kind": "pile",
        "media": spec.media,
        "px_per_m": float(spec.px_per_m),
        "cranberry": {"id": f"synthetic-pile-{spec.seed}"},
    }
    return write_scene_folder(folder, scene, truth)


#: named variants for ``cranberry render pile --preset``: overrides of :class:`PileSpec`
PRESETS: dict[str, dict] = {
    "default": {},
    "steep": {"left_deg": 39.0, "right_deg": 39.0},
    "shallow": {"left_deg": 21.0, "right_deg": 21.0},
    "asymmetric": {"left_deg": 26.0, "right_deg": 33.0},
    "spread": {"size_spread": 0.25},
    "rolled": {"roll_deg": 3.0},
    "dim": {"gain": 0.45, "noise_sigma": 4.0, "uneven_light": 0.5},
    "png": {
        "media": "pile.png",
        "wall_rgb": (90.0, 110.0, 150.0),
        "plate_rgb": (235.0, 235.0, 235.0),
        "table_rgb": (140.0, 104.0, 70.0),
    },
    "video": {
        "media": "pile.mp4",
        "half_base_frac": 0.25,
        "width": 512,
        "height": 320,
        "px_per_m": 950.0,
        "n_drops": 9,
        "fps": 12.0,
    },
    "two_piles": {"n_piles": 2, "half_base_frac": 0.16},
    "cut": {"apex_x_frac": 0.12},
    "empty": {"n_piles": 0},
}


#: one line per preset for ``cranberry render pile --list`` (keys: those of :data:`PRESETS`)
PRESET_NOTES: dict[str, str] = {
    "default": "JPEG side view (640 x 400 px, 1100 px/m) of a heap on a plate, flanks at 22-38 deg, camera roll "
    "+-2 deg, radii spread 0-25 % (drawn from the seed)",
    "steep": "both flanks at 39 deg",
    "shallow": "both flanks at 21 deg",
    "asymmetric": "left flank at 26 deg, right flank at 33 deg",
    "spread": "berry radii spread by 25 %",
    "rolled": "the camera rolled by 3 deg",
    "dim": "dim and noisy: exposure gain 0.45, sensor noise 4 levels, strongly uneven light",
    "png": "a PNG photo with a blue wall, a white plate and a brown table",
    "video": "a 12 fps .mp4 of the heap growing as 9 berries are dropped on it (with avalanches)",
    "two_piles": "two heaps side by side (an error case: one heap per scene)",
    "cut": "the apex at 12 % of the width: the left flank is cut by the picture's edge (an error case)",
    "empty": "an empty plate (an error case: no pile)",
}


def render_preset(folder: str | Path, seed: int = 0, preset: str = "default") -> Path:
    """Render a preset with an angle (20-40 deg), roll (+-2 deg) and size spread (0-25 %) drawn from the seed.

    The preset's own values override the drawn ones.
    """
    rng = np.random.default_rng(seed)
    angle = float(rng.uniform(22.0, 38.0))
    params = {
        "left_deg": angle,
        "right_deg": angle + float(rng.uniform(-2, 2)),
        "roll_deg": float(rng.uniform(-2.0, 2.0)),
        "size_spread": float(rng.uniform(0.0, 0.25)),
    }
    params.update(PRESETS[preset])
    return render_pile(folder, PileSpec(seed=seed, **params))
