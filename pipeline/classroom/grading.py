"""Grade students' submitted values against a scene's measurement (or hidden truth).

Tolerances come from ``pipeline/classroom/tolerances.yaml`` (a relative tolerance per
quantity, with a ``default``), optionally overridden by an instructor's YAML
file of the same shape. A submitted value passes when it lies within that
relative tolerance of the reference value, or within ``Z_PASS`` combined
standard uncertainties. ``z`` is the difference in units of the combined
uncertainty, sqrt(sigma_measured^2 + sigma_submitted^2), where a submitted
uncertainty counts only up to tolerance x |reference| / Z_PASS: declaring a
huge uncertainty cannot pass a value farther than the tolerance (plus the
measurement's own uncertainty) from the reference. A reference whose own
uncertainty exceeds its magnitude (e.g. a cluster fit the video does not
determine) grades nothing: the row says "the scene does not determine ..."
and does not pass.

A submissions table (``cranberry grade SUBMISSIONS.csv``) has one row per
student, scene and quantity (columns ``student, scene, quantity, value``,
optional ``uncertainty`` and ``unit``); every row is graded on its own, and a
malformed row (unknown scene or quantity, non-numeric value or one beyond any
measurement's magnitude, duplicate, wrong unit) gets a one-line message in its
``message`` column instead of stopping the rest.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Callable
from functools import cache
from pathlib import Path

import pandas as pd

from pipeline.core.errors import CranberryError
from pipeline.core.yamlio import read_yaml, show

TOLERANCE_FILE = Path(__file__).with_name("tolerances.yaml")
MAX_TOLERANCE_BYTES = 64 * 1024
#: a value within this many combined standard uncertainties passes
Z_PASS = 2.0
#: no measurement (SI units, pixels) comes near this magnitude: a submitted value or uncertainty beyond it
#: is a typo or a test of the grader, and is not graded (its differences and plots would overflow)
MAX_MAGNITUDE = 1e100

#: unit of a measurement key, from its suffix (docs/scenes.md: SI units, the unit in the key's name)
_SUFFIX_UNITS = (("_m_s", "m/s"), ("_deg", "deg"), ("_px", "px"), ("_s", "s"), ("_m", "m"))
#: other spellings of a unit -> (canonical unit, factor to it)
_UNIT_ALIASES = {
    "m/s": ("m/s", 1.0),
    "m s^-1": ("m/s", 1.0),
    "m s-1": ("m/s", 1.0),
    "m/sec": ("m/s", 1.0),
    "cm/s": ("m/s", 1e-2),
    "mm/s": ("m/s", 1e-3),
    "km/h": ("m/s", 1 / 3.6),
    "s": ("s", 1.0),
    "sec": ("s", 1.0),
    "ms": ("s", 1e-3),
    "m": ("m", 1.0),
    "cm": ("m", 1e-2),
    "mm": ("m", 1e-3),
    "um": ("m", 1e-6),
    "deg": ("deg", 1.0),
    "degree": ("deg", 1.0),
    "degrees": ("deg", 1.0),
    "°": ("deg", 1.0),
    "rad": ("deg", 180 / math.pi),
    "px": ("px", 1.0),
    "pixel": ("px", 1.0),
    "pixels": ("px", 1.0),
    "1": ("1", 1.0),
    "": ("1", 1.0),
    "-": ("1", 1.0),
    "none": ("1", 1.0),
    "dimensionless": ("1", 1.0),
}
#: the columns of a submissions table that grading needs, and all that it reads
REQUIRED_COLUMNS = ("student", "scene", "quantity", "value")
SUBMISSION_COLUMNS = (*REQUIRED_COLUMNS, "uncertainty", "unit")
GRADE_COLUMNS = [
    "student",
    "scene",
    "quantity",
    "value",
    "uncertainty",
    "unit",
    "reference",
    "reference_err",
    "difference",
    "z",
    "tolerance_rel",
    "pass",
    "status",
    "message",
]


def load_tolerances(path: str | Path = TOLERANCE_FILE) -> dict[str, float]:
    """Relative tolerance per quantity from a YAML mapping (must hold ``default`` unless merged)."""
    path = Path(path)
    data = read_yaml(path, "tolerance file", MAX_TOLERANCE_BYTES)
    if not isinstance(data, dict):
        raise CranberryError("tolerance file must map quantity names to relative tolerances", path)
    out = {}
    for key, value in data.items():
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 <= value < 10:
            raise CranberryError(f"tolerance of {show(key)} must be a number in [0, 10), got {show(value)}", path)
        out[str(key)] = float(value)
    return out


@cache
def tolerances(path: Path = TOLERANCE_FILE) -> dict[str, float]:
    """The default tolerances (``pipeline/classroom/tolerances.yaml``), cached."""
    return load_tolerances(path)


def merged_tolerances(override: str | Path | None) -> dict[str, float]:
    """The defaults updated with an instructor's tolerance file (None: the defaults)."""
    merged = dict(tolerances())
    if override is not None:
        merged.update(load_tolerances(override))
    return merged


def unit_of(key: str) -> str:
    """The SI unit of a measurement key from its suffix (``v_T_m_s`` -> ``m/s``; ``1`` when none)."""
    for suffix, unit in _SUFFIX_UNITS:
        if key.endswith(suffix):
            return unit
    return "1"


def grade_value(
    key: str,
    submitted: float,
    measured: float | None,
    measured_err: float | None,
    submitted_err: float | None = None,
    tolerance: dict[str, float] | None = None,
) -> dict:
    """Grade one submitted value; returns value, measured, difference, z, tolerance, pass."""
    table = tolerance or tolerances()
    tol = table.get(key, table["default"])
    if measured is None or not math.isfinite(measured):
        return {
            "value": submitted,
            "measured": None,
            "difference": None,
            "z": None,
            "tolerance_rel": tol,
            "pass": False,
            "message": f"the scene has no measured '{key}'",
        }
    if measured_err is not None and not measured_err <= abs(measured):
        return {
            "value": submitted,
            "measured": measured,
            "difference": None,
            "z": None,
            "tolerance_rel": tol,
            "pass": False,
            "message": f"the scene does not determine '{key}' ({measured:.4g} +- {measured_err:.3g}, an uncertainty "
            "larger than the value): not graded",
        }
    diff = submitted - measured
    # a declared uncertainty counts only up to the tolerance (else any value passes with a huge one)
    counted = min(submitted_err or 0.0, tol * abs(measured) / Z_PASS)
    combined = math.hypot(measured_err or 0.0, counted)
    z = diff / combined if combined > 0 else None
    ok = abs(diff) <= tol * abs(measured) or (z is not None and abs(z) <= Z_PASS)
    return {
        "value": submitted,
        "measured": measured,
        "difference": diff,
        "z": z,
        "tolerance_rel": tol,
        "pass": bool(ok),
        "uncertainty_counted": counted,
    }


def grade_scene(student: dict[str, float], measurement: dict) -> dict:
    """Grade a scene.yaml ``student`` mapping (keys like ``v_T_m_s``) against ``measurement``."""
    return {
        key: grade_value(key, value, measurement.get(key), measurement.get(f"{key}_err"))
        for key, value in student.items()
    }


def _number(text) -> float | None:
    """A finite float from a CSV cell, or None (empty, non-numeric, inf, nan)."""
    if text is None:
        return None
    s = str(text).strip()
    if not s or s.lower() == "nan":
        return None
    try:
        x = float(s)
    except ValueError:
        return None
    return x if math.isfinite(x) else None


def _magnitude_problem(**cells: tuple[str, float | None]) -> str | None:
    """Why one of ``cells`` (name -> (text, number)) is no measurement's number (None when none is)."""
    for name, (text, x) in cells.items():
        if x is not None and abs(x) > MAX_MAGNITUDE:
            return f"{name} {text!r} is beyond any measurement's magnitude (|{name}| > {MAX_MAGNITUDE:g}): not graded"
    return None


def _unit_problem(key: str, unit: str, value: float) -> str | None:
    """Why ``unit`` is wrong for ``key`` (None when it is the key's unit)."""
    expected = unit_of(key)
    spelled = unit.strip()
    canon = _UNIT_ALIASES.get(spelled, _UNIT_ALIASES.get(spelled.lower()))
    if canon is None:
        return f"unknown unit {spelled!r} for {key} (submit in {expected})"
    name, factor = canon
    if name != expected:
        return f"unit {spelled!r} is not a unit of {key} (submit in {expected})"
    if factor != 1.0:
        return f"{key} must be submitted in {expected}, not {spelled!r} ({value:g} {spelled} = {value * factor:.6g} {expected})"
    return None


def _scale_hint(key: str, value: float, reference: float) -> str:
    """A hint when the submission looks like the reference in another unit (100x, 1000x)."""
    if not reference or not value:
        return ""
    ratio = value / reference
    hints = {"m/s": {100: "cm/s", 1000: "mm/s"}, "m": {100: "cm", 1000: "mm"}, "s": {1000: "ms"}}
    for factor, unit in hints.get(unit_of(key), {}).items():
        if abs(ratio / factor - 1) < 0.25:
            return f"; the value looks like {unit}: submit {key} in {unit_of(key)}"
    return ""


def read_submissions(path: str | Path) -> pd.DataFrame:
    """The submissions CSV as strings, one row per data line, with its file and line (``_file``, ``_line``).

    Only the columns grading reads (:data:`SUBMISSION_COLUMNS`) are kept, so a column of the file's own
    (``email``, even one named ``_file``) cannot collide with the bookkeeping columns; a column grading reads
    named twice in the header is a one-line error (which of the two is meant?). Spreadsheet exports are
    forgiven what does not change a row's meaning: empty cells past the header's columns (trailing commas)
    and empty header columns are dropped, a short row is padded. A row with values beyond the header's
    columns is kept with ``_error`` saying so, and graded as an error on its own line; only an unreadable
    file or header is a one-line error.
    """
    path = Path(path)
    try:
        with open(path, newline="", encoding="utf-8-sig") as f:
            reader = csv.reader(f, skipinitialspace=True)
            records = [(reader.line_num, row) for row in reader]
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise CranberryError(f"unreadable submissions table ({' '.join(str(exc).split())})", path) from exc
    records = [(n, row) for n, row in records if any(cell.strip() for cell in row)]
    if not records:
        raise CranberryError("the submissions table is empty", path)
    (header_line, header_cells), data = records[0], records[1:]
    header = [str(c).strip().lower() for c in header_cells]
    while header and not header[-1]:
        header.pop()  # a trailing comma on the header line
    columns = _column_indices(header, path, header_line)
    rows = []
    for line, cells in data:
        cells = [c.strip() for c in cells] + [""] * (len(header) - len(cells))
        row = {name: cells[i] for name, i in columns.items()}
        row.update(_file=path.name, _line=line, _error="")
        if any(cells[len(header) :]):
            row["_error"] = f"{len(cells)} cells for the {len(header)} columns of the header (a shifted row?)"
        rows.append(row)
    return pd.DataFrame(rows, columns=[*columns, "_file", "_line", "_error"], dtype=object)


def _column_indices(header: list[str], path: Path, line: int) -> dict[str, int]:
    """Where each of :data:`SUBMISSION_COLUMNS` is in ``header``; a one-line error for a required column
    missing or a column named twice."""
    missing = [c for c in REQUIRED_COLUMNS if c not in header]
    if missing:
        raise CranberryError(
            f"submissions table lacks column(s) {', '.join(missing)} "
            f"(need {', '.join(REQUIRED_COLUMNS)}; optional uncertainty, unit)",
            path,
        )
    repeated = [c for c in SUBMISSION_COLUMNS if header.count(c) > 1]
    if repeated:
        raise CranberryError(
            f"line {line}: column {repeated[0]!r} appears {header.count(repeated[0])} times in the header "
            "(which one is meant? rename or delete the others)",
            path,
        )
    return {c: header.index(c) for c in SUBMISSION_COLUMNS if c in header}


#: ``reference(scene) -> (kind, {quantity: (value, err)})`` or None for an unknown scene
ReferenceLookup = Callable[[str], "tuple[str, dict[str, tuple[float | None, float | None]]] | None"]


def grade_rows(
    rows: pd.DataFrame,
    reference: ReferenceLookup,
    quantities: Callable[[str], tuple[str, ...]],
    tolerance: dict[str, float] | None = None,
) -> pd.DataFrame:
    """Grade every submission row on its own; malformed rows get ``status = error`` and a message.

    Parameters
    ----------
    rows : DataFrame of strings with columns student, scene, quantity, value (uncertainty, unit optional).
    reference : scene name -> (kind, {quantity: (value, standard uncertainty)}), None when unknown.
    quantities : kind -> the gradable quantity names of that kind.
    tolerance : relative tolerance per quantity (default: ``pipeline/classroom/tolerances.yaml``).
    """
    table = tolerance or tolerances()
    seen: dict[tuple[str, str, str], int] = {}
    out = []
    for i, row in enumerate(rows.to_dict("records")):
        # where the row came from: "file.csv line N" (row numbers do not run on across files)
        line = f"{row['_file']} line {row['_line']}" if row.get("_file") else f"row {i + 2}"
        student, scene, key = (str(row.get(c, "")).strip() for c in ("student", "scene", "quantity"))
        unit = str(row.get("unit", "")).strip()
        value, err = _number(row.get("value")), _number(row.get("uncertainty"))
        raw_value = str(row.get("value", "")).strip()
        rec = {
            "student": student,
            "scene": scene,
            "quantity": key,
            "value": value if value is not None else raw_value,
            "uncertainty": err,
            "unit": unit or unit_of(key),
            "reference": None,
            "reference_err": None,
            "difference": None,
            "z": None,
            "tolerance_rel": table.get(key, table["default"]),
            "pass": False,
        }

        def fail(message: str, rec=rec, line=line) -> None:
            out.append({**rec, "status": "error", "message": f"{line}: {message}"})

        if row.get("_error"):
            fail(row["_error"])
            continue
        if not student or not scene or not key:
            fail("student, scene and quantity must all be filled in")
            continue
        ref = reference(scene)
        if ref is None:
            fail(f"unknown scene {scene!r} (no measurement or truth for it)")
            continue
        kind, values = ref
        allowed = quantities(kind)
        if key not in allowed:
            fail(f"unknown quantity {key!r} for a {kind} scene (gradable: {', '.join(allowed)})")
            continue
        if value is None:
            fail(f"value {raw_value!r} is not a finite number")
            continue
        raw_err = str(row.get("uncertainty", "")).strip()
        if raw_err and raw_err.lower() != "nan" and (err is None or err < 0):
            fail(f"uncertainty {raw_err!r} is not a non-negative number")
            continue
        if problem := _magnitude_problem(value=(raw_value, value), uncertainty=(raw_err, err)):
            fail(problem)
            continue
        if unit and (problem := _unit_problem(key, unit, value)):
            fail(problem)
            continue
        ident = (student, scene, key)
        if ident in seen:
            fail(f"duplicate of {seen[ident]} ({student}, {scene}, {key}); only the first is graded")
            continue
        seen[ident] = line
        measured, measured_err = values.get(key, (None, None))
        g = grade_value(key, value, measured, measured_err, err, table)
        message = f"{line}: {g['message']}" if "message" in g else ""  # no reference, or one not determined
        if not g["pass"] and "message" not in g:
            message = f"outside tolerance ({g['tolerance_rel']:.0%} or {Z_PASS:g} sigma)" + _scale_hint(
                key, value, measured
            )
        out.append(
            {
                **rec,
                "reference": g["measured"],
                "reference_err": measured_err,
                "difference": g["difference"],
                "z": g["z"],
                "pass": g["pass"],
                "status": "error" if "message" in g else "graded",  # no reference, or one the scene does not determine
                "message": message,
            }
        )
    return pd.DataFrame(out, columns=GRADE_COLUMNS)


def _finite(x) -> float | None:
    return float(x) if isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) else None


def measurement_reference(results_dir: str | Path) -> ReferenceLookup:
    """A reference lookup over ``results_dir/<scene>/measurement.json`` (value, ``_err``) per kind quantity."""
    from pipeline.kinds import KINDS

    root = Path(results_dir)
    cache: dict[str, tuple | None] = {}

    def lookup(scene: str):
        if scene not in cache:
            path = root / scene / "measurement.json"
            cache[scene] = None
            if scene not in ("", ".", "..") and "/" not in scene and "\\" not in scene and path.is_file():
                try:
                    m = json.loads(path.read_text())
                except (OSError, ValueError):
                    m = {}
                kind = KINDS.get(m.get("kind"))
                if kind is not None:
                    cache[scene] = (
                        kind.name,
                        {q: (_finite(m.get(q)), _finite(m.get(f"{q}_err"))) for q in kind.quantities},
                    )
        return cache[scene]

    return lookup


def scene_student_rows(scenes_dir: str | Path) -> pd.DataFrame:
    """Submission rows from the ``student:`` key of every ``scenes_dir/*/scene.yaml`` (student ``scene.yaml``)."""
    from pipeline.core.scene import load_scene

    rows = []
    for path in sorted(Path(scenes_dir).glob("*/scene.yaml")):
        try:
            scene = load_scene(path.parent)
        except CranberryError:
            continue  # an invalid scene is reported by `cranberry analyze`, not by grading
        rows += [
            {
                "student": "scene.yaml",
                "scene": scene.name,
                "quantity": key,
                "value": repr(value),
                "uncertainty": "",
                "unit": "",
            }
            for key, value in scene.student.items()
        ]
    return pd.DataFrame(rows, columns=["student", "scene", "quantity", "value", "uncertainty", "unit"])
