"""The files a scene's results depend on: its folder's files and the lens file its scene.yaml names.

A lens file (``camera: ../phone.yaml``, one file for every scene of a phone) lies outside the scene
folder; the Snakefile's inputs (rules/common.smk) and ``cranberry section``'s staleness check
(:mod:`pipeline.core.section`) both take the scene's files from here, so an edited or deleted lens file
re-runs the scenes that use it. Light: reads scene.yaml with the strict loader only (the Snakefile's parse
imports this).
"""

from __future__ import annotations

import os
from pathlib import Path

from pipeline.core.errors import CranberryError
from pipeline.core.yamlio import SCENE_YAML_BYTES, read_yaml


def scene_files(folder: str | Path) -> list[Path]:
    """Every file in ``folder`` and the lens file of its scene.yaml's ``camera``, sorted.

    A lens file that ``camera`` names but that does not exist (deleted after a measurement) is stood in
    for by the nearest folder above it that exists: deleting the file touched that folder, so the scene's
    jobs run again and fail naming the missing file (Snakemake cannot take a missing file as an input: it
    would stop the whole workflow, every other scene with it). A scene.yaml that cannot be read, or a
    ``camera`` that is not a path, adds nothing: the analysis then says what is wrong in one line.
    """
    folder = Path(folder)
    files = {p for p in folder.iterdir() if p.is_file()}
    try:
        data = read_yaml(folder / "scene.yaml", "scene.yaml", SCENE_YAML_BYTES)
    except CranberryError:
        data = None
    camera = data.get("camera") if isinstance(data, dict) else None
    if isinstance(camera, str) and camera.strip():
        lens = folder / camera
        try:
            if lens.is_file():
                files.add(lens)
            elif not lens.exists():
                # normalised: Snakemake looks for "x/.." in the listing of x, which does not hold it
                files.add(Path(os.path.normpath(next(p for p in lens.parents if p.is_dir()))))
        except OSError:  # a name too long for the file system
            pass
    return sorted(files)
