"""Per-frame detections between the track and analyze stages.

On disk: ``detections.csv`` (one row per detection; columns chosen by the
kind's detector, always ``frame`` and ``t_s``) and ``detections.json``
(media facts, warnings, run time of the tracking).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from pipeline.core.atomic import write_csv, write_json, write_outputs
from pipeline.core.errors import CranberryError


@dataclass
class Detections:
    table: pd.DataFrame
    meta: dict = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    runtime_s: float = 0.0
    #: files the track step writes beside the detections (name -> content, as
    #: :func:`pipeline.core.atomic.write_output` takes it); not read back by :meth:`load`
    outputs: dict = field(default_factory=dict)
    #: the annotated video's frames, kept while the media was decoded for the detections (a
    #: :class:`pipeline._shared.annotate.KeptFrames`, or None); in memory only, neither saved nor loaded
    kept_frames: object = field(default=None, repr=False)

    def save(self, out_dir: str | Path) -> None:
        out_dir = Path(out_dir)
        write_csv(out_dir / "detections.csv", self.table)
        write_outputs(out_dir, self.outputs)
        write_json(
            out_dir / "detections.json", {"meta": self.meta, "warnings": self.warnings, "runtime_s": self.runtime_s}
        )

    @classmethod
    def load(cls, path: str | Path) -> Detections:
        """Read ``detections.csv`` (``path``) and the ``detections.json`` beside it."""
        path = Path(path)
        side = path.with_suffix(".json")
        try:
            table = pd.read_csv(path)
            info = json.loads(side.read_text())
        except (OSError, ValueError) as exc:
            raise CranberryError(f"unreadable detections ({exc})", path) from exc
        if not {"frame", "t_s"} <= set(table.columns):
            raise CranberryError("detections lack the columns frame, t_s", path)
        return cls(
            table=table,
            meta=info.get("meta", {}),
            warnings=list(info.get("warnings", [])),
            runtime_s=float(info.get("runtime_s", 0.0)),
        )
