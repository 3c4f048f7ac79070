"""Rise scenes end to end: rendered with known truth, analysed, compared."""

import json

import pandas as pd
import pytest

from pipeline.core.analysis import analyze
from pipeline.kinds.rise.synth import PRESETS


@pytest.fixture(scope="session")
def rise_results(rise_scenes, tmp_path_factory):
    out = tmp_path_factory.mktemp("rise-out")
    return {
        name: (analyze(folder, out / name), json.loads((folder / "truth.json").read_text()), out / name)
        for name, folder in rise_scenes.items()
    }


@pytest.mark.slow
@pytest.mark.parametrize("preset", list(PRESETS))
def test_terminal_velocity_within_one_percent(rise_results, preset):
    m, truth, _ = rise_results[preset]
    assert m["v_T_m_s"] == pytest.approx(truth["v_T_m_s"], rel=0.01)
    # the reported uncertainty is honest: the truth lies within a few sigma (or 0.3 %)
    assert abs(m["v_T_m_s"] - truth["v_T_m_s"]) < max(5 * m["v_T_m_s_err"], 0.003 * truth["v_T_m_s"])


@pytest.mark.slow
@pytest.mark.parametrize("preset", [p for p in PRESETS if p != "terminal"])
def test_transient_time_within_fifteen_percent(rise_results, preset):
    m, truth, _ = rise_results[preset]
    assert m["transient_in_view"] and m["tau_s_source"] == "fit"
    assert m["tau_s_s"] == pytest.approx(truth["tau_s_s"], rel=0.15)
    assert m["density_ratio"] == pytest.approx(truth["density_ratio"], abs=0.03)


@pytest.mark.slow
def test_tilted_camera_needs_the_board_homography(rise_scenes, rise_results, tmp_path):
    """The camera turned 20 deg (preset "tilted"): the board's homography gives v_T (above) and R; the
    board's scale alone, on the same detections, gives v_T 2 % or more off."""
    import shutil

    import yaml

    m, truth, out = rise_results["tilted"]
    assert m["plane"]["corners"] >= 12 and m["plane"]["frames"] >= 10
    # the radius through the board's homography: the board beside the path no longer stands in for the water
    # outside the berry's edge (it gave 14.2-14.5 px edge radii for 12.3 where it was level with the berry,
    # +3.7 %), nor do the frames at the surface count; +0.5 % measured, quoted error 3.6 % (1.9 % from the frames,
    # 3 % for the shape)
    assert m["radius_m"] == pytest.approx(truth["radius_m"], rel=0.015)
    assert abs(m["radius_m"] - truth["radius_m"]) < 2 * m["radius_m_err"]
    assert m["radius_m_err"] < 0.04 * truth["radius_m"]
    folder = tmp_path / "naive"
    shutil.copytree(rise_scenes["tilted"], folder)
    data = yaml.safe_load((folder / "scene.yaml").read_text())
    del data["reference"]
    data["px_per_m"] = m["plane"]["px_per_m"]
    (folder / "scene.yaml").write_text(yaml.safe_dump(data))
    naive = analyze(folder, tmp_path / "out", detections_csv=out / "detections.csv")
    assert abs(naive["v_T_m_s"] / truth["v_T_m_s"] - 1) > 0.02


@pytest.mark.slow
@pytest.mark.parametrize("preset", list(PRESETS))
def test_bobbing_against_truth(rise_results, preset):
    m, truth, _ = rise_results[preset]
    assert m["bob_note"] is None, m["bob_note"]
    for key in ("bob_frequency_hz", "bob_damping_ratio", "bob_decay_time_s"):
        assert abs(m[key] - truth[key]) < 3 * m[f"{key}_err"], key
    assert m["bob_frequency_hz_err"] < 0.02 * truth["bob_frequency_hz"]
    assert m["bob_damping_ratio_err"] < 0.5 * truth["bob_damping_ratio"]


@pytest.mark.slow
def test_terminal_start_is_flagged(rise_results):
    m, truth, _ = rise_results["terminal"]
    assert not m["transient_in_view"]
    assert m["tau_s_source"] == "model"
    assert any("terminal velocity in the first frame" in w for w in m["warnings"])


@pytest.mark.slow
def test_variable_frame_rate_is_warned_and_timed_by_timestamps(rise_results):
    m, _, _ = rise_results["dropped"]
    assert any("variable frame rate" in w for w in m["warnings"])
    assert any("dropped frames" in w for w in m["warnings"])


@pytest.mark.slow
def test_outputs_and_track_csv(rise_results):
    m, truth, out = rise_results["default"]
    track = pd.read_csv(out / m["track_csv"])
    assert {"t_s", "x_m", "z_m"} <= set(track.columns)
    assert len(track) == truth["n_frames"]
    for name in ("fit.png", "tracking.png", "measurement.json", "detections.csv"):
        assert (out / name).stat().st_size > 0
    for key in ("kind", "scene", "runtime_s", "warnings", "v_T_m_s_err", "tau_s_s_err", "radius_m"):
        assert key in m
    assert m["radius_m"] == pytest.approx(truth["radius_m"], rel=0.05)


@pytest.mark.slow
def test_known_density_ratio_gives_drag_coefficient(rise_scenes, tmp_path):
    import shutil

    import yaml

    scene = tmp_path / "known"
    shutil.copytree(rise_scenes["default"], scene)
    data = yaml.safe_load((scene / "scene.yaml").read_text())
    truth = json.loads((scene / "truth.json").read_text())
    data["cranberry"] = {"id": "b1", "density_ratio": truth["density_ratio"], "radius_m": truth["radius_m"]}
    (scene / "scene.yaml").write_text(yaml.safe_dump(data))
    m = analyze(scene, tmp_path / "out")
    assert m["drag_coefficient"] == pytest.approx(truth["drag_coefficient"], rel=0.03)


@pytest.mark.slow
@pytest.mark.parametrize(
    "variant",
    [
        {"water_rgb": (215, 215, 205), "berry_rgb": (110, 10, 45)},  # white tank, maroon berry
        {"water_rgb": (60, 110, 70), "fps": 30.0},  # green tank, 30 fps phone
        {"water_rgb": (128, 128, 128), "crf": 34, "berry_rgb": (190, 60, 20), "gain": 0.5, "noise_sigma": 6.0},
    ],
    ids=["white-tank", "green-30fps", "grey-crf34-orange-dim"],
)
def test_other_looks_than_the_samples(tmp_path, variant):
    """Colours, frame rate and compression unlike the shipped samples: v_T still within 1 %."""
    from pipeline.kinds.rise.synth import RiseSpec, render_rise

    folder = render_rise(tmp_path / "scene", RiseSpec(seed=5, **variant))
    m = analyze(folder, tmp_path / "out")
    truth = json.loads((folder / "truth.json").read_text())
    assert m["v_T_m_s"] == pytest.approx(truth["v_T_m_s"], rel=0.01)
    assert m["tau_s_s"] == pytest.approx(truth["tau_s_s"], rel=0.15)


def _paint_backdrop(src, dst, seed=0):
    """Re-encode video ``src`` into ``dst`` with a fixed, busy colour pattern added to every frame
    (blotches of +-40 levels per channel, ~12 px across: posters or tiles behind the tank)."""
    import av
    import cv2
    import numpy as np

    rng = np.random.default_rng(seed)
    with av.open(str(src)) as inp, av.open(str(dst), "w") as out:
        vin = inp.streams.video[0]
        vout = out.add_stream("libx264", rate=vin.average_rate)
        vout.width, vout.height, vout.pix_fmt = vin.width, vin.height, "yuv420p"
        vout.options = {"crf": "18"}
        pattern = None
        for frame in inp.decode(vin):
            img = frame.to_ndarray(format="rgb24").astype(np.float32)
            if pattern is None:
                h, w = img.shape[:2]
                coarse = rng.normal(0.0, 40.0, (h // 12 + 2, w // 12 + 2, 3)).astype(np.float32)
                pattern = cv2.resize(coarse, (w, h), interpolation=cv2.INTER_CUBIC)
            # the pattern lies behind the berry: where the berry is (redness well above the water's), keep it
            red = img[..., 0] - 0.5 * (img[..., 1] + img[..., 2])
            behind = np.clip(1.0 - (red - 20.0) / 20.0, 0.0, 1.0)[..., None]
            new = av.VideoFrame.from_ndarray(np.clip(img + behind * pattern, 0, 255).astype(np.uint8), format="rgb24")
            new.pts, new.time_base = frame.pts, frame.time_base
            for packet in vout.encode(new):
                out.mux(packet)
        for packet in vout.encode():
            out.mux(packet)


@pytest.mark.slow
def test_busy_static_backdrop_is_subtracted(rise_scenes, tmp_path):
    import shutil

    folder = tmp_path / "busy"
    shutil.copytree(rise_scenes["default"], folder)
    _paint_backdrop(rise_scenes["default"] / "rise.mp4", folder / "rise.mp4")
    truth = json.loads((folder / "truth.json").read_text())
    m = analyze(folder, tmp_path / "out")
    assert any("static backdrop subtracted" in w for w in m["warnings"])
    assert m["v_T_m_s"] == pytest.approx(truth["v_T_m_s"], rel=0.02)
    assert abs(m["v_T_m_s"] - truth["v_T_m_s"]) < max(5 * m["v_T_m_s_err"], 0.003 * truth["v_T_m_s"])
