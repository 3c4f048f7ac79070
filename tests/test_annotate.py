"""The annotated video: a short, small H.264 copy of the scene's frames with the tracked and model marks."""

from __future__ import annotations

import argparse
from pathlib import Path

import av
import numpy as np
import pytest

from pipeline._shared import annotate
from pipeline._shared.annotate import AnnotatedVideo, KeptFrames, Marks, pick_frames, with_kept_frames
from pipeline._shared.camera import VideoWriter
from pipeline.core.atomic import write_output
from pipeline.core.media import Media


def test_pick_frames_keeps_first_and_last_and_at_most_the_limit():
    assert list(pick_frames([3, 1, 2])) == [1, 2, 3]
    picked = pick_frames(np.arange(1000), 120)
    assert len(picked) == 120 and picked[0] == 0 and picked[-1] == 999 and np.all(np.diff(picked) > 0)


def test_the_marks_are_drawn_where_they_belong_on_a_scaled_down_h264_video(tmp_path, monkeypatch):
    """A 320 x 192 grey video of 30 frames, 10 of them marked, scaled to a longer side of 160 px: an H.264
    copy of those 10 frames with a green ring around the tracked point and magenta at the model's point."""
    monkeypatch.setattr(annotate, "MAX_SIDE_PX", 160)
    media = tmp_path / "grey.mp4"
    with VideoWriter(media, 30) as writer:
        for i in range(30):
            writer.write(np.full((192, 320, 3), 90, np.uint8), i / 30)
    frames = pick_frames(np.arange(30), 10)
    marks = {
        int(f): Marks(np.array([[80.0, 96.0]]), np.array([24.0]), np.array([[240.0, 96.0]]), f"t = {f / 30:.2f} s")
        for f in frames
    }
    path = write_output(tmp_path / annotate.ANNOTATED, AnnotatedVideo(media, None, marks))
    with av.open(str(path)) as container:
        stream = container.streams.video[0]
        assert stream.codec_context.name == "h264" and stream.codec_context.pix_fmt == "yuv420p"
        images = [f.to_ndarray(format="rgb24") for f in container.decode(stream)]
    assert len(images) == len(frames) == 10
    img = images[5].astype(int)
    assert img.shape == (96, 160, 3)  # scale 1/2
    ring = img[48, 27:30]  # the circle of radius 24 px about (80, 96), 12 px about (40, 48) here
    assert (ring[:, 1] - ring[:, 0]).max() > 60, ring  # green
    assert abs(img[48, 40] - 90).max() < 12  # its inside untouched
    cross = img[48, 123]  # an arm of the model's cross about (120, 48)
    assert cross[0] - cross[1] > 60 and cross[2] - cross[1] > 60, cross  # magenta
    assert abs(img[30, 80] - 90).max() < 12  # away from every mark


def test_the_rise_model_cross_is_the_tracked_centre_moved_up_by_the_residual():
    """z_model - z_tracked = 2 mm at 2000 px/m, the berry rising towards -y: the cross sits 4 px above."""
    from types import SimpleNamespace

    import pandas as pd

    from pipeline.kinds.rise.annotate import annotated_video

    scene = SimpleNamespace(up=(0.0, -1.0), px_per_m=2000.0, media="rise.mp4", frame_rate=None)
    n = 10
    t = np.arange(n) / 100
    detections = pd.DataFrame(
        {"frame": np.arange(n), "found": True, "x_px": 50.0, "y_px": 300.0 - 100 * t, "r_px": 12.0}
    )
    track = pd.DataFrame({"t_s": t, "z_m": 0.05 * t, "usable": True})
    video = annotated_video(scene, detections, track, lambda ts: 0.05 * ts + 0.002, (0.02, 0.07))
    inside, outside = video.marks[3], video.marks[8]
    np.testing.assert_allclose(inside.tracked, [[50.0, 297.0]])
    np.testing.assert_allclose(inside.model, [[50.0, 293.0]])
    assert "model - tracked +2.00 mm" in inside.label
    assert outside.model.shape == (0, 2) and "model" not in outside.label  # after the fit window


def test_the_cluster_model_crosses_are_the_boom_centre_plus_the_simulated_positions_in_pixels():
    from types import SimpleNamespace

    import pandas as pd

    from pipeline.kinds.cluster.annotate import annotated_video

    boom = pd.DataFrame({"frame": [4, 5, 6], "t_s": [1.0, 1.5, 2.0], "cx_px": 100.0, "cy_px": [80.0, 81.0, 82.0]})
    tracks = pd.DataFrame({"frame": [4, 4, 5, 6], "x_px": 1.0, "y_px": 2.0, "r_px": 10.0})
    m = SimpleNamespace(boom=boom, tracks=tracks, radius_px=10.0)
    tracked = np.zeros((3, 2, 2))
    sim = tracked + np.array([0.3, 0.4])  # 0.5 R off for every berry
    sim[:, 1] += 2.0
    video = annotated_video(SimpleNamespace(media="c.mp4", frame_rate=None), m, sim, tracked + [[0.0, 0.0], [2, 2]])
    assert sorted(video.marks) == [4, 5, 6]
    np.testing.assert_allclose(video.marks[5].model, [[103.0, 85.0], [123.0, 105.0]])
    assert len(video.marks[4].tracked) == 2 and len(video.marks[6].tracked) == 1
    assert video.marks[6].label == "t = 1.00 s, rms model - tracked 0.50 R"


def _decoded(path):
    with av.open(str(path)) as container:
        return [f.to_ndarray(format="rgb24") for f in container.decode(container.streams.video[0])]


def test_kept_frames_make_the_same_video_without_decoding_the_media_again(tmp_path, monkeypatch):
    """Frames kept while the media is decoded once (every frame offered, as a tracker does) give the video
    drawn from the media decoded again, pixel for pixel, and the media is not opened a second time."""
    monkeypatch.setattr(annotate, "MAX_SIDE_PX", 150)
    media = tmp_path / "ramp.mp4"
    n = annotate.MAX_FRAMES + 20
    with VideoWriter(media, 30) as writer:
        for i in range(n):
            writer.write(np.full((100, 300, 3), 40 + 2 * i, np.uint8), i / 30)
    kept = KeptFrames(Media(media))
    for frame in Media(media):
        kept.offer(frame)
    shown = pick_frames(np.arange(n))
    assert sorted(kept.frames) == list(shown) and len(shown) == annotate.MAX_FRAMES
    assert kept.frames[0].shape == (50, 150, 3) and kept.width == 300  # scaled by 1/2, even sides
    marks = {
        int(f): Marks(np.array([[100.0, 50.0]]), np.array([20.0]), np.array([[200.0, 50.0]]), f"t = {f / 30:.2f} s")
        for f in shown
    }
    video = AnnotatedVideo(media, None, marks)
    decoded = write_output(tmp_path / "decoded.mp4", video)

    def no_decoding(*args, **kwargs):
        raise AssertionError("the media was decoded again")

    monkeypatch.setattr("pipeline.core.media.Media.__iter__", no_decoding)
    (given,) = with_kept_frames({annotate.ANNOTATED: video}, kept).values()
    assert given.kept is kept
    from_kept = write_output(tmp_path / "kept.mp4", given)
    first, second = _decoded(decoded), _decoded(from_kept)
    assert len(first) == len(second) == len(shown) and all(np.array_equal(a, b) for a, b in zip(first, second))


def test_a_video_marking_frames_that_were_not_kept_decodes_the_media():
    """Kept frames that miss a marked frame are not used (the media is decoded instead), nor another media's."""
    kept = KeptFrames.__new__(KeptFrames)
    kept.media, kept.frames, kept.width = annotate.Path("a.mp4"), {0: np.zeros((2, 2, 3), np.uint8)}, 2
    marks = {f: Marks(np.empty((0, 2)), np.empty(0), np.empty((0, 2)), "") for f in (0, 1)}
    assert not kept.hold(marks) and kept.hold([0])
    other = AnnotatedVideo(annotate.Path("b.mp4"), None, marks)
    assert with_kept_frames({"v": other}, kept)["v"].kept is None


def _decoding_passes(monkeypatch) -> list[str]:
    """The media file names decoded from now on, one entry per pass over a video's frames."""
    from pipeline.core import media as media_module

    passes = []
    decode = media_module.Media._video_frames

    def counted(self):
        passes.append(self.path.name)
        yield from decode(self)

    monkeypatch.setattr(media_module.Media, "_video_frames", counted)
    return passes


@pytest.mark.slow
def test_a_rise_analysis_decodes_its_video_once(rise_scenes, tmp_path, monkeypatch):
    """`cranberry analyze` of a rise: the annotated video is drawn on the frames kept while tracking."""
    from pipeline.core.analysis import analyze

    passes = _decoding_passes(monkeypatch)
    analyze(rise_scenes["default"], tmp_path)
    assert len(passes) == 1 and len(_decoded(tmp_path / annotate.ANNOTATED)) == annotate.MAX_FRAMES


@pytest.mark.slow
def test_a_rise_analysis_tracks_with_prompt_thread_switches_and_restores_them(rise_scenes, tmp_path, monkeypatch):
    """While the analysis stage is imported in a second thread (GIL-bound), the decoding thread must get the GIL
    after each frame within SWITCH_INTERVAL_S, not the default 5 ms; the interpreter's setting is restored."""
    import sys

    from pipeline.core import analysis

    seen = []
    track = analysis.track

    def recording(*args, **kwargs):
        seen.append(sys.getswitchinterval())
        return track(*args, **kwargs)

    monkeypatch.setattr(analysis, "track", recording)
    before = sys.getswitchinterval()
    analysis.analyze(rise_scenes["default"], tmp_path)
    assert seen == [min(before, analysis.SWITCH_INTERVAL_S)] and seen[0] < 5e-3
    assert sys.getswitchinterval() == before


def test_a_failed_tracking_leaves_no_import_running_behind_the_caller(rise_scenes, tmp_path, monkeypatch):
    """The stage's imports beside the tracking are waited for when the tracking fails too (a half-done pyplot
    import would meet the caller's next `import matplotlib.pyplot` as a partially initialized module)."""
    import sys
    import threading
    import time

    import pytest

    from pipeline.core import analysis

    done = threading.Event()

    def slow_import(kind):
        time.sleep(0.5)
        done.set()

    def failing(*args, **kwargs):
        raise RuntimeError("tracking failed")

    monkeypatch.setattr(analysis, "_import_analysis", slow_import)
    monkeypatch.setattr(analysis, "track", failing)
    before = sys.getswitchinterval()
    with pytest.raises(RuntimeError, match="tracking failed"):
        analysis.analyze(rise_scenes["default"], tmp_path)
    assert done.is_set() and sys.getswitchinterval() == before


@pytest.mark.slow
def test_track_then_analyze_detections_decodes_the_video_once(rise_scenes, tmp_path, monkeypatch):
    """The workflow's two steps (`cranberry track`, then `analyze --detections`): the track step writes the kept
    frames losslessly beside the detections, the analysis draws the same annotated video on them without
    decoding the media; detections without the file (or with a damaged one) decode it again."""
    from pipeline.commands import track as track_command
    from pipeline.core.analysis import analyze

    scene = rise_scenes["default"]
    once = tmp_path / "once"
    analyze(scene, once)
    assert not (once / annotate.KEPT_FILE).exists()  # one process: the frames stay in memory
    passes = _decoding_passes(monkeypatch)
    steps = tmp_path / "steps"
    args = argparse.Namespace(scene=Path(scene), out=steps, quiet=True)
    assert track_command.run(args) == 0 and len(passes) == 1
    analyze(scene, steps, steps / "detections.csv")
    assert len(passes) == 1
    assert (steps / annotate.ANNOTATED).read_bytes() == (once / annotate.ANNOTATED).read_bytes()
    (steps / annotate.KEPT_FILE).write_bytes(b"not a video")
    analyze(scene, steps, steps / "detections.csv")
    assert len(passes) == 2
    assert (steps / annotate.ANNOTATED).read_bytes() == (once / annotate.ANNOTATED).read_bytes()
