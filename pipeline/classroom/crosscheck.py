"""Cross-check one berry's density ratio from a rise scene against its floating height.

A berry filmed rising (kind ``rise``: ``density_ratio`` from the fitted v_T
and tau_s) and floating (kind ``float``: ``density_ratio`` from h/R by the
buoyancy cubic, ``density_ratio_surface_tension`` with the meniscus) is
the same berry when both scenes' ``scene.yaml`` give the same
``cranberry.id``, or when the user pairs the two scenes. In a float scene
with several berries, the one whose radius is nearest the rise fit's is
taken (``matched_by = "radius"``), unless a berry number is given.

Each pair gives the discrepancy of each float estimate in units of the
combined standard uncertainty, z = (rho_float - rho_rise) / sqrt(err_f^2 + err_r^2),
and ``agree`` when |z| <= ``AGREE_SIGMA``.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from pipeline.core.errors import CranberryError
from pipeline.core.scene import load_scene

AGREE_SIGMA = 2.0

COLUMNS = [
    "cranberry_id",
    "rise_scene",
    "float_scene",
    "berry",
    "matched_by",
    "radius_rise_m",
    "radius_float_m",
    "density_ratio_rise",
    "density_ratio_rise_err",
    "density_ratio_float",
    "density_ratio_float_err",
    "discrepancy_sigma",
    "agree",
    "density_ratio_float_surface_tension",
    "density_ratio_float_surface_tension_err",
    "discrepancy_surface_tension_sigma",
    "agree_surface_tension",
]


@dataclass(frozen=True)
class Pair:
    """A rise scene and a float scene showing the same berry (``berry``: 1-based, left to right; None: by radius)."""

    rise_scene: str
    float_scene: str
    berry: int | None = None
    cranberry_id: str | None = None


def load_measurements(results_dir: Path) -> dict[str, dict]:
    """Every ``results_dir/*/measurement.json`` of kind rise or float, by scene name."""
    found = {}
    for path in sorted(Path(results_dir).glob("*/measurement.json")):
        try:
            m = json.loads(path.read_text())
        except (OSError, ValueError) as exc:
            raise CranberryError(f"unreadable measurement ({exc})", path) from exc
        if m.get("kind") in ("rise", "float") and "scene" in m:
            found[m["scene"]] = m
    return found


def pairs_by_id(measurements: dict[str, dict], scenes_root: Path) -> list[Pair]:
    """Rise/float pairs whose scene folders under ``scenes_root`` name the same ``cranberry.id``."""
    ids: dict[str, dict[str, list[str]]] = {}
    for name, m in measurements.items():
        folder = Path(scenes_root) / name
        if not (folder / "scene.yaml").is_file():
            continue
        ident = load_scene(folder).cranberry.id
        if ident is not None:
            ids.setdefault(ident, {"rise": [], "float": []})[m["kind"]].append(name)
    return [
        Pair(r, f, None, ident) for ident, kinds in sorted(ids.items()) for r in kinds["rise"] for f in kinds["float"]
    ]


def _z(a, a_err, b, b_err) -> float:
    if a is None or b is None:
        return math.nan
    s = math.hypot(a_err or 0.0, b_err or 0.0)
    return (a - b) / s if s > 0 else math.nan


def compare(pair: Pair, rise: dict, floating: dict) -> dict:
    """One row of the cross-check table for ``pair``."""
    berries = floating.get("berries") or []
    if not berries:
        raise CranberryError(f"float scene {pair.float_scene!r} has no measured berries")
    if pair.berry is not None:
        if not 1 <= pair.berry <= len(berries):
            raise CranberryError(f"float scene {pair.float_scene!r} has {len(berries)} berries, no berry {pair.berry}")
        index, how = pair.berry - 1, "given"
    elif len(berries) == 1:
        index, how = 0, "only berry"
    else:
        r = rise.get("radius_m")
        index = min(range(len(berries)), key=lambda i: abs(berries[i]["radius_m"] - r))
        how = "radius"
    b = berries[index]
    rho_r, rho_r_err = rise.get("density_ratio"), rise.get("density_ratio_err")
    z = _z(b.get("density_ratio"), b.get("density_ratio_err"), rho_r, rho_r_err)
    z_st = _z(b.get("density_ratio_surface_tension"), b.get("density_ratio_surface_tension_err"), rho_r, rho_r_err)
    return {
        "cranberry_id": pair.cranberry_id,
        "rise_scene": pair.rise_scene,
        "float_scene": pair.float_scene,
        "berry": index + 1,
        "matched_by": how,
        "radius_rise_m": rise.get("radius_m"),
        "radius_float_m": b["radius_m"],
        "density_ratio_rise": rho_r,
        "density_ratio_rise_err": rho_r_err,
        "density_ratio_float": b.get("density_ratio"),
        "density_ratio_float_err": b.get("density_ratio_err"),
        "discrepancy_sigma": z,
        "agree": bool(abs(z) <= AGREE_SIGMA) if math.isfinite(z) else None,
        "density_ratio_float_surface_tension": b.get("density_ratio_surface_tension"),
        "density_ratio_float_surface_tension_err": b.get("density_ratio_surface_tension_err"),
        "discrepancy_surface_tension_sigma": z_st,
        "agree_surface_tension": bool(abs(z_st) <= AGREE_SIGMA) if math.isfinite(z_st) else None,
    }


def crosscheck(results_dir: Path, scenes_root: Path, extra: list[Pair] = ()) -> pd.DataFrame:
    """The cross-check table over all id-matched pairs plus ``extra`` (user-given) pairs."""
    measurements = load_measurements(results_dir)
    pairs = pairs_by_id(measurements, scenes_root) + list(extra)
    rows = []
    for pair in pairs:
        for name, kind in ((pair.rise_scene, "rise"), (pair.float_scene, "float")):
            m = measurements.get(name)
            if m is None or m["kind"] != kind:
                raise CranberryError(f"no {kind} measurement for scene {name!r} under {results_dir}")
        rows.append(compare(pair, measurements[pair.rise_scene], measurements[pair.float_scene]))
    return pd.DataFrame(rows, columns=COLUMNS)
