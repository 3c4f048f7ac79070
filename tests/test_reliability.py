"""Reliability: interrupted runs resume to identical results, concurrent runs do not corrupt each other,
and hostile scene.yaml files are refused with a one-line message."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pipeline.core.errors import CranberryError
from pipeline.core.scene import load_scene
from tests.helpers import ROOT, run_process

SAMPLE = ROOT / "videos" / "rise-120fps"


def make_workdir(path: Path) -> Path:
    """A Snakemake working directory of its own (its .snakemake/ lock and metadata stay in ``path``)."""
    shutil.copytree(ROOT / "config", path / "config")
    (path / "scenes").mkdir()
    shutil.copytree(SAMPLE, path / "scenes" / "tank ü")  # a space and a non-ASCII letter in the name
    return path


@pytest.fixture
def workdir(tmp_path):
    return make_workdir(tmp_path)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """Two simultaneous runs on one results folder: the second is refused by Snakemake's lock and the
    first finishes cleanly; its outputs are the reference of the interrupted runs."""
    wd = make_workdir(tmp_path_factory.mktemp("clean"))
    procs = [
        subprocess.Popen(
            snakemake_cmd(wd, "res"), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env()
        )
        for _ in range(2)
    ]
    outs = [p.communicate(timeout=300)[0] for p in procs]
    return {"workdir": wd, "codes": [p.returncode for p in procs], "outs": outs, "scene": wd / "res" / "tank ü"}


def snakemake_cmd(workdir: Path, results: str) -> list[str]:
    target = f"{workdir / results}/tank ü/measurement.json"
    return [
        sys.executable,
        "-m",
        "snakemake",
        "-s",
        str(ROOT / "Snakefile"),
        "-d",
        str(workdir),
        "--profile",
        str(ROOT / "profiles" / "default"),
        "--cores",
        "1",
        "--config",
        f"scenes_dir={workdir / 'scenes'}",
        f"results_dir={workdir / results}",
        "--",
        target,
    ]


def env():
    return dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))


def run(workdir, results):
    return subprocess.run(snakemake_cmd(workdir, results), capture_output=True, text=True, timeout=300, env=env())


def measurement(path: Path) -> dict:
    m = json.loads(path.read_text())
    m.pop("runtime_s")
    return m


def check_no_corrupt_files(results: Path) -> None:
    """Every output that exists parses completely (JSON, CSV)."""
    for path in results.rglob("*.json"):
        json.loads(path.read_text())
    for path in results.rglob("*.csv"):
        if not path.name.startswith("."):
            pd.read_csv(path)


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGKILL], ids=["sigint", "kill"])
def test_interrupted_run_resumes_to_identical_results(workdir, reference, sig):
    proc = subprocess.Popen(
        snakemake_cmd(workdir, "res"),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env=env(),
        start_new_session=True,
    )
    log = workdir / "res" / "logs" / "track" / "tank ü.log"
    deadline = time.monotonic() + 120
    while not (log.is_file() and log.stat().st_size > 0) and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    time.sleep(0.5)  # tracking is under way
    os.killpg(proc.pid, sig)
    proc.wait(timeout=60)
    check_no_corrupt_files(workdir / "res")
    assert not (workdir / "res" / "tank ü" / "measurement.json").exists()

    again = run(workdir, "res")
    if sig == signal.SIGKILL and "cannot be locked" in again.stdout + again.stderr:
        # a killed Snakemake leaves its lock: the documented recovery is --unlock, then the same command
        assert (
            subprocess.run(
                snakemake_cmd(workdir, "res")[:-2] + ["--unlock"], capture_output=True, env=env(), timeout=120
            ).returncode
            == 0
        )
        again = run(workdir, "res")
    assert again.returncode == 0, again.stderr[-3000:]
    assert measurement(workdir / "res" / "tank ü" / "measurement.json") == measurement(
        reference["scene"] / "measurement.json"
    )
    pd.testing.assert_frame_equal(
        pd.read_csv(workdir / "res" / "tank ü" / "track.csv"), pd.read_csv(reference["scene"] / "track.csv")
    )
    check_no_corrupt_files(workdir / "res")


@pytest.mark.slow
def test_two_runs_on_one_results_folder(reference):
    codes, outs = reference["codes"], reference["outs"]
    assert 0 in codes, outs
    for code, out in zip(codes, outs):
        if code != 0:
            assert "cannot be locked" in out, out[-2000:]
    check_no_corrupt_files(reference["workdir"] / "res")
    assert run(reference["workdir"], "res").returncode == 0  # nothing left to do, nothing broken
    assert json.loads((reference["scene"] / "measurement.json").read_text())["kind"] == "rise"


# --- hostile scene.yaml ------------------------------------------------------------------------------


@pytest.fixture
def scene(tmp_path):
    folder = tmp_path / "bog scene"
    folder.mkdir()
    shutil.copy(SAMPLE / "rise.mp4", folder / "rise.mp4")
    return folder


def refused(folder: Path, text: str | bytes, match: str) -> None:
    path = folder / "scene.yaml"
    path.write_bytes(text if isinstance(text, bytes) else text.encode("utf-8"))
    with pytest.raises(CranberryError, match=match) as info:
        load_scene(folder)
    assert "\n" not in str(info.value) and "scene.yaml" in str(info.value)


HUGE = "1" + "0" * 400


@pytest.mark.parametrize(
    "text, match",
    [
        ("kind: rise\nmedia: !include rise.mp4\npx_per_m: 2000\n", "invalid YAML"),  # unknown tag
        ("kind: rise\nmedia: !!binary cmlzZS5tcDQ=\npx_per_m: 2000\n", "'media' must be a file name"),
        ("kind: rise\nmedia: rise.mp4\npx_per_m: 2020-01-01\n", "'px_per_m' must be a number"),  # a timestamp
        (f"kind: rise\nmedia: rise.mp4\npx_per_m: {HUGE}\n", "'px_per_m'.*outside"),  # int beyond float
        ("kind: rise\nmedia: rise.mp4\npx_per_m: 1e400\n", "'px_per_m' = inf is outside"),  # YAML 1.2 float
        ("kind: rise\nmedia: rise.mp4\npx_per_m: !!float 1e999x\n", "invalid YAML"),  # the constructor fails
        pytest.param("[" * 30000, "invalid YAML", marks=pytest.mark.slow),  # deep nesting
        (f"kind: rise\nmedia: rise.mp4\npx_per_m: 2000\nroi: [0, 0, {HUGE}, 10]\n", "roi"),
        (f"kind: rise\nmedia: rise.mp4\npx_per_m: 2000\nstudent: {{v_T_m_s: {HUGE}}}\n", "student.v_T_m_s"),
        ("kind: rise\nmedia: /etc/passwd\npx_per_m: 2000\n", "inside the scene folder"),
        ("kind: rise\nmedia: sub/../../rise.mp4\npx_per_m: 2000\n", "inside the scene folder"),
        ("kind: rise\nmedia: .\npx_per_m: 2000\n", "does not exist"),
        ("kind: rise\nmedia: rise.mp4\npx_per_m: 2000\n" + "x: 1\n" * 20000, "larger than"),
        ("kind: rise\nmedia: rise.mp4\npx_per_m: 2000\nstudent: &a [*a]\n", "aliases .* are not accepted"),
        (
            "a: &a [x, x, x, x, x, x, x, x]\nb: &b [*a, *a, *a, *a, *a, *a, *a, *a]\nc: &c [*b, *b, *b, *b, *b, *b]\n"
            "d: [*c, *c, *c, *c, *c, *c, *c, *c]\n",
            "aliases .* are not accepted",
        ),  # alias bomb
        ("kind: [rise]\nmedia: rise.mp4\npx_per_m: 2000\n", "'kind' must be one of .* got \\['rise'\\]"),
        (
            "kind: rise\nmedia: rise.mp4\npx_per_m: 2000\nrefrence: 1\n",
            "unknown key 'refrence' .did you mean 'reference'",
        ),
        ("kind: rise\nmedia: rise.mp4\npx_per_m: 2000\ncranberry: {radius: 0.01}\n", "did you mean 'radius_m'"),
        ("kind: rise\nmedia: rise.mp4\npx_per_m: " + "9" * 4000 + "\n", "'px_per_m' = 9{50,60}\\.\\.\\. is outside"),
        ("\ufeffkind: rise\nmedia: rise.mp4\npx_per_m: 2000\nwater: {temperature_c: nan}\n", "temperature_c"),
        ("kind: rise\nmedia: rise.mp4\npx_per_m: 2000\n".encode("utf-16"), "not UTF-8|invalid YAML"),
        (b"kind: rise\x00\nmedia: rise.mp4\n", "invalid YAML"),
    ],
    ids=lambda v: ascii(v[:24]),
)
def test_hostile_scene_yaml_is_refused(scene, text, match):
    refused(scene, text, match)


def test_yaml_1_2_floats_are_numbers(scene):
    """``2e3`` is 2000 (YAML 1.2), not the string '2e3' (PyYAML's YAML 1.1)."""
    (scene / "scene.yaml").write_text("kind: rise\nmedia: rise.mp4\npx_per_m: 2e3\nwater: {temperature_c: 1.5E1}\n")
    loaded = load_scene(scene)
    assert loaded.px_per_m == 2000.0 and loaded.water_temperature_c == 15.0


def test_media_symlink_leaving_the_folder_is_refused(scene, tmp_path):
    outside = tmp_path / "outside.mp4"
    shutil.copy(SAMPLE / "rise.mp4", outside)
    (scene / "link.mp4").symlink_to(outside)
    refused(scene, "kind: rise\nmedia: link.mp4\npx_per_m: 2000\n", "leaves the scene folder")


@pytest.mark.slow
def test_unicode_and_spaces_in_names_work_end_to_end(tmp_path):
    folder = tmp_path / "bóg 🍒 scène 1"
    folder.mkdir()
    shutil.copy(SAMPLE / "rise.mp4", folder / "vidéo de la baie.mp4")
    (folder / "scene.yaml").write_text(
        'kind: rise\nmedia: vidéo de la baie.mp4\npx_per_m: 2000.0\ncranberry: {id: "baie n°7 🍒"}\n', encoding="utf-8"
    )
    out = tmp_path / "résultats" / folder.name
    proc = run_process("analyze", str(folder), "--out", str(out), "--quiet")  # the names pass through argv
    assert proc.returncode == 0, proc.stderr
    m = json.loads((out / "measurement.json").read_text(encoding="utf-8"))
    assert m["scene"] == "bóg 🍒 scène 1" and m["v_T_m_s"] > 0


@pytest.mark.slow
@settings(max_examples=200, deadline=None)
@given(
    text=st.one_of(
        st.text(max_size=200),
        st.lists(
            st.sampled_from(
                [
                    "kind: rise",
                    "media: rise.mp4",
                    "px_per_m: 2000",
                    "px_per_m: -0",
                    "roi: [1, 2]",
                    "up: [0, 0]",
                    "student: {a: 1}",
                    "student: [1]",
                    "- x",
                    "? k",
                    "&a x",
                    "*a",
                    "!!str 5",
                    "!!float 1e999",
                    "!foo bar",
                    "{",
                    "'",
                    "reference: {a: [0, 0], b: [0, 0]}",
                    "cranberry: {radius_m: 1e-300}",
                    "water: {temperature_c: 1e18}",
                    "kind: " + HUGE,
                ]
            ),
            max_size=8,
        ).map("\n".join),
    )
)
def test_loader_fuzz_raw_text(tmp_path_factory, text):
    """Arbitrary scene.yaml text: a Scene or a one-line CranberryError, never another exception."""
    folder = tmp_path_factory.mktemp("rawfuzz")
    (folder / "rise.mp4").write_bytes(b"x")
    (folder / "scene.yaml").write_text(text, encoding="utf-8")
    try:
        load_scene(folder)
    except CranberryError as exc:
        assert "\n" not in str(exc)
