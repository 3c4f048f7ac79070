"""The registry entry every scene kind declares (``pipeline/kinds/<kind>/__init__.py``).

An entry carries what the Snakefile, the summary, grading and the report need
without importing any stage (quantities, figure files, Snakemake rules), and
a ``stages`` function that imports the kind's stage modules and returns the
stage functions themselves: the CLI pays for a kind's imports (lmfit, OpenCV,
numba) only when it runs that kind, and a reader follows the import from the
entry into the kind's modules.

Stage signatures
----------------
detect(scene, out_dir: Path, progress: bool) -> pipeline.core.detections.Detections
    per-frame detections from the media (streamed).
analyze(scene, detections, out_dir: Path) -> dict
    measure + fit + figures; returns the kind's measurement.json fields
    (without ``kind``, ``scene``, ``runtime_s``, ``warnings``, which the
    driver adds) and may append to ``detections.warnings``.
render(folder: Path, seed: int, preset: str) -> Path
    a synthetic scene folder with ``truth.json``; ``presets`` lists the
    preset names.
figures(out_dir: Path, measurements: list[dict]) -> list[Path]
    the paper's figures for this kind, with measured scenes overlaid.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, NamedTuple


class Stages(NamedTuple):
    """The stage functions of one kind (see the module docstring for their signatures)."""

    detect: Callable
    analyze: Callable
    render: Callable
    figures: Callable
    #: preset names ``render`` accepts
    presets: tuple[str, ...]


@dataclass(frozen=True)
class Kind:
    name: str
    #: imports the kind's stage modules and returns their functions
    stages: Callable[[], Stages]
    #: measurement.json keys that go into summary.csv (each has a ``<key>_err``)
    quantities: tuple[str, ...]
    #: files that ``figures`` writes into results/figures/
    figure_files: tuple[str, ...] = ()
    #: Snakemake rules a scene of this kind needs, in DAG order
    rules: tuple[str, ...] = ("track", "analyze")
