"""Figures of the aggregation model: the paper's Fig. 4(c), Fig. 5(a), Fig. 5(b) and a movie of 5(b).

Dimensionless units throughout (lengths in berry radii R, time in the viscous
time tau); the simulations are :func:`models.aggregation.simulate` runs with
the paper's parameters A = 1, B = 10, Bo = 10.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pipeline._shared.plot import pyplot, save_figure
from pipeline.core.atomic import atomic_path

#: Fig. 5(a): berry numbers in a fixed boom of radius 15, times shown
FIG5A_N = (50, 75, 100, 125, 150)
FIG5A_TIMES = (0.0, 1.0, 5.0, 25.0)
#: Fig. 5(b): 300 berries, boom radius halving from 40 to 20 over t = 0-200
FIG5B = {"n": 300, "radius": 40.0, "final": 20.0, "shrink_time": 200.0}
FIG5B_TIMES = (0.0, 50.0, 100.0, 150.0, 200.0)


#: what :func:`make_aggregation_figures` writes (the Snakefile's outputs)
FIGURE_FILES = ("fig4c_morse.png", "fig5a_aggregation.png", "fig5b_shrinking_boom.png", "fig5b_shrinking_boom.mp4")


def make_aggregation_figures(out_dir: Path, seed: int = 1) -> list[Path]:
    """Write fig4c_morse.png, fig5a_aggregation.png, fig5b_shrinking_boom.png and .mp4 into ``out_dir``.

    Returns
    -------
    list of Path
        The files written.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = [
        save_figure(plot_morse().figure, out_dir / "fig4c_morse.png", dpi=130),
        save_figure(plot_fixed_boom(_run_fig5a(seed)), out_dir / "fig5a_aggregation.png", dpi=130),
    ]
    snap_t, snaps = _run_fig5b(seed)
    written.append(save_figure(plot_shrinking_boom(snap_t, snaps), out_dir / "fig5b_shrinking_boom.png", dpi=130))
    written.append(_movie(out_dir / "fig5b_shrinking_boom.mp4", snap_t, snaps))
    return written


#: Fig. 4(c): the Bond numbers of the Morse curves
FIG4C_BONDS = (1.0, 3.0, 10.0, 30.0)


def plot_morse(ax=None):
    """Fig. 4(c): the Morse pair energy U/A = (1 - exp(-sqrt(Bo) (r - 2)))^2 against r/R for ``FIG4C_BONDS``,
    contact (r = 2R) dotted; the Axes (a new figure's when ``ax`` is None)."""
    from models.aggregation import morse_energy

    if ax is None:
        _, ax = pyplot().subplots(figsize=(5, 3.6))
    r = np.linspace(1.6, 6.0, 500)
    for bond in FIG4C_BONDS:
        ax.plot(r, morse_energy(r, 1.0, bond), label=f"Bo = {bond:g}")
    ax.axvline(2.0, color="0.6", lw=0.8, ls=":")
    ax.set(
        xlabel="centre distance r / R",
        ylabel="U / A",
        ylim=(-0.05, 1.6),
        title="Morse pair potential U = A (1 - exp(-sqrt(Bo) (r - 2)))$^2$",
    )
    ax.title.set_fontsize(9)
    ax.legend()
    ax.figure.tight_layout()
    return ax


def _draw(ax, x, radius, title):
    from matplotlib.collections import EllipseCollection
    from matplotlib.patches import Circle

    ax.add_collection(
        EllipseCollection(
            2.0,
            2.0,
            0.0,
            units="xy",
            offsets=x,
            offset_transform=ax.transData,
            facecolors="#b3001b",
            edgecolors="#5c000d",
            linewidths=0.3,
        )
    )
    ax.add_patch(Circle((0, 0), radius, fill=False, color="#2b5d8a", lw=1.5))
    lim = radius * 1.05
    ax.set(xlim=(-lim, lim), ylim=(-lim, lim), aspect="equal", xticks=[], yticks=[])
    ax.set_title(title, fontsize=8)


def _run_fig5a(seed: int) -> dict:
    """Fig. 5(a)'s runs: berry number -> (snapshot times, snapshots) in a fixed boom of radius 15 R."""
    from models.aggregation import Boom, place_berries, simulate

    runs = {}
    for n in FIG5A_N:
        res = simulate(place_berries(n, 15.0, seed=seed), FIG5A_TIMES[-1], Boom(15.0), save_every=1.0)
        runs[n] = (res.snapshot_t, res.snapshots)
    return runs


def plot_fixed_boom(runs: dict, fig=None):
    """Fig. 5(a): a column per berry number of ``runs`` (n -> (times, snapshots)), a row per ``FIG5A_TIMES``;
    each panel titled with N, the snapshot's time in tau and its number of clusters. Returns the Figure."""
    if fig is None:
        fig = pyplot().figure(figsize=(2.2 * len(runs), 2.3 * len(FIG5A_TIMES)))
    axes = fig.subplots(len(FIG5A_TIMES), len(runs), squeeze=False)
    for col, (n, (snap_t, snaps)) in enumerate(runs.items()):
        for row, t in enumerate(FIG5A_TIMES):
            k = int(np.argmin(np.abs(snap_t - t)))
            sizes = _cluster_count(snaps[k])
            label = f"{sizes} cluster" + ("s" if sizes != 1 else "")
            _draw(axes[row, col], snaps[k], 15.0, f"N = {n}, t = {snap_t[k]:.1f} τ, {label}")
    fig.suptitle("Aggregation in a fixed boom R_conf = 15 R (A = 1, B = 10, Bo = 10; t in viscous times τ)")
    fig.tight_layout()
    return fig


def _cluster_count(x) -> int:
    from models.aggregation import clusters

    return len(clusters(x)[1])


def _run_fig5b(seed: int):
    from models.aggregation import Boom, place_berries, simulate

    p = FIG5B
    res = simulate(
        place_berries(p["n"], p["radius"], seed=seed),
        p["shrink_time"],
        Boom(p["radius"], p["final"], p["shrink_time"]),
        save_every=1.0,
    )
    return res.snapshot_t, res.snapshots


def plot_shrinking_boom(snap_t, snaps, fig=None):
    """Fig. 5(b): the snapshots nearest ``FIG5B_TIMES`` (times in tau, positions in R) with the boom at
    its radius then; the Figure."""
    from models.aggregation import Boom

    boom = Boom(FIG5B["radius"], FIG5B["final"], FIG5B["shrink_time"])
    if fig is None:
        fig = pyplot().figure(figsize=(2.6 * len(FIG5B_TIMES), 2.9))
    axes = fig.subplots(1, len(FIG5B_TIMES))
    for ax, t in zip(axes, FIG5B_TIMES):
        k = int(np.argmin(np.abs(snap_t - t)))
        radius = float(boom.at(snap_t[k]))
        _draw(ax, snaps[k], FIG5B["radius"], f"t = {snap_t[k]:.0f} τ, R_conf = {radius:.1f} R")
        ax.patches[0].set_radius(radius)
    fig.suptitle(
        f"{FIG5B['n']} berries, boom radius halving from {FIG5B['radius']:g} to {FIG5B['final']:g} "
        f"over t = 0-{FIG5B['shrink_time']:g} τ",
        fontsize=10,
    )
    fig.tight_layout()
    return fig


def _movie(path: Path, snap_t, snaps, size_px: int = 480, fps: int = 20) -> Path:
    import av

    from models.aggregation import Boom

    plt = pyplot()

    boom = Boom(FIG5B["radius"], FIG5B["final"], FIG5B["shrink_time"])
    fig, ax = plt.subplots(figsize=(size_px / 100, size_px / 100), dpi=100)
    with atomic_path(path) as tmp:
        with av.open(str(tmp), mode="w") as container:
            stream = container.add_stream("libx264", rate=fps)
            stream.width = stream.height = size_px
            stream.pix_fmt = "yuv420p"
            stream.options = {"crf": "28", "preset": "veryfast"}
            for t, x in zip(snap_t, snaps):
                ax.clear()
                _draw(ax, x, FIG5B["radius"], f"t = {t:5.1f} τ   R_conf = {float(boom.at(t)):.1f} R")
                ax.patches[0].set_radius(float(boom.at(t)))
                fig.canvas.draw()
                rgb = np.asarray(fig.canvas.buffer_rgba())[..., :3]
                for packet in stream.encode(av.VideoFrame.from_ndarray(np.ascontiguousarray(rgb), format="rgb24")):
                    container.mux(packet)
            for packet in stream.encode():
                container.mux(packet)
    plt.close(fig)
    return path


#: extra (not in the default run): the million-berry raft of ``benchmarks/bench_bog.py``
RAFT_FIGURE = "fig5b_raft.png"


def raft_figure(snap_t, snaps, boom, zoom: float = 40.0, bins: int = 400):
    """The whole raft at each saved time: berry area fraction on a grid (top) and the berries at the centre (bottom).

    A raft of 1e6 berries is ~2000 R across, so each berry is under a pixel:
    the top row shows the area fraction phi = (berries per cell) pi R^2 / cell
    area on a ``bins`` x ``bins`` grid over the initial boom; the bottom row
    draws the discs of the central ``zoom`` x ``zoom`` R square (its outline
    marked on the top row); a title gives the share of berries wholly outside
    the boom when there are any (:func:`models.aggregation.escaped`). Lengths in R,
    times in tau.

    Parameters
    ----------
    snap_t : array_like, shape (K,)
        Times of the frames (tau).
    snaps : array_like, shape (K, N, 2)
        Positions (R).
    boom : models.aggregation.Boom
        The boom schedule (its circle at each frame's time).

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.patches import Circle, Rectangle

    from models.aggregation import escaped
    from pipeline._shared.plot import pyplot

    plt = pyplot()
    k = len(snap_t)
    fig, axes = plt.subplots(2, k, figsize=(3.0 * k + 0.8, 6.4), squeeze=False)
    lim = 1.05 * boom.radius
    edges = np.linspace(-lim, lim, bins + 1)
    cell = (edges[1] - edges[0]) ** 2
    image = None
    for col, (t, x) in enumerate(zip(snap_t, snaps)):
        x = np.asarray(x)
        radius = float(boom.at(t))
        phi = np.histogram2d(x[:, 0], x[:, 1], bins=(edges, edges))[0].T * np.pi / cell
        top = axes[0, col]
        image = top.imshow(phi, origin="lower", extent=(-lim, lim, -lim, lim), cmap="magma", vmin=0.0, vmax=0.9)
        top.add_patch(Circle((0, 0), radius, fill=False, color="#6fa8dc", lw=1.0))
        top.add_patch(Rectangle((-zoom / 2, -zoom / 2), zoom, zoom, fill=False, color="w", lw=0.8))
        top.set(xlabel="x / R", ylabel="y / R" if col == 0 else None, aspect="equal")
        out = escaped(x, radius) / max(len(x), 1)
        leak = f", {100 * out:.0f} % outside" if out else ""
        top.set_title(f"t = {t:.0f} τ, R_conf = {radius:.0f} R{leak}", fontsize=9)
        inside = np.all(np.abs(x) < zoom / 2 + 1.0, axis=1)
        _draw(axes[1, col], x[inside], radius, f"centre {zoom:g} R x {zoom:g} R")
        axes[1, col].set(xlim=(-zoom / 2, zoom / 2), ylim=(-zoom / 2, zoom / 2))
    fig.suptitle(
        f"{len(snaps[0]):,} berries, boom radius {boom.radius:.0f} R → {boom.r1:.0f} R over t = 0-{boom.t_shrink:g} τ",
        fontsize=10,
    )
    fig.tight_layout(rect=(0, 0, 0.93, 1))
    bar = fig.add_axes((0.94, 0.55, 0.012, 0.35))
    fig.colorbar(image, cax=bar, label="area fraction φ")
    return fig


def raft_figure_from_run(run_dir: Path, path: Path) -> Path:
    """Draw :func:`raft_figure` from a ``cranberry simulate`` folder (its run.json and trajectory.npz) into ``path``."""
    import json

    from models.aggregation import Boom

    run_dir = Path(run_dir)
    info = json.loads((run_dir / "run.json").read_text())
    with np.load(run_dir / "trajectory.npz") as data:
        snap_t, snaps = data["t"], data["x"]
    boom = Boom(info["boom_radius"], info["boom_final"], info["shrink_time"])
    return save_figure(raft_figure(snap_t, snaps, boom), path, dpi=130)
