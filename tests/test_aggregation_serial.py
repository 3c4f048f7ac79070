"""The serial builds of the kernels (models/aggregation/serial.py) and the snapshots' berry order."""

from __future__ import annotations

import numpy as np
import pytest

from models.aggregation import Boom, ForceField, Model, forces, integrators, neighbors, place_berries, simulate
from models.aggregation import serial as serial_kernels
from models.aggregation.serial import serial


def _dynamics(serial_below, monkeypatch, n=60):
    monkeypatch.setattr(serial_kernels, "SERIAL_BELOW", serial_below)
    radius = float(np.sqrt(n / 0.5))
    x0 = place_berries(n, radius, seed=3)
    return integrators.Dynamics(
        x0, np.zeros_like(x0), ForceField(Model(A=1.0, bond=10.0, B=10.0)), Boom(radius, 0.8 * radius, 20.0)
    )


def test_serial_step_is_bit_identical(monkeypatch):
    """Serial and parallel stepping give the same state bit for bit, across list rebuilds and chunks."""
    runs = {}
    for name, below in (("serial", np.inf), ("parallel", 0)):
        dyn = _dynamics(below, monkeypatch)
        assert (dyn._advance is integrators._advance_serial) == (name == "serial")
        for steps in (1, 7, 300, 1, 400):  # chunks of several lengths, as snapshots cut a run
            dyn.run(0.05, steps)
        runs[name] = dyn
    assert runs["serial"].ff.nlist.builds > 3  # the run crossed rebuilds
    np.testing.assert_array_equal(runs["serial"].positions(), runs["parallel"].positions())
    np.testing.assert_array_equal(runs["serial"].velocities(), runs["parallel"].velocities())
    assert runs["serial"].t == runs["parallel"].t


def test_serial_build_calls_only_serial_kernels():
    """The serial step opens no OpenMP region: every kernel it calls was rebuilt without ``parallel``."""
    glb = integrators._advance_serial.py_func.__globals__
    for name in ("_kick_drift", "_kick", "add_pair_forces", "_pairs_kick_drift"):
        assert integrators._advance.py_func.__globals__[name].targetoptions.get("parallel")
        assert not glb[name].targetoptions.get("parallel")
        assert glb[name].targetoptions["error_model"] == "numpy"
    assert serial_kernels.SERIAL_BELOW <= integrators.PARALLEL_MIN


def test_forces_energies_and_lists_of_few_berries_are_the_parallel_ones_bit_for_bit(monkeypatch):
    """The rebuild's and observation's kernels (list fill, displacement, forces with energies, contact pairs)."""
    x = place_berries(200, float(np.sqrt(200 / 0.5)), seed=5)
    x = x + np.random.default_rng(1).normal(scale=0.1, size=x.shape)  # within the skin: the list stays valid
    out = {}
    for name, below in (("serial", np.inf), ("parallel", 0)):
        monkeypatch.setattr(serial_kernels, "SERIAL_BELOW", below)
        ff = ForceField(Model(A=1.0, bond=10.0, B=10.0))
        f, e = ff.compute(x, 19.0, energy=True)
        f0, _ = ff.compute(x, 19.0)
        nl = ff.nlist
        runs = np.concatenate([nl.index[a : a + c] for a, c in zip(nl.start, nl.count)])  # the buffer has slack
        out[name] = (f, e, f0, runs, nl.count.copy(), nl.displacement2(x + 0.01), nl.pairs_within(x, 2.1))
    for a, b in zip(out["serial"], out["parallel"]):
        np.testing.assert_array_equal(a, b)


def test_few_berries_call_only_serial_kernels(monkeypatch):
    """Below SERIAL_BELOW no parallel kernel is called: a sweep process compiles or loads none of them."""
    called = []
    for module, name in (
        (forces, "init_boom"),
        (forces, "add_pair_forces"),
        (neighbors, "_fill_half"),
        (neighbors, "max_displacement2"),
        (neighbors, "_pairs_within"),
    ):
        monkeypatch.setattr(module, name, lambda *a, _n=name: called.append(_n))
    x0 = place_berries(60, 11.0, seed=2)
    simulate(x0, 2.0, Boom(11.0, 10.0, 2.0), Model(A=1.0, bond=10.0, B=10.0), save_every=0.5)
    assert called == []


def test_serial_refuses_unknown_callee():
    with pytest.raises(ValueError, match="calls no"):
        serial(integrators._kick, add_pair_forces=integrators._kick)


def test_snapshots_in_initial_order():
    """Snapshots hold every berry in its initial row although the dynamics re-sorts rows at each rebuild."""
    x0 = place_berries(80, 12.0, seed=2)
    res = simulate(x0, 20.0, Boom(12.0, 10.0, 10.0), Model(A=1.0, bond=10.0, B=10.0), save_every=0.05)
    assert res.neighbor_builds > 3
    np.testing.assert_array_equal(res.snapshots[0], x0)
    np.testing.assert_array_equal(res.snapshots[-1], res.positions)
    step = np.linalg.norm(np.diff(res.snapshots, axis=0), axis=2)
    assert step.max() < 1.0  # berries >= ~1.9 R apart: rows mixed up between frames would jump that far
