"""Coverage of the quoted errors on fresh random synthetic scenes (issue 13, "Plausible numbers, honest errors").

For each kind, renders ``--n`` scenes with the project's renderers
(``pipeline/kinds/<kind>/synth.py``), their parameters drawn at random in
realistic ranges (:data:`DRAWS`), analyses each (``pipeline.core.analysis.analyze``,
as ``cranberry analyze`` does) and writes ``results/bench/coverage_<kind>.csv``:

    scene, seed, quantity, truth, measured, quoted_err, z

one row per measured quantity with a truth (pile: also the outline's height, toe-to-toe width and
berry radius, :data:`EXTRA_Q`; float: per berry ``h_over_R[i]``,
``radius_m[i]``, ``density_ratio[i]`` (buoyancy only, against the cubic at the true h/R) and
``density_ratio_surface_tension[i]`` (where the scene models the berry's meniscus), matched to the truth by x;
``h_over_R_mean`` against the true mean of the berries it is over (``in_h_over_R_mean``, matched by x: where
some berries are not measured the scene's mean over all of them is another quantity);
values the measurement marks ``model``, ``assumed`` or ``given`` in its ``sources``
are not measurements and are left out); ``z = (measured - truth) / quoted_err``.
A failed analysis is a row with quantity ``analysis``, its one-line error in ``measured``.
The per-quantity summary (rows, rms z, fraction |z| <= 2, max |z|) is printed
and written to ``coverage_<kind>_summary.csv``.

Seeds: the check split uses seeds 20000 + i, the floor split (``--split floor``,
files ``coverage_<kind>_floor*.csv``) 30000 + i, the test suite's small version
(``tests/test_coverage.py``) 40000 + i; nothing else uses these ranges, and
error floors are set on the floor split only.

``--raytraced`` (float and pile): POV-Ray scenes instead (:data:`RAYTRACED_DRAWS`,
``validation/povray_scenes.py``: real optics, the front glass and its meniscus, shading, 2-10 min each on
2 busy cores), seeds 50000 + i (check), 60000 + i (floor), 70000 + i (test), files
``coverage_<kind>_raytraced[_floor]*.csv``; float berries in the paper's density range 0.6-0.9 or, in 40 %
of the scenes, 0.3-0.95, the camera level with the surface, 2 cm above or 1 cm below it. The quoted
errors must cover both sets: the synthetic one alone cannot show what real optics add.

Cluster scenes cost a simulation sweep each (24-73 s); ``--cluster-fit K``
fits A, Bo and tau on the first K of them and measures only the detection
quantities (n_berries, boom_radius_px, g_r_peak_r_over_R) on the others; ``--first F --reuse``
analyses scenes F, F + 1, ... again (e.g. to fit more of them) into ``coverage_<kind>_fromF.csv``.

    nice -n 10 python benchmarks/bench_coverage.py [--kinds rise float pile cluster] [--n 40] [--split check]
    nice -n 10 python benchmarks/bench_coverage.py --raytraced --kinds float pile --n 10 [--split floor]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pipeline.core.errors import CranberryError  # noqa: E402
from pipeline.kinds import get_kind  # noqa: E402

OUT = ROOT / "results" / "bench"
SEED_BASE = {"check": 20000, "floor": 30000, "test": 40000}
#: the ray-traced set's seeds (``--raytraced``), apart from the synthetic ones and from validation/'s (1-13)
RAYTRACED_SEED_BASE = {"check": 50000, "floor": 60000, "test": 70000}
COLUMNS = ["scene", "seed", "quantity", "truth", "measured", "quoted_err", "z"]
CLUSTER_DETECTION_Q = ("n_berries", "boom_radius_px", "g_r_peak_r_over_R")
#: measured quantities scored beside the kind's own (``Kind.quantities``): the pile outline's
EXTRA_Q = {"pile": ("height_px", "base_diameter_px", "radius_px", "height_m", "base_diameter_m")}


def _rise(folder: Path, rng: np.random.Generator, seed: int) -> Path:
    from pipeline._shared.scenefolder import video_name
    from pipeline.kinds.rise.synth import RiseSpec, render_rise

    terminal = rng.random() < 0.2
    codec = "libx265" if rng.random() < 0.2 else "libx264"
    spec = RiseSpec(
        seed=seed,
        fps=float(rng.choice([60.0, 120.0, 120.0, 240.0])),
        px_per_m=float(rng.uniform(1600.0, 2600.0)),
        radius_m=float(rng.uniform(0.005, 0.009)),
        density_ratio=float(rng.uniform(0.6, 0.9)),
        release_s=float(rng.uniform(-1.0, -0.3) if terminal else rng.uniform(0.05, 0.2)),
        drift_px_s=float(rng.uniform(-40.0, 40.0)),
        wobble_px=float(rng.uniform(0.0, 4.0)),
        exposure=float(rng.uniform(0.2, 1.0)),
        noise_sigma=float(rng.uniform(1.0, 4.0)),
        gain=float(rng.uniform(0.4, 1.0)),
        uneven_light=float(rng.uniform(0.1, 0.5)),
        drop_fraction=float(rng.uniform(0.0, 0.08)) if rng.random() < 0.3 else 0.0,
        vfr_jitter=float(rng.uniform(0.0, 0.2)) if rng.random() < 0.3 else 0.0,
        codec=codec,
    )
    return render_rise(folder, spec, media_name=video_name("rise", codec))


def _pile(folder: Path, rng: np.random.Generator, seed: int) -> Path:
    from pipeline.kinds.pile.synth import PRESETS, PileSpec, render_pile

    left = float(rng.uniform(21.0, 39.0))
    params = {
        "seed": seed,
        "left_deg": left,
        "right_deg": left + float(rng.uniform(-4.0, 4.0)),
        "roll_deg": float(rng.uniform(-2.0, 2.0)),
        "size_spread": float(rng.uniform(0.0, 0.25)),
        "radius_m": float(rng.uniform(0.005, 0.0065)),
        "px_per_m": float(rng.uniform(950.0, 1250.0)),
        "half_base_frac": float(rng.uniform(0.27, 0.36)),
        "noise_sigma": float(rng.uniform(1.0, 4.0)),
        "gain": float(rng.uniform(0.45, 1.0)),
        "uneven_light": float(rng.uniform(0.1, 0.5)),
        "media": str(rng.choice(["pile.jpg", "pile.jpg", "pile.png"])),
    }
    if rng.random() < 0.15:  # a growing heap filmed (the video preset's frame and scale)
        params.update(PRESETS["video"], px_per_m=float(rng.uniform(850.0, 1050.0)))
    return render_pile(folder, PileSpec(**params))


def _preset_draw(kind: str, presets: list[str]):
    """A renderer's own seeded draws (its ``render_preset``) under a preset chosen at random."""

    def draw(folder: Path, rng: np.random.Generator, seed: int) -> Path:
        return get_kind(kind).stages().render(folder, seed, str(rng.choice(presets)))

    return draw


#: kind -> scene drawer (folder, rng, seed) -> folder
DRAWS = {
    "rise": _rise,
    "pile": _pile,
    "float": _preset_draw("float", ["default", "default", "jpg", "video", "dim", "tilted", "line", "dark", "crowded"]),
    "cluster": _preset_draw("cluster", ["default", "default", "sparse", "shrink", "dim", "hevc"]),
}


def _raytraced_float(folder: Path, rng: np.random.Generator, seed: int) -> Path:
    """A POV-Ray float scene (:func:`validation.povray_scenes.make_float`): berries in the paper's density
    range 0.6-0.9 or a wider one, the camera level with the water, a little above or below it."""
    from validation.povray_scenes import make_float

    wide = rng.random() < 0.4
    return make_float(
        folder,
        seed,
        camera_height_m=float(rng.choice([0.001, 0.001, 0.001, 0.02, -0.01])),
        distance_m=float(rng.uniform(0.45, 0.75)),
        dyed=bool(rng.random() < 0.5),
        density_ratio_range=(0.3, 0.95) if wide else (0.6, 0.9),
        media=str(rng.choice(["float.png", "float.jpg"])),
    )


def _raytraced_pile(folder: Path, rng: np.random.Generator, seed: int) -> Path:
    """A POV-Ray heap (:func:`validation.povray_scenes.make_pile`) filmed from 0.6-1.3 m."""
    from validation.povray_scenes import make_pile

    return make_pile(
        folder, seed, distance_m=float(rng.uniform(0.6, 1.3)), media=str(rng.choice(["pile.png", "pile.jpg"]))
    )


#: kind -> ray-traced scene drawer (``--raytraced``)
RAYTRACED_DRAWS = {"float": _raytraced_float, "pile": _raytraced_pile}


def _z(truth: float, measured: float, err: float) -> float:
    """(measured - truth) / err; an exact quoted value (err 0, e.g. a count) scores 0 when right, inf when wrong."""
    if not math.isfinite(measured):
        return math.nan
    if err == 0:
        return 0.0 if measured == truth else math.inf
    return (measured - truth) / err


def _true_berry(b: dict, true_berries: list[dict]) -> dict | None:
    """The true berry nearest in x to the measured ``b``, None where none lies within its radius."""
    if not true_berries:
        return None
    t = min(true_berries, key=lambda tb: abs(tb["x_px"] - b["x_px"]))
    return t if abs(t["x_px"] - b["x_px"]) <= t["radius_px"] else None


def float_mean_truth(m: dict, truth: dict) -> float | None:
    """The true h/R mean of the berries a float measurement's ``h_over_R_mean`` is over (``in_h_over_R_mean``):
    the scene's own over all its berries is another quantity where some are not measured. The scene's
    ``h_over_R_mean`` for a measurement without the flags; None where one of its berries matches no true one."""
    if not any("in_h_over_R_mean" in b for b in m.get("berries", [])):
        return truth.get("h_over_R_mean")
    matched = [_true_berry(b, truth.get("berries", [])) for b in m["berries"] if b["in_h_over_R_mean"]]
    if not matched or any(t is None for t in matched):
        return None
    return float(np.mean([t["h_over_R"] for t in matched]))


def quantity_rows(kind: str, m: dict, truth: dict, only: tuple[str, ...] | None = None) -> list[tuple]:
    """(quantity, truth, measured, quoted_err) for every measured quantity of ``m`` with a truth."""
    sources = m.get("sources") or {}
    if kind == "float":
        truth = {**truth, "h_over_R_mean": float_mean_truth(m, truth)}
    rows = []
    for q in only or get_kind(kind).quantities + EXTRA_Q.get(kind, ()):
        if (
            m.get(q) is not None
            and truth.get(q) is not None
            and sources.get(q, "measured") == "measured"
            and f"{q}_err" in m
        ):
            rows.append((q, float(truth[q]), float(m[q]), float(m[f"{q}_err"])))
    if kind == "float":
        for i, b in enumerate(m.get("berries", [])):
            t = _true_berry(b, truth.get("berries", []))
            if t is None:
                continue
            for q, tq in (
                ("h_over_R", "h_over_R"),
                ("radius_m", "radius_m"),
                ("density_ratio", "density_ratio_buoyancy_only"),
                ("density_ratio_surface_tension", "density_ratio"),
            ):
                # the surface-tension density is scored only where the scene has the berry's meniscus (a
                # contact angle in the truth; the POV-Ray scenes model none)
                if q == "density_ratio_surface_tension" and "contact_angle_deg" not in t:
                    continue
                if b.get(q) is not None and b.get(f"{q}_err") is not None and tq in t:
                    rows.append((f"{q}[{i}]", float(t[tq]), float(b[q]), float(b[f"{q}_err"])))
    return rows


def _cluster_detection(scene_dir: Path) -> dict:
    """The cluster detection quantities without the model fit (tracking and measurement only)."""
    from pipeline.core.analysis import track
    from pipeline.core.scene import load_scene
    from pipeline.kinds.cluster.fit import detection_fields
    from pipeline.kinds.cluster.measure import measure

    scene = load_scene(scene_dir)
    with tempfile.TemporaryDirectory() as tmp:
        detections = track(scene, Path(tmp))
    return detection_fields(scene, measure(scene, detections))


def run_kind(
    kind: str,
    n: int,
    split: str,
    work: Path,
    cluster_fit: int = 0,
    reuse: bool = False,
    out_csv: Path | None = None,
    first: int = 0,
    raytraced: bool = False,
) -> pd.DataFrame:
    """Render (unless ``reuse`` finds them) and analyse ``n`` scenes of ``kind`` in ``work``; the table of
    :data:`COLUMNS`, also written to ``out_csv`` (when given) after each scene. ``raytraced``: the POV-Ray
    scenes of :data:`RAYTRACED_DRAWS` instead of the synthetic ones."""
    from pipeline.core.analysis import analyze

    draws, bases = (RAYTRACED_DRAWS, RAYTRACED_SEED_BASE) if raytraced else (DRAWS, SEED_BASE)
    rows = []
    for i in range(first, first + n):
        seed = bases[split] + i
        name = f"{kind}{'-rt' if raytraced else ''}-{seed}"
        folder = work / name
        start = time.perf_counter()
        draw_rng = np.random.default_rng([seed, 13])
        try:
            if not (reuse and (folder / "truth.json").is_file()):
                draws[kind](folder, draw_rng, seed)
            truth = json.loads((folder / "truth.json").read_text())
            if kind == "cluster" and i >= first + cluster_fit:
                m, only = _cluster_detection(folder), CLUSTER_DETECTION_Q
            else:
                m, only = analyze(folder, work / f"{name}-out"), None
            found = quantity_rows(kind, m, truth, only)
        except CranberryError as exc:
            found = [("analysis", math.nan, str(exc), math.nan)]
        rows += [(name, seed, q, t, v, e, _z(t, v, e) if q != "analysis" else math.nan) for q, t, v, e in found]
        if out_csv is not None:
            pd.DataFrame(rows, columns=COLUMNS).to_csv(out_csv, index=False)
        print(f"{name}: {len(found)} rows in {time.perf_counter() - start:.1f} s", flush=True)
    return pd.DataFrame(rows, columns=COLUMNS)


def summarize(table: pd.DataFrame) -> pd.DataFrame:
    """Per quantity (float's per-berry ones pooled): rows, rms z, fraction |z| <= 2, max |z|, failures."""
    t = table.assign(quantity=table["quantity"].str.replace(r"\[\d+\]$", "", regex=True))
    out = []
    for q, g in t.groupby("quantity", sort=False):
        z = pd.to_numeric(g["z"], errors="coerce").dropna().to_numpy()
        out.append(
            {
                "quantity": q,
                "rows": len(g),
                "rms_z": float(np.sqrt(np.mean(z**2))) if z.size else math.nan,
                "frac_abs_z_le_2": float(np.mean(np.abs(z) <= 2)) if z.size else math.nan,
                "max_abs_z": float(np.abs(z).max()) if z.size else math.nan,
            }
        )
    return pd.DataFrame(out)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--kinds", nargs="+", default=["rise", "float", "pile", "cluster"], choices=sorted(DRAWS))
    p.add_argument("--n", type=int, default=40, help="scenes per kind")
    p.add_argument("--split", choices=("check", "floor"), default="check")
    p.add_argument("--cluster-fit", type=int, default=10, help="cluster scenes with the full model fit")
    p.add_argument("--work", type=Path, help="folder for the scenes and their results (default: a temporary one)")
    p.add_argument("--reuse", action="store_true", help="analyse the scenes already rendered in --work again")
    p.add_argument("--first", type=int, default=0, help="start at scene FIRST (files get _fromFIRST): extend a run")
    p.add_argument(
        "--raytraced",
        action="store_true",
        help=f"POV-Ray scenes (kinds {', '.join(sorted(RAYTRACED_DRAWS))}) instead of synthetic ones (_raytraced files)",
    )
    a = p.parse_args(argv)
    if a.raytraced and not set(a.kinds) <= set(RAYTRACED_DRAWS):
        p.error(f"--raytraced has the kinds {', '.join(sorted(RAYTRACED_DRAWS))} only")
    OUT.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        work = a.work or Path(tmp)
        for kind in a.kinds:
            stem = (
                OUT
                / f"coverage_{kind}{'_raytraced' if a.raytraced else ''}{'' if a.split == 'check' else '_' + a.split}"
                f"{f'_from{a.first}' if a.first else ''}"
            )
            table = run_kind(
                kind, a.n, a.split, work, a.cluster_fit, a.reuse, Path(f"{stem}.csv"), a.first, a.raytraced
            )
            summary = summarize(table)
            summary.to_csv(f"{stem}_summary.csv", index=False)
            which = "ray-traced" if a.raytraced else "synthetic"
            print(f"\n{kind} ({which}, {a.split} split, {a.n} scenes)\n{summary.to_string(index=False)}\n", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
