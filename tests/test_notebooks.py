"""Classroom notebooks: each runs top to bottom, regenerates its kind's paper figures, and so does
its student version (solution cells emptied by `cranberry exercise`), which reports its gaps."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from tests.helpers import ROOT

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

NOTEBOOKS = sorted(p for p in (ROOT / "notebooks").glob("*.ipynb") if not p.name.endswith(".student.ipynb"))


def execute(path: Path):
    nb = nbformat.read(path, as_version=4)
    client = nbclient.NotebookClient(
        nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(ROOT / "notebooks")}}
    )
    client.execute()  # raises CellExecutionError on the first failing cell
    return nb


def text_of(nb) -> str:
    return "\n".join(o.get("text", "") for c in nb.cells if c.cell_type == "code" for o in c.outputs)


def test_one_notebook_per_registered_problem():
    from pipeline.kinds import KINDS

    names = {p.stem for p in NOTEBOOKS}
    assert "rise" in names and names <= set(KINDS)


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_and_student_version_run(cranberry, path, tmp_path):
    from pipeline.classroom.exercise import is_solution
    from pipeline.kinds import KINDS

    source = nbformat.read(path, as_version=4)
    solutions = [c for c in source.cells if is_solution(c)]
    assert solutions, "a classroom notebook marks its solution cells"
    assert "from pipeline" in "".join(c.source for c in source.cells)  # it calls the package

    student = tmp_path / f"{path.stem}.student.ipynb"
    proc = cranberry("exercise", str(path), "--out", str(student))
    assert proc.returncode == 0, proc.stderr
    assert f"{len(solutions)} solution cells emptied" in proc.stdout
    nb = nbformat.read(student, as_version=4)
    assert not any(is_solution(c) for c in nb.cells)
    code_solutions = [c for c in solutions if c.cell_type == "code"]
    for cell in code_solutions:  # the task comments stay, the code goes
        assert cell.source not in "".join(c.source for c in nb.cells)

    with ThreadPoolExecutor(2) as pool:  # both versions at once: one kernel each
        full, out = (text_of(nb) for nb in pool.map(execute, [path, student]))
    for name in KINDS[path.stem].figure_files:
        assert name in full, f"{path.name} does not regenerate {name}"
    assert "gap:" not in full and "differs" not in full
    assert out.count("gap:") == len(code_solutions)
    for name in KINDS[path.stem].figure_files:
        assert name in out


def test_exercise_refuses_notebook_without_solutions(cranberry, tmp_path):
    nb = nbformat.v4.new_notebook()
    nb.cells.append(nbformat.v4.new_code_cell("x = 1"))
    path = tmp_path / "plain.ipynb"
    nbformat.write(nb, path)
    proc = cranberry("exercise", str(path))
    assert proc.returncode == 2 and "no cells tagged 'solution'" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
