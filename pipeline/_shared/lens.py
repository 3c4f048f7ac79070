"""A phone's lens: distortion calibrated once from a checkerboard clip, applied to measured points.

OpenCV's pinhole + radial/tangential model (``cv2.calibrateCamera``): an ideal point (x, y) =
((u - c_x) / f_x, (v - c_y) / f_y) is seen at x (1 + k1 r^2 + k2 r^4 + k3 r^6) + tangential terms,
r^2 = x^2 + y^2. :meth:`Lens.undistort` inverts it for measured pixel points (``cv2.undistortPoints``
with P = K): the result is in pixels of the ideal pinhole picture, so a scale read on it is in px / m
as before. The lens file (YAML, written by ``cranberry calibrate-lens``) holds the picture size it was
calibrated at, K, the coefficients and the calibration's rms reprojection error (px).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pipeline.core.errors import CranberryError
from pipeline.core.yamlio import number, read_yaml, show

_KEYS = {"width", "height", "fx", "fy", "cx", "cy", "dist", "rms_px", "views"}
#: the largest reprojection rms (px) of a lens file taken: a calibration this poor corrects nothing (a lens
#: file's rms_px of 1e300 overflowed the target's error budget)
MAX_RMS_PX = 50.0
#: fewest board views that calibrate a lens
MIN_VIEWS = 6
#: largest picture side a lens file may give (px)
MAX_SIDE_PX = 100_000
#: largest round-trip error (px) of undistorting then distorting a picture point (:meth:`Lens.check_invertible`)
ROUND_TRIP_PX = 0.05
#: largest factor by which undoing the distortion may stretch or shrink the picture's middle row or column
#: (a phone's lens changes lengths by a few per cent, a wide one by tens)
MAX_STRETCH = 2.0


@dataclass(frozen=True)
class Lens:
    """Intrinsics (px) and distortion coefficients (k1, k2, p1, p2, k3) of one phone camera at width x height."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    dist: tuple[float, ...]
    rms_px: float
    views: int

    @property
    def matrix(self) -> np.ndarray:
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def undistort(self, pts) -> np.ndarray:
        """Measured pixel points (N, 2) -> the ideal pinhole picture's pixel points (N, 2)."""
        import cv2

        pts = np.asarray(pts, np.float64).reshape(-1, 1, 2)
        if pts.size == 0:
            return pts.reshape(0, 2)
        k = self.matrix
        crit = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 50, 1e-9)
        out = cv2.undistortPoints(pts, k, np.asarray(self.dist), R=None, P=k, criteria=crit)
        return out.reshape(-1, 2)

    def check_invertible(self, where) -> None:
        """A one-line error unless :meth:`undistort` inverts the lens model over the picture.

        A grid of 9 x 9 pixel points spanning the picture (corners and edges included) is undistorted
        and mapped back through the model (``cv2.projectPoints``); every point must come back within
        :data:`ROUND_TRIP_PX`, and the undistorted grid keep its order (x growing along each row, y down
        each column), its middle row and column no more than :data:`MAX_STRETCH` times longer or
        shorter than the picture's. Coefficients that fold the picture (a huge k1, k1 = -50) cannot be undone
        and would move the measured points anywhere.
        """
        import cv2

        u, v = np.meshgrid(np.linspace(0, self.width - 1, 9), np.linspace(0, self.height - 1, 9))
        seen = np.column_stack([u.ravel(), v.ravel()])
        with np.errstate(all="ignore"):
            ideal = (self.undistort(seen) - [self.cx, self.cy]) / [self.fx, self.fy]
            grid = ideal.reshape(9, 9, 2)  # [row, column]: x must grow along rows, y down columns (no fold)
            ok = bool(np.all(np.isfinite(ideal)) and np.all(np.diff(grid[..., 0], axis=1) > 0))
            ok = ok and bool(np.all(np.diff(grid[..., 1], axis=0) > 0))
            span = (
                np.ptp(grid[4, :, 0]) * self.fx / max(self.width - 1, 1),
                np.ptp(grid[:, 4, 1]) * self.fy / max(self.height - 1, 1),
            )
            ok = ok and bool(all(1 / MAX_STRETCH <= x <= MAX_STRETCH for x in span))
            if ok:
                obj = np.column_stack([ideal, np.ones(len(ideal))])
                back, _ = cv2.projectPoints(obj, np.zeros(3), np.zeros(3), self.matrix, np.asarray(self.dist))
                err = np.hypot(*(back.reshape(-1, 2) - seen).T)
                ok = bool(np.all(np.isfinite(err)) and err.max() <= ROUND_TRIP_PX)
        if not ok:
            raise CranberryError(
                "lens file: its distortion coefficients 'dist' do not map the picture one to one onto one of about its size "
                "(a fold, no way back, or a stretch beyond 2x): calibrate the lens again",
                where,
            )

    def check_size(self, width: int, height: int, where) -> None:
        """A one-line error when the media is not the size the lens was calibrated at."""
        if (width, height) != (self.width, self.height):
            raise CranberryError(
                f"the lens file was calibrated at {self.width}x{self.height} but the media is {width}x{height}: "
                "calibrate this phone at the resolution it films the scene with",
                where,
            )

    def facts(self) -> dict:
        return {
            "width": self.width,
            "height": self.height,
            "fx": self.fx,
            "fy": self.fy,
            "cx": self.cx,
            "cy": self.cy,
            "dist": list(self.dist),
            "rms_px": self.rms_px,
            "views": self.views,
        }

    def save(self, path: str | Path) -> None:
        import yaml

        from pipeline.core.atomic import atomic_path

        with atomic_path(Path(path)) as tmp:
            tmp.write_text(yaml.safe_dump({"lens": self.facts()}, sort_keys=False))


def grey_frames(path: Path, frame_rate: float | None, max_frames: int):
    """Up to about ``max_frames`` frames spread evenly over the media, as H x W uint8 luma (BT.601 weights)."""
    from pipeline.core.media import Media

    media = Media(path, frame_rate)
    step = max(1, (media.info.n_frames or max_frames) // max_frames)
    for frame in media:
        if frame.index % step == 0:
            yield (frame.rgb().astype(np.float32) @ np.float32([0.299, 0.587, 0.114])).round().astype(np.uint8)


def load_lens(path: Path) -> Lens:
    """Read a lens file written by ``cranberry calibrate-lens``; a one-line error naming it when it is not one."""
    if not path.is_file():
        if path.exists():  # a folder, a device, a pipe named as the lens file
            raise CranberryError("the lens file is not a regular file (a folder or a device?)", path)
        raise CranberryError("lens file does not exist (write it with 'cranberry calibrate-lens')", path)
    data = read_yaml(path, "lens file", 1 << 16)
    lens = data.get("lens") if isinstance(data, dict) else None
    if not isinstance(lens, dict) or set(lens) != _KEYS:
        raise CranberryError(f"not a lens file: need a 'lens' mapping of {', '.join(sorted(_KEYS))}", path)
    return lens_from_mapping(lens, path)


def lens_from_mapping(lens: dict, path: Path) -> Lens:
    """The :class:`Lens` of a lens file's ``lens`` mapping, checked (every value in its range, the principal
    point in the picture, the distortion invertible); a one-line error naming ``path`` otherwise."""
    dist = lens["dist"]
    if not isinstance(dist, list) or len(dist) not in (4, 5, 8):
        raise CranberryError(f"lens file: 'dist' must be a list of 4, 5 or 8 coefficients, got {show(dist)}", path)
    sizes = {k: _count(k, lens[k], 1, MAX_SIDE_PX, path) for k in ("width", "height")}
    views = _count("views", lens["views"], 0, 10**6, path)
    values = {k: _real(k, lens[k], path) for k in ("fx", "fy", "cx", "cy", "rms_px")}
    if min(values["fx"], values["fy"]) <= 0 or not 0 <= values["rms_px"] <= MAX_RMS_PX:
        raise CranberryError(f"lens file: fx and fy must be positive, rms_px within [0, {MAX_RMS_PX:g}] px", path)
    if not (0 <= values["cx"] <= sizes["width"] and 0 <= values["cy"] <= sizes["height"]):
        raise CranberryError("lens file: the principal point cx, cy must lie in the picture", path)
    out = Lens(
        **sizes,
        **values,
        views=views,
        dist=tuple(_real(f"dist[{i}]", v, path) for i, v in enumerate(dist)),
    )
    out.check_invertible(path)
    return out


def _real(key: str, value, path: Path) -> float:
    """A lens file's finite number (an int or a float; not a bool or a string)."""
    x = number(key, value, path, "lens file: ")
    if not math.isfinite(x):
        raise CranberryError(f"lens file: '{key}' = {show(value)} is not finite", path)
    return x


def _count(key: str, value, lo: int, hi: int, path: Path) -> int:
    """A lens file's whole number in [lo, hi]."""
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        raise CranberryError(f"lens file: '{key}' must be a whole number {lo}-{hi}, got {show(value)}", path)
    return value


#: a view counts as a pose of its own when its corners lie this far (px, mean) from every earlier pose's
POSE_MOVE_PX = 5.0


def distinct_poses(corners: list[np.ndarray]) -> int:
    """How many of the views (each an (n, 1, 2) array of the board's corners) differ from every earlier
    distinct one by more than :data:`POSE_MOVE_PX` on average: a board held still for 60 frames is one pose,
    and one pose determines no lens (it gave a principal point far outside the picture at rms 0.04 px)."""
    kept: list[np.ndarray] = []
    for c in corners:
        pts = c.reshape(-1, 2)
        if all(np.mean(np.linalg.norm(pts - k, axis=1)) > POSE_MOVE_PX for k in kept):
            kept.append(pts)
    return len(kept)


def calibrate(frames, cols: int, rows: int, square_m: float, where) -> Lens:
    """Calibrate from grey frames of a checkerboard with ``cols`` x ``rows`` inner corners (``square_m`` squares).

    Corners by ``cv2.findChessboardCornersSB`` (sub-pixel, saddle points); ``cv2.calibrateCamera``
    with k1, k2, p1, p2 free and k3 = 0 (a phone clip rarely pins k3 down). Pixel centres at integers.
    """
    import cv2

    obj = np.zeros((cols * rows, 3), np.float32)
    obj[:, :2] = np.mgrid[0:cols, 0:rows].T.reshape(-1, 2) * square_m
    objs, imgs, size = [], [], None
    for gray in frames:
        size = gray.shape[::-1]
        ok, corners = cv2.findChessboardCornersSB(gray, (cols, rows), cv2.CALIB_CB_ACCURACY)
        if ok:
            objs.append(obj)
            imgs.append(corners.astype(np.float32))
    if len(imgs) < MIN_VIEWS:
        raise CranberryError(
            f"the {cols}x{rows} checkerboard is found in {len(imgs)} frames (need {MIN_VIEWS}): check --board "
            "(inner corners) and that the whole board is in view",
            where,
        )
    poses = distinct_poses(imgs)
    if poses < MIN_VIEWS:
        raise CranberryError(
            f"the checkerboard is found in {len(imgs)} frames but in only {poses} distinct poses (need "
            f"{MIN_VIEWS}, each moved by more than {POSE_MOVE_PX:g} px): move and tilt the board between views",
            where,
        )
    rms, k, dist, _, _ = cv2.calibrateCamera(objs, imgs, size, None, None, flags=cv2.CALIB_FIX_K3)
    return Lens(
        width=int(size[0]),
        height=int(size[1]),
        fx=float(k[0, 0]),
        fy=float(k[1, 1]),
        cx=float(k[0, 2]),
        cy=float(k[1, 2]),
        dist=tuple(float(v) for v in dist.ravel()[:5]),
        rms_px=float(rms),
        views=len(imgs),
    )
