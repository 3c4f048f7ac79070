"""Load and validate a scene folder (``scene.yaml`` + media), per docs/scenes.md.

Every problem is a :class:`~pipeline.core.errors.CranberryError` whose one-line
message names ``scene.yaml`` (or the media file) and what is wrong. The YAML
is read with a safe loader; unknown keys, tags, non-finite or absurd numbers
and media paths that leave the scene folder are refused.
"""

from __future__ import annotations

import difflib
import json
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from models import optics
from pipeline._shared.lens import Lens, load_lens
from pipeline._shared.marker import Plane, Target
from pipeline.core.errors import CranberryError, DataWarning
from pipeline.core.yamlio import SCENE_YAML_BYTES, SHOW_CHARS, cut, number, parse_yaml, read_text, show

KINDS = ("rise", "float", "cluster", "pile")
VIDEO_SUFFIXES = {".mp4", ".mov", ".avi", ".mkv", ".m4v", ".webm", ".3gp"}
IMAGE_SUFFIXES = {".png", ".jpg", ".jpeg", ".tif", ".tiff", ".bmp", ".webp", ".heic", ".heif"}
#: photos in HEIF (HEVC stills: a phone camera's default), read through pillow-heif
HEIF_SUFFIXES = {".heic", ".heif"}

_TOP_KEYS = {
    "kind",
    "media",
    "px_per_m",
    "px_per_m_err",
    "reference",
    "frame_rate",
    "up",
    "roi",
    "cranberry",
    "water",
    "boom_radius_m",
    "student",
    "optics",
    "camera",
    "waterline",
}
_CRANBERRY_KEYS = {"id", "radius_m", "density_ratio"}
#: the slowest frame rate (frames per s) a scene may give: one frame in 1000 s, slower than any time-lapse
#: of a raft (beyond it times overflow the fits: ``frame_rate: 1e-300``)
MIN_FRAME_RATE = 1e-3
#: the smallest printed target's square or marker side (m) taken: 0.1 mm, far below any printer's (OpenCV's
#: board arithmetic fails near 1e-300; a 1e-9 m square gave a scale 20 times past px_per_m's range)
MIN_TARGET_M = 1e-4
#: the smallest ``cranberry.radius_m`` (m) taken: 0.1 mm, far below any berry (plausibility warns below 2 mm)
MIN_RADIUS_M = 1e-4
_WATER_KEYS = {"temperature_c"}
_REFERENCE_KEYS = {"a", "b", "length_m"}
_TARGET_KEYS = {"marker": {"dictionary", "id", "side_m"}, "charuco": {"dictionary", "squares", "square_m", "marker_m"}}
#: kinds whose detections the printed target's homography and a lens file map into the plane
PLANE_KINDS = ("rise",)
_WATERLINE_KEYS = {"a", "b"}
_OPTICS_KEYS = {"camera_to_glass_m", "glass_thickness_m", "berry_depth_m", "ruler_depth_m", "distance_err_m"}
#: kinds whose berry rises or floats, so a given density ratio must be below 1
FLOATING_KINDS = ("rise", "float")
#: standard uncertainty of one reference point read off a frame (px, along the ruler)
REFERENCE_POINT_ERR_PX = 0.5
#: default standard uncertainty of a distance in ``optics`` (a tape-measure reading), m
OPTICS_DISTANCE_ERR_M = 0.005


@dataclass(frozen=True)
class Cranberry:
    """What is known about the berry in advance (None where to be measured)."""

    id: str | None = None
    radius_m: float | None = None
    density_ratio: float | None = None


@dataclass(frozen=True)
class Scene:
    """A validated scene. Lengths in metres, scale in pixels per metre."""

    folder: Path
    kind: str
    media: Path
    px_per_m: float
    frame_rate: float | None = None
    up: tuple[float, float] = (0.0, -1.0)
    roi: tuple[int, int, int, int] | None = None
    cranberry: Cranberry = field(default_factory=Cranberry)
    water_temperature_c: float = 20.0
    boom_radius_m: float | None = None
    student: dict[str, float] = field(default_factory=dict)
    #: relative standard uncertainty of ``px_per_m`` (reference reading or a given ``px_per_m_err``, optics)
    scale_rel_err: float = 0.0
    #: s_berry / s_ruler of ``optics`` (:func:`models.optics.plane_scale_ratio`); 1 without it
    scale_correction: float = 1.0
    #: the ``reference`` points a and b (px), when the scale was given that way
    reference_points: tuple[tuple[float, float], ...] = ()
    #: the printed target of ``reference: {marker: ...}`` / ``{charuco: ...}``: px_per_m is NaN until
    #: the driver finds it in the media and sets ``plane``
    target: Target | None = None
    #: the phone's lens file (``camera``)
    lens: Lens | None = None
    #: picture -> berry's-plane mapping (:mod:`pipeline._shared.marker`); None: picture px are plane px
    plane: Plane | None = None
    #: float scenes: two points (px) on the water surface marked by hand (``waterline``), or None
    waterline: tuple[tuple[float, float], tuple[float, float]] | None = None

    def check_points_in(self, width: int, height: int) -> None:
        """A one-line error when a ``reference`` or ``waterline`` point lies outside a width x height picture:
        a photo's as decoded (its EXIF turn applied), a video's in either orientation (its container's size
        is the stored frame's, which a rotation tag may turn)."""
        points = {f"reference.{k}": p for k, p in zip("ab", self.reference_points)}
        points |= {f"waterline.{k}": p for k, p in zip("ab", self.waterline or ())}
        for key, (x, y) in points.items():
            turned = not self.is_image and 0 <= x <= height and 0 <= y <= width
            if not ((0 <= x <= width and 0 <= y <= height) or turned):
                raise CranberryError(
                    f"'{key}' [{x:g}, {y:g}] lies outside the {width}x{height} picture: read both points "
                    "off a frame of this media (pixels from the top-left corner)",
                    self.yaml_path,
                )

    def waterline_y(self, x: float) -> float:
        """The hand-marked ``waterline``'s y (px) at image column ``x`` (px); the line through its two points."""
        (xa, ya), (xb, yb) = self.waterline
        return ya + (yb - ya) * (x - xa) / (xb - xa)

    @property
    def name(self) -> str:
        return self.folder.name

    @property
    def yaml_path(self) -> Path:
        return self.folder / "scene.yaml"

    @property
    def is_image(self) -> bool:
        return self.media.suffix.lower() in IMAGE_SUFFIXES

    def roi_box(self, width: int, height: int, min_size: int = 16) -> tuple[int, int, int, int]:
        """``roi`` clipped to a ``width`` x ``height`` picture (the whole picture without ``roi``).

        Raises a one-line error when less than ``min_size`` pixels of it lie in the picture.
        """
        if self.roi is None:
            return 0, 0, width, height
        x0, y0, x1, y1 = self.roi
        x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, width), min(y1, height)
        if x1 - x0 < min_size or y1 - y0 < min_size:
            raise CranberryError(f"'roi' {list(self.roi)} lies outside the {width}x{height} picture", self.yaml_path)
        return x0, y0, x1, y1

    def truth(self) -> dict[str, Any]:
        """The renderer's ``truth.json`` beside the scene, or {} for a real scene (:func:`read_truth`)."""
        return read_truth(self.folder / "truth.json")


def read_truth(path: Path) -> dict[str, Any]:
    """The renderer's truth file ``path`` (a synthetic scene's ``truth.json``), or {} where there is none.

    The truth only scores a synthetic scene, so a truth file that is not a readable JSON object (truncated,
    hand-edited) never stops an analysis, a summary or a figure: it is left out with a warning naming it.
    """
    path = Path(path)
    if not path.is_file():
        return {}
    try:
        truth = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        why = f"unreadable ({exc.__class__.__name__}: {cut(str(exc))})"
    else:
        if isinstance(truth, dict):
            return truth
        why = f"not a JSON object (got {cut(json.dumps(truth))})"
    warnings.warn(f"{path}: truth file {why}: the scene's truth left out", DataWarning, stacklevel=2)
    return {}


def _closed(where: str, value: Any, lo: float, hi: float, path: Path) -> float:
    """``value`` as a number within [lo, hi] (the water model's range: liquid water), else a one-line error."""
    x = number(where, value, path)
    if not math.isfinite(x) or not lo <= x <= hi:
        raise CranberryError(f"'{where}' = {show(value)} is outside [{lo:g}, {hi:g}]", path)
    return x


def _number(where: str, value: Any, lo: float, hi: float, path: Path) -> float:
    x = number(where, value, path)
    if not math.isfinite(x) or not lo < x < hi:
        raise CranberryError(f"'{where}' = {show(value)} is outside ({lo:g}, {hi:g})", path)
    return x


def _nonnegative(where: str, value: Any, hi: float, path: Path) -> float:
    x = _number(where, value, -math.inf, hi, path)
    if x < 0:
        raise CranberryError(f"'{where}' = {show(value)} must not be negative", path)
    return x


def _point(where: str, value: Any, path: Path) -> tuple[float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise CranberryError(f"'{where}' must be a pair [x, y], got {show(value)}", path)
    return tuple(_number(f"{where}[{i}]", v, -1e6, 1e6, path) for i, v in enumerate(value))


def _did_you_mean(key: Any, allowed: set[str]) -> str:
    """' (did you mean 'x'?)' for a near miss of an allowed key, else the allowed list."""
    close = difflib.get_close_matches(str(key)[:SHOW_CHARS], sorted(allowed), n=1, cutoff=0.6)
    if close:
        return f" (did you mean '{close[0]}'?)"
    return f" (allowed: {', '.join(sorted(allowed))})"


def _mapping(where: str, value: Any, allowed: set[str], path: Path) -> dict:
    if not isinstance(value, dict):
        raise CranberryError(f"'{where}' must be a mapping, got {show(value)}", path)
    for key in value:
        if key not in allowed:
            raise CranberryError(f"unknown key '{where}.{cut(str(key))}'{_did_you_mean(key, allowed)}", path)
    return value


def _read_yaml(path: Path) -> dict:
    if not path.is_file():
        raise CranberryError("no scene.yaml in the scene folder", path)
    return parse_scene_yaml(read_text(path, "scene.yaml", SCENE_YAML_BYTES), path)


def parse_scene_yaml(text: str, path: Path) -> dict:
    """The mapping that ``text``, the scene.yaml ``path``, holds (strict loader, :mod:`pipeline.core.yamlio`)."""
    data = parse_yaml(text, path, "scene.yaml")
    if not isinstance(data, dict):
        raise CranberryError("scene.yaml must be a mapping of keys to values", path)
    return data


def _why(exc: Exception) -> str:
    """What stopped a path from being followed, in words (OSError: its strerror; else a symlink loop)."""
    return exc.strerror if isinstance(exc, OSError) and exc.strerror else "a symbolic link loop"


def _normalised_hint(folder: Path, value: str) -> str:
    """Where ``value`` names a file of ``folder`` in another Unicode normalisation (an accented name typed on
    one system, the file written by another: NFC against NFD), the hint that says so; else ''."""
    import unicodedata

    try:
        names = {p.name for p in folder.iterdir()}
    except OSError:
        return ""
    for form in ("NFC", "NFD"):
        other = unicodedata.normalize(form, value)
        if other != value and other in names:
            return (
                f" (a file of that name in another Unicode form, {form}, is there: retype the name or rename the file)"
            )
    return ""


def media_path(folder: Path, value: Any, path: Path) -> Path:
    """The media file that the ``media`` value names in ``folder`` (``path``: the scene.yaml, for errors)."""
    if not isinstance(value, str) or not value.strip():
        raise CranberryError(f"'media' must be a file name, got {show(value)}", path)
    if "\0" in value:
        raise CranberryError(f"'media' {show(value)} holds a NUL character: not a file name", path)
    candidate = Path(value)
    if candidate.is_absolute() or ".." in candidate.parts:
        raise CranberryError(f"'media' must be a file inside the scene folder, got {show(value)}", path)
    media = folder / candidate
    try:
        inside = media.resolve().is_relative_to(folder.resolve())
        exists = media.is_file()
    except (OSError, RuntimeError) as exc:  # a symlink loop (RuntimeError before Python 3.13), a name too long
        raise CranberryError(f"media {show(value)} cannot be opened: {_why(exc)}", path) from None
    if not inside:
        raise CranberryError(f"'media' {show(value)} leaves the scene folder", path)
    if not exists:
        raise CranberryError(f"media file {show(value)} does not exist{_normalised_hint(folder, value)}", path)
    _check_utf8(media, f"media {show(value)}", path)
    suffix = media.suffix.lower()
    if suffix not in VIDEO_SUFFIXES | IMAGE_SUFFIXES:
        raise CranberryError(f"media {show(value)} has an unknown extension {suffix!r}", path)
    return media


def _dictionary(where: str, value: Any, path: Path) -> str:
    import cv2

    if not isinstance(value, str) or not value.startswith("DICT_") or not hasattr(cv2.aruco, value):
        names = ", ".join(n for n in dir(cv2.aruco) if n.startswith("DICT_4X4") or n == "DICT_APRILTAG_36h11")
        raise CranberryError(
            f"'{where}' must be an OpenCV ArUco dictionary name such as {names}, got {show(value)}", path
        )
    return value


def _target(ref: dict, path: Path) -> Target:
    """The printed target of ``reference: {marker: ...}`` or ``{charuco: ...}``."""
    if len(ref) != 1:
        raise CranberryError("'reference' holds one printed target: 'marker' or 'charuco', nothing beside it", path)
    ((kind, spec),) = ref.items()
    spec = _mapping(f"reference.{kind}", spec, _TARGET_KEYS[kind], path)
    missing = _TARGET_KEYS[kind] - set(spec)
    if missing:
        raise CranberryError(f"'reference.{kind}' lacks {', '.join(sorted(missing))}", path)
    dictionary = _dictionary(f"reference.{kind}.dictionary", spec["dictionary"], path)
    if kind == "marker":
        ident = spec["id"]
        if isinstance(ident, bool) or not isinstance(ident, int) or not 0 <= ident < 1000:
            raise CranberryError(f"'reference.marker.id' must be a marker number 0-999, got {show(ident)}", path)
        return Target(
            "marker",
            dictionary,
            marker_id=ident,
            side_m=_number("reference.marker.side_m", spec["side_m"], MIN_TARGET_M, 10.0, path),
        )
    sq = spec["squares"]
    if (
        not isinstance(sq, (list, tuple))
        or len(sq) != 2
        or not all(isinstance(n, int) and not isinstance(n, bool) and 2 <= n <= 100 for n in sq)
    ):
        raise CranberryError(f"'reference.charuco.squares' must be [across, down], 2-100 each, got {show(sq)}", path)
    square = _number("reference.charuco.square_m", spec["square_m"], MIN_TARGET_M, 10.0, path)
    marker = _number("reference.charuco.marker_m", spec["marker_m"], MIN_TARGET_M / 2, 10.0, path)
    if marker >= square:
        raise CranberryError("'reference.charuco.marker_m' must be smaller than square_m", path)
    return Target("charuco", dictionary, squares=(sq[0], sq[1]), square_m=square, marker_m=marker)


#: the largest relative uncertainty of the scale that ``optics`` may give (beyond it no length is measured)
OPTICS_MAX_REL_ERR = 0.5
#: the smallest scale accepted (px/m): one pixel over the longest reference length_m (1e4 m)
MIN_PX_PER_M = 1e-4


def _scale(data: dict, path: Path, lens: Lens | None) -> tuple[float, float, tuple, Target | None]:
    """(px_per_m at the scale's plane, its relative standard uncertainty, the reference points or (), the printed target or None).

    A given ``px_per_m`` is uncertain by its ``px_per_m_err`` (px/m; 0, exact, when not given).

    With a lens file, the reference points are measured on the lens-corrected picture.
    A printed target's px_per_m is NaN here: the driver finds it in the media.
    """
    if "px_per_m" in data and "reference" in data:
        raise CranberryError("give either 'px_per_m' or 'reference', not both", path)
    if "px_per_m_err" in data and "px_per_m" not in data:
        raise CranberryError("'px_per_m_err' is the uncertainty of a given 'px_per_m': give it beside px_per_m", path)
    if "px_per_m" in data:
        # the bounds a reference can give (points >= 1 px apart, length_m < 1e4 m); a smaller scale overflows the fits
        scale = _number("px_per_m", data["px_per_m"], MIN_PX_PER_M, 1e9, path)
        err = _nonnegative("px_per_m_err", data.get("px_per_m_err", 0.0), scale, path)  # exact when not stated
        return scale, err / scale, (), None
    if "reference" in data:
        value = data["reference"]
        if isinstance(value, dict) and set(value) & set(_TARGET_KEYS):
            return math.nan, 0.0, (), _target(value, path)
        ref = _mapping("reference", value, _REFERENCE_KEYS | set(_TARGET_KEYS), path)
        missing = _REFERENCE_KEYS - set(ref)
        if missing:
            raise CranberryError(f"'reference' lacks {', '.join(sorted(missing))}", path)
        a, b = _point("reference.a", ref["a"], path), _point("reference.b", ref["b"], path)
        length = _number("reference.length_m", ref["length_m"], 0.0, 1e4, path)
        dist = math.dist(*lens.undistort([a, b])) if lens is not None else math.dist(a, b)
        if dist < 1.0:
            raise CranberryError("'reference' points a and b are less than one pixel apart", path)
        scale = dist / length
        if not MIN_PX_PER_M < scale < 1e9:
            raise CranberryError(
                f"'reference' gives {scale:.3g} px per m ({dist:.4g} px over length_m = {show(ref['length_m'])}), "
                f"outside ({MIN_PX_PER_M:g}, 1e+09)",
                path,
            )
        return scale, math.sqrt(2.0) * REFERENCE_POINT_ERR_PX / dist, (a, b), None
    raise CranberryError("missing calibration: give 'px_per_m' or 'reference'", path)


def _optics(data: dict, path: Path) -> tuple[float, float]:
    """(s_berry / s_ruler, its relative standard uncertainty) of the ``optics`` mapping; (1, 0) without it.

    Eq. (2) of :mod:`models.optics`; each distance (camera to glass, berry
    and ruler depths) uncertain by ``distance_err_m``, propagated by central
    differences.
    """
    if "optics" not in data:
        return 1.0, 0.0
    o = _mapping("optics", data["optics"], _OPTICS_KEYS, path)
    for key in ("camera_to_glass_m", "berry_depth_m"):
        if key not in o:
            raise CranberryError(f"'optics' lacks {key} (see docs/scenes.md)", path)
    geo = {
        # a camera at least 1 cm from the glass, at most 1 km; walls under 20 cm; depths under 10 m: a tank
        "camera_to_glass_m": _number("optics.camera_to_glass_m", o["camera_to_glass_m"], 0.01, 1e3, path),
        "glass_thickness_m": _nonnegative("optics.glass_thickness_m", o.get("glass_thickness_m", 0.0), 0.2, path),
        "berry_depth_m": _nonnegative("optics.berry_depth_m", o["berry_depth_m"], 10.0, path),
        "ruler_depth_m": None
        if o.get("ruler_depth_m") is None
        else _nonnegative("optics.ruler_depth_m", o["ruler_depth_m"], 10.0, path),
    }
    err = _nonnegative("optics.distance_err_m", o.get("distance_err_m", OPTICS_DISTANCE_ERR_M), 1e3, path)
    ratio = float(optics.plane_scale_ratio(**geo))
    var = 0.0
    for key in ("camera_to_glass_m", "berry_depth_m", "ruler_depth_m"):
        if geo[key] is None or err == 0:
            continue
        step = 0.5 * min(err, geo[key]) or err  # stays inside the domain (a depth of 0 is stepped forward only)
        lo_x = max(geo[key] - step, 0.0)
        hi = float(optics.plane_scale_ratio(**{**geo, key: geo[key] + step}))
        lo = float(optics.plane_scale_ratio(**{**geo, key: lo_x}))
        var += ((hi - lo) / (geo[key] + step - lo_x) * err) ** 2
    rel = math.sqrt(var) / ratio
    if not rel < OPTICS_MAX_REL_ERR:
        raise CranberryError(
            f"'optics' leaves the scale uncertain by {100 * rel:.3g} % (distance_err_m = {err:g} m against the "
            "distances given): give the distances more precisely, or a scale in the berries' plane",
            path,
        )
    return ratio, rel


def _camera(folder: Path, data: dict, path: Path) -> Lens | None:
    """The lens file named by ``camera`` (a path relative to the scene folder; one file serves every scene of a phone)."""
    if "camera" not in data:
        return None
    value = data["camera"]
    if not isinstance(value, str) or not value.strip() or Path(value).suffix.lower() not in (".yaml", ".yml"):
        raise CranberryError(
            f"'camera' must name a lens file (.yaml, from 'cranberry calibrate-lens'), got {show(value)}", path
        )
    return load_lens(folder / value)


def load_scene(folder: str | Path) -> Scene:
    """Read ``folder/scene.yaml`` and return a validated :class:`Scene`."""
    folder = Path(folder)
    if not folder.is_dir():
        raise CranberryError("scene folder does not exist", folder)
    _check_utf8(folder.absolute(), "the scene folder's path", folder)
    return _scene(folder, _read_yaml(folder / "scene.yaml"))


def _check_utf8(path: Path, what: str, where: Path) -> None:
    """A one-line error unless ``path`` is valid UTF-8: OpenCV's readers crash on a name that is not (a
    segmentation fault in cv2.imread), and so do the figures' titles."""
    try:
        str(path).encode("utf-8")
    except UnicodeEncodeError:
        raise CranberryError(f"{what} is not valid UTF-8 text: rename it", where) from None


def scene_from_text(folder: str | Path, text: str) -> Scene:
    """The :class:`Scene` that ``text`` would be as ``folder/scene.yaml``, checked as :func:`load_scene` checks it.

    Nothing is read but the media's presence, nothing written: a tool that
    writes scene.yaml validates its text with this first.
    """
    folder = Path(folder)
    path = folder / "scene.yaml"
    if len(text.encode("utf-8")) > SCENE_YAML_BYTES:
        raise CranberryError(f"scene.yaml is larger than {SCENE_YAML_BYTES} bytes", path)
    return _scene(folder, parse_scene_yaml(text, path))


def _scene(folder: Path, data: dict) -> Scene:
    """The validated :class:`Scene` of the mapping ``data`` read from ``folder/scene.yaml``."""
    path = folder / "scene.yaml"
    for key in data:
        if key not in _TOP_KEYS:
            raise CranberryError(f"unknown key '{cut(str(key))}'{_did_you_mean(key, _TOP_KEYS)}", path)
    for key in ("kind", "media"):
        if key not in data:
            raise CranberryError(f"missing required key '{key}'", path)
    kind = data["kind"]
    if not isinstance(kind, str) or kind not in KINDS:
        raise CranberryError(f"'kind' must be one of {', '.join(KINDS)}, got {show(kind)}", path)
    media = media_path(folder, data["media"], path)
    lens = _camera(folder, data, path)
    ruler_px_per_m, reading_err, reference_points, target = _scale(data, path, lens)
    correction, optics_err = _optics(data, path)
    if (target is not None or lens is not None) and kind not in PLANE_KINDS:
        key = "camera" if target is None else "reference." + target.kind
        raise CranberryError(
            f"'{key}' is supported in {', '.join(PLANE_KINDS)} scenes only (give px_per_m or reference a, b)", path
        )
    if target is not None and "optics" in data:
        raise CranberryError("'optics' moves a ruler's scale; a printed target in the berries' plane needs none", path)

    frame_rate = None
    if "frame_rate" in data:
        frame_rate = _number("frame_rate", data["frame_rate"], MIN_FRAME_RATE, 1e5, path)
    up = (0.0, -1.0)
    if "up" in data:
        ux, uy = _point("up", data["up"], path)
        norm = math.hypot(ux, uy)
        if norm == 0:
            raise CranberryError("'up' must be a non-zero direction", path)
        up = (ux / norm, uy / norm)
    roi = None
    if "roi" in data:
        value = data["roi"]
        if not isinstance(value, (list, tuple)) or len(value) != 4:
            raise CranberryError(f"'roi' must be [x0, y0, x1, y1], got {show(value)}", path)
        x0, y0, x1, y1 = (int(_number(f"roi[{i}]", v, -1, 1e6, path)) for i, v in enumerate(value))
        if x1 <= x0 or y1 <= y0:
            raise CranberryError(f"'roi' {show(value)} is empty (need x1 > x0 and y1 > y0)", path)
        roi = (x0, y0, x1, y1)

    waterline = None
    if "waterline" in data:
        if kind != "float":
            raise CranberryError(f"'waterline' is for float scenes, not {kind}", path)
        w = _mapping("waterline", data["waterline"], _WATERLINE_KEYS, path)
        if set(w) != _WATERLINE_KEYS:
            raise CranberryError("'waterline' needs both points a and b", path)
        waterline = (_point("waterline.a", w["a"], path), _point("waterline.b", w["b"], path))
        (xa, ya), (xb, yb) = waterline
        if abs(xb - xa) < max(1.0, abs(yb - ya)):
            raise CranberryError("'waterline' points a and b must lie side by side along the water surface", path)

    cranberry = Cranberry()
    if "cranberry" in data:
        c = _mapping("cranberry", data["cranberry"], _CRANBERRY_KEYS, path)
        ident = c.get("id")
        if ident is not None and not isinstance(ident, (str, int)):
            raise CranberryError(f"'cranberry.id' must be a string or integer, got {show(ident)}", path)
        cranberry = Cranberry(
            id=None if ident is None else str(ident),
            radius_m=None
            if c.get("radius_m") is None
            else _number("cranberry.radius_m", c["radius_m"], MIN_RADIUS_M, 1.0, path),
            density_ratio=None
            if c.get("density_ratio") is None
            else _number("cranberry.density_ratio", c["density_ratio"], 0.0, 10.0, path),
        )
        if cranberry.density_ratio is not None and kind in FLOATING_KINDS and cranberry.density_ratio >= 1:
            raise CranberryError(
                f"'cranberry.density_ratio' = {cranberry.density_ratio:g}: a berry at least as dense "
                f"as water does not {'rise' if kind == 'rise' else 'float'} (give rho_c/rho_f < 1)",
                path,
            )
    temperature = 20.0
    if "water" in data:
        w = _mapping("water", data["water"], _WATER_KEYS, path)
        if "temperature_c" in w:
            temperature = _closed("water.temperature_c", w["temperature_c"], 0.0, 100.0, path)
    boom = None
    if "boom_radius_m" in data:
        boom = _number("boom_radius_m", data["boom_radius_m"], 0.0, 1e3, path)
    student: dict[str, float] = {}
    if "student" in data:
        s = data["student"]
        if not isinstance(s, dict):
            raise CranberryError(f"'student' must be a mapping of quantity to value, got {show(s)}", path)
        for key, value in s.items():
            if not isinstance(key, str):
                raise CranberryError(f"'student' key {show(key)} must be a string", path)
            student[key] = _number(f"student.{key}", value, -1e12, 1e12, path)

    return Scene(
        folder=folder,
        kind=kind,
        media=media,
        px_per_m=ruler_px_per_m * correction,
        frame_rate=frame_rate,
        up=up,
        roi=roi,
        cranberry=cranberry,
        water_temperature_c=temperature,
        boom_radius_m=boom,
        student=student,
        scale_rel_err=math.hypot(reading_err, optics_err),
        scale_correction=correction,
        reference_points=reference_points,
        target=target,
        lens=lens,
        plane=None if lens is None or target is not None else Plane(px_per_m=ruler_px_per_m * correction, lens=lens),
        waterline=waterline,
    )
