"""Write a synthetic scene folder: scene.yaml, media and truth.json."""

from __future__ import annotations

from pathlib import Path

import yaml

from pipeline.core.atomic import atomic_path, write_json


def video_name(stem: str, codec: str | None) -> str:
    """The media file name for a video encoded with ``codec``: HEVC goes in .mov (as phones write it), else .mp4."""
    return f"{stem}.mov" if codec == "libx265" else f"{stem}.mp4"


def write_scene_folder(folder: str | Path, scene: dict, truth: dict) -> Path:
    """Write ``scene.yaml`` and ``truth.json`` into ``folder`` (the media is written by the caller)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    with atomic_path(folder / "scene.yaml") as tmp:
        tmp.write_text(yaml.safe_dump(scene, sort_keys=False))
    write_json(folder / "truth.json", truth)
    return folder
