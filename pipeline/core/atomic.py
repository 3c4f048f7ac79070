"""Atomic file writes: a reader sees the old file or the whole new one, never a part.

Each writer goes to a temporary file in the destination folder and is moved
into place with :func:`os.replace` only when complete.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any


@contextlib.contextmanager
def atomic_path(path: str | Path, private: bool = False) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; move it onto ``path`` on success.

    The temporary name keeps the suffix so writers that pick a format from the
    file extension (matplotlib, OpenCV, PyAV) still work. A ``private`` file
    is readable by its owner only (0600: secrets, hidden truth).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    umask = os.umask(0)
    os.umask(umask)
    if not private:
        os.chmod(tmp_path, 0o666 & ~umask)  # mkstemp makes 0600; give the file normal permissions
    try:
        yield tmp_path
        os.replace(tmp_path, path)
    finally:
        if tmp_path.exists():
            tmp_path.unlink()


def _clean(obj: Any) -> Any:
    """JSON-safe copy: NumPy scalars to Python, non-finite floats to None."""
    if isinstance(obj, dict):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if hasattr(obj, "tolist") and not isinstance(obj, (str, bytes)):
        return _clean(obj.tolist())
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def write_json(path: str | Path, obj: Any, private: bool = False) -> None:
    """Write ``obj`` as indented JSON, atomically (NaN and inf become null); owner-only when ``private``."""
    with atomic_path(path, private) as tmp:
        tmp.write_text(json.dumps(_clean(obj), indent=2, allow_nan=False) + "\n")


#: first characters that make a spreadsheet read a cell as a formula (OWASP: CSV injection)
FORMULA_STARTS = ("=", "+", "-", "@", "\t", "\r")


def neutralise_cell(value: Any) -> Any:
    """A text cell that a spreadsheet would run as a formula, prefixed with ``'``; anything else as it is.

    Text that is a number (``-1.5``, ``+2e3``) stays as it is, so negative
    numbers keep working; only strings are touched, never numeric columns.
    """
    if not isinstance(value, str) or not value.startswith(FORMULA_STARTS):
        return value
    try:
        float(value)
    except ValueError:
        return "'" + value
    return value


def write_csv(path: str | Path, frame) -> None:
    """Write a pandas DataFrame as CSV without its index, atomically, formula-like text cells neutralised."""
    text = frame.select_dtypes(include=["object", "string"]).columns
    if len(text):
        frame = frame.copy()
        for column in text:
            frame[column] = frame[column].map(neutralise_cell)
    with atomic_path(path) as tmp:
        frame.to_csv(tmp, index=False)


def write_output(path: str | Path, content: Any) -> Path:
    """Write one stage output atomically, by its type; return the path.

    A pandas DataFrame is written as CSV (no index), a dict or list as JSON,
    a str as text, a matplotlib Figure saved as an image (the format from the
    suffix; closed after), an object with a ``write_video(path)`` method (an
    :class:`~pipeline._shared.annotate.AnnotatedVideo`) by that method, an RGB
    uint8 array (H x W x 3) as a picture (PNG or JPEG quality 92 by the
    suffix), bytes as they are (a file made in memory: a figure rendered in
    another thread), and a callable is called first (a figure drawn only when
    it is written, or the result of a drawing under way).
    """
    path = Path(path)
    if callable(content):
        content = content()
    if hasattr(content, "savefig"):
        from pipeline._shared.plot import save_figure

        save_figure(content, path)
    elif hasattr(content, "write_video"):
        content.write_video(path)
    elif isinstance(content, (dict, list)):
        write_json(path, content)
    elif isinstance(content, str):
        with atomic_path(path) as tmp:
            tmp.write_text(content)
    elif isinstance(content, bytes):
        with atomic_path(path) as tmp:
            tmp.write_bytes(content)
    elif hasattr(content, "to_csv"):
        write_csv(path, content)
    elif getattr(content, "ndim", 0) == 3 and getattr(content, "dtype", None) == "uint8":
        from PIL import Image

        with atomic_path(path) as tmp:
            Image.fromarray(content).save(tmp, quality=92)
    else:
        raise TypeError(f"no writer for a {type(content).__name__} output ({path.name})")
    return path


def write_outputs(out_dir: str | Path, outputs: dict) -> list[Path]:
    """:func:`write_output` of each ``name -> content`` of ``outputs`` into ``out_dir``; the paths.

    The videos (contents with a ``write_video`` method) are encoded in a second thread while the
    other outputs (figures) are drawn in this one: the encoder and OpenCV's drawing release the
    GIL, matplotlib holds it, so the two overlap on a second core. An error of either is raised
    here, after both are done.
    """
    from concurrent.futures import ThreadPoolExecutor

    out_dir = Path(out_dir)
    videos = {n: c for n, c in outputs.items() if hasattr(c, "write_video") and not callable(c)}
    with ThreadPoolExecutor(max_workers=1) as pool:
        encoded = [pool.submit(write_output, out_dir / name, content) for name, content in videos.items()]
        written = {n: write_output(out_dir / n, c) for n, c in outputs.items() if n not in videos}
        written |= {name: job.result() for name, job in zip(videos, encoded)}
    return [written[name] for name in outputs]
