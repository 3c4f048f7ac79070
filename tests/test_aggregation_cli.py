"""`cranberry simulate` end to end, in a temporary folder."""

import json

import numpy as np
import pandas as pd
import pytest

from tests.helpers import ROOT, run_process


@pytest.fixture
def simulate(cranberry, monkeypatch):
    """``simulate(*args, cwd=...)``: ``cranberry simulate ARGS --quiet`` in this process, PATH bare."""
    monkeypatch.setenv("PATH", "/usr/bin:/bin")
    return lambda *args, cwd: cranberry("simulate", *args, "--quiet", cwd=cwd)


def test_simulate_writes_the_contract_files(simulate, tmp_path):
    proc = simulate(
        "--n",
        20,
        "--boom-radius",
        8,
        "--t-end",
        0.5,
        "--seed",
        3,
        "--dt",
        0.01,
        "--save-every",
        0.25,
        "--out",
        "run",
        cwd=tmp_path,
    )
    assert proc.returncode == 0, proc.stderr
    final = pd.read_csv(tmp_path / "run" / "final.csv")
    assert list(final.columns) == ["x", "y"] and len(final) == 20
    info = json.loads((tmp_path / "run" / "run.json").read_text())
    for key in ("n", "steps", "dt", "wall_s", "particle_steps_per_s", "energy_final"):
        assert key in info
    assert info["n"] == 20 and info["steps"] * info["dt"] == pytest.approx(0.5)
    assert info["escaped_final"] == info["escaped_max"] == 0 and "warning" not in proc.stderr
    obs = pd.read_csv(tmp_path / "run" / "observables.csv")
    assert obs["t"].iloc[-1] == pytest.approx(0.5) and obs["energy"].iloc[-1] == pytest.approx(info["energy_final"])
    traj = np.load(tmp_path / "run" / "trajectory.npz")
    assert traj["x"].shape == (3, 20, 2)
    assert np.allclose(traj["x"][-1], final[["x", "y"]].to_numpy())


def test_dt_scale_multiplies_the_chosen_step(simulate, tmp_path):
    """--dt-scale S: S times the step chosen from the stiffness (a cluster sweep's args.txt gives it every point)."""
    info = {}
    for scale in (1, 3):
        args = ("--n", 20, "--boom-radius", 8, "--t-end", 2, "--seed", 3, "--out", f"run{scale}")
        assert simulate(*args, "--dt-scale", scale, cwd=tmp_path).returncode == 0
        info[scale] = json.loads((tmp_path / f"run{scale}" / "run.json").read_text())
    assert info[3]["dt_scale"] == 3 and info[1]["dt_scale"] == 1
    assert info[3]["dt"] == pytest.approx(3 * info[1]["dt"], rel=0.02)  # each rounded to whole steps of t_end


@pytest.mark.slow
def test_several_points_in_one_process_are_the_single_runs(simulate, tmp_path):
    """--A/--bond lists (a cluster sweep's row per job): each point's folder holds exactly its own single run."""
    common = ("--n", 20, "--boom-radius", 8, "--t-end", 0.5, "--seed", 3, "--save-every", 0.25)
    assert simulate(*common, "--A", 0.5, "--bond", 5, 20, "--out", "row", cwd=tmp_path).returncode == 0
    assert sorted(p.name for p in (tmp_path / "row").iterdir()) == ["A0.5_Bo20", "A0.5_Bo5"]
    for bond in (5, 20):
        assert simulate(*common, "--A", 0.5, "--bond", bond, "--out", f"one{bond}", cwd=tmp_path).returncode == 0
        a = np.load(tmp_path / "row" / f"A0.5_Bo{bond}" / "trajectory.npz")
        b = np.load(tmp_path / f"one{bond}" / "trajectory.npz")
        assert np.array_equal(a["x"], b["x"]) and np.array_equal(a["t"], b["t"])
        info = json.loads((tmp_path / "row" / f"A0.5_Bo{bond}" / "run.json").read_text())
        assert (info["A"], info["bond"]) == (0.5, bond)
    assert simulate(*common, "--grid", "--out", "g", cwd=tmp_path).returncode == 0  # one point, still in a folder
    assert (tmp_path / "g" / "A1_Bo10" / "run.json").is_file()


def test_one_impossible_point_refuses_the_whole_row_before_it_starts(simulate, tmp_path):
    proc = simulate("--n", 20, "--boom-radius", 8, "--t-end", 1e9, "--bond", 5, 10, "--out", "row", cwd=tmp_path)
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1 and "--max-work" in proc.stderr
    assert not (tmp_path / "row").exists() or not any((tmp_path / "row").rglob("run.json"))


def test_raft_figure_from_a_simulate_folder(simulate, cranberry, tmp_path):
    args = ("--n", 30, "--boom-radius", 10, "--boom-final", 6, "--shrink-time", 1, "--t-end", 0.2, "--out", "run")
    assert simulate(*args, "--save-every", 0.1, cwd=tmp_path).returncode == 0
    proc = cranberry("figures", "aggregation", "--raft", "run", "--out", "fig", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "fig" / "fig5b_raft.png").read_bytes()[:4] == b"\x89PNG"
    (tmp_path / "run" / "trajectory.npz").unlink()
    proc = cranberry("figures", "aggregation", "--raft", "run", "--out", "fig", cwd=tmp_path)
    assert proc.returncode == 2 and "no trajectory.npz" in proc.stderr and len(proc.stderr.splitlines()) == 1


def test_a_leaking_boom_is_a_warning_and_in_the_observables(simulate, tmp_path):
    args = ("--n", 60, "--boom-radius", 15, "--boom-final", 6, "--shrink-time", 0.3, "--t-end", 0.6, "--seed", 2)
    proc = simulate(*args, "--out", "run", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    info = json.loads((tmp_path / "run" / "run.json").read_text())
    assert info["escaped_final"] > 0.5 and info["area_fraction_final"] == pytest.approx(
        60 * (1 - info["escaped_final"]) / 36
    )
    before, line = [w for w in proc.stderr.splitlines() if w.startswith("cranberry: warning:")]
    assert "the boom is expected to let berries through" in before and "drag ratio 1.21" in before
    assert f"{100 * info['escaped_final']:.3g} % of the berries ended outside the boom" in line
    assert "shrinking at 30 R/tau" in line and "first at t = " in line
    obs = pd.read_csv(tmp_path / "run" / "observables.csv")
    assert obs["escaped"].iloc[-1] == info["escaped_final"] and obs["escaped"].iloc[0] == 0


def test_raft_of_another_kind_is_one_line(cranberry, tmp_path):
    proc = cranberry("figures", "rise", "--raft", str(tmp_path), "--out", str(tmp_path / "fig"))
    assert proc.returncode == 2 and "--raft draws an aggregation run" in proc.stderr
    assert len(proc.stderr.splitlines()) == 1


def test_init_file_keeps_the_berry_order_and_shrinking_boom(simulate, tmp_path):
    x0 = np.array([[-3.0, 0.0], [3.0, 0.0], [0.0, 4.0]])
    pd.DataFrame({"x": x0[:, 0], "y": x0[:, 1]}).to_csv(tmp_path / "init.csv", index=False)
    proc = simulate(
        "--init",
        "init.csv",
        "--boom-radius",
        10,
        "--boom-final",
        8,
        "--shrink-time",
        1,
        "--t-end",
        1,
        "--dt",
        0.01,
        "--out",
        "run",
        cwd=tmp_path,
    )
    assert proc.returncode == 0, proc.stderr
    final = pd.read_csv(tmp_path / "run" / "final.csv").to_numpy()
    assert np.all(np.abs(final - x0) < 1.0)  # each row is still the same berry
    assert json.loads((tmp_path / "run" / "run.json").read_text())["boom_final"] == 8


@pytest.mark.parametrize(
    "content,needle",
    [
        ("a,b\n1,2\n", "missing column"),
        ("x,y\n1,2\n1,nan\n", "non-finite"),
        ("x,y\n1,2\n1,2\n", "same place"),
        ("x,y\n", "no berries"),
    ],
)
def test_bad_init_file_exits_2_with_one_line(simulate, tmp_path, content, needle):
    (tmp_path / "bad.csv").write_text(content)
    proc = simulate("--init", "bad.csv", "--boom-radius", 10, "--t-end", 1, "--out", "run", cwd=tmp_path)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "bad.csv" in lines[0] and needle in lines[0]
    assert not (tmp_path / "run" / "final.csv").exists()


@pytest.mark.parametrize(
    "extra, needle",
    [
        (("--skin", 0), "skin=0.0 must be positive"),
        (("--integrator", "adaptive", "--tol", 0), "tol=0.0 must be positive"),
        (("--B", 1e300), "berry-steps, more than --max-work"),  # the stable step underflows: astronomically many
        (("--t-end", 1e12), "berry-steps, more than --max-work"),
        (("--dt", 1e-12), "berry-steps, more than --max-work"),
        (("--dt-scale", 0), "--dt-scale 0.0 must be positive"),
        (("--dt-scale", "nan"), "--dt-scale nan must be positive"),
        (("--dt-scale", 1e-12), "berry-steps, more than --max-work"),
        (("--n", 10**9), "GiB, more than 80 % of this machine"),
    ],
)
def test_impossible_runs_are_refused_before_they_start(simulate, tmp_path, extra, needle):
    """Work and memory are estimated first: a run that would take years or memory the machine lacks is one line."""
    args = {"--n": 20, "--boom-radius": 8, "--t-end": 0.5, "--out": "run", **dict(zip(extra[::2], extra[1::2]))}
    proc = simulate(*[str(x) for kv in args.items() for x in kv], cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], proc.stderr


def test_a_bad_skin_is_refused_before_the_placement(simulate, tmp_path, monkeypatch):
    """The skin is checked with the other numbers, not by the neighbour list after the berries are placed
    (the placement's kernels compiled and ran first: ~37 s on a fresh clone)."""
    import models.aggregation

    def placement(*args, **kwargs):
        raise AssertionError("placed before the skin was checked")

    monkeypatch.setattr(models.aggregation, "place_berries", placement)
    proc = simulate("--n", 20, "--boom-radius", 8, "--t-end", 0.5, "--skin", -1, "--out", "run", cwd=tmp_path)
    assert proc.returncode == 2 and "skin=-1.0 must be positive" in proc.stderr, proc.stderr


def test_too_many_berries_is_a_clear_error(tmp_path):
    """The real process: exit status 2 and one line on its stderr."""
    proc = run_process(
        "simulate", "--n", 300, "--boom-radius", 15, "--t-end", 1, "--out", "run", "--quiet", cwd=tmp_path
    )
    assert proc.returncode == 2
    assert "cannot fit" in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "run").exists()


def test_collect_gathers_runs(simulate, tmp_path):
    for name, n in [("a", 5), ("b", 7)]:
        assert simulate("--n", n, "--boom-radius", 6, "--t-end", 0.1, "--out", name, cwd=tmp_path).returncode == 0
    proc = simulate("--collect", "a/run.json", "b/run.json", "--out", "sweep.csv", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    table = pd.read_csv(tmp_path / "sweep.csv")
    assert list(table["point"]) == ["a", "b"] and list(table["n"]) == [5, 7]


def test_lammps_deck_only_needs_no_lammps(simulate, tmp_path):
    proc = simulate(
        "--n",
        12,
        "--boom-radius",
        6,
        "--t-end",
        0.2,
        "--dt",
        0.01,
        "--engine",
        "lammps",
        "--deck-only",
        "--out",
        "run",
        cwd=tmp_path,
    )
    assert proc.returncode == 0, proc.stderr
    deck = (tmp_path / "run" / "lammps" / "in.lmp").read_text()
    assert "run 20" in deck and "12 atoms" in (tmp_path / "run" / "lammps" / "data.lmp").read_text()
    assert not (tmp_path / "run" / "final.csv").exists()


def test_sweep_points_cover_the_grid():
    import yaml

    from pipeline.simulation.simulate import sweep_points

    cfg = yaml.safe_load((ROOT / "config" / "sweep.yaml").read_text())["sweep"]
    points = sweep_points(cfg)
    assert len(points) == len(cfg["n"]) * len(cfg["A"]) * len(cfg["bond"]) * len(cfg["boom"])
    args = points["n150_A1_Bo10_halve30"]
    assert "--n 150" in args and "--boom-final 15.0" in args and "--shrink-time 100.0" in args
    assert "--boom-final" not in points["n150_A1_Bo10_fixed15"]


def test_a_failed_placement_leaves_no_earlier_results(simulate, tmp_path):
    ok = simulate("--n", 20, "--boom-radius", 8, "--t-end", 0.1, "--out", "run", cwd=tmp_path)
    assert ok.returncode == 0, ok.stderr
    assert (tmp_path / "run" / "final.csv").exists()
    bad = simulate("--n", 500, "--boom-radius", 8, "--t-end", 0.1, "--out", "run", cwd=tmp_path)
    assert bad.returncode != 0
    assert "cannot fit" in bad.stderr and len(bad.stderr.strip().splitlines()) == 1
    assert not any(
        (tmp_path / "run" / name).exists() for name in ("final.csv", "run.json", "observables.csv", "trajectory.npz")
    )
