"""Practice sets: one synthetic scene per student with hidden truth, and their grading.

``make_practice_set`` renders, for every student, one scene of a kind through
that kind's registered ``render`` stage (so any registered kind works), with a
seed drawn from the student id and an instructor secret: each student gets
different parameters, the same roster and secret give the same set again, and
a student who has the code cannot re-derive the truth without the secret.
The folder it writes::

    DIR/scenes/<scene>/          handed out: scene.yaml + media (no truth.json)
    DIR/hidden/<scene>.json      the renderer's truth, for the instructor only (0600, folder 0700)
    DIR/hidden/practice.json     kind, preset, secret (0600)
    DIR/roster.csv               student, scene, kind, preset
    DIR/submission_template.csv  one row per student and gradable quantity

``grade_practice`` grades a submissions table against the hidden truth (the
truth has no uncertainty, so ``z`` uses the student's own).
"""

from __future__ import annotations

import hashlib
import secrets
import shutil
from pathlib import Path

import pandas as pd
import yaml

from pipeline.classroom.grading import grade_rows, read_submissions, unit_of
from pipeline.classroom.html import safe_names
from pipeline.core.atomic import atomic_path, write_csv, write_json
from pipeline.core.errors import CranberryError
from pipeline.core.jsonio import read_json_object
from pipeline.core.yamlio import show
from pipeline.kinds import get_kind


def student_seed(student: str, kind: str, secret: str) -> int:
    """A 31-bit render seed from the student id, the kind and the instructor's secret (SHA-256)."""
    digest = hashlib.sha256(f"{secret}\0{kind}\0{student}".encode()).digest()
    return int.from_bytes(digest[:4], "big") & 0x7FFFFFFF


def scene_names(kind: str, students: list[str]) -> dict[str, str]:
    """A folder-safe scene name per student, one-to-one: ``<kind>-<ascii slug>-<6 hex of the id>`` (the whole
    SHA-256 where two ids' would coincide: :func:`~pipeline.classroom.html.safe_names`)."""
    return {student: f"{kind}-{name}" for student, name in safe_names(students).items()}


def gradable(kind: str, truth: dict) -> tuple[str, ...]:
    """The kind's summary quantities that the truth gives as numbers."""
    return tuple(
        q
        for q in get_kind(kind).quantities
        if isinstance(truth.get(q), (int, float)) and not isinstance(truth.get(q), bool)
    )


def _presets(kind: str) -> dict[str, str]:
    return get_kind(kind).stages().presets


def make_practice_set(
    kind: str,
    students: list[str],
    out_dir: str | Path,
    preset: str = "default",
    secret: str | None = None,
    progress: bool = False,
) -> pd.DataFrame:
    """Render one scene per student into ``out_dir`` (layout in the module docstring); return the roster.

    With ``progress`` a bar on stderr counts the students rendered (seconds each).
    """
    from tqdm import tqdm

    out_dir = Path(out_dir)
    k = get_kind(kind)
    if preset not in _presets(kind):
        raise CranberryError(f"unknown preset {preset!r} for {kind} (known: {', '.join(_presets(kind))})")
    students = [s.strip() for s in students if s and s.strip()]
    if not students:
        raise CranberryError("no students given for the practice set")
    if len(set(students)) != len(students):
        dup = sorted({s for s in students if students.count(s) > 1})
        raise CranberryError(f"student ids appear twice: {', '.join(dup)}")
    hidden = out_dir / "hidden"
    settings_path = hidden / "practice.json"
    if secret is None and settings_path.is_file():
        secret = read_json_object(settings_path, "the practice settings").get("secret")
        if not isinstance(secret, (str, type(None))):
            raise CranberryError(f"'secret' must be a string, got {show(secret)}", settings_path)
    secret = secret or secrets.token_hex(16)
    rows, template = [], []
    names = scene_names(kind, students)
    for student in tqdm(students, disable=not progress, desc=f"practice {kind}", unit="student"):
        name = names[student]
        folder = out_dir / "scenes" / name
        if folder.exists():
            shutil.rmtree(folder)
        k.stages().render(folder, student_seed(student, kind, secret), preset)
        truth_file = folder / "truth.json"
        truth = read_json_object(truth_file, "a truth file")
        write_json(hidden / f"{name}.json", truth, private=True)
        truth_file.unlink()
        _anonymise(folder / "scene.yaml", name)
        rows.append({"student": student, "scene": name, "kind": kind, "preset": preset})
        template += [
            {"student": student, "scene": name, "quantity": q, "value": "", "uncertainty": "", "unit": unit_of(q)}
            for q in gradable(kind, truth)
        ]
    write_json(settings_path, {"kind": kind, "preset": preset, "secret": secret}, private=True)
    hidden.chmod(0o700)
    roster = pd.DataFrame(rows)
    write_csv(out_dir / "roster.csv", roster)
    write_csv(out_dir / "submission_template.csv", pd.DataFrame(template))
    return roster


def _anonymise(yaml_path: Path, name: str) -> None:
    """Replace a berry id that would reveal the render seed with the scene name."""
    data = yaml.safe_load(yaml_path.read_text())
    if isinstance(data.get("cranberry"), dict) and "id" in data["cranberry"]:
        data["cranberry"]["id"] = name
        with atomic_path(yaml_path) as tmp:
            tmp.write_text(yaml.safe_dump(data, sort_keys=False))


def truth_reference(practice_dir: str | Path):
    """A reference lookup (see :func:`pipeline.classroom.grading.grade_rows`) over a practice set's hidden truth."""
    hidden = Path(practice_dir) / "hidden"
    if not hidden.is_dir():
        raise CranberryError("not a practice set (no hidden/ folder)", practice_dir)
    cache: dict[str, tuple | None] = {}

    def lookup(scene: str):
        if scene not in cache:
            path = hidden / f"{scene}.json"
            if "/" in scene or "\\" in scene or scene.startswith(".") or not path.is_file():
                cache[scene] = None
            else:
                truth = read_json_object(path, "a truth file")
                kind = truth.get("kind")
                if not isinstance(kind, str):
                    raise CranberryError(f"'kind' must name the scene kind, got {show(kind)}", path)
                get_kind(kind, path)  # one naming the file for a kind not registered
                cache[scene] = (kind, {q: (float(truth[q]), None) for q in gradable(kind, truth)})
        return cache[scene]

    return lookup


def grade_practice(
    submissions: str | Path, practice_dir: str | Path, tolerance: dict[str, float] | None = None
) -> pd.DataFrame:
    """Grade a submissions CSV against a practice set's hidden truth (one row per submission row)."""
    lookup = truth_reference(practice_dir)

    def quantities(kind: str) -> tuple[str, ...]:
        return get_kind(kind).quantities

    return grade_rows(read_submissions(submissions), lookup, quantities, tolerance)
