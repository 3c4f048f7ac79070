"""The registry entry every scene kind declares (``pipeline/kinds/<kind>/__init__.py``).

An entry carries what the Snakefile, the summary, grading and the report need
without importing any stage (quantities, figure files, Snakemake rules), and
a ``stages`` function that returns the kind's :class:`Stages`, whose stage
functions each import their own module (``<kind>/detect.py``, ``fit.py``,
``synth.py``, ``figures.py``) when first used: the CLI pays for a kind's
imports (lmfit, OpenCV, numba) only when it runs that kind, and for a stage's
only when it runs that stage.

Stage signatures
----------------
detect(scene, progress: bool) -> pipeline.core.detections.Detections
    per-frame detections from the media (streamed), with any files the
    track step writes beside them in ``Detections.outputs``.
analyze(scene, detections, results_dir: Path, progress: bool) -> Analysis
    measure + fit (``progress``: a bar on stderr where the fit takes long); returns the kind's measurement.json fields and the
    tables and figures to write (without ``kind``, ``scene``,
    ``runtime_s``, ``warnings``, which the driver adds) and may append to
    ``detections.warnings``. ``results_dir`` is the scene's results folder,
    read only (a cluster scene's model sweep is there); the stage writes
    nothing: :mod:`pipeline.core.analysis` writes what it returns.
render(folder: Path, seed: int, preset: str) -> Path
    a synthetic scene folder with ``truth.json``; ``presets`` maps each
    preset name to its one-line description.
figures(measurements: list[dict]) -> dict[str, Figure]
    the paper's figures for this kind (file name -> matplotlib Figure; the
    names are ``figure_files``), with measured scenes overlaid; the
    ``cranberry figures`` command saves them. The files a measurement names
    under the keys ``figure_inputs`` (a track, a picture) are read by that
    command into the measurement's ``files`` entry (key -> DataFrame or RGB
    array); a measurement without them is drawn without them.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any


class Stages:
    """The stage functions of one kind's package (see the module docstring for their signatures).

    Each is imported from its module when first used: ``detect`` from
    ``<package>.detect``, ``analyze`` from ``<package>.fit``, ``render`` and
    ``presets`` (preset name ``render`` accepts -> its one-line description for
    ``cranberry render KIND --list``, ``PRESETS`` and ``PRESET_NOTES``) from ``<package>.synth``,
    ``figures`` (``paper_figures``) from ``<package>.figures``, so analysing a
    scene does not import the renderer (and the renderer's numba and models).
    """

    def __init__(self, package: str):
        self.package = package

    def _module(self, name: str):
        return importlib.import_module(f"{self.package}.{name}")

    @property
    def detect(self) -> Callable:
        return self._module("detect").detect

    @property
    def analyze(self) -> Callable:
        return self._module("fit").analyze

    @property
    def render(self) -> Callable:
        return self._module("synth").render_preset

    @property
    def figures(self) -> Callable:
        return self._module("figures").paper_figures

    @property
    def presets(self) -> dict[str, str]:
        synth = self._module("synth")
        return {name: synth.PRESET_NOTES[name] for name in synth.PRESETS}


@dataclass
class Analysis:
    """What a kind's ``analyze`` stage returns; the driver writes it, the stage writes nothing.

    ``fields`` are the kind's measurement.json entries; ``outputs`` maps a
    file name in the scene's results folder to its content (see
    :func:`pipeline.core.atomic.write_output`: a DataFrame is a CSV, a dict a
    JSON file, a str a text file, a callable returning a matplotlib Figure a
    PNG).
    """

    fields: dict
    outputs: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Kind:
    name: str
    #: imports the kind's stage modules and returns their functions
    stages: Callable[[], Stages]
    #: measurement.json keys that go into summary.csv (each has a ``<key>_err``)
    quantities: tuple[str, ...]
    #: files that ``figures`` writes into results/figures/: the paper's (``fig*``), then extra model charts
    figure_files: tuple[str, ...] = ()
    #: measurement.json keys naming files beside it that ``figures`` draws (read by ``cranberry figures``)
    figure_inputs: tuple[str, ...] = ()
    #: Snakemake rules a scene of this kind needs, in DAG order
    rules: tuple[str, ...] = ("track", "analyze")
    #: the kind measures motion: a still photo as its media is refused before anything is detected
    needs_video: bool = False
    #: detections.csv columns its analysis reads beside frame and t_s (``analyze --detections`` checks them)
    detection_columns: tuple[str, ...] = ()
