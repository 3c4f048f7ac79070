"""summary.csv: one row per scene and quantity, with truth and error where known.

Columns: ``scene, kind, quantity, value, uncertainty, truth, error,
rel_error, z_score, runtime_s, source``. ``truth`` comes from the scene's
``truth.json`` (synthetic scenes only); ``error = value - truth`` and
``z_score = error / uncertainty``. ``source`` says where the value comes
from (the measurement's ``sources``): ``measured`` from the media, ``model``
inferred with an assumption, ``assumed`` a default, ``given`` from
scene.yaml; only measured values are scored (error, rel_error and z_score
are left empty for the others).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pandas as pd

from pipeline.core.errors import CranberryError
from pipeline.core.jsonio import read_json_object
from pipeline.core.scene import read_truth
from pipeline.core.yamlio import cut
from pipeline.kinds import get_kind

COLUMNS = [
    "scene",
    "kind",
    "quantity",
    "value",
    "uncertainty",
    "truth",
    "error",
    "rel_error",
    "z_score",
    "runtime_s",
    "source",
]


def _num(x) -> float:
    return float(x) if isinstance(x, (int, float)) and not isinstance(x, bool) else math.nan


def summary_rows(measurement: dict, truth: dict) -> list[dict]:
    """The summary rows of one measurement (its kind's quantities)."""
    kind = get_kind(measurement.get("kind"))
    rows = []
    for q in kind.quantities:
        if q not in measurement:
            continue
        value, err, true = _num(measurement.get(q)), _num(measurement.get(f"{q}_err")), _num(truth.get(q))
        source = str((measurement.get("sources") or {}).get(q, "measured"))
        error = value - true if source == "measured" else math.nan
        rows.append(
            {
                "scene": measurement["scene"],
                "kind": kind.name,
                "quantity": q,
                "value": value,
                "uncertainty": err,
                "truth": true,
                "error": error,
                "rel_error": error / true if true else math.nan,
                "z_score": error / err if err and err > 0 else math.nan,
                "runtime_s": _num(measurement.get("runtime_s")),
                "source": source,
            }
        )
    return rows


def read_measurement(path: str | Path) -> dict:
    """The measurement.json ``path``: a JSON object with a scene name, a known kind and a ``sources`` mapping
    (a hand-edited file may lack them); a one-line error naming the file otherwise."""
    m = read_json_object(path, "a measurement")
    for key, wanted in (("scene", "the scene's name"), ("kind", "the scene kind")):
        if not isinstance(m.get(key), str) or not m[key]:
            got = f"got {cut(json.dumps(m[key]))}" if key in m else "missing"
            raise CranberryError(f"'{key}' must be {wanted}, a non-empty string ({got})", path)
    get_kind(m["kind"], path)
    if not isinstance(m.get("sources") or {}, dict):
        raise CranberryError("'sources' must map quantities to where their values come from", path)
    return m


def build_summary(measurement_files: list[Path], scenes_root: Path | None) -> pd.DataFrame:
    rows = []
    for path in measurement_files:
        m = read_measurement(path)
        truth = {} if scenes_root is None else read_truth(Path(scenes_root) / m["scene"] / "truth.json")
        rows.extend(summary_rows(m, truth))
    return pd.DataFrame(rows, columns=COLUMNS)
