"""Shared fixtures: synthetic scenes rendered once per session, and ``cranberry`` run in this process."""

from __future__ import annotations

import sys
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import pytest

import pipeline  # noqa: F401  (first: numba's cache keyed by the kernels' sources, pipeline/kernel_cache.py)


@dataclass
class CliResult:
    """What a ``cranberry`` run left: exit status and captured output (as ``subprocess.CompletedProcess``)."""

    returncode: int
    stdout: str
    stderr: str


def _warning_to_stderr(message, category, filename, lineno, file=None, line=None):
    sys.stderr.write(warnings.formatwarning(message, category, filename, lineno, line))


@pytest.fixture
def cranberry(capfd, monkeypatch):
    """``cranberry(*args, cwd=None) -> CliResult``: ``pipeline.cli.main(args)`` in this process.

    Output is captured at the file-descriptor level (capfd), so it holds what a separate process would
    print, libraries' C code included. Warnings reach stderr under the interpreter's default filters, as
    in a fresh process (pytest would otherwise record them). ``main``'s global warning format is undone
    at teardown. An argparse error (``SystemExit``) becomes its exit status.
    """
    from pipeline.cli import main

    monkeypatch.setattr(warnings, "formatwarning", warnings.formatwarning)

    def run(*args, cwd: Path | None = None) -> CliResult:
        if cwd is not None:
            monkeypatch.chdir(cwd)
        capfd.readouterr()  # only this run's output
        with warnings.catch_warnings():
            warnings.resetwarnings()
            warnings.simplefilter("default")
            for category in (DeprecationWarning, PendingDeprecationWarning, ImportWarning, ResourceWarning):
                warnings.simplefilter("ignore", category)
            warnings.showwarning = _warning_to_stderr
            try:
                code = main([str(a) for a in args])
            except SystemExit as exc:
                code = exc.code if isinstance(exc.code, int) else 1
        out, err = capfd.readouterr()
        return CliResult(code, out, err)

    return run


@pytest.fixture(autouse=True)
def _close_figures():
    """Close the pyplot figures a test leaves open (figure tests inspect theirs): pyplot warns on stderr beyond
    20 open figures, and an in-process ``cranberry`` run after them would print that warning."""
    yield
    if "matplotlib.pyplot" in sys.modules:
        sys.modules["matplotlib.pyplot"].close("all")


class _RiseScenes(Mapping):
    """Preset name -> scene folder, each rendered (seed 100 + its index in PRESETS) when first asked for."""

    def __init__(self, root: Path):
        from pipeline.kinds.rise.synth import PRESETS

        self._root, self._presets, self._folders = root, list(PRESETS), {}

    def __getitem__(self, name: str) -> Path:
        from pipeline.kinds.rise.synth import render_preset

        if name not in self._presets:
            raise KeyError(name)
        if name not in self._folders:
            seed = 100 + self._presets.index(name)
            self._folders[name] = render_preset(self._root / name, seed=seed, preset=name)
        return self._folders[name]

    def __iter__(self):
        return iter(self._presets)

    def __len__(self) -> int:
        return len(self._presets)


@pytest.fixture(scope="session")
def rise_scenes(tmp_path_factory):
    """Every rise preset rendered once (seeded), keyed by preset name; a test asking for one renders only that."""
    return _RiseScenes(tmp_path_factory.mktemp("rise"))


#: test modules whose set-up renders or analyses a batch (every rise preset, foreign renderers, notebooks, whole
#: Snakemake runs, POV-Ray renders, N-body runs): collected first, so that under ``-n auto --dist loadfile`` (the
#: README's test command; ``--no-loadscope-reorder`` in pyproject keeps this order) no worker starts one of them
#: last. Longest first (CPU seconds of one ``-n 2`` run with an empty numba cache, load 5-20: 84, 76, 88, 62, 71,
#: 50, 38, 69, 22, then 97, 70, 60, 47, 32, 29); the first compiles the cluster kernels, and the worker that takes
#: the third (notebooks, the cluster one first) runs it after the first, from the kernels' cache
HEAVY_FIRST = (
    "test_foreign_pile_cluster.py",
    "test_rise_scene.py",
    "test_notebooks.py",
    "test_reliability.py",
    "test_validation.py",
    "test_pile_scene.py",
    "test_foreign_scenes.py",
    "test_properties_cli.py",
    "test_pile_povray_heap.py",
    "test_aggregation_numerics.py",
    "test_aggregation_serial.py",
    "test_float_scene.py",
    "test_snakefile.py",
    "test_cluster_scene.py",
    "test_scale_uncertainty.py",
)


def pytest_collection_modifyitems(items):
    """Heavy modules (:data:`HEAVY_FIRST`) first, in that order; the others after them, as collected."""
    rank = {name: i for i, name in enumerate(HEAVY_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(HEAVY_FIRST)))
