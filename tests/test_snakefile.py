"""The Snakefile: lint-clean, a validated config, every file a rule reads declared as a rule's output,
a parse that imports no stage module, and a scene's DAG holding only its kind's rules."""

import re
import shutil
import subprocess
import sys

import pytest
import yaml

from pipeline.simulation.simulate import point_folder
from tests.helpers import ROOT

pytestmark = pytest.mark.slow

#: modules the kinds' stages import; parsing the Snakefile (every snakemake call) must not pay for them
HEAVY = ("lmfit", "numba", "cv2", "matplotlib", "pandas", "trackpy", "av")


def snakemake(*args, cwd=ROOT, python_args=()):
    return subprocess.run(
        [sys.executable, *python_args, "-m", "snakemake", *args], cwd=cwd, capture_output=True, text=True, timeout=300
    )


def rule_blocks(text: str, rule: str) -> list[dict[str, str]]:
    """The ``input:``/``output:``/shell lines of every job of ``rule`` in a dry run's listing."""
    blocks = []
    for m in re.finditer(rf"^rule {rule}:\n((?:    .*\n)+)(Shell command: .*)?", text, re.M):
        fields = dict(re.findall(r"^    (\w+): (.*)$", m.group(1), re.M))
        blocks.append({**fields, "shell": m.group(2) or ""})
    return blocks


def job_counts(text: str) -> dict[str, int]:
    """Parse the 'Job stats' table of a dry run."""
    block = text.split("Job stats:")[1]
    return {
        m.group(1): int(m.group(2)) for m in re.finditer(r"^(\w+)\s+(\d+)\s*$", block, re.M) if m.group(1) != "total"
    }


def test_lint_is_clean():
    proc = snakemake("--lint")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "Congratulations" in proc.stdout + proc.stderr


def test_rise_dag_has_only_rise_rules(rise_scenes, tmp_path):
    scenes = tmp_path / "scenes"
    shutil.copytree(rise_scenes["default"], scenes / "my rise")  # a name with a space
    proc = snakemake("-n", "--cores", "1", "--config", f"scenes_dir={scenes}", f"results_dir={tmp_path / 'res'}")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    jobs = job_counts(proc.stdout)
    assert jobs == {"track": 1, "analyze": 1, "summary": 1, "figures_rise": 1, "report": 1, "all": 1}


BAD_SCENE_YAML = {
    "typo": "kind: rsie\nmedia: rise.mp4\npx_per_m: 2000\n",
    "listkind": "kind: [rise]\nmedia: rise.mp4\npx_per_m: 2000\n",
    "bomb": "a: &a [x, x, x, x, x, x, x, x, x]\nb: &b [*a, *a, *a, *a, *a, *a, *a, *a]\nc: [*b, *b, *b, *b, *b]\nkind: rise\n",
    "a{b}": "kind: rise\nmedia: rise.mp4\npx_per_m: 2000\n",
    "rise-" + "0" * 20: "kind: rise\nmedia: rise.mp4\npx_per_m: 2000\n",  # Snakemake's runaway-wildcard check
    "r" * 252: "kind: rise\nmedia: rise.mp4\npx_per_m: 2000\n",  # its logs' names would pass 255 bytes
    "braced-media": "kind: rise\nmedia: rise{1}.mp4\npx_per_m: 2000\n",
}


def test_bad_scenes_are_listed_and_the_rest_still_runs(rise_scenes, tmp_path):
    """An unknown kind, a list as kind, a YAML alias bomb, folder names Snakemake refuses (braces, a repeated
    ending, too long) and braces in the media's name: the parse goes on, each named; a good scene with a
    braced file beside its media (a student's notes) still runs."""
    scenes = tmp_path / "scenes"
    shutil.copytree(rise_scenes["default"], scenes / "good")
    shutil.copytree(rise_scenes["default"], scenes / "good-notes")
    (scenes / "good-notes" / "notes{1}.txt").write_text("x")
    for name, text in BAD_SCENE_YAML.items():
        (scenes / name).mkdir()
        (scenes / name / "scene.yaml").write_text(text)
    proc = snakemake("-n", "--cores", "1", "--config", f"scenes_dir={scenes}", f"results_dir={tmp_path / 'res'}")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert job_counts(proc.stdout) == {"track": 2, "analyze": 2, "summary": 1, "figures_rise": 1, "report": 1, "all": 1}
    said = [ln for ln in proc.stderr.splitlines() if " left out: " in ln]
    assert sorted(ln.split(str(scenes) + "/")[1].split(" left out")[0] for ln in said) == sorted(BAD_SCENE_YAML)
    assert any("kind 'rsie' is not one of" in ln for ln in said)
    assert any("braces in the file name 'rise{1}.mp4'" in ln for ln in said)
    assert any("repeated 20 times or more" in ln for ln in said)


def shipped_config() -> dict:
    """config/config.yaml and config/sweep.yaml merged, as the Snakefile loads them."""
    return {
        k: v
        for name in ("config.yaml", "sweep.yaml")
        for k, v in yaml.safe_load((ROOT / "config" / name).read_text()).items()
    }


def test_the_snakefile_refuses_a_bad_config_naming_the_key(tmp_path):
    (tmp_path / "bad.yaml").write_text("cluster: {sweep: {A: [-1.0, 1.0], bond: [3.0]}}\n")
    proc = snakemake("-n", "--configfile", str(tmp_path / "bad.yaml"))
    text = proc.stdout + proc.stderr
    assert proc.returncode != 0
    assert "Error validating config file" in text and "-1.0 is less than or equal to the minimum of 0" in text
    assert "On instance['cluster']['sweep']['A'][0]" in text


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda c: c.update(results_dri="x"), "'results_dri' was unexpected"),
        (lambda c: c.update(results_dir=3), "3 is not of type 'string'"),
        (lambda c: c["cluster"]["sweep"].pop("bond"), "'bond' is a required property"),
        (lambda c: c["cluster"]["sweep"].update(A=[]), "should be non-empty"),
        (lambda c: c["cluster"]["sweep"].update(A=[1.0, 1.0]), "has non-unique elements"),
        (
            lambda c: c["sweep"]["boom"].append({"name": "half", "radius": 30.0, "final": 15.0}),
            "'shrink_time' is a dependency",
        ),
    ],
    ids=("unknown key", "wrong type", "missing key", "empty grid", "repeated point", "half a shrink"),
)
def test_the_schema_refuses(change, message):
    from snakemake.exceptions import WorkflowError
    from snakemake.utils import validate

    validate(shipped_config(), str(ROOT / "config" / "schema.yaml"))  # the shipped settings pass
    config = shipped_config()
    change(config)
    with pytest.raises(WorkflowError, match=re.escape(message)):
        validate(config, str(ROOT / "config" / "schema.yaml"))


@pytest.fixture(scope="module")
def cluster_dry_run(tmp_path_factory):
    """A dry run of the default target on the cluster sample alone, with the interpreter's import times."""
    tmp = tmp_path_factory.mktemp("cluster_dag")
    shutil.copytree(ROOT / "videos" / "cluster-sample", tmp / "scenes" / "cluster-sample")
    proc = snakemake(
        "-n",
        "--cores",
        "1",
        "--config",
        f"scenes_dir={tmp / 'scenes'}",
        f"results_dir={tmp / 'res'}",
        python_args=("-X", "importtime"),
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return proc, tmp / "res" / "cluster-sample"


def test_cluster_dag_runs_the_config_grid_from_declared_files(cluster_dry_run):
    proc, res = cluster_dry_run
    grid = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())["cluster"]["sweep"]
    jobs = job_counts(proc.stdout)
    assert jobs == {
        "track_cluster": 1,
        "kernels": 1,
        "cluster_simulate": len(grid["A"]),  # a row of the grid per job
        "cluster_sweep": 1,
        "analyze": 1,
        "summary": 1,
        "figures_cluster": 1,
        "figures_aggregation": 1,
        "report": 1,
        "all": 1,
    }
    sim = [f"{res}/sim/init.csv", f"{res}/sim/args.txt"]
    (track,) = rule_blocks(proc.stdout, "track_cluster")
    assert all(f in track["output"].split(", ") for f in sim)
    (kernels,) = rule_blocks(proc.stdout, "kernels")  # compiled once, before every job that simulates
    points = rule_blocks(proc.stdout, "cluster_simulate")
    for job in points:  # the track step's files are the runs' declared inputs, passed as such
        assert job["input"].split(", ") == [*sim, kernels["output"]]
        assert "$(" not in job["shell"] and f"--options-file {res}/sim/args.txt" in job["shell"]
    ran = set()
    for job in points:  # each row's points, and each point's files where analyze and the collection read them
        a, bonds = re.search(r"--A (\S+) --bond ([\d. ]+?) --grid", job["shell"]).groups()
        row = {(float(a), float(b)) for b in bonds.split()}
        folders = {f"{res}/sweep/{point_folder(*p)}/{name}" for p in row for name in ("run.json", "trajectory.npz")}
        assert set(job["output"].split(", ")) == folders
        ran |= row
    assert ran == {(a, b) for a in grid["A"] for b in grid["bond"]}
    (figures,) = rule_blocks(proc.stdout, "figures_aggregation")
    assert figures["input"] == kernels["output"]
    (analyze,) = rule_blocks(proc.stdout, "analyze")  # it reads the sweep's table and every trajectory
    assert f"{res}/sweep/sweep.csv" in analyze["input"] and analyze["input"].count("/trajectory.npz") == len(ran)


def imported_by_the_project(importtime: str) -> set[str]:
    """The modules that ``-X importtime`` output shows imported under a pipeline/models module.

    Each line is printed after its children, indented by depth: a module's importer is the next line
    below it with a smaller indent. Snakemake's own start-up (its plugins may import pandas) is not counted.
    """
    rows = []
    for line in importtime.splitlines():
        if line.startswith("import time:") and "|" in line:
            name = line.rsplit("|", 1)[1]
            rows.append((len(name) - len(name.lstrip()), name.strip()))
    out = set()
    for i, (depth, name) in enumerate(rows):
        d = depth
        for depth_j, importer in rows[i + 1 :]:
            if depth_j < d:
                if importer.split(".")[0] in ("pipeline", "models"):
                    out.add(name)
                    break
                d = depth_j
    return out


def test_parsing_the_snakefile_imports_no_stage_module(cluster_dry_run):
    proc, _ = cluster_dry_run
    imported = imported_by_the_project(proc.stderr)
    assert "pipeline.core.kind" in imported  # the registry is read (the attribution sees the project's imports)
    heavy = sorted(m for m in imported if m.split(".")[0] in HEAVY)
    assert not heavy, heavy


def test_the_config_grid_is_the_grid_of_a_standalone_analyze():
    from pipeline.kinds.cluster.fit import DEFAULT_SWEEP_A, DEFAULT_SWEEP_BOND

    grid = shipped_config()["cluster"]["sweep"]
    assert (tuple(grid["A"]), tuple(grid["bond"])) == (DEFAULT_SWEEP_A, DEFAULT_SWEEP_BOND)


def test_the_fit_takes_its_grid_from_the_collected_sweep(tmp_path):
    from pipeline.kinds.cluster.fit import DEFAULT_SWEEP_A, DEFAULT_SWEEP_BOND, sweep_grid

    assert sweep_grid(tmp_path) == [(a, b, None) for a in DEFAULT_SWEEP_A for b in DEFAULT_SWEEP_BOND]
    (tmp_path / "sweep").mkdir()
    (tmp_path / "sweep" / "sweep.csv").write_text("point,n,A,bond\nA0.1_Bo2,5,0.1,2.0\nA0.5335_Bo3,5,0.5335,3.0\n")
    assert sweep_grid(tmp_path) == [
        (0.1, 2.0, tmp_path / "sweep" / "A0.1_Bo2" / "trajectory.npz"),
        (0.5335, 3.0, tmp_path / "sweep" / "A0.5335_Bo3" / "trajectory.npz"),
    ]


def test_simulate_reads_the_track_steps_options_file(tmp_path):
    from pipeline.cli import build_parser

    (tmp_path / "args.txt").write_text("--boom-radius 12.5 --t-end 3.0 --B 10.0 --no-progress\n")
    args = build_parser("simulate").parse_args(
        ["simulate", "--options-file", str(tmp_path / "args.txt"), "--A", "0.5335", "--t-end", "1.5"]
    )
    assert (args.boom_radius, args.t_end, args.B, args.quiet, args.A) == (12.5, 1.5, 10.0, True, [0.5335])


def test_the_import_attribution_counts_the_project_not_snakemakes_plugins():
    sample = (
        "import time:       100 |        100 |       lmfit.minimizer\n"
        "import time:       100 |        200 |     lmfit\n"
        "import time:       100 |        300 |   pipeline.kinds.cluster.fit\n"
        "import time:       100 |        100 |     pandas\n"
        "import time:       100 |        200 |   snakemake_executor_plugin_slurm\n"
    )
    assert imported_by_the_project(sample) == {"lmfit", "lmfit.minimizer"}


def test_an_edited_lens_file_reruns_the_scenes_that_use_it(tmp_path):
    """The lens file of ``camera: ../phone.yaml`` (outside the scene folder) is an input of the scene's jobs."""
    import os
    import time

    scenes, res = tmp_path / "scenes", tmp_path / "res"
    for name, camera in (("with-lens", "camera: ../phone.yaml\n"), ("without", "")):
        (scenes / name).mkdir(parents=True)
        (scenes / name / "scene.yaml").write_text(f"kind: rise\nmedia: rise.mp4\npx_per_m: 2000\n{camera}")
        (scenes / name / "rise.mp4").write_bytes(b"\0")
    (scenes / "phone.yaml").write_text("lens: {}\n")
    old = time.time() - 100
    for p in [scenes / "phone.yaml", *scenes.glob("*/*")]:
        os.utime(p, (old, old))
    targets = []
    for name in ("with-lens", "without"):
        (res / name).mkdir(parents=True)
        for f in ("detections.csv", "detections.json"):
            (res / name / f).write_text("")
            targets.append(str(res / name / f))
    config = ("--config", f"scenes_dir={scenes}", f"results_dir={res}")
    proc = snakemake("-n", "--cores", "1", *targets, *config)
    assert proc.returncode == 0 and "Nothing to be done" in proc.stdout + proc.stderr, proc.stdout + proc.stderr
    (scenes / "phone.yaml").write_text("lens: {fx: 1}\n")  # edited now: newer than the detections
    proc = snakemake("-n", "--cores", "1", *targets, *config)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    blocks = rule_blocks(proc.stdout, "track")
    assert len(blocks) == 1 and "with-lens" in blocks[0]["output"], proc.stdout
    assert str(scenes / "with-lens" / ".." / "phone.yaml") in blocks[0]["input"].split(", ")
    # deleted (after the scene's detections, made again since the edit): the scene runs again, to fail naming it,
    # without Snakemake's record of the inputs (a missing input file would stop the whole workflow instead)
    for f in ("detections.csv", "detections.json"):
        os.utime(res / "with-lens" / f, (old + 50, old + 50))
    os.utime(scenes / "phone.yaml", (old, old))
    (scenes / "phone.yaml").unlink()
    proc = snakemake("-n", "--cores", "1", *targets, *config, "--rerun-triggers", "mtime")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    blocks = rule_blocks(proc.stdout, "track")
    assert len(blocks) == 1 and "with-lens" in blocks[0]["output"], proc.stdout


def test_a_run_that_left_a_scene_out_says_so_and_exits_1(tmp_path):
    """A scene the workflow cannot run (kind 'rsie') is no failed job: the run finishes, the summary and the
    report are written, and the exit status still says the section is not whole (1), naming the scene."""
    scenes = tmp_path / "scenes"
    (scenes / "typo").mkdir(parents=True)
    (scenes / "typo" / "scene.yaml").write_text(BAD_SCENE_YAML["typo"])
    res = tmp_path / "res"
    proc = snakemake("--cores", "1", "--config", f"scenes_dir={scenes}", f"results_dir={res}")
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert (res / "summary.csv").is_file() and "typo" in (res / "report.html").read_text()
    last = [ln for ln in proc.stderr.splitlines() if "left out, listed in the report" in ln]
    assert len(last) == 1 and "typo: kind 'rsie' is not one of" in last[0]
    dry = snakemake("-n", "--cores", "1", "--config", f"scenes_dir={scenes}", f"results_dir={res}")
    assert dry.returncode == 0, dry.stdout + dry.stderr
