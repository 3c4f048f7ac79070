"""Ray-traced validation scenes (POV-Ray), independent of ``pipeline.synth``.

Each ``make_<kind>(folder, seed, **variant)`` writes a scene folder
(``scene.yaml``, one media file, ``truth.json``, the ``.pov`` source under
``pov/``) from a seeded spec and renders it with POV-Ray. The optics are
real: a perspective camera 0.4-1.3 m away, a glass tank (IOR 1.5, 5 mm
walls) of water (IOR 1.333, clear or dyed) with a meniscus climbing every
wall, a ruler either in the berry's plane or taped on the front glass,
shadows, highlights and a room (sky, walls, a bright window) reflected in
glass and water, and a mild barrel distortion applied to the render with
OpenCV (:mod:`validation.optics`). Truth is computed from the scene
geometry; truth in pixels is projected through the same camera model
(refraction through the flat front wall included) and refers to the
delivered (distorted) image unless its key says ``undistorted``.

Command line::

    python -m validation.povray_scenes rise --seed 1 --out validation/renders/rise-s1 [--variant ruler=glass]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import subprocess
import tempfile
import time
from fractions import Fraction
from pathlib import Path

import numpy as np
import yaml

from models import bobbing
from models.floating import cap_height_ratio
from models.rise import terminal_velocity, transient_time
from validation.optics import N_GLASS, N_WATER, Camera

GLASS_M = 0.005
MENISCUS_M = 0.0027  # water climbs the glass this high
CAPILLARY_M = 0.0027  # decay length of the wall meniscus
RULER_TICK_M = 0.0008  # width of a tick line


# ------------------------------------------------------------------------------------------------
# POV-Ray text
# ------------------------------------------------------------------------------------------------
def v3(p) -> str:
    return "<{:.7f},{:.7f},{:.7f}>".format(*p)


def header(camera: Camera, dyed: bool = False) -> str:
    # dye: a filter at each water surface a ray crosses (POV-Ray 3.7.0.10 here ignored the interior's
    # fade_distance / media for rays that had passed the glass, so path-length absorption is not modelled)
    water_pig = "rgbf <0.45,0.75,0.95,1>" if dyed else "rgbf <1,1,1,1>"
    return f"""#version 3.7;
global_settings {{ assumed_gamma 1.0 max_trace_level 16 adc_bailout 0.01 }}
{camera.pov_camera()}
// the room: sky through a window, walls, ceiling light
sky_sphere {{ pigment {{ gradient y color_map {{ [0 rgb <0.55,0.56,0.60>] [0.5 rgb <0.80,0.86,0.95>] [1 rgb <0.60,0.75,1.0>] }} }} }}
light_source {{ <-0.7, 1.4, -1.1> rgb <1.0,0.98,0.95>*1.1 }}
light_source {{ <0.9, 0.8, -0.9> rgb <0.85,0.9,1.0>*0.45 shadowless }}
plane {{ z, 1.4 pigment {{ rgb <0.72,0.76,0.80> }} finish {{ diffuse 0.8 }} }}
box {{ <-0.55,-0.10,1.39>, <-0.15,0.45,1.395> pigment {{ rgb <0.25,0.45,0.75> }} }}
box {{ <0.25,-0.05,1.39>, <0.70,0.35,1.395> pigment {{ rgb <0.35,0.62,0.40> }} }}
box {{ <-2,0.9,1.38>, <2,1.1,1.39> pigment {{ rgb <0.9,0.85,0.45> }} }}
plane {{ x, -1.6 pigment {{ rgb <0.80,0.84,0.78> }} }}
plane {{ x, 1.8 pigment {{ rgb <0.78,0.78,0.84> }} }}
plane {{ y, 2.2 pigment {{ rgb 0.9 }} }}
box {{ <-1.0,0.5,-2.5>, <0.2,1.6,-2.45> pigment {{ rgb 1 }} finish {{ emission 1.4 diffuse 0 }} }}  // window behind the camera
plane {{ y, -1.2 pigment {{ checker rgb <0.45,0.45,0.48> rgb <0.55,0.55,0.58> scale 0.3 }} }}
#declare M_Glass = material {{ texture {{ pigment {{ rgbf <0.97,0.995,0.985,0.985> }}
    finish {{ ambient 0 diffuse 0 specular 0.7 roughness 0.001 reflection {{ 0.0, 1.0 fresnel on }} conserve_energy }} }}
    interior {{ ior {N_GLASS} }} }}
#declare M_Water = material {{ texture {{ pigment {{ {water_pig} }}
    finish {{ ambient 0 diffuse 0 specular 0.5 roughness 0.002 reflection {{ 0.0, 1.0 fresnel on }} conserve_energy }} }}
    interior {{ ior {N_WATER} }} }}
#declare T_Berry = texture {{
    pigment {{ bozo turbulence 0.7 color_map {{ [0.0 rgb <0.50,0.025,0.05>] [0.55 rgb <0.42,0.02,0.045>]
                                            [0.70 rgb <0.24,0.01,0.025>] [1.0 rgb <0.16,0.005,0.02>] }} scale 0.0022 }}
    finish {{ ambient 0.02 diffuse 0.75 phong 0.6 phong_size 70 specular 0.25 roughness 0.01 reflection 0.025 }} }}
"""


def berry(centre, radius, yaw_deg: float, elong: float = 1.05, spin=(0.0, 0.0, 0.0)) -> str:
    """An oblong berry: radius ``radius`` across, ``elong`` x radius along a horizontal axis at ``yaw_deg``."""
    return (
        f"sphere {{ 0, 1 texture {{ T_Berry rotate {v3(spin)} }} scale <{elong * radius:.7f},{radius:.7f},{radius:.7f}> "
        f"rotate y*{yaw_deg:.3f} translate {v3(centre)} }}\n"
    )


def _prism(profile, length, matrix) -> str:
    pts = ", ".join(f"<{u:.7f},{v:.7f}>" for u, v in profile)
    return (
        f"prism {{ linear_sweep linear_spline {-length / 2:.6f}, {length / 2:.6f}, {len(profile)}, {pts} "
        f"matrix <{', '.join(f'{m:.7f}' for m in matrix)}> }}\n"
    )


def meniscus_profile(n: int = 90) -> list[tuple[float, float]]:
    """(distance from the wall, height) of the wall meniscus, closed polygon: eta = h0 exp(-d / l_c)."""
    d = np.concatenate([[0.0], np.linspace(0.0, 6 * CAPILLARY_M, n)])
    h = np.concatenate([[-0.0005], MENISCUS_M * np.exp(-d[1:] / CAPILLARY_M)])
    prof = [(0.0, -0.0005)] + list(zip(d[1:], h[1:])) + [(6 * CAPILLARY_M, -0.0005)]
    return prof


def tank(x0, x1, y_bottom, z0, z1, y_top, water: bool = True) -> str:
    """Glass tank (inner box x0..x1, y_bottom.., z0..z1; 5 mm walls) with water up to y = 0 and its wall meniscus."""
    g = GLASS_M
    out = (
        f"difference {{ box {{ {v3((x0 - g, y_bottom - g, z0 - g))}, {v3((x1 + g, y_top, z1 + g))} }} "
        f"box {{ {v3((x0, y_bottom, z0))}, {v3((x1, y_top + 0.1, z1))} }} material {{ M_Glass }} }}\n"
    )
    # the table under the tank
    out += f"box {{ <-0.8,{y_bottom - g - 0.03:.5f},-0.4>, <0.8,{y_bottom - g:.5f},0.9> pigment {{ rgb <0.62,0.60,0.55> }} finish {{ diffuse 0.7 specular 0.1 }} }}\n"
    if not water:
        return out
    # the water overlaps the glass by 0.05 mm: no coincident surfaces. (A 2 um air film instead made
    # POV-Ray 3.7.0.10 refract at the water as if its index were ~1.0-1.1: ruler ticks in the water came
    # out up to 2.5 px from their projection; with the overlap they lie within 0.2 px of it.)
    e = 0.00005
    prof = meniscus_profile()
    w, dz = x1 - x0, z1 - z0
    parts = [f"box {{ {v3((x0 - e, y_bottom - e, z0 - e))}, {v3((x1 + e, 0.0, z1 + e))} }}\n"]
    # prism points (u, v) = (distance from the wall, height); swept along its own y (the wall's length)
    parts.append(_prism(prof, w + 2 * e, (0, 0, 1, 1, 0, 0, 0, 1, 0, 0, 0, z0 - e)))  # front wall
    parts.append(_prism(prof, w + 2 * e, (0, 0, -1, 1, 0, 0, 0, 1, 0, 0, 0, z1 + e)))  # back wall
    parts.append(_prism(prof, dz + 2 * e, (1, 0, 0, 0, 0, 1, 0, 1, 0, x0 - e, 0, (z0 + z1) / 2)))  # left
    parts.append(_prism(prof, dz + 2 * e, (-1, 0, 0, 0, 0, 1, 0, 1, 0, x1 + e, 0, (z0 + z1) / 2)))  # right
    return out + "merge {\n" + "".join(parts) + "material { M_Water } }\n"


def ruler(x_centre, y0, y1, z_front, width=0.02, thick=0.001, tick_origin=0.0) -> str:
    """A pale yellow vertical ruler (front face at ``z_front``) with a black tick every centimetre.

    Tick k's centre line is at y = tick_origin + 0.01 k (it is RULER_TICK_M wide);
    every 5 cm a tick runs across the whole width, the others over half of it.
    """
    tw = RULER_TICK_M / 0.01
    return f"""box {{ <{x_centre - width / 2:.6f},{y0:.6f},{z_front:.6f}>, <{x_centre + width / 2:.6f},{y1:.6f},{z_front + thick:.6f}>
  pigment {{ gradient y color_map {{ [0 rgb 0.02] [{tw:.4f} rgb 0.02] [{tw:.4f} rgb <0.93,0.90,0.62>] [1 rgb <0.93,0.90,0.62>] }}
            scale 0.01 translate y*{tick_origin - RULER_TICK_M / 2:.6f} }}
  finish {{ diffuse 0.8 specular 0.2 roughness 0.02 }} }}
"""


MARKER_DICTIONARY = "DICT_4X4_50"
MARKER_ID = 7
MARKER_FILE = "marker.png"
BOARD_FILE = "board.png"


def marker_image(dictionary: str = MARKER_DICTIONARY, marker_id: int = MARKER_ID, module_px: int = 40):
    """(grey image, plate side / marker side): the printed ArUco marker with a white quiet zone of one module."""
    import cv2

    d = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, dictionary))
    modules = d.markerSize + 2  # the code and its black border
    img = cv2.aruco.generateImageMarker(d, marker_id, modules * module_px)
    img = cv2.copyMakeBorder(img, module_px, module_px, module_px, module_px, cv2.BORDER_CONSTANT, value=255)
    return img, (modules + 2) / modules


BOARD_SQUARES = (3, 9)  # ChArUco board: squares across, down (as tall as most of the rise)
BOARD_MARKER_RATIO = 0.75  # marker side / square side


def charuco_image(square_px: int = 60):
    """(grey image, plate size in squares (w, h)): the printed ChArUco board with a one-square white margin."""
    import cv2

    d = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, MARKER_DICTIONARY))
    board = cv2.aruco.CharucoBoard(BOARD_SQUARES, 1.0, BOARD_MARKER_RATIO, d)
    nx, ny = BOARD_SQUARES[0] + 2, BOARD_SQUARES[1] + 2
    return board.generateImage((nx * square_px, ny * square_px), marginSize=square_px), (nx, ny)


def board_image(cols: int, rows: int, square_px: int = 40) -> np.ndarray:
    """A printed checkerboard of ``cols`` x ``rows`` inner corners (squares black at the top-left) with a one-square white margin."""
    sq = (np.add.outer(np.arange(rows + 1), np.arange(cols + 1)) % 2 == 1).astype(np.uint8) * 255
    img = np.kron(sq, np.ones((square_px, square_px), np.uint8))
    return np.pad(img, square_px, constant_values=255)


def image_plate(image: str, x0, y0, z_front, w, h, matrix=None) -> str:
    """A thin plate printed with ``image`` (PNG in the render folder) over x0..x0+w, y0..y0+h, front face at ``z_front``.

    POV-Ray maps the image's bottom-left corner to the plate's (x0, y0): the image's top is up.
    ``matrix`` (12 numbers) moves the plate afterwards (for the calibration views).
    """
    move = f" matrix <{', '.join(f'{m:.7f}' for m in matrix)}>" if matrix is not None else ""
    return (
        f'box {{ <0,0,0>, <1,1,1> texture {{ pigment {{ image_map {{ png "{image}" map_type 0 once }} }} '
        f"finish {{ ambient 0.05 diffuse 0.8 specular 0.1 roughness 0.05 }} }} "
        f"scale <{w:.7f},{h:.7f},0.001> translate <{x0:.7f},{y0:.7f},{z_front:.7f}>{move} }}\n"
    )


# ------------------------------------------------------------------------------------------------
# rendering
# ------------------------------------------------------------------------------------------------
def povray(
    pov_text: str,
    workdir: Path,
    size: tuple[int, int],
    frames: int | None = None,
    antialias: float = 0.2,
    quality: int = 9,
    assets: dict | None = None,
) -> list[Path]:
    """Render ``pov_text`` (``frames``: an animation over frame_number 0..frames-1); the PNG paths.

    ``assets``: file name -> grey/RGB image written into ``workdir`` first (image maps).
    """
    workdir.mkdir(parents=True, exist_ok=True)
    for name, img in (assets or {}).items():
        import cv2

        cv2.imwrite(str(workdir / name), img)
    pov = workdir / "scene.pov"
    pov.write_text(pov_text)
    w, h = size
    cmd = [
        "nice",
        "-n",
        "10",
        "povray",
        f"+I{pov.name}",
        "+Oimg.png",
        "+FN",
        f"+W{w}",
        f"+H{h}",
        "-D",
        "-V",
        "-GA",
        f"+Q{quality}",
        "+WT2",
    ]
    if antialias:
        cmd += [f"+A{antialias}", "+AM2", "+R2"]
    if frames:
        cmd += ["+KFI0", f"+KFF{frames - 1}", "+KI0", f"+KF{max(frames - 1, 1)}"]
    for old in workdir.glob("img*.png"):
        old.unlink()
    proc = subprocess.run(cmd, cwd=workdir, capture_output=True, text=True)
    outs = sorted(workdir.glob("img*.png"))
    if proc.returncode != 0 or not outs:
        raise RuntimeError(f"povray failed ({proc.returncode}): {proc.stderr[-2000:]}")
    return outs


def read_png(path: Path) -> np.ndarray:
    import cv2

    img = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    return cv2.cvtColor(img, cv2.COLOR_BGR2RGB)


def write_video(path: Path, frames, fps: float, crf: int = 18) -> None:
    """H.264 (yuv420p) with timestamps i / fps, written with PyAV."""
    import av

    tmp = path.with_suffix(".part" + path.suffix)
    with av.open(str(tmp), "w", format="mp4") as c:
        s = c.add_stream("libx264", rate=Fraction(fps).limit_denominator(1001))
        s.pix_fmt = "yuv420p"
        s.options = {"crf": str(crf), "preset": "medium"}
        opened = False
        for img in frames:
            if not opened:
                s.height, s.width = img.shape[:2]
                opened = True
            for pkt in s.encode(av.VideoFrame.from_ndarray(np.ascontiguousarray(img), format="rgb24")):
                c.mux(pkt)
        for pkt in s.encode():
            c.mux(pkt)
    tmp.replace(path)


def write_image(path: Path, img: np.ndarray, jpeg_quality: int = 92) -> None:
    import cv2

    bgr = cv2.cvtColor(img, cv2.COLOR_RGB2BGR)
    params = [cv2.IMWRITE_JPEG_QUALITY, jpeg_quality] if path.suffix.lower() in (".jpg", ".jpeg") else []
    cv2.imwrite(str(path), bgr, params)


def _to8(img: np.ndarray) -> np.ndarray:
    if img.dtype == np.uint16:
        return np.clip(img / 257.0 + 0.5, 0, 255).astype(np.uint8)
    return img.astype(np.uint8)


def _finish(folder: Path, scene: dict, truth: dict, pov_text: str) -> Path:
    (folder / "pov").mkdir(parents=True, exist_ok=True)
    (folder / "pov" / "scene.pov").write_text(pov_text)
    (folder / "scene.yaml").write_text(yaml.safe_dump(scene, sort_keys=False))
    (folder / "truth.json").write_text(json.dumps(_jsonable(truth), indent=2))
    return folder


def _jsonable(x):
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    return x


def _reference(camera: Camera, x_r, y_a, y_b, z_r, layers, normal=(0, 0, 1)) -> dict:
    """The scene.yaml reference (delivered-image points of two ruler ticks) and its undistorted twin."""
    _, pa = camera.project((x_r, y_a, z_r), layers, normal)
    _, pb = camera.project((x_r, y_b, z_r), layers, normal)
    ua, _ = camera.project((x_r, y_a, z_r), layers, normal)
    ub, _ = camera.project((x_r, y_b, z_r), layers, normal)
    return {
        "a": [round(float(pa[0]), 2), round(float(pa[1]), 2)],
        "b": [round(float(pb[0]), 2), round(float(pb[1]), 2)],
        "length_m": round(abs(y_b - y_a), 6),
    }, {"a": ua.tolist(), "b": ub.tolist()}


def _water_layers(depth_behind_inner_glass: float):
    return [(GLASS_M, N_GLASS), (depth_behind_inner_glass, N_WATER)]


# ------------------------------------------------------------------------------------------------
# rise
# ------------------------------------------------------------------------------------------------
def rise_track(t, z0, t_rel, v_t, tau, t_arrive, z_rest, omega, zeta):
    """Height of the berry centre: free rise from rest at t_rel to the rest height z_rest at t_arrive, then
    the bobbing of :mod:`models.bobbing` (natural frequency ``omega``, damping ratio ``zeta``) from z_rest
    with the arrival velocity."""
    t = np.asarray(t, dtype=float)
    s = np.clip(t - t_rel, 0, None)
    x = s / tau
    free = z0 + v_t * tau * (x + np.log1p(np.exp(-2 * x)) - math.log(2))
    after = np.clip(t - t_arrive, 0, None)
    w_d = omega * math.sqrt(1.0 - zeta**2)
    v_a = v_t * math.tanh((t_arrive - t_rel) / tau)
    bob = z_rest + v_a / w_d * np.exp(-zeta * omega * after) * np.sin(w_d * after)
    return np.where(t < t_arrive, free, bob)


def make_rise(
    folder: Path,
    seed: int,
    ruler_at: str = "plane",
    distance_m: float = 0.6,
    dyed: bool = False,
    fps: float = 60.0,
    width: int = 288,
    height: int = 480,
    sub_frames: int = 2,
    k1: float = 0.02,
    antialias: float = 0.2,
    n_frames: int | None = None,
    rise_m: float = 0.20,
    noise_sigma: float = 1.5,
    marker_side_m: float = 0.0,
    board_square_m: float = 0.0,
    yaw_deg: float = 0.0,
    pitch_deg: float = 0.0,
    roll_deg: float = 0.0,
) -> Path:
    """One berry rising from rest in a glass tank, filmed from ``distance_m`` in front of the glass.

    ``marker_side_m`` > 0: a printed ArUco marker (:data:`MARKER_DICTIONARY` id :data:`MARKER_ID`, black
    square of that side) stands upright in the berry's plane in place of the ruler there, and scene.yaml's
    ``reference`` is that marker; ``board_square_m`` > 0: a ChArUco board (:data:`BOARD_SQUARES`, that
    square side) instead. ``yaw_deg``, ``pitch_deg`` (positive: looking down), ``roll_deg``: the
    camera turned about the middle of the berry's path (distance kept), looking obliquely through the glass.
    """
    t_start = time.perf_counter()
    rng = np.random.default_rng(seed)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    radius = float(rng.uniform(0.0060, 0.0080))
    rho = float(rng.uniform(0.62, 0.78))
    cd = 0.4
    v_t = float(terminal_velocity(radius, rho, cd))
    tau = float(transient_time(radius, rho, cd))
    h_cap = float(cap_height_ratio(rho)) * radius
    z_rest = h_cap - radius  # centre height floating at rest
    z0 = z_rest - rise_m  # release height
    plane_depth = float(rng.uniform(0.035, 0.065))  # berry plane behind the inner face of the front glass
    zb = GLASS_M + plane_depth
    xb = float(rng.uniform(-0.01, 0.01))
    yaw = float(rng.uniform(0, 180))
    t_rel = 4.0 / fps + float(rng.uniform(0, 1.0 / fps))
    t_arrive = t_rel + tau * math.acosh(math.exp(rise_m / (v_t * tau)))
    omega, zeta = float(bobbing.natural_frequency(radius, rho)), float(bobbing.damping_ratio(radius, rho))
    if n_frames is None:
        n_frames = int(math.ceil((t_arrive + 0.60) * fps))
    exposure = 0.5 / fps
    # camera: axis horizontal, level with the middle of the rise; field ~0.20 m tall at the berry plane
    y_cam = 0.5 * (z0 + z_rest) + 0.01
    d_eff = distance_m + GLASS_M / N_GLASS + plane_depth / N_WATER
    field_m = rise_m + 0.07
    f_px = height * d_eff / field_m
    margin = int(math.ceil(k1 * math.hypot(width, height) / 2)) + 3
    yaw, pitch, roll = (math.radians(a) for a in (yaw_deg, pitch_deg, roll_deg))
    fwd = np.array([math.sin(yaw) * math.cos(pitch), -math.sin(pitch), math.cos(yaw) * math.cos(pitch)])
    up0 = np.array([0.0, 1.0, 0.0]) - fwd[1] * fwd
    up0 /= np.linalg.norm(up0)
    cam_up = math.cos(roll) * up0 + math.sin(roll) * np.cross(up0, fwd)  # rolled about the forward axis
    loc = np.array([xb, y_cam, zb]) - (distance_m + zb) * fwd
    cam = Camera(
        location=tuple(loc),
        width=width,
        height=height,
        f_px=f_px,
        forward=tuple(fwd),
        up=tuple(cam_up),
        k1=k1,
        margin=margin,
    )
    # ruler 3.5 cm beside the berry's path: in its plane (in the water) or taped on the front glass
    # two rulers, both in every render: one in the berry's plane (in the water, tick face in the plane of
    # the berry's centre, 3.5 cm left of its path), one taped on the front glass 3.5 cm right of it;
    # ``ruler_at`` picks the one scene.yaml's reference reads (the other is in truth.json's references)
    if ruler_at not in ("plane", "glass"):
        raise ValueError(f"ruler_at must be 'plane' or 'glass', got {ruler_at!r}")
    y_a, y_b = round(z0 + 0.005, 2), round(z0 + 0.005, 2) + 0.15
    # (a camera turned towards -x sees the glass ruler shifted towards the path: moved out by the parallax)
    x_glass = xb + 0.035 + max(0.0, -math.tan(yaw)) * (zb + 0.0011)
    rulers = {"plane": (xb - 0.035, zb, _water_layers(plane_depth)), "glass": (x_glass, -0.0011, [])}
    assets = {}
    printed = marker_side_m > 0 or board_square_m > 0
    if marker_side_m > 0:  # the marker stands where the plane ruler would, its centre level with the camera
        img, plate_ratio = marker_image()
        assets[MARKER_FILE] = img
        pw = ph = marker_side_m * plate_ratio
        ruler_pov = image_plate(MARKER_FILE, xb - 0.045 - pw / 2, y_cam - ph / 2, zb, pw, ph)
    elif board_square_m > 0:  # the board's right edge 4 mm left of the widest berry's path
        img, (nx, ny) = charuco_image()
        assets[MARKER_FILE] = img
        pw, ph = nx * board_square_m, ny * board_square_m
        ruler_pov = image_plate(MARKER_FILE, xb - 0.012 - pw, y_cam - ph / 2, zb, pw, ph)
    else:
        ruler_pov = ruler(rulers["plane"][0], z0 - 0.02, -0.004, zb)
    ruler_pov += ruler(rulers["glass"][0], z0 - 0.02, 0.02, -0.0011)
    if printed:
        del rulers["plane"]
    refs = {k: _reference(cam, x, y_a, y_b, z, lay) for k, (x, z, lay) in rulers.items()}
    if marker_side_m > 0:
        ref = {"marker": {"dictionary": MARKER_DICTIONARY, "id": MARKER_ID, "side_m": marker_side_m}}
        ref_u = None
    elif board_square_m > 0:
        ref = {
            "charuco": {
                "dictionary": MARKER_DICTIONARY,
                "squares": list(BOARD_SQUARES),
                "square_m": board_square_m,
                "marker_m": BOARD_MARKER_RATIO * board_square_m,
            }
        }
        ref_u = None
    else:
        ref, ref_u = refs[ruler_at]
    # sub-frame times (exposure centred on the frame time) and positions
    times = np.arange(n_frames) / fps
    offs = (np.arange(sub_frames) + 0.5) / sub_frames * exposure - exposure / 2 if sub_frames > 1 else np.zeros(1)
    t_sub = (times[:, None] + offs[None, :]).ravel()
    y_sub = rise_track(t_sub, z0, t_rel, v_t, tau, t_arrive, z_rest, omega, zeta)
    spin = np.cumsum(np.r_[0, np.diff(y_sub)]) / radius * 180 / math.pi * 0.3  # a little roll while rising
    arr_y = ", ".join(f"{y:.7f}" for y in y_sub)
    arr_s = ", ".join(f"{s:.4f}" for s in spin)
    pov = header(cam, dyed) + tank(-0.10, 0.10, -0.26, GLASS_M, GLASS_M + 0.12, 0.04) + ruler_pov
    pov += f"#declare YB = array[{len(y_sub)}] {{ {arr_y} }};\n#declare SP = array[{len(y_sub)}] {{ {arr_s} }};\n"
    pov += (
        f"sphere {{ 0, 1 texture {{ T_Berry rotate x*SP[frame_number] }} scale <{1.05 * radius:.7f},{radius:.7f},{radius:.7f}> "
        f"rotate y*{yaw:.3f} translate <{xb:.7f}, YB[frame_number], {zb:.7f}> }}\n"
    )
    work = Path(tempfile.mkdtemp(prefix="pov-rise-"))
    try:
        t0 = time.perf_counter()
        pngs = povray(pov, work, cam.render_size, frames=len(t_sub), antialias=antialias, assets=assets)
        render_s = time.perf_counter() - t0
        imgs = np.stack([read_png(p).astype(np.float32) for p in pngs])
    finally:
        shutil.rmtree(work, ignore_errors=True)
    imgs = imgs.reshape(n_frames, sub_frames, *imgs.shape[1:]).mean(axis=1)
    noise = np.random.default_rng(seed + 77)
    frames = [
        np.clip(cam.warp(im) + noise.normal(0, noise_sigma, (height, width, 3)) + 0.5, 0, 255).astype(np.uint8)
        for im in imgs
    ]
    write_video(folder / "rise.mp4", frames, fps)
    # truth: physics, and the berry centre's image track (frame times; blur is symmetric about them)
    y_fr = rise_track(times, z0, t_rel, v_t, tau, t_arrive, z_rest, omega, zeta)
    track_u, track_d = [], []
    for y in y_fr:
        pu, pdl = cam.project((xb, y, zb), _water_layers(plane_depth))
        track_u.append(pu)
        track_d.append(pdl)
    track_d = np.array(track_d)
    mid = int(np.argmin(np.abs(y_fr - 0.5 * (z0 + z_rest))))
    _, p_lo = cam.project((xb, y_fr[mid] - 0.01, zb), _water_layers(plane_depth))
    _, p_hi = cam.project((xb, y_fr[mid] + 0.01, zb), _water_layers(plane_depth))
    px_per_m_plane = float(np.linalg.norm(p_hi - p_lo) / 0.02)
    ruler_ref = refs["glass" if printed else ruler_at][0]  # the ruler truth's scale ratio refers to
    px_per_m_ref = math.dist(ruler_ref["a"], ruler_ref["b"]) / ruler_ref["length_m"]
    scene = {
        "kind": "rise",
        "media": "rise.mp4",
        "reference": ref,
        "frame_rate": float(fps),
        "cranberry": {"id": f"povray-rise-{seed}"},
        "water": {"temperature_c": 20.0},
    }
    truth = {
        "kind": "rise",
        "v_T_m_s": v_t,
        "v_T_linear_m_s": v_t,
        "tau_s_s": tau,
        "radius_m": radius,
        "density_ratio": rho,
        "drag_coefficient": cd,
        "release_s": t_rel,
        "arrival_s": t_arrive,
        "bob_frequency_hz": omega * math.sqrt(1 - zeta**2) / (2 * math.pi),
        "bob_natural_frequency_hz": omega / (2 * math.pi),
        "bob_damping_ratio": zeta,
        "bob_decay_time_s": 1.0 / (zeta * omega),
        "transient_in_view": True,
        "n_frames": n_frames,
        "image": "delivered (barrel-distorted) unless a key says undistorted; pixel centres at integers",
        "radius_note": "radius_m is the berry's short semi-axis (it is 5 % longer along a horizontal axis)",
        "px_per_m_reference": px_per_m_ref,
        "px_per_m_berry_plane": px_per_m_plane,
        "scale_ratio_plane_over_reference": px_per_m_plane / px_per_m_ref,
        "reference_undistorted": ref_u,
        "references": {k: {"reference": r, "undistorted": u} for k, (r, u) in refs.items()},
        **_marker_truth(
            cam,
            xb - 0.045 if marker_side_m > 0 else xb - 0.012 - (BOARD_SQUARES[0] + 2) * board_square_m / 2,
            y_cam,
            zb,
            marker_side_m,
            board_square_m,
            _water_layers(plane_depth),
        ),
        "track_px": [
            {"frame": i, "t_s": float(times[i]), "x_px": float(track_d[i][0]), "y_px": float(track_d[i][1])}
            for i in range(n_frames)
        ],
        "spec": {
            "seed": seed,
            "generator": "validation.povray_scenes.make_rise",
            "ruler_at": ruler_at,
            "camera_distance_m": distance_m,
            "camera_height_m": y_cam,
            "dyed": dyed,
            "fps": fps,
            "noise_sigma": noise_sigma,
            "width": width,
            "height": height,
            "sub_frames": sub_frames,
            "exposure_s": exposure,
            "k1": k1,
            "f_px": f_px,
            "berry_plane_depth_m": plane_depth,
            "berry_x_m": xb,
            "release_height_m": z0,
            "rest_height_m": z_rest,
            "rise_m": rise_m,
            "marker_side_m": marker_side_m,
            "camera_yaw_pitch_roll_deg": [yaw_deg, pitch_deg, roll_deg],
            "antialias": antialias,
            "render_s": render_s,
            "total_s": time.perf_counter() - t_start,
        },
    }
    return _finish(folder, scene, truth, pov)


def _marker_truth(cam: Camera, x, y, z, side, square, layers) -> dict:
    """The printed target's corners in the picture, centred on (x, y) in the plane z.

    A marker (``side``): top-left, top-right, bottom-right, bottom-left as ArUco orders them; a ChArUco
    board (``square``): its inner corners in OpenCV's order (row by row from the top-left).
    """
    if side > 0:
        h = side / 2
        corners = [(x - h, y + h, z), (x + h, y + h, z), (x + h, y - h, z), (x - h, y - h, z)]
    elif square > 0:
        nx, ny = BOARD_SQUARES
        corners = [
            (x + (i - nx / 2) * square, y - (j - ny / 2) * square, z) for j in range(1, ny) for i in range(1, nx)
        ]
    else:
        return {}
    pu, pdl = cam.project(corners, layers)
    return {"marker_corners_px": pdl.tolist(), "marker_corners_px_undistorted": pu.tolist()}


# ------------------------------------------------------------------------------------------------
# lens calibration clip
# ------------------------------------------------------------------------------------------------
def make_lens_clip(
    folder: Path,
    seed: int,
    width: int = 288,
    height: int = 480,
    f_px: float = 1000.0,
    k1: float = 0.02,
    n_views: int = 16,
    cols: int = 6,
    rows: int = 9,
    distance_m: float = 0.5,
    antialias: float = 0.2,
) -> Path:
    """A checkerboard (``cols`` x ``rows`` inner corners) held in ``n_views`` poses before the camera, one per frame.

    The camera (``width`` x ``height``, ``f_px``, barrel ``k1``) is the one :func:`make_rise` builds for the
    same numbers, so a lens file calibrated on this clip fits that scene. Writes ``lens.mp4`` (2 fps) and
    ``truth.json`` (the camera model and the board's square side).
    """
    rng = np.random.default_rng(seed)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    margin = int(math.ceil(k1 * math.hypot(width, height) / 2)) + 3
    cam = Camera(location=(0.0, 0.0, 0.0), width=width, height=height, f_px=f_px, k1=k1, margin=margin)
    field_w = width * distance_m / f_px
    square = 0.75 * field_w / (cols + 3)
    bw, bh = square * (cols + 3), square * (rows + 3)  # the printed sheet, margins included
    cases = []
    for i in range(n_views):
        ax, ay, az = np.radians(rng.uniform(-30, 30, 3) * (1.0, 1.0, 0.4))
        rx = np.array([[1, 0, 0], [0, math.cos(ax), -math.sin(ax)], [0, math.sin(ax), math.cos(ax)]])
        ry = np.array([[math.cos(ay), 0, math.sin(ay)], [0, 1, 0], [-math.sin(ay), 0, math.cos(ay)]])
        rz = np.array([[math.cos(az), -math.sin(az), 0], [math.sin(az), math.cos(az), 0], [0, 0, 1]])
        r = rz @ ry @ rx
        dist = distance_m * rng.uniform(0.85, 1.15)
        off = rng.uniform(-0.22, 0.22, 2) * np.array([width, height]) * dist / f_px
        matrix = [*r.T.ravel(), off[0], off[1], dist]
        cases.append(f"#case({i}) " + image_plate(BOARD_FILE, -bw / 2, -bh / 2, 0.0, bw, bh, matrix) + "#break\n")
    pov = header(cam) + "#switch (frame_number)\n" + "".join(cases) + "#end\n"
    work = Path(tempfile.mkdtemp(prefix="pov-lens-"))
    try:
        t0 = time.perf_counter()
        pngs = povray(
            pov,
            work,
            cam.render_size,
            frames=n_views,
            antialias=antialias,
            assets={BOARD_FILE: board_image(cols, rows)},
        )
        render_s = time.perf_counter() - t0
        frames = [_to8(np.clip(cam.warp(read_png(p).astype(np.float32)) + 0.5, 0, 255)) for p in pngs]
    finally:
        shutil.rmtree(work, ignore_errors=True)
    write_video(folder / "lens.mp4", frames, 2.0)
    truth = {
        "board": {"cols": cols, "rows": rows, "square_m": square},
        "camera": {"width": width, "height": height, "f_px": f_px, "k1": k1, "centre": list(cam.centre)},
        "image": "delivered (barrel-distorted): p_u = c + (p_d - c)(1 + k1 |p_d - c|^2 / r_n^2), r_n the half-diagonal",
        "spec": {
            "seed": seed,
            "generator": "validation.povray_scenes.make_lens_clip",
            "n_views": n_views,
            "distance_m": distance_m,
            "render_s": render_s,
        },
    }
    (folder / "truth.json").write_text(json.dumps(_jsonable(truth), indent=2))
    (folder / "pov").mkdir(exist_ok=True)
    (folder / "pov" / "scene.pov").write_text(pov)
    return folder


def _aim(location, target) -> tuple[tuple, tuple]:
    """(forward, up) of a camera at ``location`` looking at ``target`` with no roll."""
    f = np.asarray(target, float) - np.asarray(location, float)
    f = f / np.linalg.norm(f)
    up = np.array([0.0, 1.0, 0.0]) - f[1] * f
    return tuple(f), tuple(up / np.linalg.norm(up))


def _render_still(pov: str, cam: Camera, antialias: float) -> tuple[np.ndarray, float]:
    work = Path(tempfile.mkdtemp(prefix="pov-still-"))
    try:
        t0 = time.perf_counter()
        png = povray(pov, work, cam.render_size, antialias=antialias)[0]
        render_s = time.perf_counter() - t0
        img = read_png(png).astype(np.float32)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return np.clip(cam.warp(img) + 0.5, 0, 255).astype(np.uint8), render_s


# ------------------------------------------------------------------------------------------------
# float
# ------------------------------------------------------------------------------------------------
def make_float(
    folder: Path,
    seed: int,
    camera_height_m: float = 0.001,
    distance_m: float = 0.45,
    dyed: bool = True,
    ruler_at: str = "plane",
    n_berries: int | None = None,
    width: int = 640,
    height: int = 360,
    k1: float = 0.02,
    antialias: float = 0.2,
    media: str = "float.png",
    density_ratio_range: tuple[float, float] = (0.30, 0.65),
) -> Path:
    """2-4 berries floating at the cap height of their density ratio, side view through the front glass.

    ``camera_height_m``: the camera's height above the undisturbed water surface
    (0: level with it; e.g. +0.02 above, -0.01 below); the camera looks at the
    waterline in the berries' plane. Density ratios are drawn uniformly from
    ``density_ratio_range`` (the validation set's 0.30-0.65 shows tall caps;
    the shipped sample uses the paper's cranberries, 0.6-0.9).
    """
    t_start = time.perf_counter()
    rng = np.random.default_rng(1000 + seed)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    n = int(n_berries or rng.integers(2, 5))
    plane_depth = float(rng.uniform(0.025, 0.04))
    zb = GLASS_M + plane_depth
    field_m = 0.115
    slots = np.linspace(-field_m / 2, field_m / 2, n + 2)[1:-1]
    berries = []
    for x in slots:
        r = float(rng.uniform(0.005, 0.0075))
        rho = float(rng.uniform(*density_ratio_range))
        hr = float(cap_height_ratio(rho))
        berries.append(
            {
                "x_m": float(x + rng.uniform(-0.15, 0.15) * (slots[1] - slots[0] if n > 1 else 0.02)),
                "radius_m": r,
                "density_ratio": rho,
                "h_over_R": hr,
                "yaw_deg": float(rng.uniform(0, 180)),
                "centre": (0.0, (hr - 1.0) * r, zb),
            }
        )
        berries[-1]["centre"] = (berries[-1]["x_m"], (hr - 1.0) * r, zb)
    loc = (float(rng.uniform(-0.005, 0.005)), camera_height_m, -distance_m)
    fwd, up = _aim(loc, (loc[0], 0.0, zb))
    d_eff = distance_m + GLASS_M / N_GLASS + plane_depth
    f_px = width * d_eff / field_m
    margin = int(math.ceil(k1 * math.hypot(width, height) / 2)) + 3
    cam = Camera(location=loc, width=width, height=height, f_px=f_px, forward=fwd, up=up, k1=k1, margin=margin)
    # ruler hanging in the berries' plane above the water (or taped on the front glass), at the left edge
    # two rulers hanging above the water at the picture's edges: left in the berries' plane, right
    # taped on the front glass; ``ruler_at`` picks the one scene.yaml reads
    if ruler_at not in ("plane", "glass"):
        raise ValueError(f"ruler_at must be 'plane' or 'glass', got {ruler_at!r}")
    y_a, y_b = 0.01, 0.02
    rulers = {
        "plane": (loc[0] - field_m / 2 + 0.006, zb, [(GLASS_M, N_GLASS), (plane_depth, 1.0)]),
        "glass": (loc[0] + field_m / 2 - 0.006, -0.0011, []),
    }
    ruler_pov = ruler(rulers["plane"][0], 0.006, 0.05, zb, width=0.008) + ruler(
        rulers["glass"][0], 0.006, 0.05, -0.0011, width=0.008
    )
    refs = {k: _reference(cam, x, y_a, y_b, z, lay) for k, (x, z, lay) in rulers.items()}
    ref, ref_u = refs[ruler_at]
    pov = header(cam, dyed) + tank(-0.14, 0.14, -0.12, GLASS_M, GLASS_M + 0.10, 0.05) + ruler_pov
    pov += "".join(
        berry(b["centre"], b["radius_m"], b["yaw_deg"], spin=(rng.uniform(0, 360), 0, rng.uniform(0, 360)))
        for b in berries
    )
    img, render_s = _render_still(pov, cam, antialias)
    write_image(folder / media, img)
    # truth in the image: the berry's outline as seen above water through the glass (air behind it)
    air = [(GLASS_M, N_GLASS), (plane_depth, 1.0)]
    rows = []
    for b in berries:
        c = np.asarray(b["centre"])
        pc_u, pc_d = cam.project(c, air)
        top_u, top_d = cam.project(c + [0, b["radius_m"], 0], air)
        side_u, side_d = cam.project(c + [b["radius_m"], 0, 0], air)
        wl_u, wl_d = cam.project((c[0], 0.0, zb), air)
        rows.append(
            {
                "x_px": float(pc_d[0]),
                "y_px": float(pc_d[1]),
                "radius_px": float(np.linalg.norm(top_d - pc_d)),
                "radius_m": b["radius_m"],
                "h_over_R": b["h_over_R"],
                "density_ratio": b["density_ratio"],
                "density_ratio_buoyancy_only": b["density_ratio"],
                "waterline_y_px_at_berry": float(wl_d[1]),
                "yaw_deg": b["yaw_deg"],
                "x_px_undistorted": float(pc_u[0]),
                "y_px_undistorted": float(pc_u[1]),
            }
        )
    _, wl_c = cam.project((loc[0], 0.0, zb), air)
    scene = {
        "kind": "float",
        "media": media,
        "reference": ref,
        "cranberry": {"id": f"povray-float-{seed}"},
        "water": {"temperature_c": 20.0},
    }
    truth = {
        "kind": "float",
        "berries": rows,
        "h_over_R_mean": float(np.mean([b["h_over_R"] for b in berries])),
        "n_berries": n,
        "waterline_y_px_at_center": float(wl_c[1]),
        "image": "delivered (barrel-distorted) unless a key says undistorted; pixel centres at integers",
        "h_over_R_note": "h = height of the berry's top above the undisturbed water level (far from walls and berries); "
        "R = its vertical semi-axis; berries are 5 % longer along a horizontal axis; "
        "no meniscus is modelled around the berries (the wall meniscus is)",
        "reference_undistorted": ref_u,
        "references": {k: {"reference": r, "undistorted": u} for k, (r, u) in refs.items()},
        "spec": {
            "seed": seed,
            "generator": "validation.povray_scenes.make_float",
            "ruler_at": ruler_at,
            "camera_distance_m": distance_m,
            "camera_height_m": camera_height_m,
            "dyed": dyed,
            "density_ratio_range": list(density_ratio_range),
            "width": width,
            "height": height,
            "k1": k1,
            "f_px": f_px,
            "berry_plane_depth_m": plane_depth,
            "antialias": antialias,
            "render_s": render_s,
            "total_s": time.perf_counter() - t_start,
        },
    }
    return _finish(folder, scene, truth, pov)


# ------------------------------------------------------------------------------------------------
# pile
# ------------------------------------------------------------------------------------------------
def _support(n, u, r, elong):
    """Support distance of an ellipsoid (semi-axes elong*r along unit u, r across) along unit n."""
    return math.sqrt(r * r + (elong**2 - 1) * r * r * float(n @ u) ** 2)


def silhouette_azimuths(camera, height_m: float, theta: float) -> tuple[float, float]:
    """Azimuths (rad, atan2(z, x)) of the two generators of a cone (apex ``height_m`` up, slope ``theta``) seen
    edge-on from ``camera`` (x, y, z): every tangent plane of the cone holds the apex, so the plane along the
    generator at azimuth phi holds the camera C when C_x cos(phi) + C_z sin(phi) = (H - C_y) / tan(theta)."""
    cx, cy, cz = camera
    rho, az = math.hypot(cx, cz), math.atan2(cz, cx)
    off = math.acos(max(-1.0, min(1.0, (height_m - cy) / (math.tan(theta) * rho))))
    return az + off, az - off


def _chain(phi: float, theta: float, height_m: float, R: float, elong: float, rng) -> list[tuple[np.ndarray, float]]:
    """(centre, yaw deg) of berries touching the cone (slope ``theta``, apex ``height_m`` up) along its generator at
    azimuth ``phi``, from a berry length below the apex down to the plate, spaced 2 elong R (+ 0-15 %) along it."""
    sn, cs = math.sin(theta), math.cos(theta)
    n_out = np.array([sn * math.cos(phi), cs, sn * math.sin(phi)])
    out, s = [], elong * R / cs * (1.0 + rng.uniform(0.0, 1.0))
    while s < height_m / sn:
        yaw = rng.uniform(0, math.pi)
        u = np.array([math.cos(yaw), 0.0, -math.sin(yaw)])
        c = (
            np.array([s * cs * math.cos(phi), height_m - s * sn, s * cs * math.sin(phi)])
            - _support(n_out, u, R, elong) * n_out
        )
        if c[1] < R * 0.999:
            break
        out.append((c, math.degrees(yaw)))
        s += 2 * elong * R * (1.0 + rng.uniform(0.0, 0.15))
    return out


def pile_outline_truth(cam: Camera, centres, yaws_deg, radius: float, elong: float, chains, feet, core=None) -> dict:
    """The heap's outline in the delivered picture as :mod:`pipeline.kinds.pile` measures it (px).

    The base line runs through the pictures of the two silhouette generators' feet on the plate (``feet``,
    world points); every berry (``centres``, semi-axes elong r along the horizontal axis at ``yaws_deg``, r
    across) is sampled on its surface and seen directly (no refraction). ``height_px``: the highest picture
    point's distance above that line; ``base_diameter_px``: the extent along it of the berries and of the red
    core cone (``core``: its base radius on the plate and its apex height, m; seen between the lowest
    berries at the toes) where the core's picture is at least 1.5 px thick (its foot tapers to nothing: the
    detector's 3 x 3 px smoothing of the redness brings a thinner sliver below half weight); ``radius_px``: half
    the median picture spacing of adjacent berries along each silhouette generator (``chains``: index lists
    into ``centres``, from the apex down), the detector's berry radius (half the spacing of adjacent tops).
    """
    a, b = np.meshgrid(np.linspace(0, 2 * np.pi, 96, endpoint=False), np.linspace(0, np.pi, 49))
    unit = np.stack([np.cos(a) * np.sin(b), np.cos(b), np.sin(a) * np.sin(b)], -1).reshape(-1, 3)
    pts, core_pts = [], np.zeros((0, 3))
    for c, yaw in zip(centres, yaws_deg):
        y = math.radians(yaw)  # POV-Ray's rotate y: x -> (cos, 0, -sin), z -> (sin, 0, cos)
        axes = np.array(
            [
                [elong * radius * math.cos(y), 0.0, -elong * radius * math.sin(y)],
                [0, radius, 0],
                [radius * math.sin(y), 0.0, radius * math.cos(y)],
            ]
        )
        pts.append(np.asarray(c, float) + unit @ axes)
    if core is not None:
        rc, hc = core
        levels = np.r_[np.linspace(0.0, 0.1, 41), np.linspace(0.1, 1.0, 46)[1:]]
        t, az = np.meshgrid(levels, np.linspace(0, 2 * np.pi, 2880, endpoint=False))
        core_pts = np.stack([(1 - t) * rc * np.cos(az), t * hc, (1 - t) * rc * np.sin(az)], -1).reshape(-1, 3)
    loc = np.asarray(cam.location, float)

    def picture(p):
        return cam.distort(cam._pixel(np.asarray(p, float) - loc))

    f0, f1 = picture(np.asarray(feet, float))
    along = (f1 - f0) / np.linalg.norm(f1 - f0)
    up = np.array([along[1], -along[0]]) * (1 if along[0] > 0 else -1)  # image up: negative y
    rel = picture(np.concatenate(pts)) - f0
    core_rel = picture(core_pts) - f0 if core_pts.size else np.zeros((0, 2))
    bins = np.floor(core_rel @ along / 0.25).astype(int)  # the core's thickness in 1/4-px columns
    _, inv = np.unique(bins, return_inverse=True)
    top, bottom = np.full(inv.max() + 1 if inv.size else 0, -np.inf), np.full(inv.max() + 1 if inv.size else 0, np.inf)
    np.maximum.at(top, inv, core_rel @ up)
    np.minimum.at(bottom, inv, core_rel @ up)
    extent = np.concatenate([rel @ along, (core_rel @ along)[(top - bottom)[inv] >= 1.5]])
    spacing = [np.linalg.norm(np.diff(picture(np.asarray(centres, float)[list(ch)]), axis=0), axis=1) for ch in chains]
    return {
        "height_px": float(np.max(rel @ up)),
        "base_diameter_px": float(np.ptp(extent)),
        "radius_px": 0.5 * float(np.median(np.concatenate(spacing))),
    }


def make_pile(
    folder: Path,
    seed: int,
    distance_m: float = 0.8,
    camera_height_m: float | None = None,
    width: int = 640,
    height: int = 400,
    k1: float = 0.02,
    antialias: float = 0.2,
    angle_deg: float | None = None,
    media: str = "pile.png",
) -> Path:
    """A conical heap of oblong berries whose tops touch a cone of known slope, side view on a plate.

    Berries first along the two generators the camera sees edge-on (:func:`silhouette_azimuths`), then by random
    sequential adsorption anywhere on the cone: without those, the picture's outline is made by berries off the
    silhouette, which the cone's curvature puts r (1 - cos dphi) sin(theta) inside it (r the ring's radius, dphi the
    azimuth from the silhouette), deepest near the apex where a ring holds few berries, and the outline's slope is
    lower than the cone's (by 0.1-2 deg on the POV-Ray check set).
    """
    t_start = time.perf_counter()
    rng = np.random.default_rng(2000 + seed)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    theta = math.radians(angle_deg if angle_deg is not None else float(rng.uniform(24.0, 36.0)))
    R = float(rng.uniform(0.0055, 0.0065))
    elong = 1.05
    rb = float(rng.uniform(0.075, 0.09))
    plate_top = 0.0
    H = rb * math.tan(theta)
    sn, cs = math.sin(theta), math.cos(theta)
    # dart throwing on the tangent cone: berry k touches it at s_k (slant from the apex) and azimuth phi_k
    L = H / sn
    # the camera first (its own stream, so the berries' draws are those of the seed): the heap is touched along
    # the two generators it sees edge-on, as a real heap's side view is made by its outermost berries
    cam_rng = np.random.default_rng([2000 + seed, 1])
    if camera_height_m is None:
        camera_height_m = float(cam_rng.uniform(0.3, 0.7)) * H
    loc = (float(cam_rng.uniform(-0.01, 0.01)), camera_height_m, -distance_m)
    phis = silhouette_azimuths(loc, H, theta)
    per_phi = [_chain(phi, theta, H, R, elong, cam_rng) for phi in phis]
    chains = [b for chain in per_phi for b in chain]
    centres, axes = [c for c, _ in chains], [a for _, a in chains]
    tries = 0
    while tries < 200000:
        tries += 1
        s = L * math.sqrt(rng.uniform(0.0, 1.0))  # uniform over the cone's area
        phi = rng.uniform(0, 2 * math.pi)
        rr, yy = s * cs, H - s * sn
        n_out = np.array([sn * math.cos(phi), cs, sn * math.sin(phi)])
        yaw = rng.uniform(0, math.pi)
        u = np.array([math.cos(yaw), 0.0, -math.sin(yaw)])
        h = _support(n_out, u, R, elong)
        c = np.array([rr * math.cos(phi), yy, rr * math.sin(phi)]) - h * n_out
        if c[1] < R * 0.999:  # would go through the plate
            continue
        if centres and np.min(np.linalg.norm(np.asarray(centres) - c, axis=1)) < 2 * elong * R:
            continue
        centres.append(c)
        axes.append(math.degrees(yaw))
    # toe ring: berries resting on the plate around the base, tangent to the cone too
    core_drop = 1.6 * R / cs
    pov_b = "".join(berry(tuple(c), R, a, elong, spin=tuple(rng.uniform(0, 360, 3))) for c, a in zip(centres, axes))
    core_r = max(rb - core_drop / math.tan(theta), 0.01)
    core = (
        f"cone {{ <0,{plate_top:.6f},0>, {core_r:.6f}, "
        f"<0,{H - core_drop:.6f},0>, 0.0 texture {{ T_Berry scale 0.5 }} }}\n"
    )
    fwd, up = _aim(loc, (0.0, 0.4 * H, 0.0))
    field_m = 2 * rb / 0.62
    f_px = width * distance_m / field_m
    margin = int(math.ceil(k1 * math.hypot(width, height) / 2)) + 3
    cam = Camera(location=loc, width=width, height=height, f_px=f_px, forward=fwd, up=up, k1=k1, margin=margin)
    header_txt = (
        header(cam).split("#declare M_Glass")[0] + "#declare T_Berry" + header(cam).split("#declare T_Berry")[1]
    )
    plate = (
        f"cylinder {{ <0,{plate_top - 0.006:.6f},0>, <0,{plate_top:.6f},0>, {rb + 0.05:.5f} "
        f"pigment {{ rgb <0.93,0.93,0.90> }} finish {{ diffuse 0.8 specular 0.2 }} }}\n"
        f"box {{ <-0.8,{plate_top - 0.036:.5f},-0.5>, <0.8,{plate_top - 0.006:.5f},0.9> "
        f"pigment {{ rgb <0.32,0.34,0.42> }} finish {{ diffuse 0.7 specular 0.1 }} }}\n"
    )
    pov = header_txt + plate + core + pov_b
    img, render_s = _render_still(pov, cam, antialias)
    write_image(folder / media, img)
    # truth in the image: silhouette of the tangent cone (top-most projected point per column)
    ss, pp = np.meshgrid(np.linspace(0, L, 160), np.linspace(0, 2 * np.pi, 720))
    pts = np.stack([ss * cs * np.cos(pp), H - ss * sn, ss * cs * np.sin(pp)], axis=-1).reshape(-1, 3)
    pu, pdl = cam.project(pts)
    apex_u, apex_d = cam.project((0.0, H, 0.0))
    base_u, base_d = cam.project((0.0, 0.0, 0.0))
    img_angles = {}
    for name, pix, apex, base in (("", pdl, apex_d, base_d), ("_undistorted", pu, apex_u, base_u)):
        cols = np.round(pix[:, 0]).astype(int)
        order = np.lexsort((pix[:, 1], cols))
        _, first = np.unique(cols[order], return_index=True)
        top = pix[order][first]
        hgt = base[1] - top[:, 1]
        hmax = hgt.max()
        for side, sel in (("left", top[:, 0] < apex[0]), ("right", top[:, 0] > apex[0])):
            m = sel & (hgt > 0.2 * hmax) & (hgt < 0.8 * hmax)
            slope = np.polyfit(top[m, 0], top[m, 1], 1)[0]
            img_angles[f"image_{side}_deg{name}"] = float(math.degrees(math.atan(abs(slope))))
    first = len(per_phi[0])
    outline = pile_outline_truth(
        cam,
        centres,
        axes,
        R,
        elong,
        [range(first), range(first, len(chains))],
        [(rb * math.cos(phi), plate_top, rb * math.sin(phi)) for phi in phis],
        core=(core_r, H - core_drop),
    )
    scene = {
        "kind": "pile",
        "media": media,
        "px_per_m": round(float(f_px / distance_m), 3),
        "cranberry": {"id": f"povray-pile-{seed}"},
    }
    deg = math.degrees(theta)
    truth = {
        "kind": "pile",
        "left_deg": deg,
        "right_deg": deg,
        "angle_deg": deg,
        "roll_deg": 0.0,
        "radius_m": R,
        "n_berries_rendered": len(centres),
        "n_berries_on_silhouette": len(chains),
        **img_angles,
        **outline,
        "image": "angle_deg/left_deg/right_deg: the 3-D cone tangent to the berry tops, touched along the two "
        "generators seen edge-on; image_*_deg: its silhouette "
        "in the delivered picture (perspective + barrel, fitted between 20 % and 80 % of the height)",
        "spec": {
            "seed": seed,
            "generator": "validation.povray_scenes.make_pile",
            "camera_distance_m": distance_m,
            "camera_height_m": camera_height_m,
            "width": width,
            "height": height,
            "k1": k1,
            "f_px": f_px,
            "base_radius_m": rb,
            "height_m": H,
            "elongation": elong,
            "antialias": antialias,
            "render_s": render_s,
            "total_s": time.perf_counter() - t_start,
        },
    }
    return _finish(folder, scene, truth, pov)


# ------------------------------------------------------------------------------------------------
# cluster
# ------------------------------------------------------------------------------------------------
def make_cluster(
    folder: Path,
    seed: int,
    camera_height_m: float = 0.7,
    n_berries: int | None = None,
    n_frames: int = 5,
    fps: float = 5.0,
    width: int = 480,
    height: int = 480,
    k1: float = 0.02,
    antialias: float = 0.2,
    drift_m: float = 0.0006,
) -> Path:
    """Top view of berries floating inside a floating ring (torus boom), a few frames of slow drift."""
    t_start = time.perf_counter()
    rng = np.random.default_rng(3000 + seed)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    R = float(rng.uniform(0.006, 0.007))
    Rm, a = 0.085, 0.007
    r_in = Rm - a
    rho = float(rng.uniform(0.30, 0.45))
    y_c = (float(cap_height_ratio(rho)) - 1.0) * R
    n = int(n_berries or rng.integers(22, 34))
    pos = []
    while len(pos) < n:
        p = rng.uniform(-1, 1, 2) * (r_in - 1.2 * R)
        if np.hypot(*p) > r_in - 1.2 * R:
            continue
        if pos and np.min(np.hypot(*(np.asarray(pos) - p).T)) < 2.25 * R:
            continue
        pos.append(p)
    pos = np.asarray(pos)
    yaw = rng.uniform(0, 180, n)
    traj = [pos.copy()]
    for _ in range(n_frames - 1):
        step = rng.normal(0, drift_m, pos.shape)
        new = traj[-1] + step
        dist = np.hypot(new[:, None, 0] - new[None, :, 0], new[:, None, 1] - new[None, :, 1]) + np.eye(n)
        bad = (dist < 2.12 * R).any(axis=1) | (np.hypot(*new.T) > r_in - 1.1 * R)
        new[bad] = traj[-1][bad]
        traj.append(new)
    traj = np.asarray(traj)
    loc = (float(rng.uniform(-0.01, 0.01)), camera_height_m, float(rng.uniform(-0.01, 0.01)))
    field_m = 2 * (Rm + a) + 0.03
    f_px = width * (camera_height_m - y_c) / field_m
    margin = int(math.ceil(k1 * math.hypot(width, height) / 2)) + 3
    cam = Camera(
        location=loc, width=width, height=height, f_px=f_px, forward=(0, -1, 0), up=(0, 0, 1), k1=k1, margin=margin
    )
    hdr = header(cam, dyed=False).replace("light_source { <-0.7, 1.4, -1.1>", "light_source { <-0.5, 1.6, 0.4>")
    water = (
        "box { <-0.6,-0.05,-0.6>, <0.6,0.0,0.6> material { M_Water } }\n"
        "box { <-0.7,-0.07,-0.7>, <0.7,-0.05,0.7> pigment { rgb <0.20,0.26,0.30> } finish { diffuse 0.8 } }\n"
        "box { <-0.5,1.9,-0.3>, <0.3,1.95,0.5> pigment { rgb 1 } finish { emission 1.2 diffuse 0 } }\n"
    )
    boom = f"torus {{ {Rm:.5f}, {a:.5f} pigment {{ rgb <0.93,0.86,0.35> }} finish {{ diffuse 0.8 phong 0.4 phong_size 40 }} }}\n"
    arr = lambda k: ", ".join(f"{traj[f, k // 2, k % 2]:.7f}" for f in range(n_frames))  # noqa: E731
    pov = hdr + water + boom
    for i in range(n):
        pov += f"#declare BX{i} = array[{n_frames}] {{ {arr(2 * i)} }};\n#declare BZ{i} = array[{n_frames}] {{ {arr(2 * i + 1)} }};\n"
        sp = rng.uniform(0, 360, 3)
        pov += (
            f"sphere {{ 0, 1 texture {{ T_Berry rotate {v3(sp)} }} scale <{1.05 * R:.7f},{R:.7f},{R:.7f}> rotate y*{yaw[i]:.3f} "
            f"translate <BX{i}[frame_number], {y_c:.7f}, BZ{i}[frame_number]> }}\n"
        )
    work = Path(tempfile.mkdtemp(prefix="pov-cluster-"))
    try:
        t0 = time.perf_counter()
        pngs = povray(pov, work, cam.render_size, frames=n_frames, antialias=antialias)
        render_s = time.perf_counter() - t0
        frames = [np.clip(cam.warp(read_png(p).astype(np.float32)) + 0.5, 0, 255).astype(np.uint8) for p in pngs]
    finally:
        shutil.rmtree(work, ignore_errors=True)
    write_video(folder / "cluster.mp4", frames, fps)
    # truth: outline centres of the berries (delivered image), the boom's inner silhouette
    rows = []
    for f in range(n_frames):
        for i in range(n):
            c3 = (traj[f, i, 0], y_c, traj[f, i, 1])
            cu, ru = cam.sphere_outline_centre(c3, R)
            cd = cam.distort(cu)
            rows.append(
                {
                    "frame": f,
                    "t_s": f / fps,
                    "id": i,
                    "x_px": float(cd[0]),
                    "y_px": float(cd[1]),
                    "r_px": float(ru),
                    "x_px_undistorted": float(cu[0]),
                    "y_px_undistorted": float(cu[1]),
                }
            )
    import pandas as pd

    pd.DataFrame(rows).to_csv(folder / "truth_positions.csv", index=False)
    psi, phi = np.meshgrid(np.linspace(0, np.pi / 2, 91), np.linspace(0, 2 * np.pi, 721))
    pts = np.stack(
        [(Rm - a * np.cos(psi)) * np.cos(phi), a * np.sin(psi), (Rm - a * np.cos(psi)) * np.sin(phi)], axis=-1
    ).reshape(-1, 3)
    pu, pdl = cam.project(pts)
    out = {}
    for name, pix in (("", pdl), ("_undistorted", pu)):
        c0 = pix.mean(axis=0)
        ang = np.round(np.degrees(np.arctan2(pix[:, 1] - c0[1], pix[:, 0] - c0[0])) * 2).astype(int)
        rad = np.hypot(pix[:, 0] - c0[0], pix[:, 1] - c0[1])
        inner = np.array([rad[ang == k].min() for k in np.unique(ang)])
        out[f"boom_radius_px{name}"] = float(inner.mean())
        out[f"boom_center_px{name}"] = c0.tolist()
    scene = {
        "kind": "cluster",
        "media": "cluster.mp4",
        "px_per_m": round(float(f_px / (camera_height_m - y_c)), 3),
        "cranberry": {"id": f"povray-cluster-{seed}", "radius_m": R},
    }
    truth = {
        "kind": "cluster",
        "n_berries": n,
        "n_berries_err": 0.0,
        **out,
        "radius_px": float(np.mean([r["r_px"] for r in rows])),
        "radius_m": R,
        "density_ratio": rho,
        "positions_csv": "truth_positions.csv",
        "n_frames": n_frames,
        "image": "delivered (barrel-distorted) unless a key says undistorted; pixel centres at integers; "
        "berry centres are the centres of their perspective outlines; boom radius = mean radius of the "
        "ring's inner silhouette about the mean of its projected points",
        "spec": {
            "seed": seed,
            "generator": "validation.povray_scenes.make_cluster",
            "camera_height_m": camera_height_m,
            "width": width,
            "height": height,
            "k1": k1,
            "f_px": f_px,
            "boom_major_m": Rm,
            "boom_tube_m": a,
            "fps": fps,
            "drift_m": drift_m,
            "antialias": antialias,
            "render_s": render_s,
            "total_s": time.perf_counter() - t_start,
        },
    }
    return _finish(folder, scene, truth, pov)


def _twin(src: Path, dst: Path) -> tuple[dict, dict]:
    """(scene.yaml, truth.json) of ``src`` with its media hard-linked into ``dst``, for a twin to edit."""
    truth = json.loads((src / "truth.json").read_text())
    scene = yaml.safe_load((src / "scene.yaml").read_text())
    dst.mkdir(parents=True, exist_ok=True)
    media = dst / scene["media"]
    if media.exists():
        media.unlink()
    try:
        media.hardlink_to(src / scene["media"])
    except OSError:
        shutil.copy2(src / scene["media"], media)
    return scene, truth


def with_camera(src: Path, dst: Path, lens_file: Path) -> Path:
    """A copy of scene folder ``src`` (media hard-linked) whose scene.yaml names the lens file ``lens_file``."""
    src, dst = Path(src), Path(dst)
    scene, truth = _twin(src, dst)
    scene["camera"] = os.path.relpath(lens_file, dst)
    truth["spec"] = dict(truth["spec"], lens_file=scene["camera"])
    (dst / "scene.yaml").write_text(yaml.safe_dump(scene, sort_keys=False))
    (dst / "truth.json").write_text(json.dumps(truth, indent=2))
    return dst


def with_reference(src: Path, dst: Path, ruler_at: str) -> Path:
    """A copy of scene folder ``src`` (media hard-linked) whose scene.yaml reads the ``ruler_at`` ruler."""
    src, dst = Path(src), Path(dst)
    scene, truth = _twin(src, dst)
    scene["reference"] = truth["references"][ruler_at]["reference"]
    truth["reference_undistorted"] = truth["references"][ruler_at]["undistorted"]
    if "px_per_m_reference" in truth:
        ref = scene["reference"]
        truth["px_per_m_reference"] = math.dist(ref["a"], ref["b"]) / ref["length_m"]
        truth["scale_ratio_plane_over_reference"] = truth["px_per_m_berry_plane"] / truth["px_per_m_reference"]
    truth["spec"] = dict(truth["spec"], ruler_at=ruler_at)
    (dst / "scene.yaml").write_text(yaml.safe_dump(scene, sort_keys=False))
    (dst / "truth.json").write_text(json.dumps(truth, indent=2))
    return dst


# ------------------------------------------------------------------------------------------------
# CLI
# ------------------------------------------------------------------------------------------------
MAKERS = {"rise": make_rise, "float": make_float, "pile": make_pile, "cluster": make_cluster, "lens": make_lens_clip}


def _parse_variant(items):
    out = {}
    for item in items or []:
        k, v = item.split("=", 1)
        for conv in (int, float):
            try:
                v = conv(v)
                break
            except ValueError:
                pass
        if v in ("true", "false"):
            v = v == "true"
        out[k] = v
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("kind", choices=sorted(MAKERS))
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--variant", nargs="*", help="key=value overrides, e.g. ruler_at=glass distance_m=1.2")
    a = ap.parse_args(argv)
    t = time.perf_counter()
    folder = MAKERS[a.kind](a.out, a.seed, **_parse_variant(a.variant))
    print(f"{folder} ({time.perf_counter() - t:.1f} s)")


if __name__ == "__main__":
    main()
