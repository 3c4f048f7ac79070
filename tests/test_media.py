"""Media: container timestamps, rotation metadata, HEVC, images."""

from fractions import Fraction

import numpy as np
import pytest

from pipeline._shared.camera import VideoWriter
from pipeline.core.errors import CranberryError
from pipeline.core.media import Media, read_ahead


def _marker_frames(h=64, w=96):
    img = np.zeros((h, w, 3), np.uint8)
    img[4:12, 4:24] = 255  # a block in the top-left corner
    return img


@pytest.mark.parametrize("codec,suffix", [("libx264", ".mp4"), ("libx265", ".mov")])
@pytest.mark.parametrize("rotation", [0, 90, 180, 270])
def test_rotation_metadata_is_applied(tmp_path, codec, suffix, rotation):
    img = _marker_frames()
    path = tmp_path / f"v{suffix}"
    with VideoWriter(path, 30, codec=codec, rotation_deg=rotation) as w:
        for i in range(4):
            w.write(img, i / 30)
    frames = list(Media(path))
    out = frames[0].rgb()
    assert out.shape == img.shape
    assert np.abs(out.astype(int) - img).mean() < 3
    y, cb, cr, step = frames[0].chroma()
    assert step == 2 and y.shape == cb.shape == (img.shape[0] // 2, img.shape[1] // 2)
    assert frames[0].size == (img.shape[1], img.shape[0])
    small = frames[0].rgb((img.shape[1] // 2, img.shape[0] // 2))  # scaled in the conversion, upright
    assert small.shape == (img.shape[0] // 2, img.shape[1] // 2, 3)
    assert np.abs(small.astype(int) - img[::2, ::2]).mean() < 6


def test_variable_frame_rate_timestamps(tmp_path):
    times = np.cumsum([0.0, 0.01, 0.02, 0.01, 0.04, 0.01, 0.01, 0.01, 0.01])
    path = tmp_path / "vfr.mp4"
    with VideoWriter(path, 100, codec="libx264") as w:
        for t in times:
            w.write(_marker_frames(), t)
    media = Media(path)
    got = [f.t_s for f in media]
    np.testing.assert_allclose(got, times, atol=1e-4)
    assert any("dropped frames" in m for m in media.warnings)


def test_frame_rate_override(tmp_path):
    path = tmp_path / "v.mp4"
    with VideoWriter(path, 30) as w:
        for i in range(5):
            w.write(_marker_frames(), i / 30)
    assert [f.t_s for f in Media(path, frame_rate=240.0)] == pytest.approx([i / 240 for i in range(5)])


def test_image_is_a_one_frame_scene(tmp_path):
    import cv2

    path = tmp_path / "photo.jpg"
    cv2.imwrite(str(path), _marker_frames())
    frames = list(Media(path))
    assert len(frames) == 1 and frames[0].t_s == 0.0
    assert frames[0].chroma()[3] == 1


def test_streaming_keeps_no_frames(tmp_path):
    """Iterating does not accumulate frames: only timestamps are kept."""
    import gc
    import weakref

    path = tmp_path / "v.mp4"
    with VideoWriter(path, 30) as w:
        for i in range(30):
            w.write(_marker_frames(), i / 30)
    refs = []
    for frame in Media(path):
        refs.append(weakref.ref(frame))
    gc.collect()
    assert sum(r() is not None for r in refs) <= 1


def _clip(path, n=30):
    with VideoWriter(path, 30) as w:
        for i in range(n):
            img = _marker_frames()
            img[40:50, 10:20] = 8 * i  # each frame its own grey
            w.write(img, i / 30)
    return path


def test_read_ahead_hands_over_every_frame_in_order_and_runs_each_before(tmp_path):
    import threading

    media = Media(_clip(tmp_path / "v.mp4"))
    seen = {}
    direct = [(f.index, f.t_s, f.rgb().copy()) for f in Media(media.path)]

    def each(frame):
        seen[frame.index] = threading.current_thread().name

    got = []
    for frame in read_ahead(media, depth=3, each=each):
        assert frame.index in seen  # ``each`` ran before the hand-over
        got.append((frame.index, frame.t_s, frame.rgb().copy()))
    assert [g[:2] for g in got] == [d[:2] for d in direct] and len(got) == 30
    assert all(np.array_equal(g[2], d[2]) for g, d in zip(got, direct))
    assert set(seen.values()) == {"decode"} and threading.current_thread().name != "decode"
    assert media.timestamps == [d[1] for d in direct]  # the media's own bookkeeping, done in the thread


def test_read_ahead_raises_the_decoders_error_after_the_frames_before_it(tmp_path):
    frames = []

    def failing():
        yield from Media(_clip(tmp_path / "v.mp4", 5))
        raise CranberryError("video is truncated: decoded 5 of 9 frames", tmp_path / "v.mp4")

    with pytest.raises(CranberryError, match="truncated"):
        for frame in read_ahead(failing(), depth=2):
            frames.append(frame.index)
    assert frames == [0, 1, 2, 3, 4]


def test_read_ahead_stops_its_thread_when_the_caller_stops(tmp_path):
    import threading

    closed = []

    def source():
        try:
            yield from Media(_clip(tmp_path / "v.mp4"))
        finally:
            closed.append(True)

    for frame in read_ahead(source(), depth=2):
        if frame.index == 3:
            break
    assert closed == [True] and "decode" not in [t.name for t in threading.enumerate()]


def _png_claiming(path, width, height):
    """A few-hundred-byte PNG whose header claims width x height pixels (a decompression bomb)."""
    import struct
    import zlib

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    idat = zlib.compress(b"\x00" * (width * 3 + 1) * 4, 9)
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", idat) + chunk(b"IEND", b""))
    return path


@pytest.mark.parametrize(
    "width, height, match",
    [(30000, 30000, "claims more than"), (10**5, 10**5, "claims more"), (8000, 7000, "8000 x 7000 = 56 megapixels")],
)
def test_image_bombs_are_refused_from_the_header(tmp_path, width, height, match):
    """A PNG claiming 9e8 or 1e10 pixels is refused before decoding (no cv2.error, no gigabytes)."""
    import resource

    from pipeline.core.errors import CranberryError

    path = _png_claiming(tmp_path / "bomb.png", width, height)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    with pytest.raises(CranberryError, match=match) as info:
        Media(path)
    assert "\n" not in str(info.value) and "bomb.png" in str(info.value)
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before < 200_000  # kB: nothing was decoded


def test_a_video_larger_than_the_pixel_budget_is_refused_from_its_header(tmp_path, monkeypatch):
    """Video frames get the images' budget (MAX_IMAGE_PIXELS), read from the stream's header before decoding;
    here the budget is lowered below a 96 x 64 clip (encoding a real 50-MP video would take the test's time)."""
    from pipeline.core import media
    from pipeline.core.errors import CranberryError

    path = tmp_path / "v.mp4"
    with VideoWriter(path, 30) as w:
        for i in range(2):
            w.write(_marker_frames(), i / 30)
    monkeypatch.setattr(media, "MAX_IMAGE_PIXELS", 96 * 64 - 1)
    with pytest.raises(CranberryError, match=r"v.mp4: video frames are 96 x 64 = 0 megapixels, more than"):
        Media(path)


def test_a_rotation_tag_that_is_no_quarter_turn_is_one_line():
    """45 deg was ignored and 135 deg rounded to 180 (the picture upside down): a phone writes quarter turns."""
    from pipeline.core.errors import CranberryError
    from pipeline.core.media import quarter_turns

    assert [quarter_turns(r, "v.mov") for r in (0, 90, -90, 180, 270, -270)] == [0, 1, 3, 2, 3, 1]
    for rotation in (45, -135, 89.5):
        with pytest.raises(CranberryError, match=r"v.mov: its rotation tag is .* deg, not a quarter turn"):
            quarter_turns(rotation, "v.mov")


def test_a_constant_rate_rounded_to_milliseconds_is_no_variable_rate(tmp_path):
    """120 fps in Matroska: the intervals come out 8 and 9 ms (whole milliseconds) around 8.333: the container's
    rounding, no variable frame rate; a real change of rate (here 1.3x for half the clip) is still named."""
    import av

    def clip(name, times):
        path = tmp_path / name
        with av.open(str(path), "w") as out:
            s = out.add_stream("libx264", rate=120)
            s.width, s.height, s.pix_fmt = 64, 48, "yuv420p"
            s.codec_context.time_base = Fraction(1, 1000)
            for t in times:
                frame = av.VideoFrame.from_ndarray(_marker_frames()[:48, :64].copy(), format="bgr24")
                frame.pts, frame.time_base = round(t * 1000), Fraction(1, 1000)
                for packet in s.encode(frame):
                    out.mux(packet)
            for packet in s.encode():
                out.mux(packet)
        return Media(path)

    steady = clip("steady.mkv", np.arange(40) / 120.0)
    list(steady)
    assert not any("variable frame rate" in m for m in steady.warnings), steady.warnings
    changing = clip("changing.mkv", np.concatenate([np.arange(20) / 120.0, 19 / 120.0 + np.arange(1, 21) * 1.3 / 120]))
    list(changing)
    assert any("variable frame rate" in m for m in changing.warnings), changing.warnings


def test_an_animated_picture_warns_that_only_its_first_frame_is_used(tmp_path):
    from PIL import Image

    frames = [Image.fromarray(np.full((40, 60, 3), 40 * i, np.uint8)) for i in range(3)]
    frames[0].save(tmp_path / "anim.png", save_all=True, append_images=frames[1:])
    media = Media(tmp_path / "anim.png")
    assert media.warnings == ["a picture of 3 frames (animated, or pages): only its first is analysed"]
    frames[0].save(tmp_path / "still.png")
    assert Media(tmp_path / "still.png").warnings == []
