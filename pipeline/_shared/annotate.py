"""Annotated videos: the scene's own frames with the tracked positions and the fitted model drawn on them.

As Tracker overlays its model on the video: an :class:`AnnotatedVideo` is a
short, cheap copy of a scene's video (at most :data:`MAX_FRAMES` frames, evenly
spaced, scaled down so its longer side is at most :data:`MAX_SIDE_PX`) with,
on each frame, the tracked berries (green circles of their measured radius)
and the fitted model's prediction for the same instant (magenta crosses), a
label (the frame's time) and a legend. It is H.264 in an .mp4 (yuv420p, which browsers play),
played in about :data:`PLAYBACK_S` seconds whatever the capture rate (2-15
frames per second), so a 2 s rise at 120 fps plays as an 8 s slow motion.

A kind's ``analyze`` stage returns an :class:`AnnotatedVideo` among its
outputs; :func:`pipeline.core.atomic.write_output` (the driver) writes it by
calling :meth:`AnnotatedVideo.write_video`. A detector that keeps the frames
the video will show while it decodes the media (:class:`KeptFrames`, scaled
down as they are shown: at most :data:`MAX_FRAMES` x :data:`MAX_SIDE_PX`^2 x 3
bytes, 98 MB for a square picture, 55 MB for 16:9) hands them to the driver
in :attr:`pipeline.core.detections.Detections.kept_frames`, and the video is
drawn on them (:func:`with_kept_frames`). ``cranberry track`` also writes them beside the detections,
losslessly (:data:`KEPT_FILE`, :meth:`KeptFrames.write_video`), and the detections read back from that folder
bring them again (:meth:`KeptFrames.read`), so ``analyze --detections`` does not decode the media either;
without them (frames missing, or the media's frame count unknown) :meth:`AnnotatedVideo.write_video` decodes
the media once more.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from fractions import Fraction
from pathlib import Path

import numpy as np

#: file name of the annotated video in a scene's results folder (beside fit.png)
ANNOTATED = "annotated.mp4"
#: most frames an annotated video holds (evenly spaced over the scene's frames): each costs a few ms to
#: convert and encode, on top of one decoding pass of the video (benchmarks/bench_annotated_video.py)
MAX_FRAMES = 80
#: longer side of the annotated video, pixels (the frames are scaled down to it, never up)
MAX_SIDE_PX = 640
#: playback rate of the annotated video, frames per second: what plays its frames in about
#: :data:`PLAYBACK_S`, within these bounds
PLAYBACK_FPS = (2.0, 15.0)
PLAYBACK_S = 8.0
#: H.264 constant rate factor: small files (the report embeds them), marks still sharp
CRF = 28
#: the track step's lossless copy of the kept frames, beside detections.csv (H.264 RGB at qp 0 in Matroska,
#: each frame's index as its timestamp: 0.35 MB and 0.25 s of CPU to encode for a 1080p rise's 80 frames)
KEPT_FILE = "annotated_frames.mkv"
TRACKED_RGB = (40, 230, 60)
MODEL_RGB = (255, 40, 255)


@dataclass(frozen=True)
class Marks:
    """What to draw on one frame, in pixels of the full-size upright frame.

    ``tracked`` (K, 2) x, y of the tracked berries with radii ``tracked_r``
    (K,); ``model`` (M, 2) x, y where the fitted model puts them (NaN rows
    are skipped); ``label`` a line of text (the time).
    """

    tracked: np.ndarray
    tracked_r: np.ndarray
    model: np.ndarray
    label: str


def pick_frames(frames, limit: int = MAX_FRAMES) -> np.ndarray:
    """At most ``limit`` of the frame indices ``frames``, evenly spaced, first and last kept, sorted."""
    frames = np.unique(np.asarray(frames, int))
    if frames.size <= limit:
        return frames
    return frames[np.unique(np.round(np.linspace(0, frames.size - 1, limit)).astype(int))]


def shown_size(width: int, height: int) -> tuple[int, int]:
    """(width, height) of a frame of ``width`` x ``height`` px in the annotated video: scaled down (never up)
    so its longer side is at most :data:`MAX_SIDE_PX`, each side even (yuv420p)."""
    scale = min(1.0, MAX_SIDE_PX / max(width, height))
    return 2 * round(width * scale / 2), 2 * round(height * scale / 2)


class KeptFrames:
    """The frames an annotated video of ``media`` (a :class:`pipeline.core.media.Media`) shows, kept while a
    detector decodes it.

    The frames are those :func:`pick_frames` chooses out of ``range(n)``, n the
    container's frame count: a video whose marks are on every frame (an
    analysis that tracked them all) shows exactly these. Each is kept RGB,
    scaled down as :func:`shown_size` says: at most :data:`MAX_FRAMES` frames
    of at most :data:`MAX_SIDE_PX`^2 x 3 bytes. A media whose frame count is
    unknown keeps none.
    """

    def __init__(self, media):
        self.media = Path(media.path)
        n = media.info.n_frames or 0
        self.wanted = frozenset(int(f) for f in pick_frames(np.arange(n))) if n > 0 else frozenset()
        self.frames: dict[int, np.ndarray] = {}
        self.width = 0  # of the full-size upright frames, px

    def offer(self, frame) -> None:
        """Keep ``frame`` (a :class:`pipeline.core.media.Frame`) when the annotated video shows it."""
        if frame.index in self.wanted:
            self.width = frame.size[0]
            self.frames[frame.index] = frame.rgb(shown_size(*frame.size))

    def hold(self, indices) -> bool:
        """Whether every frame index of ``indices`` is kept."""
        return all(int(f) in self.frames for f in indices)

    def facts(self) -> dict:
        """What :meth:`read` needs besides the file: the media's path, the full frame width (px), the frames."""
        return {"file": KEPT_FILE, "media": str(self.media), "width": self.width, "frames": sorted(self.frames)}

    def write_video(self, path: str | Path) -> None:
        """The kept frames, losslessly (H.264 RGB, qp 0; timestamp = frame index), written atomically."""
        import av

        from pipeline.core.atomic import atomic_path

        with atomic_path(path) as tmp, av.open(str(tmp), "w", format="matroska") as container:
            stream = container.add_stream("libx264rgb", rate=1)
            stream.pix_fmt = "rgb24"
            stream.time_base = stream.codec_context.time_base = Fraction(1, 1)
            stream.options = {"qp": "0", "preset": "ultrafast"}
            for n, index in enumerate(sorted(self.frames)):
                img = self.frames[index]
                if n == 0:
                    stream.height, stream.width = img.shape[:2]
                frame = av.VideoFrame.from_ndarray(np.ascontiguousarray(img), format="rgb24")
                frame.pts, frame.time_base = index, Fraction(1, 1)
                for packet in stream.encode(frame):
                    container.mux(packet)
            for packet in stream.encode():
                container.mux(packet)

    @classmethod
    def read(cls, folder: str | Path, facts: dict) -> KeptFrames | None:
        """The frames :meth:`write_video` wrote in ``folder`` (``facts`` from :meth:`facts`); None when the file
        is missing, unreadable or does not hold the frames the facts list (the media is then decoded again)."""
        import av

        kept = cls.__new__(cls)
        try:
            kept.media, kept.width, kept.frames = Path(facts["media"]), int(facts["width"]), {}
            kept.wanted = frozenset(int(f) for f in facts["frames"])
            with av.open(str(Path(folder) / facts["file"])) as container:
                stream = container.streams.video[0]
                for frame in container.decode(stream):
                    kept.frames[int(round(frame.pts * stream.time_base))] = frame.to_ndarray(format="rgb24")
        except (OSError, av.FFmpegError, IndexError, KeyError, TypeError, ValueError):
            return None
        return kept if set(kept.frames) == kept.wanted else None


def with_kept_frames(outputs: dict, kept: KeptFrames | None) -> dict:
    """``outputs`` (a stage's, name -> content) with each :class:`AnnotatedVideo` of ``kept``'s media given them."""
    if kept is None:
        return outputs
    return {
        name: replace(c, kept=kept) if isinstance(c, AnnotatedVideo) and Path(c.media) == kept.media else c
        for name, c in outputs.items()
    }


@dataclass(frozen=True)
class AnnotatedVideo:
    """The annotated copy of ``media``: ``marks`` maps a frame index to what is drawn on it (other frames
    skipped); the model's crosses have half-width ``cross`` times the median tracked radius. ``kept``: the
    frames a detector kept while it decoded the media (:class:`KeptFrames`); when they hold every marked frame
    they are drawn on instead of decoding the media again."""

    media: Path
    frame_rate: float | None
    marks: Mapping[int, Marks]
    cross: float = 0.6
    kept: KeptFrames | None = field(default=None, repr=False)

    def write_video(self, path: str | Path) -> None:
        """Draw the marks on the chosen frames (scaled down) and encode them to ``path``.

        The frames are the ``kept`` ones when they hold all the marked ones, else the media decoded again
        (its own warnings, frame rate and dropped frames, were given when it was tracked: not again here).
        """
        from pipeline._shared.camera import VideoWriter

        fps = float(np.clip(len(self.marks) / PLAYBACK_S, *PLAYBACK_FPS))
        with VideoWriter(path, fps, crf=CRF) as writer:
            for n, (index, img, width) in enumerate(self._frames()):
                img = np.array(img, order="C")  # OpenCV draws in place, on a contiguous copy (kept ones stay)
                draw(img, self.marks[index], img.shape[1] / width, self.cross)
                writer.write(img, n / fps)

    def _frames(self):
        """(frame index, RGB at :func:`shown_size`, full width in px) of each marked frame, in order."""
        if self.kept is not None and self.kept.hold(self.marks):
            for index in sorted(self.marks):
                yield index, self.kept.frames[index], self.kept.width
            return
        from pipeline.core.errors import DataWarning
        from pipeline.core.media import Media

        last = max(self.marks)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DataWarning)
            for frame in Media(self.media, self.frame_rate):
                if frame.index in self.marks:
                    yield frame.index, frame.rgb(shown_size(*frame.size)), frame.size[0]
                if frame.index >= last:
                    break


def draw(img: np.ndarray, marks: Marks, scale: float, cross: float = 0.6) -> None:
    """Draw ``marks`` (full-size pixels) on the RGB image ``img`` scaled by ``scale``, in place; the model's
    crosses have half-width ``cross`` times the median tracked radius."""
    import cv2

    shift = 4  # OpenCV's fixed-point sub-pixel coordinates: 1/16 px
    one = 1 << shift

    def fixed(x: float) -> int:
        return int(round(x * scale * one))

    for (x, y), r in zip(marks.tracked, marks.tracked_r):
        if np.isfinite(x) and np.isfinite(y):
            radius = fixed(r) if np.isfinite(r) else 3 * one
            cv2.circle(img, (fixed(x), fixed(y)), max(radius, 2 * one), TRACKED_RGB, 1, cv2.LINE_AA, shift)
    radii = marks.tracked_r[np.isfinite(marks.tracked_r)]
    arm = max(3.0, cross * float(np.median(radii)) * scale) if radii.size else 5.0  # cross half-width, output px
    for x, y in marks.model:
        if np.isfinite(x) and np.isfinite(y):
            cx, cy, a = fixed(x), fixed(y), int(round(arm * one))
            cv2.line(img, (cx - a, cy), (cx + a, cy), MODEL_RGB, 1, cv2.LINE_AA, shift)
            cv2.line(img, (cx, cy - a), (cx, cy + a), MODEL_RGB, 1, cv2.LINE_AA, shift)
    h, w = img.shape[:2]
    _text(img, [(marks.label, (255, 255, 255))], 15, w)
    _text(img, [("o tracked", TRACKED_RGB), ("   + model", MODEL_RGB)], h - 6, w)


def _text(img: np.ndarray, pieces: list[tuple[str, tuple]], y: int, width: int) -> None:
    """Coloured text pieces on one line at baseline ``y`` on a black band, shrunk to fit ``width``."""
    import cv2

    font, size = cv2.FONT_HERSHEY_SIMPLEX, 0.45
    (total, height), _ = cv2.getTextSize("".join(p for p, _ in pieces), font, size, 1)
    size *= min(1.0, (width - 10) / max(total, 1))
    cv2.rectangle(img, (0, y - height - 4), (width, y + 5), (0, 0, 0), -1)
    x = 5
    for text, rgb in pieces:
        cv2.putText(img, text, (x, y), font, size, rgb, 1, cv2.LINE_AA)
        x += cv2.getTextSize(text, font, size, 1)[0][0]
