"""One calibration of a scene folder: its frames, the values the page posts checked, scene.yaml written.

The page posts ``{"frame": i, "reference": {"a": [x, y], "b": [x, y],
"length_m": L} | null, "roi": [x0, y0, x1, y1] | null, "waterline": {"a":
[x, y], "b": [x, y]} | null}`` in image pixels of frame ``i`` (origin at the
top-left corner, pixel centres at integers). Each value is checked here
(types, points inside the frame), written into the scene.yaml text
(:mod:`pipeline.calibrate.yamledit`, comments kept) and the whole text is
then checked by the project's own loader
(:func:`pipeline.core.scene.scene_from_text`) before anything is written;
scene.yaml is replaced atomically, so a bad post leaves it as it was.
``reference: null`` keeps the scale scene.yaml already has; ``roi`` and
``waterline`` null remove those keys.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from pipeline.calibrate.yamledit import updated_text
from pipeline.core.atomic import atomic_path
from pipeline.core.errors import CranberryError
from pipeline.core.media import Media
from pipeline.core.scene import (
    IMAGE_SUFFIXES,
    KINDS,
    SCENE_YAML_BYTES,
    VIDEO_SUFFIXES,
    Scene,
    media_path,
    parse_scene_yaml,
    scene_from_text,
)
from pipeline.core.yamlio import read_text, show

#: keys a post may hold
POST_KEYS = {"frame", "reference", "roi", "waterline", "quit"}
#: largest photo the page shows at full size, for points read off its own pixels (pixels: a 48-MP phone
#: photo); the detector's check runs on it downscaled as the analysis would (pipeline.core.downscale)
CALIBRATE_PIXELS = 50_000_000
#: decoded frames kept in memory
CACHED_FRAMES = 4


def _number(where: str, value: Any, path: Path) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise CranberryError(f"'{where}' must be a finite number, got {show(value)}", path)
    return float(value)


def _point(where: str, value: Any, width: int, height: int, path: Path) -> list[float]:
    """[x, y] rounded to 0.01 px, inside the ``width`` x ``height`` frame (pixel centres 0 .. width - 1)."""
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise CranberryError(f"'{where}' must be a pair [x, y], got {show(value)}", path)
    x, y = (_number(f"{where}[{i}]", v, path) for i, v in enumerate(value))
    if not (0 <= x <= width - 1 and 0 <= y <= height - 1):
        raise CranberryError(f"'{where}' [{x:g}, {y:g}] lies outside the {width}x{height} frame", path)
    return [round(x, 2), round(y, 2)]


def _mapping(where: str, value: Any, keys: set[str], path: Path) -> dict:
    if not isinstance(value, dict) or set(value) != keys:
        raise CranberryError(f"'{where}' must be a mapping of exactly {', '.join(sorted(keys))}", path)
    return value


def _roi(value: Any, width: int, height: int, path: Path) -> list[int]:
    if not isinstance(value, (list, tuple)) or len(value) != 4:
        raise CranberryError(f"'roi' must be [x0, y0, x1, y1], got {show(value)}", path)
    x0, y0, x1, y1 = (round(_number(f"roi[{i}]", v, path)) for i, v in enumerate(value))
    if not (0 <= x0 < x1 <= width and 0 <= y0 < y1 <= height):
        raise CranberryError(
            f"'roi' [{x0}, {y0}, {x1}, {y1}] must lie inside the {width}x{height} frame with x0 < x1, y0 < y1", path
        )
    return [x0, y0, x1, y1]


def _single_media(folder: Path) -> str:
    found = sorted(p.name for p in folder.iterdir() if p.suffix.lower() in VIDEO_SUFFIXES | IMAGE_SUFFIXES)
    if len(found) != 1:
        raise CranberryError(
            f"no scene.yaml and {len(found)} media files ({', '.join(found) or 'none'}): give --media", folder
        )
    return found[0]


class Calibration:
    """The scene folder being calibrated: scene.yaml's current text, the media and its decoded frames."""

    def __init__(self, folder: str | Path, kind: str | None = None, media: str | None = None):
        self.folder = Path(folder)
        self.path = self.folder / "scene.yaml"
        if not self.folder.is_dir():
            raise CranberryError("scene folder does not exist", self.folder)
        if self.path.is_file():
            if kind is not None or media is not None:
                raise CranberryError("--kind and --media are for a new scene: this one has its scene.yaml", self.path)
            self.text = read_text(self.path, "scene.yaml", SCENE_YAML_BYTES)
            data = parse_scene_yaml(self.text, self.path)
        else:
            if kind is None:
                raise CranberryError("no scene.yaml: give --kind (and --media) to start one", self.folder)
            data = {"kind": kind, "media": media or _single_media(self.folder)}
            self.text = "# written by cranberry calibrate (docs/scenes.md)\n" + yaml.safe_dump(data, sort_keys=False)
        self.kind = data.get("kind")
        if self.kind not in KINDS:
            raise CranberryError(f"'kind' must be one of {', '.join(KINDS)}, got {show(self.kind)}", self.path)
        self.media = media_path(self.folder, data.get("media"), self.path)
        self.info = Media(self.media, max_pixels=CALIBRATE_PIXELS).info
        self.saved = 0
        self._frames: dict[int, np.ndarray] = {}
        self.start = self._current(data)

    def _current(self, data: dict) -> dict:
        """The calibration scene.yaml holds now, for the page to start from ({} where the loader refuses it)."""
        try:
            scene_from_text(self.folder, self.text)
        except CranberryError as exc:
            return {"problem": str(exc)}
        return {key: data[key] for key in ("reference", "px_per_m", "roi", "waterline") if key in data}

    @property
    def n_frames(self) -> int:
        """Frames the container says it holds (1 for an image; 0 when unknown)."""
        return self.info.n_frames

    def frames(self, index: int, count: int = 1) -> list[tuple[np.ndarray, float]]:
        """Frames ``index`` .. ``index + count - 1`` (as many as the media has, at least the first) as
        (H x W x 3 uint8 RGB upright, time in s), decoded from the start of the media."""
        out = []
        for frame in Media(self.media, max_pixels=CALIBRATE_PIXELS):
            if frame.index >= index:
                out.append((np.ascontiguousarray(frame.rgb()), frame.t_s))
                if len(out) == count:
                    break
        if not out:
            raise CranberryError(f"the media has no frame {index}", self.media)
        if len(self._frames) >= CACHED_FRAMES:
            self._frames.pop(next(iter(self._frames)))
        self._frames[index] = out[0][0]
        return out

    def frame(self, index: int) -> np.ndarray:
        """Frame ``index`` (H x W x 3 uint8 RGB, upright)."""
        return self._frames[index] if index in self._frames else self.frames(index)[0][0]

    def proposal(self, post: Any) -> tuple[str, Scene, int]:
        """(the new scene.yaml text, its Scene, the frame index) of a post; a one-line error where it is bad."""
        path = self.path
        if not isinstance(post, dict):
            raise CranberryError(f"the page posted {show(post)}, not a mapping", path)
        unknown = set(post) - POST_KEYS
        if unknown:
            raise CranberryError(f"the page posted unknown keys {', '.join(sorted(map(str, unknown)))}", path)
        index = post.get("frame", 0)
        if isinstance(index, bool) or not isinstance(index, int) or index < 0:
            raise CranberryError(f"'frame' must be a frame number, got {show(index)}", path)
        height, width = self.frame(index).shape[:2]
        values: dict[str, Any] = {}
        if post.get("reference") is not None:
            ref = _mapping("reference", post["reference"], {"a", "b", "length_m"}, path)
            length = _number("reference.length_m", ref["length_m"], path)
            if length <= 0:
                raise CranberryError(
                    f"'reference.length_m' = {length:g} must be positive (the ruler's length, m)", path
                )
            values["reference"] = {
                "a": _point("reference.a", ref["a"], width, height, path),
                "b": _point("reference.b", ref["b"], width, height, path),
                "length_m": length,
            }
        values["roi"] = None if post.get("roi") is None else _roi(post["roi"], width, height, path)
        values["waterline"] = None
        if post.get("waterline") is not None:
            if self.kind != "float":
                raise CranberryError(f"'waterline' is for float scenes, not {self.kind}", path)
            line = _mapping("waterline", post["waterline"], {"a", "b"}, path)
            values["waterline"] = {k: _point(f"waterline.{k}", line[k], width, height, path) for k in ("a", "b")}
        try:
            text = updated_text(self.text, values)
        except ValueError as exc:
            raise CranberryError(str(exc), path) from exc
        scene = scene_from_text(self.folder, text)
        scene.check_points_in(width, height)
        scene.roi_box(width, height)
        return text, scene, index

    def save(self, post: Any) -> Scene:
        """Check ``post`` and write scene.yaml atomically; the Scene it now holds."""
        text, scene, _ = self.proposal(post)
        with atomic_path(self.path) as tmp:
            tmp.write_text(text, encoding="utf-8")
        self.text = text
        self.saved += 1
        return scene
