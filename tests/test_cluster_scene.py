"""Cluster scenes rendered from the simulator: detection, boom, linking, g(r), the fit of A and Bo, errors."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from scipy.spatial import cKDTree

from pipeline.core.errors import CranberryError
from pipeline.core.scene import load_scene
from pipeline.kinds.cluster.detect import detect
from pipeline.kinds.cluster.measure import g_of_r, link_tracks, measure
from pipeline.kinds.cluster.synth import PRESETS, ClusterSpec, match_to_truth, render_cluster

#: small scenes: (spec overrides); N = 50-300, sparse to dense rafts, few frames
SCENES = {
    "sparse": dict(PRESETS["sparse"], n=50, fps=6.0, duration_s=1.0, width=480, height=480, radius_px=12.0),
    "dense": dict(PRESETS["dense"], fps=6.0, duration_s=0.67, width=560, height=560, radius_px=11.0),
    "raft": dict(PRESETS["raft"], fps=6.0, duration_s=0.5, width=760, height=760, radius_px=10.5),
    "hevc-dim": dict(
        PRESETS["dim"],
        codec="libx265",
        crf=24,
        n=80,
        area_fraction=0.5,
        fps=6.0,
        duration_s=0.67,
        width=480,
        height=480,
        radius_px=12.0,
    ),
}


@pytest.fixture(scope="module")
def scenes(tmp_path_factory):
    root = tmp_path_factory.mktemp("cluster")
    out = {}
    for k, (name, over) in enumerate(SCENES.items()):
        media = "cluster.mov" if over.get("codec") == "libx265" else "cluster.mp4"
        folder = render_cluster(root / name, ClusterSpec(seed=40 + k, **over), media_name=media)
        scene = load_scene(folder)
        out[name] = (
            scene,
            detect(scene),
            json.loads((folder / "truth.json").read_text()),
            pd.read_csv(folder / "truth_positions.csv"),
        )
    return out


@pytest.mark.slow
@pytest.mark.parametrize("name", list(SCENES))
def test_every_berry_found_with_subpixel_centres(scenes, name):
    scene, det, truth, pos = scenes[name]
    misses, false, err = match_to_truth(det.table, pos, truth["radius_px"])
    assert misses == 0 and false == 0, f"{name}: {misses} missed, {false} false detections"
    rms = float(np.sqrt(np.mean(np.sum(err**2, axis=1))))
    assert rms < 0.5, f"{name}: centre RMS {rms:.3f} px"
    assert np.all(np.abs(err.mean(axis=0)) < 0.15), f"{name}: centre bias {err.mean(axis=0)}"


@pytest.mark.slow
@pytest.mark.parametrize("preset", ["default", "raft"])
def test_overlapping_berries_are_separated_in_every_frame(tmp_path, preset):
    # seed 3: where three or four berries overlap (up to ~0.3 R) the distance-transform peak lies between
    # them (default: 1 miss and 1 false detection in frame 4; raft: 44 misses in 11 of 24 frames before
    # the explain-away step and the template-correlation check)
    from pipeline.kinds.cluster.synth import render_preset

    folder = render_preset(tmp_path / preset, seed=3, preset=preset)
    det = detect(load_scene(folder)).table
    pos = pd.read_csv(folder / "truth_positions.csv")
    radius = json.loads((folder / "truth.json").read_text())["radius_px"]
    for frame, truth in pos.groupby("frame"):
        misses, false, _ = match_to_truth(det[det["frame"] == frame], truth, radius)
        assert misses == 0 and false == 0, f"frame {frame}: {misses} missed, {false} false detections"
    err = match_to_truth(det, pos, radius)[2]
    assert float(np.sqrt(np.mean(np.sum(err**2, axis=1)))) < 0.5


@pytest.mark.slow
@pytest.mark.parametrize("name", list(SCENES))
def test_boom_fit(scenes, name):
    scene, det, truth, pos = scenes[name]
    per_frame = det.table.groupby("frame").first()
    assert np.allclose(per_frame[["boom_cx_px", "boom_cy_px"]].to_numpy(), truth["boom_center_px"], atol=0.5)
    true_r = pos.groupby("frame")["boom_radius_px"].first().to_numpy()
    assert np.allclose(per_frame["boom_r_px"].to_numpy(), true_r, atol=0.6)  # 0.4 % of R_conf


@pytest.mark.slow
def test_shrinking_boom_is_followed(tmp_path):
    spec = ClusterSpec(
        seed=7,
        n=40,
        area_fraction=0.3,
        boom_final_fraction=0.85,
        shrink_time_s=0.8,
        fps=10.0,
        duration_s=1.2,
        width=420,
        height=420,
        radius_px=10.0,
    )
    scene = load_scene(render_cluster(tmp_path / "shrink", spec))
    det = detect(scene)
    pos = pd.read_csv(tmp_path / "shrink" / "truth_positions.csv")
    r = det.table.groupby("frame")["boom_r_px"].first().to_numpy()
    true_r = pos.groupby("frame")["boom_radius_px"].first().to_numpy()
    assert true_r[0] - true_r[-1] > 10
    assert np.allclose(r, true_r, atol=1.0)
    m = measure(scene, det)
    r0, r1, ts, _ = m.schedule
    assert r1 is not None and ts == pytest.approx(0.8, abs=0.15)
    assert r0 == pytest.approx(true_r[0] / spec.radius_px, abs=0.05)
    assert r1 == pytest.approx(true_r[-1] / spec.radius_px, abs=0.05)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["sparse", "raft"])
def test_g_r_from_the_video_matches_the_truth(scenes, name):
    scene, det, truth, pos = scenes[name]
    m = measure(scene, det)
    R = truth["radius_px"]
    cx, cy = truth["boom_center_px"]
    frames = [np.column_stack([(g["x_px"] - cx) / R, (g["y_px"] - cy) / R]) for _, g in pos.groupby("frame")]
    domain = pos.groupby("frame")["boom_radius_px"].first().to_numpy() / R - 1.0
    r, g, g_err, peak, peak_err = g_of_r(frames, domain)
    assert np.allclose(m.g_r["r_over_R"], r)
    combined = np.sqrt(m.g_r["g_err"].to_numpy() ** 2 + g_err**2)
    assert np.all(np.abs(m.g_r["g"].to_numpy() - g) <= 2 * combined + 0.02), "video g(r) outside the error bars"
    assert m.peak == pytest.approx(peak, abs=max(2 * np.hypot(m.peak_err, peak_err), 0.01))
    assert 1.9 < m.peak < 2.1


@pytest.mark.slow
def test_linking_keeps_identities_and_bridges_a_missed_frame(scenes):
    scene, det, truth, pos = scenes["sparse"]
    table = det.table
    tracks = link_tracks(table, truth["radius_px"])
    assert tracks["particle"].nunique() == truth["n_berries"]
    # the truth id under each detection stays the same along every track
    true_id = []
    for f, g in tracks.groupby("frame"):
        tg = pos[pos["frame"] == f]
        _, idx = cKDTree(tg[["x_px", "y_px"]].to_numpy()).query(g[["x_px", "y_px"]].to_numpy())
        true_id.append(pd.Series(tg["id"].to_numpy()[idx], index=g.index))
    tracks["true_id"] = pd.concat(true_id)
    assert (tracks.groupby("particle")["true_id"].nunique() == 1).all()
    # drop one berry from one frame: memory bridges the gap (same particle before and after)
    frames = np.sort(table["frame"].unique())
    victim = table[table["frame"] == frames[2]].index[0]
    gapped = link_tracks(table.drop(index=victim), truth["radius_px"])
    assert gapped["particle"].nunique() == truth["n_berries"]


@pytest.mark.slow
def test_analyze_fits_A_and_bond_within_10_percent(cranberry, tmp_path):
    from pipeline.kinds.cluster.synth import render_preset

    folder = render_preset(tmp_path / "fit", seed=3, preset="default")  # 60 berries, 24 frames, R = 14 px
    truth = json.loads((folder / "truth.json").read_text())
    out = tmp_path / "out"
    proc = cranberry("analyze", str(folder), "--out", str(out), "--quiet")
    assert proc.returncode == 0, proc.stderr
    m = json.loads((out / "measurement.json").read_text())
    for key in (
        "n_berries",
        "boom_center_px",
        "boom_radius_px",
        "tracks_csv",
        "g_r_csv",
        "g_r_peak_r_over_R",
        "g_r_peak_r_over_R_err",
        "A",
        "A_err",
        "bond",
        "bond_err",
    ):
        assert key in m
    assert m["n_berries"] == truth["n_berries"]
    assert m["A"] == pytest.approx(truth["A"], rel=0.1)
    assert m["bond"] == pytest.approx(truth["bond"], rel=0.1)
    tracks = pd.read_csv(out / m["tracks_csv"])
    assert {"frame", "particle", "x_px", "y_px"} <= set(tracks.columns)
    g = pd.read_csv(out / m["g_r_csv"])
    assert list(g.columns[:3]) == ["r_over_R", "g", "g_err"]
    for name in m["figures"]:
        assert (out / name).stat().st_size > 10_000
    assert {
        "tracks.csv",
        "g_r.csv",
        "series.csv",
        "cluster_sizes.csv",
        "cost_landscape.csv",
        "sim_series.csv",
        "sim_g_r.csv",
        "fit.json",
        "cluster_frames.png",
        "cluster_comparison.png",
        "cluster_cost_landscape.png",
    } <= {p.name for p in out.iterdir()}
    assert not (out / "sweep").exists()  # the sweep without Snakemake runs in memory


def test_no_berries_is_a_one_line_error(cranberry, tmp_path):
    import cv2

    folder = tmp_path / "empty"
    folder.mkdir()
    img = np.full((200, 200, 3), (90, 110, 60), np.uint8)
    cv2.circle(img, (100, 100), 80, (40, 200, 220), 6)
    cv2.imwrite(str(folder / "water.png"), img)
    (folder / "scene.yaml").write_text("kind: cluster\nmedia: water.png\npx_per_m: 1000\n")
    with pytest.raises(CranberryError):
        detect(load_scene(folder))
    proc = cranberry("analyze", str(folder), "--out", str(tmp_path / "out"), "--quiet")
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1 and "water.png" in proc.stderr
    assert not (tmp_path / "out" / "measurement.json").exists()


@pytest.mark.parametrize("shape", [(1, 1), (4000, 2)])
def test_a_picture_too_small_for_a_boom_is_a_one_line_error(cranberry, tmp_path, shape):
    import cv2

    folder = tmp_path / "tiny"
    folder.mkdir()
    cv2.imwrite(str(folder / "tiny.png"), np.full((*shape, 3), 200, np.uint8))  # cv2.resize failed before
    (folder / "scene.yaml").write_text("kind: cluster\nmedia: tiny.png\npx_per_m: 1000\n")
    # the detector (which the calibration page runs on one picture) refuses it ...
    with pytest.raises(CranberryError, match="too small for a boom"):
        detect(load_scene(folder))
    # ... and analyze refuses a photo for a cluster scene before detecting
    proc = cranberry("analyze", str(folder), "--out", str(tmp_path / "out"), "--quiet")
    assert proc.returncode == 2, proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and "tiny.png" in proc.stderr
    assert not (tmp_path / "out" / "measurement.json").exists()


@pytest.mark.slow
def test_boom_radius_from_scene_yaml_is_used_and_checked(scenes, tmp_path):
    import shutil

    import yaml

    scene, det, truth, pos = scenes["sparse"]
    folder = tmp_path / "given"
    shutil.copytree(scene.folder, folder)
    data = yaml.safe_load((folder / "scene.yaml").read_text())
    given_m = 1.05 * truth["boom_radius_px"] / data["px_per_m"]
    data["boom_radius_m"] = given_m
    (folder / "scene.yaml").write_text(yaml.safe_dump(data))
    given_scene = load_scene(folder)
    det.warnings.clear()
    m = measure(given_scene, det)
    assert np.allclose(m.boom["r_px"], given_m * data["px_per_m"])
    assert any("boom_radius_m" in w for w in det.warnings)
    det.warnings.clear()
    data["boom_radius_m"] = 999.0  # a thousand times the ring: mistyped (was fitted, A and Bo far off)
    (folder / "scene.yaml").write_text(yaml.safe_dump(data))
    with pytest.raises(CranberryError, match=r"'boom_radius_m' 999 m is .* px .* but the ring found measures"):
        measure(load_scene(folder), det)
