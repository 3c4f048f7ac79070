"""The rise tracker's per-frame helpers against the SciPy and NumPy functions they stand in for."""

import cv2
import numpy as np
from scipy import ndimage

from pipeline._shared.numerics import median
from pipeline.kinds.rise.blob import CROSS, fill_holes


def test_median_is_numpys_value_and_dtype_and_propagates_nan():
    rng = np.random.default_rng(3)
    for n in (1, 2, 3, 4, 17, 1024, 1025):
        for dtype in (np.float32, np.float64, np.int64):
            x = (rng.normal(size=n) * 10).astype(dtype).reshape(-1, 1)  # 2-D: flattened
            got, want = median(x), np.median(x)
            assert got == want and got.dtype == want.dtype, (n, dtype)
    x = rng.normal(size=(6, 7))
    x[2, 3] = np.nan
    assert np.isnan(median(x))


def test_fill_holes_and_the_cross_dilation_are_scipys():
    """Random masks (holes, specks, regions touching the border): scipy.ndimage's hole filling
    (4-connected background) and two dilations by its default cross, pixel for pixel."""
    rng = np.random.default_rng(4)
    for _ in range(300):
        mask = rng.random(tuple(rng.integers(1, 30, 2))) < rng.uniform(0.3, 0.9)
        filled = fill_holes(mask)
        np.testing.assert_array_equal(filled, ndimage.binary_fill_holes(mask))
        grown = cv2.dilate(filled.view(np.uint8), CROSS, iterations=2).view(bool)
        np.testing.assert_array_equal(grown, ndimage.binary_dilation(filled, iterations=2))
    ring = np.ones((5, 5), bool)
    ring[2, 2] = False
    assert fill_holes(ring).all() and fill_holes(~ring).sum() == 1


def test_find_blob_does_not_depend_on_the_maps_memory_layout():
    """A rotated video's planes are views (np.rot90): the Blob of such a map is the Blob of its contiguous copy,
    to the last bit (float32 sums run in memory order)."""
    from pipeline.kinds.rise.blob import find_blob

    rng = np.random.default_rng(5)
    yy, xx = np.mgrid[0:90, 0:70]
    for k in range(20):
        cx, cy, r = rng.uniform(25, 45), rng.uniform(25, 65), rng.uniform(5, 12)
        disc = np.clip(r + 0.5 - np.hypot(xx - cx, yy - cy), 0, 1)
        red = (60 * disc + rng.normal(0, 2, disc.shape)).astype(np.float32)
        light = (120 + 40 * disc + rng.normal(0, 3, disc.shape)).astype(np.float32)
        red[int(cy), int(cx)] -= 30  # a highlight hole
        view, lview = np.rot90(red, k % 4), np.rot90(light, k % 4)
        assert not view.flags.c_contiguous or k % 4 == 0
        got = find_blob(view, lview, guess=None)
        want = find_blob(np.ascontiguousarray(view), np.ascontiguousarray(lview), guess=None)
        assert got == want, k
