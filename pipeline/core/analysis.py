"""The driver: run one scene through its kind's stages and write what they return.

The stages are pure (they read media and given inputs, return data); this
module is the only writer of a scene's results folder: detections and the
track step's outputs, then the analysis tables and figures, and
``measurement.json`` last and atomically, so a failure at any stage leaves
none behind (an older one from a previous run is removed first).
"""

from __future__ import annotations

import math
import sys
import threading
import time
from dataclasses import replace
from pathlib import Path

from pipeline._shared.annotate import with_kept_frames
from pipeline.core.atomic import write_json, write_outputs
from pipeline.core.detections import Detections
from pipeline.core.downscale import named_as_photo, within_budget
from pipeline.core.errors import CranberryError
from pipeline.core.kind import Kind
from pipeline.core.media import Media
from pipeline.core.scene import Scene, load_scene
from pipeline.kinds import get_kind


def check_media(scene: Scene, kind: Kind) -> None:
    """A one-line error naming the media when ``kind`` measures motion and the media is a still photo.

    The detector itself still runs on one picture (the calibration page checks a frame); a rise or
    cluster analysis of one would fail later with a misleading reason (no berry found, too few frames).
    """
    if kind.needs_video and scene.is_image:
        raise CranberryError(
            f"a {kind.name} scene needs a video, and this is a still photo: give a video file as 'media'",
            scene.media,
        )


def track(scene: Scene, out_dir: Path, progress: bool = False, frames: bool = False) -> Detections:
    """Detect the scene's berries frame by frame and save the detections in ``out_dir``.

    ``frames``: save the annotated video's frames kept during the decoding beside them
    (:meth:`Detections.save`), for a later ``analyze --detections`` (the ``cranberry track`` step).
    """
    kind = get_kind(scene.kind, scene.yaml_path)
    check_media(scene, kind)
    start = time.perf_counter()
    photo = scene
    scene, note = within_budget(scene, out_dir)  # a photo beyond the memory budget: analysed downscaled
    with named_as_photo(scene, photo):
        if scene.reference_points or scene.waterline:  # a point read off another picture would mislead silently
            info = Media(scene.media, scene.frame_rate).info
            scene.check_points_in(info.width, info.height)
        detections = kind.stages().detect(scene, progress=progress)
    detections.warnings[:0] = [note] if note else []
    detections.runtime_s = time.perf_counter() - start
    detections.save(out_dir, frames)
    return detections


#: detection columns that are radii (px), mapped into the berry's plane with the centres
RADIUS_COLUMNS = ("r_px", "r_edge_px", "r_area_px")


def find_target(scene: Scene) -> Scene:
    """The scene with its printed target (``reference: {marker|charuco: ...}``) found in the media (a lens file checked).

    Sets ``plane`` and ``px_per_m`` (:func:`pipeline._shared.marker.find_plane`, up to MAX_FRAMES frames
    spread over the media); a scene without a target is returned as it is.
    """
    from pipeline._shared.lens import grey_frames
    from pipeline._shared.marker import MAX_FRAMES, find_plane

    if scene.target is None:
        if scene.lens is not None:  # a ruler scene corrected for the lens: the media must be the lens file's size
            grey = next(grey_frames(scene.media, scene.frame_rate, 1))
            scene.lens.check_size(grey.shape[1], grey.shape[0], scene.media)
        return scene

    frames = grey_frames(scene.media, scene.frame_rate, MAX_FRAMES)
    plane = find_plane(scene.target, frames, scene.lens, scene.media)
    return replace(scene, px_per_m=plane.px_per_m, plane=plane)


def to_plane(scene: Scene, detections: Detections) -> tuple[Scene, Detections]:
    """Detections mapped into the berry's plane (``x_px``, ``y_px`` and the radii in plane px), the scale's error widened.

    The scene's ``scale_rel_err`` gains the target's length error over the span of the found detections
    (:meth:`pipeline._shared.marker.Plane.length_rel_err`). Without a ``plane`` both are returned as they are.
    """
    if scene.plane is None:
        return scene, detections
    t = detections.table.copy()
    radii = {c: t[c].to_numpy(float) for c in RADIUS_COLUMNS if c in t}
    x0, y0 = t["x_px"].to_numpy(float), t["y_px"].to_numpy(float)
    t["x_px"], t["y_px"], mapped = scene.plane.map_points(x0, y0, radii)
    for column, values in mapped.items():
        t[column] = values
    found = t["found"].astype(bool).to_numpy() if "found" in t else slice(None)
    err = scene.plane.length_rel_err(list(zip(x0[found], y0[found])))
    return replace(scene, scale_rel_err=math.hypot(scene.scale_rel_err, err)), replace(detections, table=t)


#: the interpreter's thread switch interval (s) while the analysis stage is imported during the tracking
SWITCH_INTERVAL_S = 5e-4


def _import_analysis(kind) -> None:
    """Import pandas (the detections' table), the kind's analysis stage and matplotlib's pyplot (its figures),
    ignoring any failure.

    Run in a thread while the video is decoded and tracked: the decoder's
    threads release the GIL and leave part of the cores idle, and these imports
    take about three seconds of CPU (a rise: pandas 0.4, lmfit and the SciPy it
    loads 1.5, pyplot 0.6) that the process would otherwise spend after the
    decoding. A failing import fails again, with its message, where the
    stage is run.
    """
    try:
        import pandas  # noqa: F401 (the tracker's table, when it is done)

        _ = kind.stages().analyze  # the attribute imports the stage's module
        from pipeline._shared.plot import pyplot

        pyplot()
    except Exception:
        return


def analyze(
    scene_dir: str | Path, out_dir: str | Path, detections_csv: str | Path | None = None, progress: bool = False
) -> dict:
    """Analyse the scene folder ``scene_dir`` into ``out_dir/measurement.json``; return its content."""
    out_dir = Path(out_dir)
    target = out_dir / "measurement.json"
    target.unlink(missing_ok=True)  # a failure below must not leave an old result looking current
    start = time.perf_counter()
    scene = load_scene(scene_dir)
    kind = get_kind(scene.kind, scene.yaml_path)
    check_media(scene, kind)  # before the target search and the tracking, and for given detections
    photo = scene
    scene, note = within_budget(scene, out_dir)  # the same downscaled photo as the tracking's
    with named_as_photo(scene, photo):
        scene = find_target(scene)
        out_dir.mkdir(parents=True, exist_ok=True)
        if detections_csv is None:
            preload = threading.Thread(target=_import_analysis, args=(kind,), daemon=True)
            switching = sys.getswitchinterval()
            preload.start()  # while the video decodes
            # the imports hold the GIL for long stretches and the decoding thread needs it after every frame:
            # at the default 5 ms between forced switches it waits that long per frame, at 0.5 ms a tenth
            sys.setswitchinterval(min(switching, SWITCH_INTERVAL_S))
            try:
                detections = track(scene, out_dir, progress)
                detections.warnings[:0] = [note] if note else []
            finally:
                # also when the tracking fails: no import is left running behind the caller (a half-imported
                # pyplot seen by the caller's next `import matplotlib.pyplot` is "partially initialized")
                preload.join()
                sys.setswitchinterval(switching)
        else:
            detections = Detections.load(detections_csv, kind.detection_columns)
        fit_start = time.perf_counter()
        scene, detections = to_plane(scene, detections)
        result = kind.stages().analyze(scene, detections, out_dir, progress=progress)
        write_outputs(out_dir, with_kept_frames(result.outputs, detections.kept_frames))  # no second decoding
        fit_s = time.perf_counter() - fit_start
        tracked_here = detections_csv is None
        runtime = (time.perf_counter() - start) if tracked_here else detections.runtime_s + fit_s
        measurement = {
            "kind": scene.kind,
            "scene": scene.name,
            "runtime_s": runtime,
            "warnings": list(dict.fromkeys(detections.warnings)),
            **result.fields,
        }
        if scene.plane is not None:
            measurement["plane"] = scene.plane.facts()
        if scene.student:
            from pipeline.classroom.grading import grade_scene

            measurement["grade"] = grade_scene(scene.student, measurement)
    write_json(target, measurement)
    return measurement
