"""A lab section with broken scenes: every good one measured, summary and report rebuilt, each failure named."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time

import pandas as pd
import pytest

from pipeline.core.section import scene_failure, section_state
from tests.helpers import ROOT


def _scene(root, name, kind="rise"):
    folder = root / name
    folder.mkdir(parents=True)
    (folder / "scene.yaml").write_text(f"kind: {kind}\nmedia: rise.mp4\npx_per_m: 2000\n")
    (folder / "rise.mp4").write_bytes(b"\0")
    return folder


def test_section_state_tells_current_from_failed_and_stale(tmp_path):
    scenes, res = tmp_path / "scenes", tmp_path / "res"
    for name in ("good", "failed-now", "never", "typo", "a{b}", "crashed", "r-" + "ab" * 20):
        _scene(scenes, name, "rsie" if name == "typo" else "rise")
    old = time.time() - 100
    for name in ("good", "failed-now"):
        (res / name).mkdir(parents=True)
        (res / name / "measurement.json").write_text("{}")
        os.utime(res / name / "measurement.json", (old + 50, old + 50))
    for p in (scenes / "good").iterdir():
        os.utime(p, (old, old))
    log = res / "logs" / "track" / "failed-now.log"
    log.parent.mkdir(parents=True)
    log.write_text("cranberry track: error: videos/failed-now/rise.mp4: not a readable video\n")
    crash = res / "logs" / "analyze" / "crashed.log"
    crash.parent.mkdir(parents=True)
    crash.write_text('Traceback (most recent call last):\n  File "x.py", line 1\nValueError: the model made NaN\n')
    current, failed = section_state(res, scenes)
    assert current == [res / "good" / "measurement.json"]
    assert "not a readable video" in failed["failed-now"] and str(log) in failed["failed-now"]  # stale result hidden
    assert "'kind' must be one of" in failed["typo"]
    assert failed["never"] == "not run"
    assert failed["a{b}"].startswith("braces in the folder name")  # the workflow cannot run it: why, not "not run"
    assert (
        failed["crashed"].startswith("crashed (ValueError: the model made NaN): a bug")
        and str(crash) in failed["crashed"]
    )
    assert "repeated 20 times" in failed["r-" + "ab" * 20]
    assert scene_failure(res, scenes, "good") is None


@pytest.mark.slow
def test_one_broken_scene_does_not_stop_the_section(tmp_path):
    scenes, res = tmp_path / "scenes", tmp_path / "res"
    shutil.copytree(ROOT / "videos" / "rise-120fps", scenes / "good")
    (scenes / "broken").mkdir()
    (scenes / "broken" / "rise.mp4").write_text("a text file named .mp4\n")
    (scenes / "broken" / "scene.yaml").write_text("kind: rise\nmedia: rise.mp4\npx_per_m: 2000\n")
    proc = subprocess.run(
        [sys.executable, "-m", "snakemake", "--cores", "2", "--config", f"scenes_dir={scenes}", f"results_dir={res}"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode != 0  # the run says that a scene failed ...
    out = proc.stdout + proc.stderr
    assert "cranberry section: broken: cranberry track: error:" in out and "not a readable video" in out
    summary = pd.read_csv(res / "summary.csv")  # ... and the section is finished all the same
    assert set(summary["scene"]) == {"good"}
    html = (res / "report.html").read_text()
    assert "Scenes without a measurement" in html and "not a readable video" in html and "track/broken.log" in html


LENS = (
    "lens: {width: 320, height: 640, fx: 600.0, fy: 600.0, cx: 160.0, cy: 320.0, dist: [0, 0, 0, 0, 0], "
    "rms_px: 0.1, views: 12}\n"
)


def _lens_section(tmp_path):
    """Two measured scenes, one naming ``camera: ../phone.yaml``, everything older than the measurements."""
    scenes, res = tmp_path / "scenes", tmp_path / "res"
    for name in ("with-lens", "without"):
        folder = _scene(scenes, name)
        if name == "with-lens":
            with open(folder / "scene.yaml", "a") as f:
                f.write("camera: ../phone.yaml\n")
    (scenes / "phone.yaml").write_text(LENS)
    old = time.time() - 100
    for p in [scenes / "phone.yaml", *scenes.glob("*/*")]:
        os.utime(p, (old, old))
    for name in ("with-lens", "without"):
        (res / name).mkdir(parents=True)
        (res / name / "measurement.json").write_text("{}")
        os.utime(res / name / "measurement.json", (old + 50, old + 50))
    assert scene_failure(res, scenes, "with-lens") is None
    return scenes, res


def test_an_edited_lens_file_makes_its_scenes_measurements_stale(tmp_path):
    """``camera: ../phone.yaml`` lies outside the scene folder; editing it outdates the scenes that name it."""
    scenes, res = _lens_section(tmp_path)
    (scenes / "phone.yaml").write_text(LENS.replace("views: 12", "views: 13"))  # edited after the measurements
    assert "lens file" in scene_failure(res, scenes, "with-lens")
    assert scene_failure(res, scenes, "without") is None


def test_a_deleted_lens_file_makes_its_scenes_measurements_not_current(tmp_path):
    """Deleted after the measurement: the scenes naming it have none, their reason names the missing file."""
    scenes, res = _lens_section(tmp_path)
    (scenes / "phone.yaml").unlink()
    why = scene_failure(res, scenes, "with-lens")
    assert "phone.yaml" in why and "lens file does not exist" in why and len(why.splitlines()) == 1
    current, failed = section_state(res, scenes)
    assert current == [res / "without" / "measurement.json"] and set(failed) == {"with-lens"}
