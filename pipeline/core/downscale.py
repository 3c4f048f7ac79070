"""Photos larger than the analyses' memory budget are analysed downscaled by a whole factor.

A 48-MP phone photo decodes to 144 MB of RGB, and the float and pile
detectors keep about 60 bytes per pixel of float copies, masks and maps
(2.9 GB at 48 MP, 0.94 GB at 12 MP, measured with ``/usr/bin/time -v
cranberry analyze``). A photo of more than :data:`~pipeline.core.media.MAX_IMAGE_PIXELS`
(and at most :data:`MAX_PHOTO_PIXELS`) is therefore box-averaged by the
smallest whole factor k that brings it within the budget (``cv2.INTER_AREA``:
each output pixel the mean of a k x k block), written into the output folder
as :data:`DOWNSCALED_NAME`, and analysed there; the scene's pixel
quantities follow the picture: ``px_per_m`` / k, and every point given in
the photo's pixels (``reference``, ``waterline``: pixel centres at integers,
so x -> (x + 1/2) / k - 1/2) and ``roi`` (its pixel edges, x -> x / k).
Every pixel key the analysis writes then refers to the downscaled picture,
and a warning says so. Berries many pixels across lose little: the
detectors fit outlines to sub-pixel precision.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from pipeline.core import media
from pipeline.core.errors import CranberryError
from pipeline.core.scene import Scene

#: largest photo decoded to be downscaled (pixels): its 8-bit RGB (360 MB at the limit) and one downscaled copy
MAX_PHOTO_PIXELS = 120_000_000
#: the shorter side (px) a downscaled photo must keep: a picture of a scene, not a strip
MIN_SIDE_PX = 16
#: the downscaled copy, in the analysis' output folder
DOWNSCALED_NAME = "photo_downscaled.png"


def photo_factor(scene: Scene) -> int:
    """The whole factor k (1: none) that brings the scene's photo within MAX_IMAGE_PIXELS, from its header."""
    if not scene.is_image:
        return 1
    size = media.image_header_size(scene.media)
    if size is None:
        return 1
    width, height = size
    if width * height > MAX_PHOTO_PIXELS:
        raise CranberryError(
            f"image is {width} x {height} = {width * height / 1e6:.0f} megapixels, more than the "
            f"{MAX_PHOTO_PIXELS / 1e6:.0f} MP read (memory): downscale it, and its scale",
            scene.media,
        )
    k = whole_factor(width, height)
    if min(width, height) // k < MIN_SIDE_PX:
        raise CranberryError(
            f"image is {width} x {height}: brought within the {media.MAX_IMAGE_PIXELS / 1e6:.0f} MP analysed "
            f"(1/{k} scale) it would be {width // k} x {height // k}, too thin to hold a scene",
            scene.media,
        )
    return k


def whole_factor(width: int, height: int) -> int:
    """The smallest whole k with (width x height) / k^2 within MAX_IMAGE_PIXELS (1 where it already is)."""
    n = width * height
    return 1 if n <= media.MAX_IMAGE_PIXELS else math.ceil(math.sqrt(n / media.MAX_IMAGE_PIXELS))


def reduced_point(p, k: int) -> tuple[float, float]:
    """A point (px, pixel centres at integers) of the full picture in the picture downscaled by ``k``."""
    return tuple((float(c) + 0.5) / k - 0.5 for c in p)


def full_point(p, k: int) -> list[float]:
    """A point of the picture downscaled by ``k`` in the full picture's pixels (the inverse of reduced_point)."""
    return [(float(c) + 0.5) * k - 0.5 for c in p]


def downscaled_scene(scene: Scene, k: int, media_path: Path) -> Scene:
    """``scene`` with its photo replaced by ``media_path`` (downscaled by ``k``) and its pixel values divided."""
    if scene.target is not None or scene.lens is not None or scene.plane is not None:
        raise CranberryError(
            "a photo this large cannot be downscaled with a printed target or a lens file: downscale it, and its scale",
            scene.media,
        )
    roi = None if scene.roi is None else (*(c // k for c in scene.roi[:2]), *(-(-c // k) for c in scene.roi[2:]))
    return dataclasses.replace(
        scene,
        media=media_path,
        px_per_m=scene.px_per_m / k,
        roi=roi,
        reference_points=tuple(reduced_point(p, k) for p in scene.reference_points),
        waterline=None if scene.waterline is None else tuple(reduced_point(p, k) for p in scene.waterline),
    )


def within_budget(scene: Scene, out_dir: Path) -> tuple[Scene, str | None]:
    """(the scene to analyse, the warning to report or None): a photo beyond the budget downscaled into ``out_dir``."""
    import cv2

    from pipeline.core.atomic import atomic_path

    k = photo_factor(scene)
    if k == 1:
        return scene, None
    rgb = media.read_photo(scene.media)
    height, width = rgb.shape[:2]
    small = cv2.resize(rgb, (width // k, height // k), interpolation=cv2.INTER_AREA)
    del rgb
    target = Path(out_dir) / DOWNSCALED_NAME
    with atomic_path(target) as tmp:
        cv2.imwrite(str(tmp), cv2.cvtColor(small, cv2.COLOR_RGB2BGR))
    note = (
        f"{scene.media.name}: {width} x {height} = {width * height / 1e6:.0f} megapixels is more than the "
        f"{media.MAX_IMAGE_PIXELS / 1e6:.0f} MP analysed (memory): analysed at 1/{k} scale "
        f"({small.shape[1]} x {small.shape[0]}, {DOWNSCALED_NAME}); pixel values refer to that picture"
    )
    return downscaled_scene(scene, k, target), note


@contextmanager
def named_as_photo(scene: Scene, photo: Scene) -> Iterator[None]:
    """An error naming ``scene``'s downscaled copy names the user's photo (``photo``'s media) instead, and
    the copy is removed (no partial results)."""
    try:
        yield
    except CranberryError as exc:
        if scene.media == photo.media:
            raise
        scene.media.unlink(missing_ok=True)
        raise CranberryError(str(exc).replace(str(scene.media), f"{photo.media} (analysed downscaled)")) from None
