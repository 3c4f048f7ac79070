"""``results/report.html``: the whole section's results in one self-contained page.

First what needs a look: the results more than :data:`Z_FLAG` standard
uncertainties from a synthetic scene's truth, and every scene's warnings.
For every scene (every ``results/<scene>/measurement.json``, in name order):
its kind's quantities with uncertainties (and truth, error and z-score when
the scene folder has ``truth.json``), the other fitted values, warnings, the
grade of a ``student:`` entry, the run time, its figures (which hold the
model curves) and videos (the annotated ``annotated.mp4``); scenes of
``scenes_dir`` without a measurement are listed with the end of their
analysis log. Then the regenerated paper figures
(``results/figures/``) and the benchmark notes and figures
(``results/bench/*.md``, ``*.png``). Everything is embedded, so the file opens
offline.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from pipeline.classroom.grading import unit_of
from pipeline.classroom.html import esc, figure, fmt, images, markdown, page, table, video
from pipeline.core.atomic import atomic_path
from pipeline.core.scene import read_truth
from pipeline.core.section import scene_failure
from pipeline.core.summary import summary_rows
from pipeline.kinds import KINDS

#: |z| against truth beyond which a result is flagged at the top of the report
Z_FLAG = 3.0


def _load(path: Path) -> dict | None:
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def collect(results_dir: Path, scenes_dir: Path | None) -> list[dict]:
    """One entry per measured scene: measurement, truth, summary rows, figure and video paths."""
    entries = []
    for path in sorted(Path(results_dir).glob("*/measurement.json")):
        m = _load(path)
        if m is None or m.get("kind") not in KINDS:
            continue
        if scene_failure(results_dir, scenes_dir, path.parent.name):
            continue  # run again and failed since: not a current result
        truth = {}
        if scenes_dir is not None:
            truth = read_truth(Path(scenes_dir) / str(m.get("scene")) / "truth.json")
        names = m.get("figures") or [p.name for p in images(path.parent)]
        figures = [path.parent / n for n in names if isinstance(n, str) and (path.parent / n).is_file()]
        entries.append(
            {
                "m": m,
                "truth": truth,
                "rows": summary_rows(m, truth),
                "figures": figures,
                "videos": images(path.parent, ".mp4"),
                "folder": path.parent,
            }
        )
    return entries


def _worst(rows: list[dict], key: str) -> float:
    vals = [abs(r[key]) for r in rows if isinstance(r[key], float) and math.isfinite(r[key])]
    return max(vals) if vals else math.nan


def _attention(entries: list[dict]) -> str:
    """The results far from truth (|z| > Z_FLAG) and the warnings, each linked to its scene."""

    def link(m: dict) -> str:
        return f'<a href="#scene-{esc(m["scene"])}">{esc(m["scene"])}</a>'

    far = [
        [link(e["m"]), esc(r["quantity"]), fmt(r["value"], 6), fmt(r["uncertainty"], 3), fmt(r["truth"], 6)]
        + [f'<span class="fail">{fmt(r["z_score"], 3)}</span>']
        for e in entries
        for r in e["rows"]
        if isinstance(r["z_score"], float) and math.isfinite(r["z_score"]) and abs(r["z_score"]) > Z_FLAG
    ]
    warned = [
        [link(e["m"]), f'<span class="warn">{esc(w)}</span>'] for e in entries for w in e["m"].get("warnings") or []
    ]
    parts = ["<h2 id='attention'>Needs a look</h2>"]
    if far:
        parts.append(f"<h4>results more than {Z_FLAG:g} standard uncertainties from the truth</h4>")
        parts.append(table(["scene", "quantity", "value", "uncertainty", "truth", "z"], far))
    if warned:
        parts.append("<h4>warnings</h4>" + table(["scene", "warning"], warned))
    if not (far or warned):
        parts.append(f"<p>Nothing: no result more than {Z_FLAG:g} standard uncertainties from truth, no warning.</p>")
    return "\n".join(parts)


def _overview(entries: list[dict]) -> str:
    rows = []
    for e in entries:
        m = e["m"]
        name = esc(m["scene"])
        rows.append(
            [
                f'<a href="#scene-{name}">{name}</a>',
                esc(m["kind"]),
                fmt(m.get("runtime_s"), 3),
                fmt(_worst(e["rows"], "rel_error"), 3),
                fmt(_worst(e["rows"], "z_score"), 3),
                str(len(m.get("warnings") or [])),
            ]
        )
    return table(
        ["scene", "kind", "run time (s)", "worst |rel. error| vs truth", "worst |z| vs truth", "warnings"], rows
    )


def _quantities(e: dict) -> str:
    rows = [
        [
            esc(r["quantity"]),
            esc(unit_of(r["quantity"])),
            fmt(r["value"], 6),
            fmt(r["uncertainty"], 3),
            fmt(r["truth"], 6),
            fmt(r["error"], 3),
            fmt(r["rel_error"], 3),
            fmt(r["z_score"], 3),
            esc(r["source"]),
        ]
        for r in e["rows"]
    ]
    return table(["quantity", "unit", "value", "uncertainty", "truth", "error", "rel. error", "z", "source"], rows)


def _other_values(m: dict, shown: set[str]) -> str:
    """Scalar fields beyond the kind's quantities (with ``_err`` where present)."""
    skip = shown | {f"{q}_err" for q in shown} | {"kind", "scene", "runtime_s", "warnings", "grade", "figures"}
    rows = []
    for key, value in m.items():
        if key in skip or key.endswith("_err") or isinstance(value, (dict, list)):
            continue
        rows.append([esc(key), fmt(value, 6), fmt(m.get(f"{key}_err"), 3)])
    return table(["other value", "value", "uncertainty"], rows) if rows else ""


def _records(m: dict) -> str:
    """Lists of per-item results (e.g. a float scene's ``berries``) as one table each."""
    parts = []
    for key, value in m.items():
        if not (isinstance(value, list) and value and all(isinstance(v, dict) for v in value)):
            continue
        columns = [
            c
            for c in dict.fromkeys(k for v in value for k in v)
            if all(not isinstance(v.get(c), (dict, list)) for v in value)
        ]
        shown = [c for c in columns if not c.endswith("_err")]
        rows = [
            [fmt(i + 1)]
            + [fmt(v.get(c), 5) + (f" ± {fmt(v[c + '_err'], 2)}" if f"{c}_err" in v else "") for c in shown]
            for i, v in enumerate(value)
        ]
        parts.append(f"<h4>{esc(key)}</h4>" + table(["#"] + shown, rows))
    return "".join(parts)


def _grade(m: dict) -> str:
    grade = m.get("grade")
    if not isinstance(grade, dict) or not grade:
        return ""
    rows = []
    for key, g in grade.items():
        ok = g.get("pass")
        rows.append(
            [
                esc(key),
                fmt(g.get("value"), 6),
                fmt(g.get("measured"), 6),
                fmt(g.get("z"), 3),
                f'<span class="{"pass" if ok else "fail"}">{"pass" if ok else "fail"}</span>',
            ]
        )
    return "<h4>student's values (scene.yaml)</h4>" + table(["quantity", "submitted", "measured", "z", "grade"], rows)


def _scene(e: dict) -> str:
    m = e["m"]
    warnings = m.get("warnings") or []
    parts = [
        f'<div class="scene" id="scene-{esc(m["scene"])}"><h3>{esc(m["scene"])} '
        f"<small>({esc(m['kind'])}, {fmt(m.get('runtime_s'), 3)} s"
        f"{', synthetic' if e['truth'] else ''})</small></h3>",
        _quantities(e),
        _other_values(m, {r["quantity"] for r in e["rows"]}),
        _records(m),
        _grade(m),
    ]
    if warnings:
        parts.append("<ul>" + "".join(f'<li class="warn">warning: {esc(w)}</li>' for w in warnings) + "</ul>")
    parts += [figure(p, f"{m['scene']}: {p.name}") for p in e["figures"]]
    parts += [video(p, f"{m['scene']}: {p.name}") for p in e["videos"]]
    return "\n".join(parts) + "</div>"


def _unmeasured(results_dir: Path, scenes_dir: Path | None, measured: set[str]) -> str:
    if scenes_dir is None:
        return ""
    rows = []
    for path in sorted(Path(scenes_dir).glob("*/scene.yaml")):
        name = path.parent.name
        if name in measured:
            continue
        why = scene_failure(results_dir, scenes_dir, name) or "not run"
        rows.append([esc(name), f'<span class="fail">{esc(why)}</span>'])
    return (
        ("<h2 id='failed'>Scenes without a measurement</h2>" + table(["scene", "why (last log line)"], rows))
        if rows
        else ""
    )


def paper_figures(results_dir: Path) -> list[Path]:
    """The regenerated paper figures: each registered kind's files (its paper figures, then its extra charts)
    first, then any other PNG."""
    folder = Path(results_dir) / "figures"
    known = [folder / f for k in KINDS.values() for f in k.figure_files if (folder / f).is_file()]
    others = [p for p in images(folder) if p not in known]
    return known + others


def _benchmarks(results_dir: Path) -> str:
    bench = Path(results_dir) / "bench"
    parts = [
        f'<div class="scene"><p><i>{esc(p.name)}</i></p>{markdown(p.read_text(errors="replace"))}</div>'
        for p in sorted(bench.glob("*.md"))
    ]
    parts += [figure(p) for p in images(bench)]
    return "\n".join(parts) if parts else "<p>No benchmark results in results/bench/ (run benchmarks/*.py).</p>"


def build_report(results_dir: str | Path, scenes_dir: str | Path | None = None) -> str:
    """The report's HTML text."""
    results_dir = Path(results_dir)
    scenes_dir = None if scenes_dir is None else Path(scenes_dir)
    entries = collect(results_dir, scenes_dir)
    kinds = sorted({e["m"]["kind"] for e in entries})
    body = [
        "<h1>cranberry-bog: results</h1>",
        f"<p>{len(entries)} measured scenes ({', '.join(kinds) or 'none'}); values in SI units with "
        "standard uncertainties; truth and error for synthetic scenes.</p>",
        '<nav><a href="#attention">needs a look</a><a href="#overview">overview</a><a href="#scenes">scenes</a>'
        '<a href="#paper">paper figures</a><a href="#bench">benchmarks</a></nav>',
        _attention(entries),
        "<h2 id='overview'>Overview: run time and error per scene</h2>",
        _overview(entries),
        _unmeasured(results_dir, scenes_dir, {e["m"]["scene"] for e in entries}),
        "<h2 id='scenes'>Scenes</h2>",
    ]
    for kind in kinds:
        body.append(f"<h2>{esc(kind)} scenes</h2>")
        body += [_scene(e) for e in entries if e["m"]["kind"] == kind]
    figs = paper_figures(results_dir)
    body.append(
        "<h2 id='paper'>Paper figures (regenerated, measured scenes overlaid; fig*.png are the paper's, "
        "the others extra model charts)</h2>"
    )
    body.append("\n".join(figure(p) for p in figs) or "<p>No figures in results/figures/.</p>")
    body += ["<h2 id='bench'>Benchmarks</h2>", _benchmarks(results_dir)]
    return page("cranberry-bog report", "\n".join(body))


def write_report(results_dir: str | Path, scenes_dir: str | Path | None, out: str | Path) -> Path:
    """Write the report atomically to ``out``."""
    out = Path(out)
    text = build_report(results_dir, scenes_dir)
    with atomic_path(out) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return out
