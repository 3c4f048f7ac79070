"""Property-based tests of the CLI (issue 13, "Never a traceback").

Hypothesis drives ``cranberry analyze`` over scene.yaml values (scale, reference points inside
and outside the frame, frame rate, the berry's density ratio and radius, roi) on small
synthetic scenes rendered once per module, and ``cranberry simulate`` over its arguments.
The only property: exit 0 with the result written, or exit 2 with exactly one line on stderr
(no traceback) and no result left behind. Warnings (a ``UserWarning`` line from the scene's
plausibility checks) may precede a success; an error is the only line. Each value that once
broke the property is an ``@example``. The fast tier runs a few examples; the ``slow`` versions
run more.
"""

from __future__ import annotations

import itertools
import math

import pytest
import yaml
from hypothesis import HealthCheck, event, example, given, settings
from hypothesis import strategies as st

_counter = itertools.count()


def _assert_contract(proc, result) -> None:
    """Exit 0 with ``result`` written, or exit 2 with one stderr line and no ``result``."""
    event(f"exit {proc.returncode}")  # --hypothesis-show-statistics: how many examples ran through
    if proc.returncode == 0:
        assert result.is_file(), proc.stderr
        return
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert proc.returncode == 2, proc.stderr
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert not result.exists()


# ---------------------------------------------------------------- analyze


@pytest.fixture(scope="module")
def rise_scene(tmp_path_factory):
    """A small rise scene (96 x 240 px, 60 fps, 1100 px/m) with truth, rendered once."""
    from pipeline.kinds.rise.synth import RiseSpec, render_rise

    spec = RiseSpec(seed=13, width=96, height=240, px_per_m=1100, fps=60, radius_m=0.007, surface_y_px=30)
    return render_rise(tmp_path_factory.mktemp("prop-rise") / "rise", spec)


@pytest.fixture(scope="module")
def pile_scene(tmp_path_factory):
    """A small pile photo (320 x 200 px, 600 px/m) with truth, rendered once."""
    from pipeline.kinds.pile.synth import PileSpec, render_pile

    return render_pile(
        tmp_path_factory.mktemp("prop-pile") / "pile", PileSpec(seed=13, width=320, height=200, px_per_m=600)
    )


def _number(lo: float, hi: float, typical: tuple[float, float]):
    """Three times in four a value in the ``typical`` range, else one spread over [lo, hi] in magnitude
    (log-uniform) or a hostile value (0, -1, inf, nan, 1e-300, 1e300)."""
    wild = st.one_of(
        st.floats(math.log10(lo), math.log10(hi)).map(lambda e: 10.0**e),
        st.sampled_from([0.0, -1.0, math.inf, math.nan, 1e-300, 1e300]),
    )
    typ = st.floats(*typical)
    return st.one_of(typ, typ, typ, wild)


def _point(size: int):
    """An image point: inside the frame (``size`` px) mostly, anywhere within +-2000 px otherwise."""
    inside = st.floats(0, size - 1)
    return st.lists(st.one_of(inside, inside, inside, st.floats(-2000, 2000)), min_size=2, max_size=2)


#: the scale of the scenes below (1100 px/m rise, 600 px/m pile): a typical value is within a factor 2
_scale = st.one_of(
    st.fixed_dictionaries({"px_per_m": _number(1e-4, 1e9, (500.0, 2000.0))}),
    st.fixed_dictionaries(
        {
            "reference": st.fixed_dictionaries(
                {"a": _point(240), "b": _point(240), "length_m": _number(1e-4, 10, (0.05, 0.3))}
            )
        }
    ),
)


def _common_keys(width: int, height: int, fps: tuple[float, float]) -> dict:
    """Optional scene.yaml keys of every kind (a ``width`` x ``height`` picture; ``fps``: typical frame rates)."""
    size = max(width, height)
    return {
        "frame_rate": _number(1.0, 1e4, fps),
        "cranberry": st.fixed_dictionaries(
            {},
            optional={
                "density_ratio": _number(1e-3, 10.0, (0.5, 0.95)),
                "radius_m": _number(1e-5, 1.0, (0.004, 0.012)),
            },
        ),
        "roi": st.one_of(
            st.just([0, 0, width, height]),
            st.lists(st.integers(0, size), min_size=4, max_size=4),
            st.lists(st.integers(-100, 3 * size), min_size=4, max_size=4),
        ),
    }


_extra = st.fixed_dictionaries({}, optional=_common_keys(96, 240, (30.0, 240.0)))


def _analyze(cranberry, scene_dir, tmp_path_factory, keys: dict):
    """``cranberry analyze`` on a copy of ``scene_dir`` whose scene.yaml holds ``keys`` for the scale and extras."""
    import shutil

    folder = tmp_path_factory.mktemp("prop")
    work = folder / "scene"
    shutil.copytree(scene_dir, work)
    base = yaml.safe_load((scene_dir / "scene.yaml").read_text())
    base.pop("px_per_m")
    (work / "scene.yaml").write_text(yaml.safe_dump({**base, **keys}))
    out = folder / f"out{next(_counter)}"
    proc = cranberry("analyze", work, "--out", out, "--quiet")
    _assert_contract(proc, out / "measurement.json")


_SETTINGS = {"deadline": None, "suppress_health_check": [HealthCheck.function_scoped_fixture]}


def _rise_property(cranberry, rise_scene, tmp_path_factory, scale, extra):
    _analyze(cranberry, rise_scene, tmp_path_factory, {**scale, **extra})


@pytest.mark.slow
@settings(max_examples=2, **_SETTINGS)
@given(scale=_scale, extra=_extra)
@example(scale={"reference": {"a": [10, 10], "b": [10, 900], "length_m": 0.8}}, extra={})  # b below the frame
def test_rise_analyze_exits_0_or_2_with_one_line(cranberry, rise_scene, tmp_path_factory, scale, extra):
    _rise_property(cranberry, rise_scene, tmp_path_factory, scale, extra)


@pytest.mark.slow
@settings(max_examples=12, **_SETTINGS)
@given(scale=_scale, extra=_extra)
@example(scale={"px_per_m": 20.0}, extra={})  # pixels per cm typed as per m
@example(scale={"px_per_m": 1e-3}, extra={})
@example(scale={"px_per_m": 1e-300}, extra={})  # lmfit overflowed on positions of 1e302 m
@example(scale={"reference": {"a": [0.0, 0.0], "b": [0.0, 1.0], "length_m": 1e-300}}, extra={})  # 1e300 px/m
@example(scale={"px_per_m": 9e8}, extra={})  # g tau_s / v_T near 1e16: the density ratio rounded to 1
@example(scale={"px_per_m": 1100.0}, extra={"frame_rate": 960.0})  # 16x the clip's 60 fps
@example(scale={"px_per_m": 1100.0}, extra={"cranberry": {"density_ratio": 2.0}})
def test_rise_analyze_exits_0_or_2_with_one_line_more(cranberry, rise_scene, tmp_path_factory, scale, extra):
    _rise_property(cranberry, rise_scene, tmp_path_factory, scale, extra)


@pytest.mark.slow
@settings(max_examples=8, **_SETTINGS)
@given(scale=_scale, extra=_extra)
def test_pile_analyze_exits_0_or_2_with_one_line(cranberry, pile_scene, tmp_path_factory, scale, extra):
    _analyze(cranberry, pile_scene, tmp_path_factory, {**scale, **extra})


@pytest.fixture(scope="module")
def float_scene(tmp_path_factory):
    """A small float photo (320 x 160 px, 3000 px/m, two berries, the water at y = 90 px), rendered once."""
    from pipeline.kinds.float.synth import FloatSpec, render_float

    spec = FloatSpec(
        seed=13,
        width=320,
        height=160,
        px_per_m=3000,
        radii_m=(0.006, 0.007),
        h_over_R=(0.6, 0.9),
        contact_angles_deg=(90.0, 90.0),
        waterline_y_px=90,
    )
    return render_float(tmp_path_factory.mktemp("prop-float") / "float", spec)


@pytest.fixture(scope="module")
def cluster_scene(tmp_path_factory):
    """A small cluster video (200 x 200 px, 1125 px/m, 8 berries, 4 frames at 6 fps), rendered once."""
    from pipeline.kinds.cluster.synth import ClusterSpec, render_cluster

    spec = ClusterSpec(seed=13, n=8, area_fraction=0.3, fps=6.0, duration_s=0.67, width=200, height=200, radius_px=9.0)
    return render_cluster(tmp_path_factory.mktemp("prop-cluster") / "cluster", spec)


@pytest.fixture
def short_cluster_fit(monkeypatch):
    """The cluster fit made short for the fast tier: a one-point sweep, three solver evaluations, no
    first-frame refits. The scene's values still pass through loading, detection, measuring, the
    simulation's setup, a fit and the figures, where hostile values break things."""
    from pipeline.kinds.cluster import fit

    monkeypatch.setattr(fit, "DEFAULT_SWEEP_A", (1.0,))
    monkeypatch.setattr(fit, "DEFAULT_SWEEP_BOND", (10.0,))
    monkeypatch.setattr(fit, "X0_REFITS", 0)
    monkeypatch.setattr(fit, "SOLVER", {**fit.SOLVER, "max_nfev": 3})


def _scene_keys(width: int, height: int, px_per_m: float, kind: str):
    """(scale, extra): strategies of scene.yaml values for a ``width`` x ``height`` scene of ``kind`` at
    ``px_per_m``: the scale (px_per_m, or reference points in and out of the frame) and the kind's other
    keys, typical or hostile."""
    size = max(width, height)
    scale = st.one_of(
        st.fixed_dictionaries({"px_per_m": _number(1e-4, 1e9, (px_per_m / 2, px_per_m * 2))}),
        st.fixed_dictionaries(
            {
                "reference": st.fixed_dictionaries(
                    {"a": _point(size), "b": _point(size), "length_m": _number(1e-4, 10, (0.02, 0.1))}
                )
            }
        ),
    )
    optional = {
        **_common_keys(width, height, (4.0, 60.0)),
        "water": st.fixed_dictionaries({"temperature_c": _number(1e-3, 1e3, (5.0, 35.0))}),
        "up": st.one_of(st.just([0, -1]), st.lists(st.floats(-2, 2), min_size=2, max_size=2)),
    }
    if kind == "float":
        optional["waterline"] = st.fixed_dictionaries({"a": _point(size), "b": _point(size)})
    if kind == "cluster":
        optional["boom_radius_m"] = _number(1e-5, 1e3, (0.05, 0.1))
    return scale, st.fixed_dictionaries({}, optional=optional)


_float_scale, _float_extra = _scene_keys(320, 160, 3000.0, "float")
_cluster_scale, _cluster_extra = _scene_keys(200, 200, 1125.0, "cluster")


@settings(max_examples=2, **_SETTINGS)
@given(scale=_float_scale, extra=_float_extra)
def test_float_analyze_exits_0_or_2_with_one_line(cranberry, float_scene, tmp_path_factory, scale, extra):
    _analyze(cranberry, float_scene, tmp_path_factory, {**scale, **extra})


@pytest.mark.slow
@settings(max_examples=30, **_SETTINGS)
@given(scale=_float_scale, extra=_float_extra)
def test_float_analyze_exits_0_or_2_with_one_line_more(cranberry, float_scene, tmp_path_factory, scale, extra):
    _analyze(cranberry, float_scene, tmp_path_factory, {**scale, **extra})


@pytest.mark.slow
@settings(max_examples=1, **_SETTINGS)
@given(scale=_cluster_scale, extra=_cluster_extra)
@example(scale={"px_per_m": 1125.0}, extra={"boom_radius_m": 0.0005})  # a boom smaller than a berry: ValueError
@example(scale={"px_per_m": 1e-300}, extra={})  # the given radius_m 1e-302 px: overflow in the cluster search
@example(scale={"px_per_m": 1125.0}, extra={"frame_rate": 1e-300})  # numba TypingError (t_end 1e301)
def test_cluster_analyze_exits_0_or_2_with_one_line(
    cranberry, cluster_scene, short_cluster_fit, tmp_path_factory, scale, extra
):
    _analyze(cranberry, cluster_scene, tmp_path_factory, {**scale, **extra})


@pytest.mark.slow
@settings(max_examples=12, **_SETTINGS)
@given(scale=_cluster_scale, extra=_cluster_extra)
@example(scale={"px_per_m": 11.25}, extra={})  # pixels per cm typed as per m
def test_cluster_analyze_exits_0_or_2_with_one_line_more(cranberry, cluster_scene, tmp_path_factory, scale, extra):
    _analyze(cranberry, cluster_scene, tmp_path_factory, {**scale, **extra})


# ---------------------------------------------------------------- simulate

_simulate_args = st.fixed_dictionaries(
    {
        "--n": st.one_of(st.integers(1, 30), st.integers(1, 30), st.sampled_from([0, -3, 10**9])),
        "--boom-radius": _number(1e-3, 1e300, (4.0, 12.0)),
        "--t-end": _number(1e-300, 1e12, (0.0, 2.0)),
    },
    optional={
        "--dt": _number(1e-12, 1e3, (1e-4, 0.05)),
        "--A": _number(1e-3, 1e300, (0.3, 3.0)),
        "--bond": _number(1e-3, 1e300, (3.0, 30.0)),
        "--B": _number(1e-3, 1e300, (1.0, 30.0)),
        "--skin": _number(1e-6, 1e300, (0.1, 2.0)),
        "--tol": _number(1e-300, 1e3, (1e-8, 1e-3)),
        "--integrator": st.sampled_from(["exp-verlet", "baoab", "adaptive"]),
        "--boom-final": _number(1e-3, 1e3, (2.0, 12.0)),
        "--shrink-time": _number(1e-300, 1e3, (0.1, 10.0)),
        "--seed": st.one_of(st.integers(0, 2**31), st.integers(0, 2**31), st.sampled_from([-1, 2**70])),
        "--save-every": _number(1e-300, 1e12, (0.0, 1.0)),
        "--observe-every": _number(1e-300, 1e12, (0.0, 1.0)),
        "--threads": st.one_of(st.integers(1, 4), st.sampled_from([0, -1, 10**6])),
        "--dt-scale": _number(1e-300, 1e300, (0.5, 3.0)),
    },
)


def _simulate_property(cranberry, tmp_path_factory, args: dict):
    folder = tmp_path_factory.mktemp("sim")
    words = [w for k, v in args.items() for w in (k, repr(v) if isinstance(v, float) else str(v))]
    # --max-work bounds each run to a fraction of a second (its refusal is one of the exit-2 cases)
    proc = cranberry("simulate", *words, "--max-work", "2e5", "--no-progress", "--out", folder / "run")
    _assert_contract(proc, folder / "run" / "final.csv")


@settings(max_examples=4, **_SETTINGS)
@given(args=_simulate_args)
@example(args={"--n": 5, "--boom-radius": 5.0, "--t-end": 1.0, "--skin": 0.0})
@example(args={"--n": 5, "--boom-radius": 5.0, "--t-end": 1.0, "--integrator": "adaptive", "--tol": 0.0})
@example(args={"--n": 5, "--boom-radius": 5.0, "--t-end": 1.0, "--B": 1e300})
@example(args={"--n": 5, "--boom-radius": 1e300, "--t-end": 1.0})  # OverflowError in the placement
@example(args={"--n": 5, "--boom-radius": 5.0, "--t-end": 1.0, "--skin": 1e300})  # OverflowError in the list
@example(args={"--n": 5, "--boom-radius": 5.0, "--t-end": 1e9, "--integrator": "adaptive"})  # ran unbounded
@example(args={"--n": 1, "--boom-radius": 4.0, "--t-end": 0.0, "--A": 1e224, "--bond": 1e169})  # overflow warnings
@example(args={"--n": 20, "--boom-radius": 8.0, "--t-end": 1.0, "--save-every": math.nan})  # ValueError traceback
@example(args={"--n": 5, "--boom-radius": 5.0, "--t-end": 1.0, "--threads": -1})  # ran, exit 0
def test_simulate_exits_0_or_2_with_one_line(cranberry, tmp_path_factory, args):
    _simulate_property(cranberry, tmp_path_factory, args)


@pytest.mark.slow
@settings(max_examples=60, **_SETTINGS)
@given(args=_simulate_args)
def test_simulate_exits_0_or_2_with_one_line_more(cranberry, tmp_path_factory, args):
    _simulate_property(cranberry, tmp_path_factory, args)
