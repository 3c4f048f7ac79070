"""Frames with true timestamps, streamed one at a time, rotated upright.

Videos are decoded with PyAV; each frame's time comes from its presentation
timestamp (``frame.time``), so variable frame rate and dropped frames give
correct times. Rotation metadata (the display matrix) is applied. Images are
one-frame scenes read with OpenCV (EXIF orientation applied).

A :class:`Frame` hands out what a detector needs without converting more than
that: ``chroma()`` gives the Cb/Cr planes (at half resolution for 4:2:0
video, which costs nothing to extract), ``rgb()`` a full RGB image.
:func:`read_ahead` decodes them in a second thread while the caller works on the last one.
"""

from __future__ import annotations

import queue
import threading
import warnings
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pipeline.core.errors import CranberryError, DataWarning
from pipeline.core.scene import HEIF_SUFFIXES, IMAGE_SUFFIXES

#: relative disagreement between median frame interval and nominal rate that warrants a warning
RATE_TOLERANCE = 0.02


def _rotate(img: np.ndarray, quarter_turns: int) -> np.ndarray:
    """Rotate counter-clockwise by ``quarter_turns`` * 90 degrees (a view)."""
    return np.rot90(img, quarter_turns) if quarter_turns % 4 else img


@dataclass
class Frame:
    """One frame: index in decode order, time in seconds, and lazy pixel access."""

    index: int
    t_s: float
    _source: object
    _quarter_turns: int = 0
    _cache: dict = field(default_factory=dict)

    def rgb(self, size: tuple[int, int] | None = None) -> np.ndarray:
        """H x W x 3 uint8 RGB image, upright; scaled to ``size`` (width, height of the upright image; area
        interpolation) when given, in the same pass as the colour conversion for video (cheaper than both)."""
        key = ("rgb", size)
        if key not in self._cache:
            src = self._source
            if size is None:
                img = src if isinstance(src, np.ndarray) else src.to_ndarray(format="rgb24")
            else:
                w, h = size if self._quarter_turns % 2 == 0 else size[::-1]  # of the stored picture
                if isinstance(src, np.ndarray):
                    import cv2

                    img = cv2.resize(src, (w, h), interpolation=cv2.INTER_AREA)
                else:
                    img = src.reformat(width=w, height=h, format="rgb24", interpolation="AREA").to_ndarray()
            self._cache[key] = _rotate(img, self._quarter_turns)
        return self._cache[key]

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) of the upright image, pixels."""
        src = self._source
        h, w = src.shape[:2] if isinstance(src, np.ndarray) else (src.height, src.width)
        return (w, h) if self._quarter_turns % 2 == 0 else (h, w)

    def chroma(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
        """(Y, Cb, Cr, step): luma and chroma on the chroma grid, and its pixel step.

        All three are uint8 views into the decoded frame (no copy, no colour
        conversion): Cb and Cr are offset by 128 as stored; Y is decimated to
        the chroma grid. Convert only the window you need.

        ``step`` is 2 when the planes are subsampled 2x (4:2:0 video), 1 for
        images; plane pixel (i, j) covers image pixels step*i .. step*i + step-1.
        """
        if "chroma" not in self._cache:
            src = self._source
            if isinstance(src, np.ndarray):
                import cv2

                ycc = cv2.cvtColor(src, cv2.COLOR_RGB2YCrCb)
                y, cr, cb, step = ycc[..., 0], ycc[..., 1], ycc[..., 2], 1
            else:
                frame = src if src.format.name in ("yuv420p", "yuvj420p") else src.reformat(format="yuv420p")
                y, cb, cr = (_plane(frame.planes[i]) for i in (0, 1, 2))
                y = y[::2, ::2][: cb.shape[0], : cb.shape[1]]
                step = 2
            turns = self._quarter_turns
            self._cache["chroma"] = (_rotate(y, turns), _rotate(cb, turns), _rotate(cr, turns), step)
        return self._cache["chroma"]


def _plane(plane) -> np.ndarray:
    """A PyAV plane as a 2-D uint8 array without its line padding."""
    buf = np.frombuffer(plane, dtype=np.uint8)
    return buf.reshape(plane.height, plane.line_size)[:, : plane.width]


#: largest picture analysed (pixels): a 12-MP phone photo (4032 x 3024) fits, and its analysis stays within
#: about 1 GB (the float and pile detectors keep ~60 bytes per pixel: 0.94-0.96 GB of peak RSS at 12 MP, 2.9 GB
#: at 48 MP); a larger photo is analysed downscaled (:mod:`pipeline.core.downscale`), a larger video refused
MAX_IMAGE_PIXELS = 12_600_000


def quarter_turns(rotation_deg: float, path) -> int:
    """The display rotation a video's tag asks for, in quarter turns (0-3); a one-line error for a tag that is
    no quarter turn (a phone writes 0, 90, 180 or 270: 45 deg was ignored, 135 deg turned the picture over)."""
    turns = rotation_deg / 90.0
    if abs(turns - round(turns)) > 1e-6:
        raise CranberryError(
            f"its rotation tag is {rotation_deg:g} deg, not a quarter turn: re-export the video upright", path
        )
    return int(round(turns)) % 4


@dataclass(frozen=True)
class MediaInfo:
    """What the container says about the media."""

    path: Path
    width: int
    height: int
    n_frames: int  # from the header; 0 when unknown
    nominal_fps: float | None
    codec: str
    rotation_deg: int
    is_image: bool

    def facts(self) -> dict:
        """The facts a detections.json records: file name, picture size, codec and nominal frame rate."""
        return {
            "media": self.path.name,
            "width": self.width,
            "height": self.height,
            "codec": self.codec,
            "nominal_fps": self.nominal_fps,
        }


class Media:
    """Iterate over the frames of a video or an image, streaming.

    Parameters
    ----------
    path : video or image file
    frame_rate : if given, times are ``index / frame_rate`` (scene.yaml's
        ``frame_rate`` override); otherwise the container's timestamps.
    """

    def __init__(self, path: str | Path, frame_rate: float | None = None, max_pixels: int | None = None):
        self.path = Path(path)
        self.frame_rate = frame_rate
        #: largest photo opened (pixels; default MAX_IMAGE_PIXELS, the analyses' budget)
        self.max_pixels = MAX_IMAGE_PIXELS if max_pixels is None else max_pixels
        self.warnings: list[str] = []
        self.timestamps: list[float] = []
        if not self.path.is_file():
            raise CranberryError("media file does not exist", self.path)
        if self.path.stat().st_size == 0:
            raise CranberryError("media file is empty", self.path)
        self.info = self._probe()

    # -- probing -----------------------------------------------------------
    def _probe(self) -> MediaInfo:
        if self.path.suffix.lower() in IMAGE_SUFFIXES:
            self._check_image_size()
            img = read_photo(self.path)
            pages = image_frame_count(self.path)
            if pages > 1:
                self.warn(f"a picture of {pages} frames (animated, or pages): only its first is analysed")
            return MediaInfo(self.path, img.shape[1], img.shape[0], 1, None, "image", 0, True)
        import av

        try:
            with av.open(str(self.path)) as container:
                if not container.streams.video:
                    raise CranberryError("file has no video stream", self.path)
                stream = container.streams.video[0]
                rate = stream.average_rate or stream.guessed_rate
                width, height = stream.codec_context.width, stream.codec_context.height
                codec = stream.codec_context.name
                n_frames = int(stream.frames or 0)
        except CranberryError:
            raise
        except Exception as exc:  # PyAV raises several types for unreadable files
            raise CranberryError(f"not a readable video ({type(exc).__name__}: {exc})", self.path) from exc
        if width <= 0 or height <= 0:
            raise CranberryError("video stream has no picture size", self.path)
        if width * height > MAX_IMAGE_PIXELS:  # each decoded frame, its RGB and the analyses' copies
            raise CranberryError(
                f"video frames are {width} x {height} = {width * height / 1e6:.0f} megapixels, more than the "
                f"{MAX_IMAGE_PIXELS / 1e6:.0f} MP analysed (memory): downscale it, and its scale",
                self.path,
            )
        return MediaInfo(self.path, width, height, n_frames, float(rate) if rate else None, codec, 0, False)

    def _check_image_size(self) -> None:
        """Refuse an image whose header claims more than MAX_IMAGE_PIXELS, before decoding it.

        A few-MB PNG can claim 30000 x 30000 pixels (a decompression bomb);
        its size is read from the header (:func:`image_header_size`). Formats
        Pillow does not know go on to OpenCV, whose own pixel limit is turned
        into the same one-line error. (The analysis downscales a photo
        beyond MAX_IMAGE_PIXELS first: :mod:`pipeline.core.downscale`.)
        """
        size = image_header_size(self.path)
        if size is not None and size[0] * size[1] > self.max_pixels:
            width, height = size
            raise CranberryError(
                f"image is {width} x {height} = {width * height / 1e6:.0f} megapixels, more than the "
                f"{self.max_pixels / 1e6:.0f} MP analysed (memory): downscale it, and its scale",
                self.path,
            )

    # -- iteration -------------------------------------------------------------
    def __iter__(self) -> Iterator[Frame]:
        if self.info.is_image:
            self.timestamps = [0.0]
            yield Frame(0, 0.0, read_photo(self.path))
            return
        yield from self._video_frames()
        self._check_timing()

    def _video_frames(self) -> Iterator[Frame]:
        import av

        self.timestamps = []
        index = -1
        try:
            with av.open(str(self.path)) as container:
                stream = container.streams.video[0]
                stream.thread_type = "AUTO"
                for index, vf in enumerate(container.decode(stream)):
                    if self.frame_rate:
                        t = index / self.frame_rate
                    elif vf.time is not None:
                        t = float(vf.time)
                    else:
                        raise CranberryError(
                            f"frame {index} has no timestamp; set 'frame_rate' in scene.yaml", self.path
                        )
                    if self.timestamps and t <= self.timestamps[-1]:
                        raise CranberryError(
                            f"timestamps not increasing at frame {index} ({t:.6f} s); set 'frame_rate' in scene.yaml",
                            self.path,
                        )
                    self.timestamps.append(t)
                    turns = quarter_turns(vf.rotation or 0, self.path)
                    yield Frame(index, t, vf, turns)
        except CranberryError:
            raise
        except Exception as exc:
            raise CranberryError(
                f"video decoding failed after {index + 1} frames ({type(exc).__name__}: {exc})", self.path
            ) from exc
        n = len(self.timestamps)
        if n == 0:
            raise CranberryError("video has no decodable frames", self.path)
        if self.info.n_frames and n < 0.98 * self.info.n_frames - 1:
            raise CranberryError(f"video is truncated: decoded {n} of {self.info.n_frames} frames", self.path)

    def _check_timing(self) -> None:
        t = np.asarray(self.timestamps)
        if t.size < 3 or not self.info.nominal_fps or self.frame_rate:
            return
        median_dt = float(np.median(np.diff(t)))
        nominal_dt = 1.0 / self.info.nominal_fps
        # intervals of at most three values (8 and 9 ms at 120 fps: Matroska keeps whole milliseconds) are the
        # container's rounding of a constant rate, not a variable one: their spread is the timestamps' quantum
        levels = np.unique(np.round(np.diff(t), 9))
        quantum = float(levels[-1] - levels[0]) if levels.size <= 3 else 0.0
        if abs(median_dt - nominal_dt) > max(RATE_TOLERANCE * nominal_dt, quantum):
            self.warn(
                f"median frame interval {median_dt * 1e3:.3f} ms disagrees with the nominal "
                f"{self.info.nominal_fps:.3f} fps ({nominal_dt * 1e3:.3f} ms): variable frame rate; "
                "per-frame timestamps are used"
            )
        gaps = np.diff(t) > 1.5 * median_dt
        if gaps.any():
            self.warn(
                f"{int(gaps.sum())} gaps longer than 1.5 frame intervals (dropped frames); "
                "per-frame timestamps are used"
            )

    def warn(self, message: str) -> None:
        self.warnings.append(message)
        warnings.warn(f"{self.path.name}: {message}", DataWarning, stacklevel=2)


#: frames :func:`read_ahead` decodes ahead of its caller (1080p 4:2:0: 3 MB each)
READ_AHEAD = 8


def read_ahead(
    frames: Iterable[Frame], depth: int = READ_AHEAD, each: Callable[[Frame], None] | None = None
) -> Iterator[Frame]:
    """The frames of ``frames`` (a :class:`Media`), in order, decoded in a second thread up to ``depth`` ahead.

    PyAV's decoder and its scaler release the GIL, so a video decodes on one core while the caller
    works on the frames (a tracker holding the GIL) on the other: the pass takes about the longer of the
    two instead of their sum. ``each`` is called on every frame in that thread before it is handed
    over (work that releases the GIL too, such as :meth:`Frame.rgb`). An error of the decoding (or of
    ``each``) is raised here, after the frames before it; when the caller stops early the thread stops too.
    """
    handoff: queue.Queue = queue.Queue(maxsize=depth)
    stop = threading.Event()
    done = object()

    def put(item) -> bool:
        while not stop.is_set():
            try:
                handoff.put(item, timeout=0.05)
                return True
            except queue.Full:
                continue
        return False

    def produce() -> None:
        source = iter(frames)
        try:
            for frame in source:
                if each is not None:
                    each(frame)
                if not put(frame):
                    return
            put(done)
        except BaseException as exc:  # handed to the caller, raised there
            put(_Failure(exc))
        finally:
            close = getattr(source, "close", None)
            if close is not None:
                close()

    thread = threading.Thread(target=produce, name="decode", daemon=True)
    thread.start()
    try:
        while True:
            item = handoff.get()
            if item is done:
                return
            if isinstance(item, _Failure):
                raise item.error
            yield item
    finally:
        stop.set()
        thread.join()


@dataclass(frozen=True)
class _Failure:
    """An exception raised in :func:`read_ahead`'s thread, on its way to the caller."""

    error: BaseException


def _register_heif() -> None:
    """Let Pillow open HEIF files (pillow-heif; 10-bit photos read as 8-bit)."""
    import pillow_heif

    pillow_heif.register_heif_opener()


def image_header_size(path: Path) -> tuple[int, int] | None:
    """(width, height) of a photo as its header says (Pillow, which decodes nothing here); None for a format
    Pillow does not know. A header beyond twice Pillow's own bomb limit is a one-line error."""
    from PIL import Image, UnidentifiedImageError

    path = Path(path)
    if path.suffix.lower() in HEIF_SUFFIXES:
        _register_heif()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)  # the limits are ours
            with Image.open(path) as im:
                return im.size
    except Image.DecompressionBombError:
        raise CranberryError(
            f"image header claims more than {2 * Image.MAX_IMAGE_PIXELS / 1e6:.0f} megapixels, "
            f"more than the {MAX_IMAGE_PIXELS / 1e6:.0f} MP analysed (memory): downscale it, and its scale",
            path,
        ) from None
    except (UnidentifiedImageError, OSError, ValueError):
        return None


def image_frame_count(path: Path) -> int:
    """How many frames a picture file holds as its header says (an animated PNG, GIF or WebP, a multi-page
    TIFF: more than 1); 1 where Pillow cannot tell."""
    from PIL import Image

    try:
        with Image.open(path) as im:
            return int(getattr(im, "n_frames", 1) or 1)
    except Exception:  # noqa: BLE001 - a format Pillow does not read: OpenCV decoded it, as one frame
        return 1


def read_photo(path: Path) -> np.ndarray:
    """The photo as 8-bit RGB, upright by its EXIF orientation: OpenCV's decoder (silenced: its own messages
    span lines), else Pillow's (HEIF through pillow-heif; a TIFF with an orientation tag, which OpenCV 5
    fails to rotate), else a one-line error. No size check: see :meth:`Media._check_image_size`."""
    import cv2

    path = Path(path)
    if path.suffix.lower() not in HEIF_SUFFIXES:
        level = cv2.utils.logging.getLogLevel()
        cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_SILENT)
        try:
            img = cv2.imread(str(path), cv2.IMREAD_COLOR)
        except cv2.error:
            img = None
        finally:
            cv2.utils.logging.setLogLevel(level)
        if img is not None:
            return cv2.cvtColor(img, cv2.COLOR_BGR2RGB)
    return _read_pillow(path)


def _read_pillow(path: Path) -> np.ndarray:
    """The photo through Pillow (HEIF through pillow-heif, its container's rotation and mirror applied by
    libheif), turned upright by any EXIF orientation left; 8-bit RGB."""
    from PIL import Image, ImageOps

    if path.suffix.lower() in HEIF_SUFFIXES:
        _register_heif()
    try:
        with Image.open(path) as im:
            return np.asarray(ImageOps.exif_transpose(im).convert("RGB"))
    except Exception as exc:  # Pillow's and libheif's errors come as several types
        raise CranberryError(f"not a readable image ({type(exc).__name__}: {exc})", path) from exc
