"""A lab section's state: which scenes have a current measurement and which failed, with why.

A scene's track and analyze steps log to ``<results>/logs/{track,analyze}/<scene>.log``; a failed step's
last line is the CLI's one-line error. A measurement is current unless one of those logs is newer than it
and ends in an error (the scene was run again and failed: its old measurement.json must not pass for a
result), the scene no longer loads (its media or the lens file its ``camera`` names deleted, its scene.yaml
broken: the loader's one line says why), or the scene's own files (scene.yaml, media, that lens file) are
newer than it.
"""

from __future__ import annotations

import re
from pathlib import Path

from pipeline.core.errors import CranberryError
from pipeline.core.scenefiles import scene_files
from pipeline.core.yamlio import SCENE_YAML_BYTES, read_yaml

STAGES = ("track", "analyze")


#: the longest scene folder name (UTF-8 bytes) the workflow takes: its logs and benchmarks add ".log" and
#: ".tsv" to it, and a file name has at most 255 bytes on common file systems
MAX_NAME_BYTES = 251
#: a name ending in one text repeated this often: Snakemake takes it for a runaway wildcard
#: (snakemake.io.PeriodicityDetector's default, 20 to 100 repeats) and stops the whole workflow
PERIODIC = re.compile(r"(?P<value>.+)(?P=value){19,99}$")


def has_braces(name: str) -> bool:
    """Whether Snakemake would read this file or folder name as a pattern: braces are its wildcards."""
    return "{" in name or "}" in name


def failure_line(log: Path) -> str:
    """The failed step's reason in its log: the CLI's one-line error (the last line, holding "error:"), or for
    a step that crashed (a Python traceback: a bug, not the input) its last line so marked; '' otherwise."""
    try:
        text = log.read_text(errors="replace")
    except OSError:
        return ""
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    line = lines[-1] if lines else ""
    if "error:" in line:
        return line
    crashed = "Traceback (most recent call last)" in text
    return f"crashed ({line}): a bug in cranberry-bog, please report it with the log" if crashed else ""


def folder_name_problem(name: str) -> str | None:
    """Why the workflow cannot run a scene folder of this name (the scene wildcard's value), or None."""
    if has_braces(name):
        return "braces in the folder name (Snakemake wildcards): rename the folder"
    if len(name.encode("utf-8", "surrogateescape")) > MAX_NAME_BYTES:
        return f"a folder name longer than {MAX_NAME_BYTES} bytes (its log files would pass 255): shorten it"
    if PERIODIC.search(name):
        return "the folder name ends in one text repeated 20 times or more (Snakemake refuses it): rename it"
    return None


def named_file_problem(folder: Path) -> str | None:
    """Why the workflow cannot run the scene in ``folder`` for the files its scene.yaml names (``media``,
    ``camera``: braces in a name), or None; an unreadable scene.yaml is the analysis's to explain."""
    try:
        data = read_yaml(Path(folder) / "scene.yaml", "scene.yaml", SCENE_YAML_BYTES)
    except CranberryError:
        return None
    named = [data.get(key) for key in ("media", "camera")] if isinstance(data, dict) else []
    braced = [name for name in named if isinstance(name, str) and has_braces(name)]
    return f"braces in the file name {braced[0]!r} (Snakemake wildcards): rename the file" if braced else None


def scene_failure(results_dir: Path, scenes_dir: Path | None, name: str) -> str | None:
    """Why ``name`` has no current measurement (its failed step's one line and log), or None when it has one."""
    results_dir = Path(results_dir)
    measurement = results_dir / name / "measurement.json"
    made = measurement.stat().st_mtime if measurement.is_file() else None
    for stage in STAGES:
        log = results_dir / "logs" / stage / f"{name}.log"
        line = failure_line(log)
        if line and (made is None or log.stat().st_mtime >= made):
            return f"{line} (log: {log})"
    folder = None if scenes_dir is None else Path(scenes_dir) / name
    if folder is not None and (made is None or (folder / "scene.yaml").is_file()):
        # a scene that does not load (never run and left out by the workflow, or its lens file or media gone,
        # its scene.yaml broken since it was measured) says why in its one line
        from pipeline.core.scene import load_scene

        try:
            load_scene(folder)
        except CranberryError as exc:
            return str(exc)
        except Exception as exc:  # noqa: BLE001 - the section lists every scene, whatever a loader's bug
            return f"crashed ({exc.__class__.__name__}: {exc}): a bug in cranberry-bog, please report it"
    if made is None:
        return folder_name_problem(name) or (folder and named_file_problem(folder)) or "not run"
    if folder is not None and folder.is_dir() and any(p.stat().st_mtime > made for p in scene_files(folder)):
        return "its scene files (or its lens file) changed after the measurement: run it again"
    return None


def section_state(results_dir: Path, scenes_dir: Path) -> tuple[list[Path], dict[str, str]]:
    """(current measurement.json files, {scene: why it has none}) over every scene folder of ``scenes_dir``."""
    current, failed = [], {}
    for path in sorted(Path(scenes_dir).glob("*/scene.yaml")):
        name = path.parent.name
        why = scene_failure(results_dir, scenes_dir, name)
        if why is None:
            current.append(Path(results_dir) / name / "measurement.json")
        else:
            failed[name] = why
    return current, failed
