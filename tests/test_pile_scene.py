"""Pile scenes end to end: rendered heaps (photos and a growing-heap video) analysed against their truth."""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from models import pile
from pipeline.core.analysis import analyze
from pipeline.core.detections import Detections
from pipeline.core.scene import load_scene
from pipeline.kinds import get_kind
from pipeline.kinds.pile.synth import PileSpec, render_pile, render_preset
from tests.helpers import ROOT

#: freshly rendered photos: angle 20-40 deg, size spread up to 25 %, camera roll up to 2.5 deg
FRESH = {
    "a20": dict(left_deg=20.0, right_deg=21.0, size_spread=0.25, roll_deg=2.5, seed=11),
    "a25": dict(left_deg=25.0, right_deg=24.0, size_spread=0.10, roll_deg=-2.0, seed=12, media="pile.png"),
    "a30": dict(left_deg=30.0, right_deg=30.0, size_spread=0.25, roll_deg=-2.5, seed=13),
    "a35": dict(left_deg=35.0, right_deg=33.0, size_spread=0.20, roll_deg=1.0, seed=14, gain=0.5, noise_sigma=4.0),
    "a40": dict(left_deg=40.0, right_deg=39.0, size_spread=0.25, roll_deg=2.0, seed=15),
}
PRESET_SCENES = {"asymmetric": 21, "png": 22, "dim": 23}
SAMPLES = sorted(p.name for p in (ROOT / "videos").glob("pile-*") if (p / "scene.yaml").is_file())


@pytest.fixture(scope="session")
def pile_photos(tmp_path_factory):
    root = tmp_path_factory.mktemp("pile")
    out = tmp_path_factory.mktemp("pile-out")
    folders = {name: render_pile(root / name, PileSpec(**spec)) for name, spec in FRESH.items()}
    folders.update({name: render_preset(root / name, seed=seed, preset=name) for name, seed in PRESET_SCENES.items()})
    return {
        name: (analyze(folder, out / name), json.loads((folder / "truth.json").read_text()), out / name)
        for name, folder in folders.items()
    }


@pytest.fixture(scope="session")
def pile_video(tmp_path_factory):
    folder = render_preset(tmp_path_factory.mktemp("pile-video") / "growing", seed=5, preset="video")
    out = tmp_path_factory.mktemp("pile-video-out")
    return analyze(folder, out), json.loads((folder / "truth.json").read_text()), out


@pytest.mark.slow
@pytest.mark.parametrize("name", list(FRESH) + list(PRESET_SCENES))
def test_angles_within_one_degree(pile_photos, name):
    m, truth, out = pile_photos[name]
    for key in ("angle_deg", "left_deg", "right_deg"):
        assert abs(m[key] - truth[key]) < 0.5, (key, m[key], truth[key])
        # the reported uncertainty is honest: the truth lies within 3 sigma
        assert abs(m[key] - truth[key]) < 3 * m[f"{key}_err"]
    assert (out / "measurement.json").is_file() and (out / "annotated.png").is_file()


@pytest.mark.slow
@pytest.mark.parametrize("name", list(FRESH))
def test_camera_roll_is_measured(pile_photos, name):
    m, truth, _ = pile_photos[name]
    assert m["plate_edge_found"]
    assert m["roll_deg"] == pytest.approx(truth["roll_deg"], abs=0.2)


@pytest.mark.slow
def test_measurement_reports_estimators_and_models(pile_photos):
    m, truth, _ = pile_photos["a30"]
    assert set(m["estimators"]) == {"tangent", "envelope", "whole", "lower", "window", "height"}
    assert m["angle_deg_err"] == pytest.approx(np.hypot(m["angle_deg_stat_err"], m["angle_deg_syst_err"]))
    assert m["estimators"]["tangent"]["mean_deg"] == m["angle_deg"]
    # the berry radius measured from the tops of the surface berries
    assert m["radius_px"] == pytest.approx(truth["radius_m"] * truth["spec"]["px_per_m"], rel=0.15)
    assert m["geometric_angle_deg"] == pytest.approx(23.8, abs=0.1)
    assert m["friction_coefficient"] == pytest.approx(pile.friction_coefficient(m["angle_deg"]))
    # arctan(2H/D) from the reported height and base diameter
    assert m["estimators"]["height"]["mean_deg"] == pytest.approx(
        np.degrees(np.arctan(2 * m["height_px"] / m["base_diameter_px"]))
    )


@pytest.mark.slow
def test_growing_heap_video(pile_video):
    m, truth, out = pile_video
    assert abs(m["angle_deg"] - truth["angle_deg"]) < 1.0
    assert abs(m["left_deg"] - truth["left_deg"]) < 1.0 and abs(m["right_deg"] - truth["right_deg"]) < 1.0
    assert m["n_avalanches"] == truth["n_avalanches"] >= 2
    frame_dt = 1.0 / truth["spec"]["fps"]
    assert np.allclose(m["avalanche_times_s"], truth["avalanche_times_s"], atol=2.5 * frame_dt)
    series = pd.read_csv(out / m["angle_csv"])
    assert {"t_s", "left_deg", "right_deg", "angle_deg"} <= set(series.columns)
    assert len(series) == m["n_frames_measured"] == truth["n_frames"]
    # the angle against time follows the truth outside the avalanches
    true_t = np.asarray(truth["angle_vs_time"]["t_s"])
    true_a = np.interp(series["t_s"], true_t, truth["angle_vs_time"]["angle_deg"])
    calm = np.ones(len(series), bool)
    for t0 in truth["avalanche_times_s"]:
        calm &= ~((series["t_s"] > t0 - 0.6) & (series["t_s"] < t0 + 0.6)).to_numpy()
    assert np.median(np.abs(series["angle_deg"].to_numpy()[calm] - true_a[calm])) < 0.5
    assert m["settled_from_s"] < series["t_s"].iloc[-1] - 0.5
    assert (out / "angle_vs_time.png").is_file()


@pytest.mark.parametrize(
    "sample", [pytest.param(s, marks=pytest.mark.slow) if s.endswith("video") else s for s in SAMPLES]
)
def test_shipped_samples(sample, tmp_path):
    folder = ROOT / "videos" / sample
    m = analyze(folder, tmp_path / sample)
    truth = json.loads((folder / "truth.json").read_text())
    for key in ("angle_deg", "left_deg", "right_deg"):
        assert abs(m[key] - truth[key]) < 1.0
    assert sum(Path(p).stat().st_size for p in folder.iterdir()) < 1_000_000
    # the analyze stage writes nothing itself: it returns the files the driver wrote
    results = tmp_path / sample
    written = sorted(p.name for p in results.iterdir())
    result = get_kind("pile").stages().analyze(load_scene(folder), Detections.load(results / "detections.csv"), results)
    assert sorted(p.name for p in results.iterdir()) == written
    video = {"angle_vs_time.csv", "angle_vs_time.png"} if "angle_csv" in m else set()
    heap = {"annotated.png", "heap.jpg", "heap_profile.csv"}
    assert set(result.outputs) == heap | video and set(result.outputs) <= set(written)
    assert m["figures"] == result.fields["figures"] == [n for n in result.outputs if n.endswith(".png")]


def test_two_samples_shipped():
    kinds = {
        json.loads((ROOT / "videos" / s / "truth.json").read_text())["spec"]["media"].rsplit(".", 1)[1] for s in SAMPLES
    }
    assert len(SAMPLES) >= 2 and "mp4" in kinds and kinds & {"jpg", "png"}


@pytest.mark.parametrize(
    "preset, needle", [("empty", "no pile found"), ("two_piles", "two piles found"), ("cut", "cut by the left edge")]
)
def test_bad_scenes_fail_cleanly(cranberry, preset, needle, tmp_path):
    folder = tmp_path / preset
    proc = cranberry("render", "pile", "--out", str(folder), "--seed", "3", "--preset", preset)
    assert proc.returncode == 0, proc.stderr
    out = tmp_path / "out"
    proc = cranberry("analyze", str(folder), "--out", str(out), "--quiet")
    assert proc.returncode == 2, proc.stderr
    lines = [ln for ln in proc.stderr.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and needle in lines[0] and "pile.jpg" in lines[0], proc.stderr
    assert not (out / "measurement.json").exists()


@pytest.mark.slow
def test_fig6c(pile_photos, tmp_path):
    from pipeline._shared.plot import pyplot
    from pipeline.core.atomic import write_outputs
    from pipeline.kinds.pile import KIND
    from pipeline.kinds.pile.figures import paper_figures, plot_models, plot_scenes

    measurements = [m for m, _, _ in pile_photos.values()]
    paths = write_outputs(tmp_path, paper_figures(measurements))
    assert tuple(p.name for p in paths) == KIND.figure_files and all(p.stat().st_size > 10_000 for p in paths)
    # its parts draw on a given axes and return it (notebooks compose them)
    fig, ax = pyplot().subplots()
    assert plot_scenes(measurements, plot_models(ax)) is ax and len(ax.lines) >= 4
    pyplot().close(fig)


def test_scene_up_and_roi(cranberry, tmp_path):
    """A picture stored turned a quarter, with ``up`` saying so, measures the same; a tight roi cuts the pile."""
    import shutil

    import cv2

    folder = tmp_path / "turned"
    shutil.copytree(ROOT / "videos" / "pile-photo", folder)
    truth = json.loads((folder / "truth.json").read_text())
    img = cv2.imread(str(folder / "pile.jpg"))
    cv2.imwrite(str(folder / "turned.png"), np.ascontiguousarray(np.rot90(img, 1)))
    (folder / "scene.yaml").write_text("kind: pile\nmedia: turned.png\npx_per_m: 1100\nup: [-1, 0]\n")
    m = analyze(folder, tmp_path / "out")
    assert abs(m["angle_deg"] - truth["angle_deg"]) < 1.0
    assert m["roll_deg"] == pytest.approx(truth["roll_deg"], abs=0.2)
    (folder / "scene.yaml").write_text("kind: pile\nmedia: pile.jpg\npx_per_m: 1100\nroi: [0, 0, 300, 400]\n")
    proc = cranberry("analyze", str(folder), "--out", str(tmp_path / "out2"), "--quiet")
    assert proc.returncode == 2 and "cut by the right edge" in proc.stderr
    assert not (tmp_path / "out2" / "measurement.json").exists()


@pytest.mark.parametrize("n_tops", [4, 15])
def test_tangent_error_scales_with_the_berry_radius_and_widens_for_few_tops(n_tops):
    """Tops exactly on a line (no scatter of their own): the slope error is the floor TOP_SCATTER_R R over
    sqrt(S_uu), a known least scatter and so not widened; it doubles with the berries' radius in pixels (a fixed
    floor in pixels would not). Tops scattered well above the floor: their scatter is widened by Student's t over
    the normal quantile at n - 2 degrees of freedom, so few tops get a wider error than many."""
    from scipy import stats

    from pipeline._shared.numerics import huber_line
    from pipeline.kinds.pile.measure import TOP_SCATTER_R, tangent_line

    u = np.linspace(0.0, 200.0, 401)
    h = 100.0 - 0.6 * u
    tops = np.linspace(20, 380, n_tops).astype(int)
    outer = np.ones(u.size, bool)
    widen = stats.t.ppf(0.975, n_tops - 2) / stats.norm.ppf(0.975)
    sxx = float(np.sum((u[tops] - u[tops].mean()) ** 2))
    for radius in (6.0, 12.0):
        line = tangent_line(u, h, tops, outer, radius)
        assert line.slope == pytest.approx(-0.6)
        assert line.slope_err == pytest.approx(TOP_SCATTER_R * radius / np.sqrt(sxx), rel=1e-6)
    bumpy = h.copy()
    bumpy[tops] += np.where(np.arange(n_tops) % 2, 3.0, -3.0)  # +-3 px: 10 x the floor at R = 6 px
    scattered = tangent_line(u, bumpy, tops, outer, 6.0)
    unwidened = huber_line(u[tops], bumpy[tops], floor=0.0)
    assert scattered.slope_err >= widen * unwidened.slope_err * (1 - 1e-9)  # the tops' own scatter is widened


#: the outline's measured values, each with its ``_err`` (docs/scenes.md, pile keys)
OUTLINE_KEYS = ("height_px", "base_diameter_px", "radius_px", "height_m", "base_diameter_m")


def test_outline_values_have_errors_that_cover_the_truth(tmp_path):
    """Height, toe-to-toe width and berry radius of a fresh heap: each has its ``_err``, the rendered outline
    (truth.json) lies within 3 of them, and a stated scale error enters the lengths in metres once."""
    folder = render_preset(tmp_path / "heap", seed=24)
    truth = json.loads((folder / "truth.json").read_text())
    m = analyze(folder, tmp_path / "out")
    for key in OUTLINE_KEYS:
        assert m[f"{key}_err"] > 0, key
        assert abs(m[key] - truth[key]) < 3 * m[f"{key}_err"], (key, m[key], truth[key], m[f"{key}_err"])
    assert m["scale_rel_err"] == 0.0
    assert m["height_m_err"] == pytest.approx(m["height_px_err"] / truth["spec"]["px_per_m"])
    yaml = (folder / "scene.yaml").read_text()
    (folder / "scene.yaml").write_text(yaml + f"px_per_m_err: {0.02 * truth['spec']['px_per_m']}\n")
    s = analyze(folder, tmp_path / "out-scaled")
    assert s["scale_rel_err"] == pytest.approx(0.02)
    for key, px in (("height_m", "height_px"), ("base_diameter_m", "base_diameter_px")):
        assert s[f"{key}_err"] == pytest.approx(np.hypot(s[f"{px}_err"], 0.02 * s[px]) / truth["spec"]["px_per_m"])
    assert s["radius_px_err"] == m["radius_px_err"]  # pixels: no scale


def test_heap_joins_berries_touching_joined_ones_and_doubts_marginal_ones():
    """A toe berry set off the heap by a dark contact is joined, and so is a loose berry touching it (not
    the heap itself); a berry whose margin (gap less radius, :func:`_heap_region`) is within JOIN_DOUBT_PX of 0
    could have gone either way: the extent it adds or would add is the toe doubt (zero for clear cases)."""
    from pipeline.kinds.pile.detect import _heap_region

    yy, xx = np.mgrid[0:120, 0:300]
    weight = ((xx >= 100) & (xx < 200) & (yy >= 40) & (yy < 100)).astype(np.float32)  # the heap
    disc = lambda x, y: (xx - x) ** 2 + (yy - y) ** 2 <= 36  # noqa: E731 (a berry of radius 6 px)
    weight[disc(207, 92)] = 1.0  # a toe berry 1 px off the heap
    weight[disc(222, 92)] = 1.0  # a loose berry 2 px off that toe berry, 16 px off the heap
    heap, rest, doubt = _heap_region(weight)
    assert rest == [] and heap[92, 225] and doubt == 0.0
    for x, joined, marginal in ((238, True, False), (242, True, True), (243, False, True), (246, False, False)):
        w = weight.copy()
        w[disc(x, 92)] = 1.0
        heap, rest, doubt = _heap_region(w)
        assert heap[92, x] == joined and (rest == []) == joined, x
        assert (doubt > 0) == marginal, (x, doubt)


@pytest.mark.parametrize("suffix", [".png", ".jpg"])
def test_heap_joins_a_rendered_berry_closer_than_its_radius(suffix, tmp_path):
    """A shaded berry (r 6.5 px) whose gap to the heap is 5.8 px (less than its radius: joined, as the rendered
    outline in truth.json joins it) is part of the heap, one 8 px off is not: the mask widens a gap and shrinks
    a radius (JOIN_OFFSET_PX), which a margin taken on the mask as it stands missed (2.4 px instead of -0.7)."""
    import cv2

    from pipeline._shared.camera import CRANBERRY_RGB, draw_sphere, to_uint8
    from pipeline.kinds.pile.detect import segment

    r, big = 6.5, 60.0
    for gap, joined in ((5.8, True), (8.0, False)):
        img = np.ones((200, 320, 3), np.float32) * np.array([196.0, 202.0, 210.0], np.float32)
        draw_sphere(img, 120.0, 130.0, big, color=CRANBERRY_RGB)
        x = 120.0 + big + gap + r
        draw_sphere(img, x, 130.0, r, color=CRANBERRY_RGB)
        rgb = to_uint8(img, np.random.default_rng(1), 2.0)
        path = tmp_path / f"heap{suffix}"
        cv2.imwrite(str(path), cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
        heap, _, _ = segment(cv2.cvtColor(cv2.imread(str(path)), cv2.COLOR_BGR2RGB), path)
        assert heap[130, int(round(x))] == joined, gap


@pytest.mark.slow
def test_outline_height_and_width_are_not_biased_low(tmp_path):
    """The half level of the redness lies inside the berries' edge (EDGE_INSET_PX at the top; the toes' ends are
    measured: detect.toe_insets) and the 5-px smoothing lowers the summit by 1/R: corrected, the height and the
    toe-to-toe width of fresh heaps lie, in the median, within 0.25 px and within 2 width errors of the rendered
    outline (they were 0.47 and 1.0 px low on the floor seeds)."""
    import cv2

    from pipeline.kinds.pile.detect import profile_of
    from pipeline.kinds.pile.measure import measure_profile

    dh, dd, d_err = [], [], []
    for seed in range(101, 109):
        folder = render_preset(tmp_path / f"heap{seed}", seed=seed)
        truth = json.loads((folder / "truth.json").read_text())
        rgb = cv2.cvtColor(cv2.imread(str(folder / truth["spec"]["media"])), cv2.COLOR_BGR2RGB)
        p, _ = profile_of(rgb, folder)
        m = measure_profile(p.u, p.h, p.toe_inset)
        dh.append(m["H_px"] - truth["height_px"])
        dd.append(m["D_px"] - truth["base_diameter_px"])
        d_err.append(p.toe_inset_err)
    assert abs(np.median(dh)) < 0.25, dh
    # the toes' measured ends bracket the tone curve (encoded or linear light; this renderer composites in encoded
    # values, so the width is wide by about the toes' half difference, which its error holds): within 2 errors
    assert -0.25 < np.median(dd) < 2 * np.median(d_err), (dd, d_err)
