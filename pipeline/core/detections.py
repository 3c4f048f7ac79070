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
from pipeline.core.yamlio import cut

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
        """Write detections.csv, the track step's outputs and then detections.json into ``out_dir``.

        With ``frames`` the kept frames too (:data:`~pipeline._shared.annotate.KEPT_FILE`, named in
        detections.json under ``kept_frames``), for a later ``analyze --detections``; else an older copy is
        removed.
        """
        from pipeline._shared.annotate import KEPT_FILE

        out_dir = Path(out_dir)
        # detections.json last, an older one removed first: a save cut short (interrupted, killed) leaves no
        # detections.csv beside a detections.json that is not its own, so load() refuses the pair
        (out_dir / "detections.json").unlink(missing_ok=True)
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
    def load(cls, path: str | Path, columns: tuple[str, ...] = ()) -> Detections:
        """Read ``detections.csv`` (``path``) and the ``detections.json`` beside it; ``columns``: those the
        kind's analysis reads beside frame and t_s (:func:`check_table` says what a table must hold)."""
        import pandas as pd

        path = Path(path)
        side = path.with_suffix(".json")
        try:
            table = pd.read_csv(path)
            info = json.loads(side.read_text())
        except (OSError, ValueError) as exc:
            raise CranberryError(f"unreadable detections ({exc})", path) from exc
        if not isinstance(info, dict):
            raise CranberryError("detections.json must be a JSON object", side)
        check_table(table, ("frame", "t_s", *columns), path)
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


#: columns that hold text or flags in a detections table (every other one is numbers)
TEXT_COLUMNS = {"found", "edge", "cut_by_edge", "thin_cap", "plate_edge", "contact_angle_note"}


def check_table(table, columns: tuple[str, ...], path: Path) -> None:
    """A one-line error naming ``path`` unless the detections ``table`` has ``columns``, numbers (or blanks)
    in each column but :data:`TEXT_COLUMNS`, finite frame numbers and times, and times that grow with the
    frame (two frames at one time make every speed infinite)."""
    import numpy as np
    import pandas as pd

    missing = [c for c in columns if c not in table.columns]
    if missing:
        raise CranberryError(f"detections lack the column(s) {', '.join(missing)}", path)
    for name in table.columns:
        if name in TEXT_COLUMNS or pd.api.types.is_bool_dtype(table[name]):
            continue
        values = pd.to_numeric(table[name], errors="coerce")
        bad = (values.isna() & table[name].notna()) | values.isin([float("inf"), float("-inf")])
        if bad.any():
            row = int(bad.to_numpy().argmax())
            raise CranberryError(
                f"column {cut(str(name))} holds {cut(str(table[name].iloc[row]))} (row {row + 2}), not a finite number",
                path,
            )
    if table[["frame", "t_s"]].isna().to_numpy().any():
        raise CranberryError("a row of the detections has no frame or t_s", path)
    times = table.groupby("frame")["t_s"].first().to_numpy(dtype=float)
    if times.size > 1 and not (np.diff(times) > 0).all():
        raise CranberryError("the detections' t_s do not grow with the frame number (two frames at one time?)", path)
