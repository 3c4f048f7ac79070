"""Classroom notebooks: student versions with the solution cells emptied, and answer checks.

A solution cell carries the tag ``solution`` in its metadata
(``{"tags": ["solution"]}``). :func:`student_version` keeps the cell's
leading comment lines (the task, as the instructor wrote it) and removes
the code, or replaces a Markdown answer with a prompt, so the student
notebook still runs top to bottom. Check cells call :func:`check`, which
reports a gap ("not done yet") instead of failing when the student has not
defined the name, and compares with the reference value when they have.
"""

from __future__ import annotations

import json
import math
import warnings
from pathlib import Path

from pipeline.core.errors import CranberryError
from pipeline.core.yamlio import cut

SOLUTION_TAG = "solution"
GAP_CODE = "# (solution removed: write your code here)\n"
GAP_MARKDOWN = "*Your answer here.* (solution removed)"
#: the notebook format version read (Jupyter's since 2015; an older notebook is saved anew by Jupyter)
FORMAT = 4


def is_solution(cell) -> bool:
    return SOLUTION_TAG in cell.get("metadata", {}).get("tags", [])


def student_version(nb):
    """A copy of the notebook ``nb`` (nbformat node) with every solution cell emptied, outputs cleared."""
    import copy

    student = copy.deepcopy(nb)
    for cell in student.cells:
        if cell.cell_type == "code":
            cell.outputs, cell.execution_count = [], None
        if not is_solution(cell):
            continue
        if cell.cell_type == "code":
            lines = cell.source.splitlines()
            task = []
            for line in lines:
                if not line.lstrip().startswith("#"):
                    break
                task.append(line)
            cell.source = "\n".join(task) + ("\n" if task else "") + GAP_CODE
        else:
            cell.source = GAP_MARKDOWN
        cell.metadata["tags"] = [t for t in cell.metadata.get("tags", []) if t != SOLUTION_TAG] + ["exercise"]
    return student


def read_notebook(path: Path):
    """The Jupyter notebook ``path`` (format version 4); a one-line error naming it when it is unreadable or
    not a notebook (not JSON, not a JSON object, another format version, against the schema). The raw JSON
    is checked first: nbformat's reader fails on malformed input with any exception."""
    import nbformat

    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise CranberryError(f"unreadable notebook ({exc})", path) from exc
    if problem := _notebook_problem(text):
        raise CranberryError(f"not a Jupyter notebook ({problem})", path)
    return nbformat.reads(text, as_version=4)


def _notebook_problem(text: str) -> str | None:
    """Why the JSON ``text`` is not a notebook of format version :data:`FORMAT` (None when it is one)."""
    import nbformat

    try:
        data = json.loads(text)
    except ValueError as exc:
        return f"not valid JSON: {exc}"
    if not isinstance(data, dict):
        return f"a notebook is a JSON object, got {cut(text.strip())}"
    major, minor, cells = data.get("nbformat"), data.get("nbformat_minor", 0), data.get("cells")
    if not _is_int(major) or major != FORMAT:
        found = f"'nbformat' is {cut(json.dumps(major))}" if "nbformat" in data else "no 'nbformat' key"
        return f"{found}, not format version {FORMAT} (an older notebook: open and save it in Jupyter)"
    if not _is_int(minor):
        return f"'nbformat_minor' is {cut(json.dumps(minor))}, not an integer"
    if not (isinstance(cells, list) and all(_is_cell(c) for c in cells)):
        return "'cells' must be a list of cell objects, each with a 'cell_type'"  # what nbformat.validate assumes
    with warnings.catch_warnings():  # nbformat.reads validates again, and warns then of what it would repair
        warnings.simplefilter("ignore")
        try:
            nbformat.validate(data)
        except nbformat.ValidationError as exc:
            return str(exc).strip().splitlines()[0]
    return None


def _is_int(x) -> bool:
    return isinstance(x, int) and not isinstance(x, bool)


def _is_cell(x) -> bool:
    """Whether ``x`` is a mapping with a string ``cell_type`` and, if any, ``id`` (nbformat's validator and its
    repair of ids fail on anything else)."""
    return isinstance(x, dict) and isinstance(x.get("cell_type"), str) and isinstance(x.get("id", ""), str)


def write_student_version(notebook: str | Path, out: str | Path | None = None) -> tuple[Path, int]:
    """Write ``out`` (default ``<name>.student.ipynb`` beside it); return it and the number of gaps."""
    import nbformat

    from pipeline.core.atomic import atomic_path

    notebook = Path(notebook)
    nb = read_notebook(notebook)
    gaps = sum(is_solution(c) for c in nb.cells)
    if not gaps:
        raise CranberryError(f"no cells tagged {SOLUTION_TAG!r}: nothing to remove", notebook)
    out = Path(out) if out else notebook.with_name(notebook.stem + ".student.ipynb")
    with atomic_path(out) as tmp:
        nbformat.write(student_version(nb), tmp)
    return out, gaps


def check(name: str, namespace: dict, expected: float, rel: float = 0.05) -> bool | None:
    """Report whether the student's ``namespace[name]`` matches ``expected`` within ``rel``.

    Returns None (and prints the gap) when ``name`` is not defined yet, so a
    student notebook with its solutions removed still runs to the end.
    """
    if name not in namespace:
        print(f"gap: '{name}' is not defined yet: complete the exercise above")
        return None
    try:
        value = float(namespace[name])
    except (TypeError, ValueError):
        print(f"check: '{name}' should be a number, got {namespace[name]!r}")
        return False
    ok = math.isfinite(value) and abs(value - expected) <= rel * abs(expected)
    print(
        f"check: {name} = {value:.5g}, reference {expected:.5g}: "
        + ("agrees" if ok else f"differs by more than {rel:.0%}")
    )
    return ok
