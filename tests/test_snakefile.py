"""The Snakefile: lint-clean, and a scene's DAG holds only its kind's rules."""

import re
import shutil
import subprocess
import sys

import pytest

from tests.helpers import ROOT

pytestmark = pytest.mark.slow


def snakemake(*args, cwd=ROOT):
    return subprocess.run([sys.executable, "-m", "snakemake", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=300)


def job_counts(text: str) -> dict[str, int]:
    """Parse the 'Job stats' table of a dry run."""
    block = text.split("Job stats:")[1]
    return {m.group(1): int(m.group(2)) for m in re.finditer(r"^(\w+)\s+(\d+)\s*$", block, re.M)
            if m.group(1) != "total"}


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
