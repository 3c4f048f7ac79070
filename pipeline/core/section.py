"""A lab section's state: which scenes have a current measurement and which failed, with why.

A scene's track and analyze steps log to ``<results>/logs/{track,analyze}/<scene>.log``; a failed step's
last line is the CLI's one-line error. A measurement is current unless one of those logs is newer than it
and ends in an error (the scene was run again and failed: its old measurement.json must not pass for a
result), the scene no longer loads (its media or the lens file its ``camera`` names deleted, its scene.yaml
broken: the loader's one line says why), or the scene's own files (scene.yaml, media, that lens file) are
newer than it.
"""

from __future__ import annotations

from pathlib import Path

from pipeline.core.scenefiles import scene_files

STAGES = ("track", "analyze")


def last_line(log: Path) -> str:
    """The last non-empty line of a log file ('' for an empty or missing one)."""
    try:
        lines = [ln for ln in log.read_text(errors="replace").splitlines() if ln.strip()]
    except OSError:
        return ""
    return lines[-1].strip() if lines else ""


def folder_name_problem(name: str) -> str | None:
    """Why the workflow cannot run a scene folder of this name, or None: braces are Snakemake's wildcards."""
    if "{" in name or "}" in name:
        return "braces in the folder name (Snakemake wildcards): rename the folder"
    return None


def scene_failure(results_dir: Path, scenes_dir: Path | None, name: str) -> str | None:
    """Why ``name`` has no current measurement (its failed step's one line and log), or None when it has one."""
    results_dir = Path(results_dir)
    measurement = results_dir / name / "measurement.json"
    made = measurement.stat().st_mtime if measurement.is_file() else None
    for stage in STAGES:
        log = results_dir / "logs" / stage / f"{name}.log"
        line = last_line(log)
        if "error:" in line and (made is None or log.stat().st_mtime >= made):
            return f"{line} (log: {log})"
    folder = None if scenes_dir is None else Path(scenes_dir) / name
    if folder is not None and (made is None or (folder / "scene.yaml").is_file()):
        # a scene that does not load (never run and left out by the workflow, or its lens file or media gone,
        # its scene.yaml broken since it was measured) says why in its one line
        from pipeline.core.errors import CranberryError
        from pipeline.core.scene import load_scene

        try:
            load_scene(folder)
        except CranberryError as exc:
            return str(exc)
    if made is None:
        return folder_name_problem(name) or "not run"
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
