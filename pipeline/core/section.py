"""A lab section's state: which scenes have a current measurement and which failed, with why.

A scene's track and analyze steps log to ``<results>/logs/{track,analyze}/<scene>.log``; a failed step's
last line is the CLI's one-line error. A measurement is current unless one of those logs is newer than it
and ends in an error (the scene was run again and failed: its old measurement.json must not pass for a
result), or the scene's own files (scene.yaml, media, the lens file its ``camera`` names) are newer than it.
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
    if made is None:
        if scenes_dir is not None:  # never run: a scene.yaml the workflow left out says why when loaded
            from pipeline.core.errors import CranberryError
            from pipeline.core.scene import load_scene

            try:
                load_scene(Path(scenes_dir) / name)
            except CranberryError as exc:
                return str(exc)
        return "not run"
    if scenes_dir is not None:
        folder = Path(scenes_dir) / name
        if folder.is_dir() and any(p.stat().st_mtime > made for p in scene_files(folder)):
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
