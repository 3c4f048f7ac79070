"""A printed target in the berry's plane (pipeline/_shared/marker.py) and the lens file (pipeline/_shared/lens.py).

Pictures are made here with a known homography (a printed sheet seen obliquely) and a known OpenCV
lens, so the truth is exact; the synthetic rise presets "board" and "tilted" run in tests/test_rise_scene.py.
"""

import math
import shutil

import cv2
import numpy as np
import pytest
import yaml

from pipeline._shared.lens import Lens, calibrate, distinct_poses, load_lens
from pipeline._shared.marker import MARKER_EDGE_PX, Plane, Target, find_plane
from pipeline.core.analysis import find_target
from pipeline.core.errors import CranberryError
from pipeline.core.scene import load_scene
from tests.helpers import run_process

BOARD = Target("charuco", "DICT_4X4_50", squares=(3, 4), square_m=0.02, marker_m=0.015)
MARKER = Target("marker", "DICT_4X4_50", marker_id=7, side_m=0.04)
#: picture px per sheet metre along the sheet's x at its left edge; the sheet seen from the side
PX_PER_M = 2500.0


def _sheet_to_picture() -> np.ndarray:
    """A homography sheet (m) -> picture (px): scale PX_PER_M, a perspective term (tilt) and a rotation."""
    a = math.radians(4.0)
    rot = np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])
    return (
        np.array([[PX_PER_M, 0, 60], [0, PX_PER_M, 80], [0, 0, 1]])
        @ rot
        @ np.array([[1, 0, 0], [0, 1, 0], [4.0, 1.0, 1]])
    )


def _sheet_image(target: Target, px_per_m: float = 10000.0) -> tuple[np.ndarray, float]:
    """(grey print of ``target`` at ``px_per_m``, the sheet's offset in m): one square / module of white margin."""
    d = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_50)
    if target.kind == "marker":
        side = int(round(target.side_m * px_per_m))
        img = cv2.aruco.generateImageMarker(d, target.marker_id, side)
        pad = side // 6
        return cv2.copyMakeBorder(img, pad, pad, pad, pad, cv2.BORDER_CONSTANT, value=255), pad / px_per_m
    board = cv2.aruco.CharucoBoard(target.squares, target.square_m, target.marker_m, d)
    sq = int(round(target.square_m * px_per_m))
    nx, ny = target.squares[0] + 2, target.squares[1] + 2
    return board.generateImage((nx * sq, ny * sq), marginSize=sq), sq / px_per_m


def _pictures(target: Target, h: np.ndarray, n: int = 3, size=(320, 420)) -> list[np.ndarray]:
    """``n`` noisy pictures of the printed target through the homography ``h`` (sheet m -> picture px)."""
    img, off = _sheet_image(target)
    img = cv2.GaussianBlur(img.astype(np.float32), (0, 0), 2.0)  # the print seen 4x smaller: no aliasing
    scale = 10000.0  # print px per m
    to_sheet = np.array([[1 / scale, 0, -off], [0, 1 / scale, -off], [0, 0, 1]])
    # print pixel centres at integers: pixel (i, j) is sheet point ((i + 1/2) / scale - off, ...)
    centre = np.array([[1, 0, 0.5], [0, 1, 0.5], [0, 0, 1]])
    warp = h @ to_sheet @ centre
    rng = np.random.default_rng(1)
    pics = []
    for _ in range(n):
        pic = cv2.warpPerspective(img, warp, size, flags=cv2.INTER_LINEAR, borderValue=200)
        pics.append(np.clip(pic + rng.normal(0, 2.0, pic.shape), 0, 255).astype(np.uint8))
    return pics


def _apply(h, pts):
    p = np.c_[pts, np.ones(len(pts))] @ h.T
    return p[:, :2] / p[:, 2:3]


def test_board_homography_maps_the_picture_into_the_sheet():
    h = _sheet_to_picture()
    plane = find_plane(BOARD, _pictures(BOARD, h), None, "clip.mp4")
    assert plane.n_frames == 3 and len(plane.corners_px) == 6
    # sheet points seen in the picture come back where they are on the sheet, in the board's own frame
    # within the corners' span, to 3 quoted corner errors (about 0.1 px, 0.05 mm here)
    sheet = np.array([[0.02, 0.02], [0.04, 0.06], [0.03, 0.05], [0.025, 0.035]])
    back = plane.to_plane_px(_apply(h, sheet)) / plane.px_per_m
    assert 0.05 <= plane.corner_err_px < 0.2
    assert np.abs(back - sheet).max() < 3 * plane.corner_err_px / plane.px_per_m
    # the scale is the picture's at the board's centre
    c = _apply(h, [[0.03, 0.04]])[0]
    d = _apply(h, [[0.0301, 0.04], [0.03, 0.0401]]) - c
    assert plane.px_per_m == pytest.approx(1e4 * math.sqrt(abs(np.linalg.det(d))), rel=2e-3)
    # the quoted error covers lengths far beyond the board, where the tilt's term matters most
    far = _apply(h, [[0.0, -0.15], [0.02, 0.25]])
    err = plane.length_rel_err(far)
    got = np.linalg.norm(np.diff(plane.to_plane_px(far), axis=0)) / plane.px_per_m
    assert 0 < err < 0.01
    assert abs(got / np.hypot(0.02, 0.40) - 1) < 3 * err


def test_single_marker_side_and_its_edge_uncertainty():
    h = _sheet_to_picture()
    plane = find_plane(MARKER, _pictures(MARKER, h), None, "clip.mp4")
    side_px = np.linalg.norm(np.diff(_apply(h, [[0, 0], [0.04, 0]]), axis=0))
    corners = plane.to_plane_px(_apply(h, MARKER.plane_points())) / plane.px_per_m
    assert np.abs(corners - MARKER.plane_points()).max() < 0.04 * 0.01  # within 1 % of the side
    # a single marker's scale carries the common edge shift: at least MARKER_EDGE_PX over the side per side pair
    err = plane.length_rel_err(_apply(h, [[0, -0.1], [0, 0.2]]))
    assert err > MARKER_EDGE_PX / side_px
    assert plane.facts()["target"].startswith("ArUco marker DICT_4X4_50 id 7")


def test_a_missing_target_is_one_line_naming_the_media():
    blank = [np.full((200, 200), 128, np.uint8)] * 2
    with pytest.raises(CranberryError, match=r"clip.mp4: the ChArUco board 3x4 DICT_4X4_50 .* not found"):
        find_plane(BOARD, blank, None, "clip.mp4")


def test_radii_map_with_the_local_scale():
    """A picture circle's radius becomes the mean distance of the circle mapped into the plane."""
    h = _sheet_to_picture()
    plane = Plane(px_per_m=1000.0, homography=np.linalg.inv(h))
    centre, r_pic = _apply(h, [[0.05, 0.02]])[0], 12.0
    x, y, radii = plane.map_points([centre[0]], [centre[1]], {"r_px": np.array([r_pic])})
    assert x[0] == pytest.approx(50.0, abs=1e-6) and y[0] == pytest.approx(20.0, abs=1e-6)
    a = np.linspace(0, 2 * np.pi, 64, endpoint=False)
    ring = plane.to_plane_px(centre + r_pic * np.column_stack([np.cos(a), np.sin(a)]))
    dist = np.hypot(ring[:, 0] - x[0], ring[:, 1] - y[0])
    assert dist.max() / dist.min() > 1.1  # the tilt makes the circle an oval in the plane
    assert radii["r_px"][0] == pytest.approx(dist.mean(), rel=0.01)


# -- the lens ----------------------------------------------------------------------------------------
TRUE_LENS = Lens(
    width=320,
    height=400,
    fx=420.0,
    fy=420.0,
    cx=161.0,
    cy=198.0,
    dist=(-0.12, 0.03, 0.0, 0.0, 0.0),
    rms_px=0.0,
    views=0,
)


def _board_views(n: int = 10) -> list[np.ndarray]:
    """Checkerboard (6 x 5 inner corners, 2 cm squares) pictures through TRUE_LENS in ``n`` poses."""
    sq_px = 40
    img = (np.add.outer(np.arange(6), np.arange(7)) % 2 == 1).astype(np.uint8) * 255
    img = np.pad(np.kron(img, np.ones((sq_px, sq_px), np.uint8)), sq_px, constant_values=255)
    k = TRUE_LENS.matrix
    rng = np.random.default_rng(4)
    yy, xx = np.mgrid[0:400, 0:320].astype(np.float64)
    ideal = TRUE_LENS.undistort(np.column_stack([xx.ravel(), yy.ravel()]))  # where each delivered pixel looks
    views = []
    for _ in range(n):
        rvec = rng.uniform(-0.5, 0.5, 3) * (1, 1, 0.3)
        tvec = np.array([rng.uniform(-0.05, 0.05), rng.uniform(-0.06, 0.06), rng.uniform(0.30, 0.38)])
        r, _ = cv2.Rodrigues(rvec)
        # sheet (m, origin at the print's top-left) -> ideal picture: K [r1 r2 t]
        hom = k @ np.column_stack([r[:, 0], r[:, 1], tvec - r @ (0.09, 0.08, 0)])
        sheet = _apply(np.linalg.inv(hom), ideal) * (sq_px / 0.02)
        pic = cv2.remap(
            img, *(sheet.reshape(400, 320, 2).astype(np.float32).transpose(2, 0, 1)), cv2.INTER_LINEAR, borderValue=200
        )
        views.append(pic)
    return views


@pytest.mark.slow
def test_calibrated_lens_undistorts_points(tmp_path):
    lens = calibrate(_board_views(), 6, 5, 0.02, "clip.mp4")
    assert lens.views >= 8 and lens.rms_px < 0.3
    grid = np.stack(np.meshgrid(np.linspace(10, 310, 9), np.linspace(10, 390, 11)), -1).reshape(-1, 2)
    seen = cv2.projectPoints(
        np.c_[(grid - (TRUE_LENS.cx, TRUE_LENS.cy)) / TRUE_LENS.fx, np.ones(len(grid))],
        np.zeros(3),
        np.zeros(3),
        TRUE_LENS.matrix,
        np.array(TRUE_LENS.dist),
    )[0].reshape(-1, 2)
    assert np.abs(seen - grid).max() > 5  # the lens bends the picture by several pixels
    back = lens.undistort(seen)
    # the calibrated camera's ideal picture may differ from the true one by its own K; compare shapes
    h, _ = cv2.findHomography(back, grid, 0)
    assert np.abs(_apply(h, back) - grid).max() < 0.3
    lens.save(tmp_path / "phone.yaml")
    again = load_lens(tmp_path / "phone.yaml")
    assert again == lens


def test_one_pose_held_still_is_no_calibration():
    """60 frames of one pose gave a principal point far outside the picture at rms 0.04 px, written as a lens
    file that every scene then refused; distinct_poses counts it as one."""
    corners = np.stack(np.meshgrid(np.arange(9) * 30.0 + 100, np.arange(6) * 30.0 + 80), -1).reshape(-1, 1, 2)
    still = [corners + np.random.default_rng(i).normal(0, 0.05, corners.shape) for i in range(60)]
    assert distinct_poses(still) == 1
    assert distinct_poses([corners + 10.0 * i for i in range(7)]) == 7


def test_calibrate_needs_the_board(tmp_path):
    blank = [np.full((120, 160), 128, np.uint8)] * 2
    with pytest.raises(CranberryError, match=r"clip.mp4: the 7x5 checkerboard is found in 0 frames"):
        calibrate(blank, 7, 5, 0.02, "clip.mp4")


@pytest.mark.parametrize(
    ("change", "needle"),
    [
        ({"fx": 10**400}, "'fx' = 1000"),  # OverflowError before
        ({"fx": True}, "'fx' must be a number"),  # read as 1.0 before
        ({"width": "320"}, "'width' must be a whole number"),  # read as 320 before
        ({"width": 320.7}, "'width' must be a whole number"),  # cut to 320 before
        ({"width": 1e300}, "'width' must be a whole number 1-100000, got 1e+300"),  # echoed 300 digits before
        ({"views": -5}, "'views' must be a whole number"),
        ({"rms_px": -1.0}, "rms_px within [0, 50] px"),
        ({"rms_px": 1e300}, "rms_px within [0, 50] px"),  # OverflowError in a target scene's errors before
        ({"cx": 1e300}, "principal point"),  # NaN radii and three stderr lines before
        ({"dist": [float("nan"), 0, 0, 0, 0]}, "'dist[0]' = nan is not finite"),
        ({"dist": "abcde"}, "'dist' must be a list of 4, 5 or 8"),
        ({"dist": [[1], [2], [3], [4]]}, "'dist[0]' must be a number"),
        ({"dist": [1e300, 0, 0, 0, 0]}, "do not map the picture one to one"),  # ValueError traceback before
        ({"dist": [1e10, -1e10, 1e5, 0, 1e12]}, "do not map the picture one to one"),  # squeezed to 0.1 px
        ({"dist": [-50.0, 0, 0, 0, 0]}, "do not map the picture one to one"),  # a fold: accepted before
        ({"fx": 1e-300, "fy": 1e-300}, "do not map the picture one to one"),
    ],
)
def test_hostile_lens_files_are_one_line_errors(tmp_path, change, needle):
    path = tmp_path / "phone.yaml"
    path.write_text(yaml.safe_dump({"lens": {**TRUE_LENS.facts(), **change}}))
    with pytest.raises(CranberryError) as info:
        load_lens(path)
    assert str(info.value).startswith(str(path)) and needle in str(info.value) and "\n" not in str(info.value)


def test_a_real_lens_passes_the_lens_file_checks(tmp_path):
    TRUE_LENS.save(tmp_path / "phone.yaml")
    assert load_lens(tmp_path / "phone.yaml") == TRUE_LENS


# -- scene.yaml --------------------------------------------------------------------------------------
@pytest.fixture
def scene(rise_scenes, tmp_path):
    folder = tmp_path / "scene"
    shutil.copytree(rise_scenes["default"], folder)
    return folder


def _write(folder, **keys):
    data = {"kind": "rise", "media": "rise.mp4", **keys}
    (folder / "scene.yaml").write_text(yaml.safe_dump(data))


@pytest.mark.parametrize(
    ("keys", "needle"),
    [
        ({"reference": {"marker": {"dictionary": "DICT_4X4_50", "id": 3}}}, "'reference.marker' lacks side_m"),
        ({"reference": {"marker": {"dictionary": "4x4", "id": 3, "side_m": 0.04}}}, "ArUco dictionary name"),
        ({"reference": {"marker": {"dictionary": "DICT_4X4_50", "id": "a", "side_m": 0.04}}}, "marker number"),
        (
            {
                "reference": {
                    "charuco": {"dictionary": "DICT_4X4_50", "squares": [3], "square_m": 0.02, "marker_m": 0.01}
                }
            },
            "'reference.charuco.squares' must be [across, down]",
        ),
        (
            {
                "reference": {
                    "charuco": {"dictionary": "DICT_4X4_50", "squares": [3, 4], "square_m": 0.02, "marker_m": 0.03}
                }
            },
            "marker_m' must be smaller than square_m",
        ),
        (
            {"reference": {"a": [0, 0], "marker": {"dictionary": "DICT_4X4_50", "id": 3, "side_m": 0.04}}},
            "one printed target",
        ),
        ({"px_per_m": 2000, "camera": "phone.yaml"}, "lens file does not exist"),
        (
            {
                "reference": {
                    "charuco": {"dictionary": "DICT_4X4_50", "squares": [3, 4], "square_m": 1e-9, "marker_m": 5e-10}
                }
            },
            "'reference.charuco.square_m' = 1e-09 is outside (0.0001, 10)",  # a scale 20 x past 1e9 px/m before
        ),
        ({"px_per_m": 2000, "camera": "phone.txt"}, "'camera' must name a lens file"),
    ],
)
def test_bad_target_and_camera_keys(scene, keys, needle):
    _write(scene, **keys)
    with pytest.raises(CranberryError, match="scene") as info:
        load_scene(scene)
    assert needle in str(info.value) and "\n" not in str(info.value)


def test_target_only_in_rise_scenes(scene):
    _write(scene, reference={"marker": {"dictionary": "DICT_4X4_50", "id": 3, "side_m": 0.04}})
    data = yaml.safe_load((scene / "scene.yaml").read_text())
    (scene / "scene.yaml").write_text(yaml.safe_dump({**data, "kind": "float"}))
    with pytest.raises(CranberryError, match="'reference.marker' is supported in rise scenes only"):
        load_scene(scene)


def test_ruler_points_are_undistorted_with_a_lens_file(scene, tmp_path):
    TRUE_LENS.save(scene / "phone.yaml")
    a, b = [20.0, 30.0], [20.0, 370.0]
    _write(scene, reference={"a": a, "b": b, "length_m": 0.1}, camera="phone.yaml")
    s = load_scene(scene)
    assert s.px_per_m == pytest.approx(np.linalg.norm(np.diff(TRUE_LENS.undistort([a, b]), axis=0)) / 0.1)
    assert s.px_per_m > 1.02 * 3400  # barrel: the ruler's ends lie further out than the picture shows
    assert s.plane is not None and s.plane.homography is None


def test_lens_file_of_another_size_is_refused(scene, tmp_path):
    TRUE_LENS.save(scene / "phone.yaml")  # 320 x 400; the scene's video is 320 x 640
    _write(scene, px_per_m=2000, camera="phone.yaml")
    with pytest.raises(
        CranberryError, match=r"rise.mp4: the lens file was calibrated at 320x400 but the media is 320x640"
    ):
        find_target(load_scene(scene))


def test_bad_board_argument_of_calibrate_lens(tmp_path):
    proc = run_process(
        "calibrate-lens", "clip.mp4", "--board", "9", "--square-m", "0.02", "--out", str(tmp_path / "p.yaml")
    )
    assert proc.returncode == 2 and "--board must be COLSxROWS" in proc.stderr


@pytest.mark.parametrize("text", ["2x2", "99999x99999", "101x5", "9x6x3"])
def test_calibrate_lens_board_sizes_outside_3_to_100_are_refused(text):
    import argparse

    from pipeline.commands.calibrate_lens import _board

    with pytest.raises(argparse.ArgumentTypeError, match="3-100 each"):  # cv2.error, MemoryError before
        _board(text)
    assert _board("9x6") == (9, 6)
