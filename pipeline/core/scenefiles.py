"""The files a scene's results depend on: its folder's files and the lens file its scene.yaml names.

A lens file (``camera: ../phone.yaml``, one file for every scene of a phone) lies outside the scene
folder; the Snakefile's inputs (rules/common.smk) and ``cranberry section``'s staleness check
(:mod:`pipeline.core.section`) both take the scene's files from here, so an edited lens file re-runs
the scenes that use it. Light: reads scene.yaml with the strict loader only (the Snakefile's parse
imports this).
"""

from __future__ import annotations

from pathlib import Path

from pipeline.core.errors import CranberryError
from pipeline.core.yamlio import SCENE_YAML_BYTES, read_yaml


def scene_files(folder: str | Path) -> list[Path]:
    """Every file in ``folder`` and the lens file of its scene.yaml's ``camera`` where that file exists, sorted.

    A scene.yaml that cannot be read, or a ``camera`` that is not a path to a file, adds nothing: the
    analysis then says what is wrong in one line.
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
        except OSError:  # a name too long for the file system
            pass
    return sorted(files)
