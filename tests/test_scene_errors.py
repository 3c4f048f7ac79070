"""Bad input: every case is a one-line error naming the file, exit 2, no measurement.json."""

import shutil
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pipeline.core.errors import CranberryError
from pipeline.core.scene import load_scene
from tests.helpers import run_process


@pytest.fixture
def scene(rise_scenes, tmp_path):
    """A private copy of a good rise scene to break."""
    folder = tmp_path / "scene"
    shutil.copytree(rise_scenes["default"], folder)
    return folder


def write_yaml(folder, text):
    (folder / "scene.yaml").write_text(text)


def assert_cli_error(cranberry, folder, tmp_path, *needles):
    """``cranberry analyze`` (the fixture, or run_process) exits 2 with one line naming ``needles``."""
    out = tmp_path / "out"
    proc = cranberry("analyze", str(folder), "--out", str(out), "--quiet")
    assert proc.returncode == 2, proc.stderr
    lines = [ln for ln in proc.stderr.strip().splitlines() if ln.strip()]
    assert len(lines) == 1, proc.stderr
    for needle in needles:
        assert needle in lines[0], lines[0]
    assert not (out / "measurement.json").exists()
    return lines[0]


def test_good_scene_runs(cranberry, scene, tmp_path):
    proc = cranberry("analyze", str(scene), "--out", str(tmp_path / "out"), "--quiet")
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "out" / "measurement.json").exists()


def test_unknown_key(cranberry, scene, tmp_path):
    write_yaml(scene, "kind: rise\nmedia: rise.mp4\npx_per_m: 2000\nspeed: 3\n")
    assert_cli_error(cranberry, scene, tmp_path, "scene.yaml", "unknown key 'speed'")


def test_unknown_nested_key(cranberry, scene, tmp_path):
    write_yaml(scene, "kind: rise\nmedia: rise.mp4\npx_per_m: 2000\ncranberry: {colour: red}\n")
    assert_cli_error(cranberry, scene, tmp_path, "unknown key 'cranberry.colour'")


def test_missing_calibration(scene, tmp_path):
    write_yaml(scene, "kind: rise\nmedia: rise.mp4\n")
    assert_cli_error(run_process, scene, tmp_path, "scene.yaml", "missing calibration")  # the real process


def test_reference_calibration_is_accepted(scene):
    write_yaml(scene, "kind: rise\nmedia: rise.mp4\nreference: {a: [0, 0], b: [300, 400], length_m: 0.25}\n")
    assert load_scene(scene).px_per_m == pytest.approx(2000.0)


def test_text_file_named_mp4(cranberry, scene, tmp_path):
    (scene / "rise.mp4").write_text("this is not a video\n" * 50)
    assert_cli_error(cranberry, scene, tmp_path, "rise.mp4", "not a readable video")


def test_empty_video(cranberry, scene, tmp_path):
    (scene / "rise.mp4").write_bytes(b"")
    assert_cli_error(cranberry, scene, tmp_path, "rise.mp4", "empty")


def test_truncated_video(cranberry, scene, tmp_path):
    data = (scene / "rise.mp4").read_bytes()
    (scene / "rise.mp4").write_bytes(data[: len(data) // 2])
    assert_cli_error(cranberry, scene, tmp_path, "rise.mp4")


def test_no_berry_in_view(cranberry, scene, tmp_path):
    import numpy as np

    from pipeline._shared.camera import VideoWriter

    with VideoWriter(scene / "rise.mp4", 30) as w:
        for i in range(20):
            w.write(np.full((120, 80, 3), (70, 125, 150), np.uint8), i / 30)
    assert_cli_error(cranberry, scene, tmp_path, "rise.mp4", "no berry found")


@pytest.mark.slow
def test_berry_leaving_the_frame(cranberry, tmp_path):
    from pipeline.kinds.rise.synth import RiseSpec, render_rise

    # the waterline lies above the picture: the berry leaves through the top edge
    folder = render_rise(tmp_path / "leaves", RiseSpec(seed=3, fps=60, height=400, surface_y_px=-200.0))
    assert_cli_error(cranberry, folder, tmp_path, "leaves the frame")


def test_missing_media_and_escaping_path(cranberry, scene, tmp_path):
    write_yaml(scene, "kind: rise\nmedia: gone.mp4\npx_per_m: 2000\n")
    assert_cli_error(cranberry, scene, tmp_path, "does not exist")
    write_yaml(scene, "kind: rise\nmedia: ../../etc/passwd\npx_per_m: 2000\n")
    assert_cli_error(cranberry, scene, tmp_path, "inside the scene folder")


def test_yaml_tags_are_refused(cranberry, scene, tmp_path):
    write_yaml(scene, "kind: !!python/object/apply:os.system ['echo hi']\nmedia: rise.mp4\npx_per_m: 2000\n")
    assert_cli_error(cranberry, scene, tmp_path, "invalid YAML")


def test_bad_numbers(cranberry, scene, tmp_path):
    write_yaml(scene, "kind: rise\nmedia: rise.mp4\npx_per_m: .inf\n")
    assert_cli_error(cranberry, scene, tmp_path, "px_per_m")
    write_yaml(scene, "kind: rise\nmedia: rise.mp4\npx_per_m: -5\n")
    assert_cli_error(cranberry, scene, tmp_path, "px_per_m")


def test_stale_measurement_is_removed_on_failure(cranberry, scene, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "measurement.json").write_text("{}")
    write_yaml(scene, "kind: rise\nmedia: rise.mp4\n")
    assert cranberry("analyze", str(scene), "--out", str(out), "--quiet").returncode == 2
    assert not (out / "measurement.json").exists()


_values = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=20),
    lambda c: st.lists(c, max_size=4) | st.dictionaries(st.text(max_size=10), c, max_size=4),
    max_leaves=10,
)


@pytest.mark.slow
@settings(max_examples=150, deadline=None)
@given(
    data=st.dictionaries(
        st.sampled_from(
            [
                "kind",
                "media",
                "px_per_m",
                "reference",
                "up",
                "roi",
                "cranberry",
                "water",
                "frame_rate",
                "student",
                "boom_radius_m",
                "other",
            ]
        ),
        _values,
        max_size=8,
    )
)
def test_loader_fuzz_only_raises_cranberry_error(tmp_path_factory, data):
    import yaml

    folder = tmp_path_factory.mktemp("fuzz")
    (folder / "rise.mp4").write_bytes(b"x")
    (folder / "scene.yaml").write_text(yaml.safe_dump(data))
    try:
        load_scene(folder)
    except CranberryError as exc:
        assert "\n" not in str(exc)


def test_duplicate_key(cranberry, scene, tmp_path):
    write_yaml(scene, "kind: rise\nmedia: rise.mp4\npx_per_m: 2000\npx_per_m: 3000\n")
    assert_cli_error(cranberry, scene, tmp_path, "scene.yaml", "duplicate key 'px_per_m'")


def test_roi_outside_the_picture(cranberry, scene, tmp_path):
    write_yaml(scene, "kind: rise\nmedia: rise.mp4\npx_per_m: 2000\nroi: [5000, 5000, 6000, 6000]\n")
    assert_cli_error(cranberry, scene, tmp_path, "scene.yaml", "'roi'", "outside")


def test_roi_restricts_the_search(scene, tmp_path):
    import json

    from pipeline.core.analysis import analyze

    # the berry rises along the middle of a 320 px wide tank: a band around it suffices
    write_yaml(scene, "kind: rise\nmedia: rise.mp4\npx_per_m: 2000\nroi: [100, 0, 220, 640]\n")
    m = analyze(scene, tmp_path / "out")
    truth = json.loads((scene / "truth.json").read_text())
    assert m["v_T_m_s"] == pytest.approx(truth["v_T_m_s"], rel=0.01)


def test_a_folder_name_that_is_not_utf8_is_one_line(cranberry, scene, tmp_path):
    """cv2.imread segfaulted on such a path (exit 139, no message); matplotlib's titles raised TypeError."""
    import os

    bad = Path(os.fsdecode(os.fsencode(tmp_path) + b"/bad\xffname"))
    scene.rename(bad)
    assert_cli_error(cranberry, bad, tmp_path, "not valid UTF-8 text: rename it")


def test_a_media_name_in_another_unicode_form_gets_a_hint(cranberry, scene, tmp_path):
    (scene / "rise.mp4").rename(scene / "cafe\u0301.mp4")  # NFD on disk
    write_yaml(scene, "kind: rise\nmedia: caf\u00e9.mp4\npx_per_m: 2000\n")  # NFC typed
    assert_cli_error(cranberry, scene, tmp_path, "does not exist (a file of that name in another Unicode form, NFD")


def test_media_names_that_cannot_be_followed(cranberry, scene, tmp_path):
    """A NUL in the media's name, a symlink that loops, a name past the file system's limit: one line each."""
    write_yaml(scene, 'kind: rise\nmedia: "rise\\0.mp4"\npx_per_m: 2000\n')
    assert_cli_error(cranberry, scene, tmp_path, "scene.yaml", "NUL character")
    (scene / "loop.mp4").symlink_to("loop.mp4")
    write_yaml(scene, "kind: rise\nmedia: loop.mp4\npx_per_m: 2000\n")
    assert_cli_error(cranberry, scene, tmp_path, "scene.yaml", "'loop.mp4' cannot be opened: a symbolic link loop")
    write_yaml(scene, f"kind: rise\nmedia: {'a' * 300}.mp4\npx_per_m: 2000\n")
    assert_cli_error(cranberry, scene, tmp_path, "scene.yaml", "cannot be opened: File name too long")


@pytest.mark.parametrize(
    "line, needle",
    [
        ("frame_rate: 1.0e-300", "'frame_rate' = 1e-300 is outside (0.001, "),
        ("cranberry: {radius_m: 1.0e-300}", "(0.0001, 1)"),
        (
            "water: {temperature_c: 100.0009}",
            "'water.temperature_c' = 100.0009 is outside [0, 100]",
        ),  # traceback before
    ],
)
def test_values_beyond_any_camera_or_berry_are_refused(cranberry, scene, tmp_path, line, needle):
    """A frame rate slower than any time-lapse overflowed the fit (lmfit NaN traceback); a radius of 1e-300 m
    reached numpy's overflow warnings and a 300-digit percentage."""
    write_yaml(scene, "kind: rise\nmedia: rise.mp4\npx_per_m: 2000\n" + line + "\n")
    assert_cli_error(cranberry, scene, tmp_path, "scene.yaml", needle)


def test_density_ratio_of_a_sinking_berry_is_refused(cranberry, scene, tmp_path):
    write_yaml(scene, "kind: rise\nmedia: rise.mp4\npx_per_m: 2000\ncranberry: {density_ratio: 2.0}\n")
    assert_cli_error(cranberry, scene, tmp_path, "scene.yaml", "density_ratio", "does not rise")


def test_frame_rate_eight_times_too_high_is_an_impossible_rise(cranberry, scene, tmp_path):
    """frame_rate: 960 on a clip filmed at 120 fps compresses time 8x: g tau_s / v_T falls below 1/2."""
    text = (scene / "scene.yaml").read_text()
    write_yaml(scene, text + "frame_rate: 960\n")
    assert_cli_error(
        cranberry, scene, tmp_path, "scene.yaml", "impossible for a berry lighter than water", "frame_rate"
    )


@pytest.mark.slow
def test_implausible_scale_is_warned_about(cranberry, scene, tmp_path):
    """A scale 10 times too small gives a 6-7 cm berry: measured, with a warning naming the scale."""
    import json

    text = (scene / "scene.yaml").read_text()
    assert "px_per_m: 2000" in text
    write_yaml(
        scene, text.replace("px_per_m: 2000.0", "px_per_m: 200.0").replace("px_per_m: 2000\n", "px_per_m: 200\n")
    )
    out = tmp_path / "out"
    proc = cranberry("analyze", str(scene), "--out", str(out), "--quiet")
    assert proc.returncode == 0, proc.stderr
    m = json.loads((out / "measurement.json").read_text())
    assert m["radius_m"] > 0.02
    assert any(
        "outside the 2-20 mm of a cranberry: check the scale (px_per_m 10 times too small" in w for w in m["warnings"]
    ), m["warnings"]


@pytest.mark.slow
def test_a_terminal_start_too_fast_for_the_assumed_drag_is_one_line(cranberry, rise_scenes, tmp_path):
    """Terminal from the first frame, a caliper radius and a scale that makes v_T too fast for the berry at
    the assumed c_D (1 - rho = 3 c_D v_T^2 / (8 g R) > 1): one line naming the scale, not a ValueError."""
    folder = tmp_path / "scene"
    shutil.copytree(rise_scenes["terminal"], folder)
    text = (folder / "scene.yaml").read_text()
    scale = next(ln for ln in text.splitlines() if ln.startswith("px_per_m"))
    px_per_m = float(scale.split(":")[1])
    write_yaml(folder, f"kind: rise\nmedia: rise.mp4\npx_per_m: {px_per_m / 3}\ncranberry: {{radius_m: 0.0075}}\n")
    assert_cli_error(cranberry, folder, tmp_path, "scene.yaml", "too fast for a berry", "at the assumed c_D")


@pytest.mark.parametrize(
    "args",
    [
        ("analyze", "{scene}", "--out", "/proc/cranberry-out", "--quiet"),
        (
            "simulate",
            "--n",
            "20",
            "--boom-radius",
            "8",
            "--t-end",
            "0.5",
            "--quiet",
            "--out",
            "/proc/cranberry-sim",
        ),
    ],
)
def test_an_unwritable_output_folder_is_one_line(cranberry, scene, args):
    """An output folder that cannot be written (read-only, full, or under /proc as here) is exit 2 and one line."""
    proc = cranberry(*(a.format(scene=scene) for a in args))
    assert proc.returncode == 2, proc.stderr
    lines = [ln for ln in proc.stderr.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and "/proc/cranberry-" in lines[0] and "cannot write" in lines[0], proc.stderr


def test_reference_point_outside_the_picture(cranberry, scene, tmp_path):
    """A reference point off the picture (read off another photo) is refused, naming the point and the size."""
    text = (scene / "scene.yaml").read_text()
    scale = next(ln for ln in text.splitlines() if ln.startswith("px_per_m"))
    write_yaml(scene, text.replace(scale, "reference: {a: [10, 10], b: [10, 9000], length_m: 0.3}"))
    assert_cli_error(cranberry, scene, tmp_path, "scene.yaml", "'reference.b' [10, 9000] lies outside the")


@pytest.mark.parametrize("kind, berry", [("rise", True), ("rise", False), ("cluster", True)])
def test_a_still_photo_of_a_motion_kind_needs_a_video(cranberry, tmp_path, kind, berry):
    """Rise and cluster scenes measure motion: a photo is refused before detection (not 'no berry found' for a
    photo of the empty tank, nor 'fewer than 3 frames' after a cluster's tracking), by analyze and track alike."""
    import cv2
    import numpy as np

    folder = tmp_path / "photo"
    folder.mkdir()
    img = np.full((120, 160, 3), (150, 120, 70), np.uint8)
    if berry:
        cv2.circle(img, (80, 60), 12, (30, 18, 150), -1)  # a red berry (BGR)
    cv2.imwrite(str(folder / "berry.jpg"), img)
    write_yaml(folder, f"kind: {kind}\nmedia: berry.jpg\npx_per_m: 2000\n")
    line = assert_cli_error(cranberry, folder, tmp_path, "berry.jpg", f"a {kind} scene needs a video")
    assert "need 8" not in line and "no berry" not in line
    proc = cranberry("track", str(folder), "--out", str(tmp_path / "tracked"), "--quiet")
    assert proc.returncode == 2 and proc.stderr.strip().count("\n") == 0
    assert f"a {kind} scene needs a video" in proc.stderr and "berry.jpg" in proc.stderr
    assert not (tmp_path / "tracked" / "detections.csv").exists()


def test_a_rise_too_slow_to_tell_from_water_is_not_called_too_fast(tmp_path):
    """At terminal velocity from the first frame, v_T = 1e-9 m/s gives a density ratio that rounds to 1."""
    from types import SimpleNamespace

    from pipeline.core.errors import CranberryError
    from pipeline.kinds.rise.fit import assumed_drag_rise

    scene = SimpleNamespace(yaml_path=tmp_path / "scene.yaml")
    with pytest.raises(CranberryError, match="is too slow for a berry of radius 5 mm .* indistinguishable from 1"):
        assumed_drag_rise(1e-9, 1e-11, 0.005, 1e-4, True, 0.0, scene)
    with pytest.raises(CranberryError, match=r"is too fast for a berry of radius 5 mm .* \(density ratio <= 0\)"):
        assumed_drag_rise(10.0, 0.01, 0.005, 1e-4, True, 0.0, scene)


def test_a_radius_no_cranberry_has_names_the_likely_slip():
    from pipeline._shared.plausible import radius_warning

    assert radius_warning(0.007) is None
    assert "(pixels per cm typed as px_per_m?)" in radius_warning(0.7)
    assert radius_warning(470.0, "the berries' median radius").startswith("the berries' median radius comes out")


def test_a_photo_s_points_must_lie_in_the_photo_as_it_is(tmp_path):
    """A photo's size is known as decoded: [10, 900] in a 960 x 400 picture is outside it, although it would
    fit the picture turned (the either-orientation rule stays for videos, whose stored frame a tag may turn)."""
    from pipeline.core.analysis import analyze
    from pipeline.kinds.float.synth import FloatSpec, render_float

    folder = render_float(tmp_path / "s", FloatSpec(seed=2))
    text = (folder / "scene.yaml").read_text()
    scale = next(ln for ln in text.splitlines() if ln.startswith("px_per_m:"))
    (folder / "scene.yaml").write_text(text.replace(scale, "reference: {a: [10, 900], b: [10, 100], length_m: 0.1}"))
    with pytest.raises(CranberryError, match=r"'reference.a' \[10, 900\] lies outside the 960x400 picture"):
        analyze(folder, tmp_path / "out")
