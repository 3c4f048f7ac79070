"""Per-frame detections between the track and analyze stages.

On disk: ``detections.csv`` (one row per detection; columns chosen by the
kind's detector, always ``frame`` and ``t_s``) and ``detections.json``
(media facts, warnings, run time of the tracking).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from pipeline.core.atomic import write_csv, write_json, write_outputs
from pipeline.core.errors import CranberryError

if TYPE_CHECKING:  # pandas is imported where a table is read: a tracker starts decoding without it
    import pandas as pd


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
    #: :class:`pipeline._shared.annotate.KeptFrames`, or None); saved by :meth:`save` with ``frames=True``
    #: (the ``cranberry track`` step) and then loaded with the detections
    kept_frames: object = field(default=None, repr=False)

    def save(self, out_dir: str | Path, frames: bool = False) -> None:
        """Write detections.csv, the track step's outputs and detections.json into ``out_dir``.

        With ``frames`` the kept frames too (:data:`~pipeline._shared.annotate.KEPT_FILE`, named in
        detections.json under ``kept_frames``), for a later ``analyze --detections``; else an older copy is
        removed.
        """
        from pipeline._shared.annotate import KEPT_FILE

        out_dir = Path(out_dir)
        write_csv(out_dir / "detections.csv", self.table)
        info = {"meta": self.meta, "warnings": self.warnings, "runtime_s": self.runtime_s}
        (out_dir / KEPT_FILE).unlink(missing_ok=True)
        outputs = dict(self.outputs)
        if frames and self.kept_frames is not None and self.kept_frames.frames:
            outputs[KEPT_FILE] = self.kept_frames  # encoded while the outputs' figures are drawn
            info["kept_frames"] = self.kept_frames.facts()
        write_outputs(out_dir, outputs)
        write_json(out_dir / "detections.json", info)

    @classmethod
    def load(cls, path: str | Path) -> Detections:
        """Read ``detections.csv`` (``path``) and the ``detections.json`` beside it."""
        import pandas as pd

        path = Path(path)
        side = path.with_suffix(".json")
        try:
            table = pd.read_csv(path)
            info = json.loads(side.read_text())
        except (OSError, ValueError) as exc:
            raise CranberryError(f"unreadable detections ({exc})", path) from exc
        if not {"frame", "t_s"} <= set(table.columns):
            raise CranberryError("detections lack the columns frame, t_s", path)
        kept = None
        if isinstance(info.get("kept_frames"), dict):
            from pipeline._shared.annotate import KeptFrames

            kept = KeptFrames.read(path.parent, info["kept_frames"])
        return cls(
            table=table,
            meta=info.get("meta", {}),
            warnings=list(info.get("warnings", [])),
            runtime_s=float(info.get("runtime_s", 0.0)),
            kept_frames=kept,
        )
