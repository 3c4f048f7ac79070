"""Bad numbers given to ``cranberry simulate`` and ``cranberry render``: one line naming the option, exit status 2."""

import pandas as pd
import pytest

TWO_BERRIES = "x,y\n0,0\n3,0\n"


@pytest.fixture
def simulate(cranberry, monkeypatch):
    """``simulate(*args, cwd=...)``: ``cranberry simulate ARGS --quiet`` in this process, PATH bare."""
    monkeypatch.setenv("PATH", "/usr/bin:/bin")
    return lambda *args, cwd: cranberry("simulate", *args, "--quiet", cwd=cwd)


def one_line(proc) -> str:
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    return lines[0]


@pytest.mark.parametrize(
    "extra, needle",
    [
        (("--save-every", "nan"), "--save-every nan must be finite and non-negative"),
        (("--save-every", -1), "--save-every -1.0 must be finite"),
        (("--save-every", "inf"), "--save-every inf must be finite"),
        (("--observe-every", "nan"), "--observe-every nan must be finite and non-negative"),
        (("--observe-every", -1), "--observe-every -1.0 must be finite"),
        (("--threads", -1), "--threads -1 must be at least 1"),
        (("--threads", 0), "--threads 0 must be at least 1"),
        (("--seed", -1), "--seed -1 must be a non-negative integer"),
        (("--mpirun", 0, "--engine", "lammps"), "--mpirun 0 must be at least 1"),
    ],
)
def test_bad_option_is_one_line_naming_it_before_the_placement(simulate, tmp_path, monkeypatch, extra, needle):
    import models.aggregation

    def placement(*args, **kwargs):
        raise AssertionError("placed before the options were checked")

    monkeypatch.setattr(models.aggregation, "place_berries", placement)
    proc = simulate("--n", 20, "--boom-radius", 8, "--t-end", 1, "--out", "run", *extra, cwd=tmp_path)
    assert needle in one_line(proc)
    assert not (tmp_path / "run" / "final.csv").exists()


def test_zero_intervals_mean_only_the_start_and_the_end(simulate, tmp_path):
    """--observe-every 0 (a cluster scene's sweep passes it) and --save-every 0: the start and the end, as --help says."""
    (tmp_path / "two.csv").write_text(TWO_BERRIES)
    args = ("--init", "two.csv", "--boom-radius", 8, "--t-end", 0.2, "--dt", 0.01, "--out", "run")
    proc = simulate(*args, "--observe-every", 0, "--save-every", 0, "--threads", 1, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert list(pd.read_csv(tmp_path / "run" / "observables.csv")["t"]) == pytest.approx([0.0, 0.2])


def test_adaptive_observations_beyond_the_work_limit_are_refused_before_the_run(simulate, tmp_path):
    """Each observation of an adaptive run ends a step: more rows than --max-work allows is refused up front
    (a tiny --observe-every hung building its event times)."""
    (tmp_path / "two.csv").write_text(TWO_BERRIES)
    args = ("--init", "two.csv", "--boom-radius", 8, "--t-end", 1, "--integrator", "adaptive", "--out", "run")
    line = one_line(simulate(*args, "--observe-every", 0.01, "--max-work", 100, cwd=tmp_path))
    assert "102 rows" in line and "--max-work" in line and "--observe-every" in line
    line = one_line(simulate(*args, "--observe-every", 1e-300, cwd=tmp_path))
    assert "rows" in line and "--max-work" in line
    assert not (tmp_path / "run" / "observables.csv").exists()


@pytest.mark.parametrize("x", ["1e300", "1e10", "-2e6"])
def test_init_position_beyond_any_boom_is_one_line(simulate, tmp_path, x):
    """A position farther than MAX_BOOM_RADIUS (1e6 R) from the centre: 1e300 overflowed the duplicate check."""
    (tmp_path / "far.csv").write_text(f"x,y\n2,0\n{x},0\n")
    proc = simulate("--init", "far.csv", "--boom-radius", 8, "--t-end", 1, "--out", "run", cwd=tmp_path)
    line = one_line(proc)
    assert "far.csv" in line and "row 3" in line and "1e+06 R" in line
    assert not (tmp_path / "run" / "final.csv").exists()


@pytest.mark.parametrize("every, dump", [(0, None), (1e300, 20), (0.05, 5)])
def test_lammps_save_every(simulate, tmp_path, every, dump):
    """--save-every 0 is the start and the end for the lammps engine too (it dumped every step); one longer than
    the run is one dump at its end (it overflowed LAMMPS' step count, or dumped only the start)."""
    (tmp_path / "two.csv").write_text(TWO_BERRIES)
    args = ("--init", "two.csv", "--boom-radius", 8, "--t-end", 0.2, "--dt", 0.01, "--engine", "lammps")
    proc = simulate(*args, "--deck-only", "--save-every", every, "--out", "run", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    deck = (tmp_path / "run" / "lammps" / "in.lmp").read_text()
    if dump is None:
        assert "dump traj" not in deck
    else:
        assert f"dump traj all custom {dump} " in deck


@pytest.mark.parametrize("seed", [-1, -(10**30)])
def test_render_negative_seed_is_one_line(cranberry, tmp_path, seed):
    proc = cranberry("render", "pile", "--out", "x", "--seed", seed, cwd=tmp_path)
    assert f"--seed {seed} must be a non-negative integer" in one_line(proc)
    assert not (tmp_path / "x").exists()
