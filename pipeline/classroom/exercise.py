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

import math
from pathlib import Path

SOLUTION_TAG = "solution"
GAP_CODE = "# (solution removed: write your code here)\n"
GAP_MARKDOWN = "*Your answer here.* (solution removed)"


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


def write_student_version(notebook: str | Path, out: str | Path | None = None) -> tuple[Path, int]:
    """Write ``out`` (default ``<name>.student.ipynb`` beside it); return it and the number of gaps."""
    import nbformat

    from pipeline.core.atomic import atomic_path
    from pipeline.core.errors import CranberryError

    notebook = Path(notebook)
    try:
        nb = nbformat.read(notebook, as_version=4)
    except (OSError, ValueError, nbformat.reader.NotJSONError) as exc:
        raise CranberryError(f"unreadable notebook ({exc})", notebook) from exc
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
