"""Rise scenes: the berry's centre and radius in every frame (image pixels).

The search runs on the chroma planes (half resolution for 4:2:0 video: no
colour conversion, a quarter of the pixels) in a window around the position
predicted from the last two detections; when the berry is not found there,
the whole frame (or ``roi``) is searched again. When the berry is found in
fewer than half the frames (a busy or reddish backdrop whose redness varies
more than the berry's contrast), the static backdrop (a low per-pixel
percentile of the redness over sampled frames) is subtracted and the video
tracked again. Output columns:
``frame, t_s, found, x_px, y_px, r_px, r_area_px, contrast, edge, r_edge_px`` (the silhouette
radius of :mod:`pipeline.kinds.rise.edge`, on the contact-sheet frames; NaN elsewhere).
"""

from __future__ import annotations

import numpy as np
from tqdm import tqdm

from pipeline._shared.annotate import KeptFrames
from pipeline._shared.numerics import redness
from pipeline.core.detections import Detections
from pipeline.core.errors import CranberryError
from pipeline.core.media import Media, read_ahead
from pipeline.core.scene import Scene
from pipeline.kinds.rise.blob import find_blob
from pipeline.kinds.rise.edge import edge_radius


def _red_map(y: np.ndarray, cb: np.ndarray, cr: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`redness` 64 (Cr - Cb) / (Y + 16) of the uint8 planes, and Y + 16 (float32, for :func:`find_blob`)."""
    light = y.astype(np.float32) + 16.0
    return redness(y, cr, cb, light), light


def detect(scene: Scene, progress: bool = False) -> Detections:
    media = Media(scene.media, scene.frame_rate)
    kept = KeptFrames(media)  # the annotated video's frames, from this pass (the only one, mostly)
    table, sheet = _track(scene, media, None, progress, kept)
    warnings = list(media.warnings)
    if table["found"].mean() < MIN_FOUND_FRACTION:  # a busy backdrop hides the berry: subtract it
        background = static_background(Media(scene.media, scene.frame_rate))
        if background is not None:
            table_bg, sheet_bg = _track(scene, Media(scene.media, scene.frame_rate), background, progress)
            if table_bg["found"].sum() > table["found"].sum():
                table, sheet = table_bg, sheet_bg
                warnings.append(
                    "berry found only against the static backdrop subtracted (a busy or red "
                    "background): keep the camera still"
                )
    if not table["found"].any():
        raise CranberryError("no berry found in any frame (is a red berry in view, inside 'roi'?)", scene.media)
    det = Detections(
        table=table,
        warnings=warnings,
        meta={
            **media.info.facts(),
            "n_frames": int(len(table)),
            "chroma_step": table.attrs["chroma_step"],
        },
        kept_frames=kept,
    )
    if sheet is not None:
        det.outputs["tracking.png"] = sheet  # rendered meanwhile: its PNG bytes
    return det


#: below this fraction of frames with a detection, the static backdrop is subtracted and the video tracked again
MIN_FOUND_FRACTION = 0.5
#: frames sampled for the static backdrop, and the memory they may take (bytes)
BACKGROUND_FRAMES = 31
BACKGROUND_BYTES = 256 * 2**20
#: per-pixel percentile of the sampled redness taken as the backdrop: the berry, redder than what it
#: covers, is in a pixel in few of the samples (unless it never moves, when there is nothing to measure)
BACKGROUND_PERCENTILE = 10.0


def static_background(media: Media) -> np.ndarray | None:
    """Redness of the still backdrop on the chroma grid: a low per-pixel percentile over sampled frames.

    The frames are spread evenly over the video (every k-th, from one
    decoding pass); None for fewer than 5 frames. Subtracting it removes a
    static pattern (posters, tiles, wood) whose redness varies more than the
    berry's contrast over it, while the berry, moving, stays.
    """
    n = media.info.n_frames or 0
    samples = []
    every = max(1, n // BACKGROUND_FRAMES) if n else 1
    for frame in media:
        if frame.index % every:
            continue
        luma, cb, cr, _ = frame.chroma()
        samples.append(redness(luma, cr, cb))
        if len(samples) * samples[0].nbytes > BACKGROUND_BYTES:
            samples = samples[::2]  # unknown length or huge frames: thin out, keep the spread
            every *= 2
    if len(samples) < 5:
        return None
    return np.percentile(np.stack(samples), BACKGROUND_PERCENTILE, axis=0).astype(np.float32)


def _track(scene: Scene, media: Media, background: np.ndarray | None, progress: bool, kept: KeptFrames | None = None):
    """(detections table, the contact sheet's PNG bytes as a function, or None) of one pass; ``background`` is
    subtracted from the redness; ``kept`` keeps the annotated video's frames. The contact sheet is rendered
    in a second thread once its crops are taken (:func:`~pipeline.kinds.rise.contact_sheet.draw_later`)."""
    from pipeline.kinds.rise.contact_sheet import SHEET_CROPS, draw_later

    rows = []
    last: list[tuple[float, float, float]] = []  # (t, x, y) in plane pixels
    radius = None
    crops = []  # for the contact sheet
    sheet = None
    title = f"{scene.name}: detections"
    r_edge: dict[int, float] = {}  # silhouette radius (px) of the contact-sheet frames, at full resolution
    n_total = media.info.n_frames or None
    sheet_every = max(1, (n_total or 240) // SHEET_CROPS)
    step = 1
    frames = read_ahead(media, each=None if kept is None else kept.offer)  # decoded while the last is searched
    for frame in tqdm(frames, total=n_total, disable=not progress, desc=f"track {scene.name}", unit="frame"):
        luma, cb, cr, step = frame.chroma()
        h, w = cb.shape
        x_lo, y_lo, x_hi, y_hi = (v // step for v in scene.roi_box(w * step, h * step, min_size=8))
        blob, window = None, None
        if radius is not None and last:
            px, py = last[-1][1], last[-1][2]
            if len(last) >= 2 and last[-1][0] > last[-2][0]:
                rate = (frame.t_s - last[-1][0]) / (last[-1][0] - last[-2][0])
                px += (last[-1][1] - last[-2][1]) * rate
                py += (last[-1][2] - last[-2][2]) * rate
            half = int(4 * radius + 2 * abs(py - last[-1][2]) + 8)
            window = (
                max(int(px) - half, x_lo),
                max(int(py) - half, y_lo),
                min(int(px) + half, x_hi),
                min(int(py) + half, y_hi),
            )
            blob = _search(luma, cb, cr, window, (px, py), background)
        if blob is None:
            window = (x_lo, y_lo, x_hi, y_hi)
            blob = _search(luma, cb, cr, window, None, background)
        if blob is None:
            rows.append((frame.index, frame.t_s, False, np.nan, np.nan, np.nan, np.nan, np.nan, False))
            continue
        bx, by = blob.x + window[0], blob.y + window[1]
        at_edge = blob.touches_edge and (
            bx - blob.r_area <= x_lo + 1
            or by - blob.r_area <= y_lo + 1
            or bx + blob.r_area >= x_hi - 2
            or by + blob.r_area >= y_hi - 2
        )
        radius = blob.r
        last = (last + [(frame.t_s, bx, by)])[-2:]
        # plane pixel i covers image pixels step*i .. step*i + step - 1: centre at step*i + (step-1)/2
        off = (step - 1) / 2.0
        rows.append(
            (
                frame.index,
                frame.t_s,
                True,
                bx * step + off,
                by * step + off,
                blob.r * step,
                blob.r_area * step,
                blob.contrast,
                bool(at_edge),
            )
        )
        if frame.index % sheet_every == 0 and len(crops) < SHEET_CROPS:
            crops.append(_crop(frame.rgb(), rows[-1]))
            c = crops[-1]
            r_edge[frame.index] = edge_radius(c["image"], c["x"], c["y"], c["r"])
            if len(crops) == SHEET_CROPS:  # all taken: drawn while the rest of the video decodes
                sheet = draw_later(crops, title)
    if sheet is None and crops:
        sheet = draw_later(crops, title)
    import pandas as pd  # imported by the driver's preload thread meanwhile (pipeline.core.analysis)

    table = pd.DataFrame(
        rows, columns=["frame", "t_s", "found", "x_px", "y_px", "r_px", "r_area_px", "contrast", "edge"]
    )
    table["r_edge_px"] = table["frame"].map(r_edge).astype(float)
    table.attrs["chroma_step"] = step
    return table, sheet


def _search(luma, cb, cr, window, guess, background=None):
    x0, y0, x1, y1 = window
    red, lum = _red_map(luma[y0:y1, x0:x1], cb[y0:y1, x0:x1], cr[y0:y1, x0:x1])
    if background is not None:
        red = red - background[y0:y1, x0:x1]
    g = None if guess is None else (guess[0] - x0, guess[1] - y0)
    return find_blob(red, lum, guess=g)


def _crop(rgb: np.ndarray, row) -> dict:
    """A square crop around a detection, with the detection for annotation."""
    _, t, _, x, y, r, *_ = row
    half = int(max(3 * r, 12))
    h, w = rgb.shape[:2]
    x0, y0 = max(int(x) - half, 0), max(int(y) - half, 0)
    x1, y1 = min(int(x) + half, w), min(int(y) + half, h)
    return {"image": np.ascontiguousarray(rgb[y0:y1, x0:x1]), "x": x - x0, "y": y - y0, "r": r, "t_s": t}
