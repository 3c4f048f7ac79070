"""``cranberry calibrate`` without a browser: the scene.yaml edit, the checks of what the page posts, the HTTP
server's request handling, and the float detector's use of a marked ``waterline``."""

from __future__ import annotations

import http.client
import json
import math
import threading

import cv2
import numpy as np
import pytest

from pipeline.calibrate.server import CalibrationServer
from pipeline.calibrate.session import Calibration
from pipeline.calibrate.yamledit import updated_text
from pipeline.core.errors import CranberryError
from pipeline.core.scene import load_scene, scene_from_text

RISE_YAML = """\
# berry 7, filmed 2 Dec (a comment that must survive)
kind: rise   # one berry rising
media: still.png
px_per_m: 2000.0   # an old guess
cranberry:
  id: berry-7  # caliper: 7.1 mm
water: {temperature_c: 18}   # thermometer
"""
WIDTH, HEIGHT = 200, 120


def _scene(tmp_path, text=RISE_YAML, name="scene"):
    folder = tmp_path / name
    folder.mkdir()
    cv2.imwrite(str(folder / "still.png"), np.full((HEIGHT, WIDTH, 3), 90, np.uint8))
    if text is not None:
        (folder / "scene.yaml").write_text(text)
    return folder


GOOD = {"frame": 0, "reference": {"a": [10, 20], "b": [10.5, 100.25], "length_m": 0.04}, "roi": [5, 6, 190, 110]}


def test_updated_text_keeps_comments_order_and_replaces_px_per_m_in_place():
    text = updated_text(
        RISE_YAML, {"reference": {"a": [1.5, 2.0], "b": [3.0, 4.0], "length_m": 0.3}, "roi": [1, 2, 3, 4]}
    )
    lines = text.splitlines()
    assert lines[0] == "# berry 7, filmed 2 Dec (a comment that must survive)"
    assert lines[1] == "kind: rise   # one berry rising"
    assert lines[3].startswith("reference: {a: [1.5, 2.0], b: [3.0, 4.0], length_m: 0.3}")
    assert lines[3].endswith("# an old guess")
    assert "px_per_m" not in text
    assert "  id: berry-7  # caliper: 7.1 mm" in lines
    assert "water: {temperature_c: 18}   # thermometer" in lines
    assert lines[-1] == "roi: [1, 2, 3, 4]"
    again = updated_text(text, {"roi": None, "reference": {"a": [9, 9], "b": [9, 99], "length_m": 0.1}})
    assert "roi" not in again and "reference: {a: [9, 9], b: [9, 99], length_m: 0.1}" in again
    assert again.count("#") == RISE_YAML.count("#")


def test_updated_text_updates_a_block_mapping_in_place():
    text = "kind: rise\nmedia: x.mp4\nreference:   # taped on the back wall\n  a: [1, 2]  # top tick\n  b: [1, 50]\n  length_m: 0.1\n"
    out = updated_text(text, {"reference": {"a": [3, 4], "b": [3, 60], "length_m": 0.2}})
    assert "reference:   # taped on the back wall\n  a: [3, 4]  # top tick\n  b: [3, 60]\n  length_m: 0.2\n" in out


def test_save_writes_a_scene_the_loader_accepts(tmp_path):
    folder = _scene(tmp_path)
    cal = Calibration(folder)
    assert cal.start == {"px_per_m": 2000.0}
    cal.save(GOOD)
    scene = load_scene(folder)
    assert scene.px_per_m == pytest.approx(math.dist((10, 20), (10.5, 100.25)) / 0.04, rel=1e-12)
    assert scene.roi == (5, 6, 190, 110)
    assert scene.reference_points == ((10.0, 20.0), (10.5, 100.25))
    text = (folder / "scene.yaml").read_text()
    assert "# berry 7, filmed 2 Dec" in text and "# caliper: 7.1 mm" in text and "# thermometer" in text
    # a post without a reference keeps the scale scene.yaml has; roi null removes the roi
    cal.save({"frame": 0, "roi": None})
    again = load_scene(folder)
    assert again.px_per_m == scene.px_per_m and again.roi is None


@pytest.mark.parametrize(
    ("post", "needle"),
    [
        ([1, 2], "not a mapping"),
        ({**GOOD, "colour": 1}, "unknown keys colour"),
        ({**GOOD, "frame": 1}, "no frame 1"),
        ({**GOOD, "frame": "0"}, "'frame' must be a frame number"),
        (
            {**GOOD, "reference": {"a": [10, 20], "b": [10, 300], "length_m": 0.04}},
            "'reference.b' [10, 300] lies outside",
        ),
        (
            {**GOOD, "reference": {"a": [-1, 20], "b": [10, 30], "length_m": 0.04}},
            "'reference.a' [-1, 20] lies outside",
        ),
        ({**GOOD, "reference": {"a": [10, 20], "b": [10, 30], "length_m": 0}}, "must be positive"),
        ({**GOOD, "reference": {"a": [10, 20], "b": [10, 30], "length_m": "4 cm"}}, "must be a finite number"),
        ({**GOOD, "reference": {"a": [10, 20], "b": [10, 30], "length_m": float("nan")}}, "must be a finite number"),
        ({**GOOD, "reference": {"a": [10, 20], "b": [10, 20.5], "length_m": 0.1}}, "less than one pixel apart"),
        ({**GOOD, "reference": {"a": [10, 20], "length_m": 0.1}}, "'reference' must be a mapping of exactly"),
        ({**GOOD, "reference": {"a": [10, True], "b": [10, 30], "length_m": 0.1}}, "'reference.a[1]' must be"),
        ({**GOOD, "roi": [5, 6, 190]}, "'roi' must be [x0, y0, x1, y1]"),
        ({**GOOD, "roi": [50, 6, 40, 100]}, "x0 < x1"),
        ({**GOOD, "roi": [0, 0, 201, 100]}, "inside the 200x120 frame"),
        ({**GOOD, "roi": [0, 0, 10, 100]}, "lies outside the 200x120 picture"),  # the loader: under 16 px wide
        ({**GOOD, "waterline": {"a": [0, 50], "b": [100, 50]}}, "'waterline' is for float scenes"),
    ],
)
def test_bad_posts_are_one_line_errors_and_leave_scene_yaml_alone(tmp_path, post, needle):
    folder = _scene(tmp_path)
    before = (folder / "scene.yaml").read_bytes()
    with pytest.raises(CranberryError) as err:
        Calibration(folder).save(post)
    message = str(err.value)
    assert needle in message and "\n" not in message and message.startswith(str(folder))
    assert (folder / "scene.yaml").read_bytes() == before
    assert sorted(p.name for p in folder.iterdir()) == ["scene.yaml", "still.png"]  # no temporary file left


def test_a_new_scene_needs_its_kind_and_gets_a_valid_scene_yaml(tmp_path):
    folder = _scene(tmp_path, text=None)
    with pytest.raises(CranberryError, match="give --kind"):
        Calibration(folder)
    cal = Calibration(folder, kind="float")
    assert "problem" in cal.start  # no scale yet
    with pytest.raises(CranberryError, match="missing calibration"):
        cal.save({"frame": 0})
    assert not (folder / "scene.yaml").exists()
    cal.save({**GOOD, "waterline": {"a": [0, 60], "b": [199, 61]}})
    scene = load_scene(folder)
    assert (scene.kind, scene.media.name, scene.waterline) == ("float", "still.png", ((0.0, 60.0), (199.0, 61.0)))
    with pytest.raises(CranberryError, match="--kind and --media are for a new scene"):
        Calibration(folder, kind="rise")


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        ("waterline: {a: [0, 50], b: [100, 50]}\n", None),
        ("waterline: {a: [0, 50]}\n", "needs both points a and b"),
        ("waterline: {a: [0, 50], b: [1, 90]}\n", "side by side"),
        ("waterline: {a: [0, 50], b: [100, 50], c: [1, 1]}\n", "unknown key 'waterline.c'"),
    ],
)
def test_loader_waterline_key(tmp_path, extra, needle):
    folder = _scene(tmp_path)
    text = RISE_YAML.replace("kind: rise", "kind: float") + extra
    if needle is None:
        scene = scene_from_text(folder, text)
        assert scene.waterline_y(50.0) == 50.0
        with pytest.raises(CranberryError, match=r"'waterline.b' \[100, 50\] lies outside the 80x60 picture"):
            scene.check_points_in(80, 60)
    else:
        with pytest.raises(CranberryError, match=needle):
            scene_from_text(folder, text)
    with pytest.raises(CranberryError, match="'waterline' is for float scenes, not rise"):
        scene_from_text(folder, RISE_YAML + "waterline: {a: [0, 50], b: [100, 50]}\n")


@pytest.mark.slow
def test_float_detector_uses_the_marked_waterline(tmp_path):
    """A dark shelf across the backdrop is the picture's strongest horizontal step: the waterline search
    fails on it; the waterline marked by hand (2 px off) gives h/R within its errors."""
    from pipeline.kinds.float.detect import detect
    from pipeline.kinds.float.synth import FloatSpec, render_float

    folder = tmp_path / "float"
    spec = FloatSpec(seed=3, width=640, height=300, radii_m=(0.006, 0.007), h_over_R=(0.6, 1.0), waterline_y_px=200.0)
    spec.x_px = (180.0, 460.0)
    render_float(folder, spec)
    img = cv2.imread(str(folder / "float.png"))
    img[30:60] = 20
    cv2.imwrite(str(folder / "float.png"), img)
    with pytest.raises(CranberryError, match="no waterline found"):
        detect(load_scene(folder))
    with open(folder / "scene.yaml", "a") as f:
        f.write("waterline: {a: [20, 202], b: [620, 201]}\n")
    table = detect(load_scene(folder)).table
    z = (table["h_over_R"].to_numpy() - np.array([0.6, 1.0])) / table["h_over_R_err"].to_numpy()
    assert np.all(np.abs(z) < 3), table[["h_over_R", "h_over_R_err"]]
    assert np.allclose(table["waterline_y_px"], 200.0, atol=0.05)


@pytest.fixture
def server(tmp_path):
    """A calibration server on a free port of 127.0.0.1, in a thread; (server, thread, scene folder)."""
    folder = _scene(tmp_path)
    srv = CalibrationServer(Calibration(folder), 0)
    thread = threading.Thread(target=srv.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True)
    thread.start()
    yield srv, thread, folder
    srv.shutdown()
    srv.server_close()


def _request(srv, method, path, body=None, headers=None):
    conn = http.client.HTTPConnection("127.0.0.1", srv.port, timeout=10)
    conn.request(method, path, body=body, headers=headers or {})
    resp = conn.getresponse()
    data = resp.read()
    conn.close()
    return resp.status, resp.getheader("Content-Type"), data


def _post(srv, route, post, **headers):
    head = {"Content-Type": "application/json", "X-Token": srv.token, **headers}
    status, _, data = _request(
        srv, "POST", route, json.dumps(post).encode() if not isinstance(post, bytes) else post, head
    )
    return status, json.loads(data)


def test_server_gets_need_the_token_and_the_local_host(server):
    srv, _, _ = server
    assert srv.url.startswith(f"http://127.0.0.1:{srv.port}/?token=")
    assert _request(srv, "GET", "/state")[0] == 403
    assert _request(srv, "GET", "/state?token=wrong")[0] == 403
    assert _request(srv, "GET", f"/state?token={srv.token}", headers={"Host": f"evil.example:{srv.port}"})[0] == 403
    status, kind, page = _request(srv, "GET", f"/?token={srv.token}")
    assert status == 200 and kind.startswith("text/html")
    assert b"<script src" not in page and b"<link" not in page and b"http" not in page.replace(b"http.", b"")
    status, _, state = _request(srv, "GET", f"/state?token={srv.token}")
    assert status == 200
    assert json.loads(state) | {"current": None} == {
        "scene": "scene",
        "kind": "rise",
        "media": "still.png",
        "n_frames": 1,
        "frame": 0,
        "width": WIDTH,
        "height": HEIGHT,
        "current": None,
    }
    status, kind, png = _request(srv, "GET", f"/frame.png?i=0&token={srv.token}")
    assert status == 200 and kind == "image/png"
    assert cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_COLOR).shape == (HEIGHT, WIDTH, 3)
    assert _request(srv, "GET", f"/frame.png?i=x&token={srv.token}")[0] == 400
    assert json.loads(_request(srv, "GET", f"/frame.png?i=3&token={srv.token}")[2])["error"].endswith("no frame 3")
    assert _request(srv, "GET", f"/nothing?token={srv.token}")[0] == 404


def test_server_posts_are_checked_before_anything_is_written(server):
    srv, thread, folder = server
    before = (folder / "scene.yaml").read_bytes()
    assert _post(srv, "/save", GOOD, **{"X-Token": "wrong"})[0] == 403
    assert _post(srv, "/save", GOOD, **{"Content-Type": "text/plain"})[0] == 415  # a cross-site form cannot post
    assert _post(srv, "/save", b"{not json")[0] == 400
    assert _post(srv, "/save", b"null") == (
        400,
        {"error": f"{folder / 'scene.yaml'}: the page posted None, not a mapping"},
    )
    status, answer = _post(srv, "/save", {**GOOD, "roi": [0, 0, 500, 100]})
    assert status == 400 and "inside the 200x120 frame" in answer["error"] and "\n" not in answer["error"]
    assert _post(srv, "/nowhere", GOOD)[0] == 404
    assert (folder / "scene.yaml").read_bytes() == before
    status, answer = _post(srv, "/save", {**GOOD, "quit": True})
    assert status == 200 and answer["saved"] == str(folder / "scene.yaml")
    assert answer["px_per_m"] == pytest.approx(load_scene(folder).px_per_m)
    thread.join(timeout=10)  # "Save and quit": the server stops after answering
    assert not thread.is_alive()


def test_cli_refuses_a_missing_folder_in_one_line(cranberry, tmp_path):
    proc = cranberry("calibrate", tmp_path / "nowhere", "--no-browser")
    assert proc.returncode == 2
    assert proc.stderr.strip() == f"cranberry calibrate: error: {tmp_path / 'nowhere'}: scene folder does not exist"
    assert cranberry("calibrate", tmp_path, "--port", "70000").returncode == 2


def test_cli_refuses_a_port_in_use_in_one_line(cranberry, server):
    srv, _, folder = server
    proc = cranberry("calibrate", folder, "--no-browser", "--port", srv.port)
    assert proc.returncode == 2
    assert proc.stderr.strip().startswith(f"cranberry calibrate: error: --port: cannot serve on 127.0.0.1:{srv.port} (")


def test_check_shapes_from_the_detections_columns():
    import pandas as pd

    from pipeline.calibrate.check import shapes

    rise = pd.DataFrame(
        {"found": [True, False], "x_px": [50.0, np.nan], "y_px": [60.0, np.nan], "r_px": [14.0, np.nan]}
    )
    drawn, notes = shapes(rise, px_per_m=2000.0, width=200)
    assert drawn == [{"type": "circle", "x": 50.0, "y": 60.0, "r": 14.0, "label": "berry"}]
    assert notes == ["1 berry found; radius 7.00 mm on this scale"]
    _, notes = shapes(rise, px_per_m=20000.0, width=200)  # a ruler length typed in the wrong unit
    assert notes[0].endswith("0.70 mm on this scale: a cranberry is 2-20 mm, check the ruler's ends and length")
    _, notes = shapes(rise, px_per_m=float("nan"), width=200)  # a printed target: no scale before the analysis
    assert notes == [
        "1 berry found; radius 14.00 px on this scale",
        "the scale comes from the printed target, measured when the scene is analysed",
    ]
    floating = pd.DataFrame(
        {"x_px": [100.0], "y_px": [50.0], "radius_px": [30.0], "waterline_y_px": [60.0], "waterline_slope": [0.01]}
        | {"h_over_R": [0.66667], "h_over_R_err": [0.01], "cut_by_edge": [False]}
    )
    drawn, notes = shapes(floating, px_per_m=6000.0, width=201)
    assert drawn[1] == {"type": "line", "a": [0.0, 59.0], "b": [200.0, 61.0], "label": "waterline"}
    assert notes[1] == "berry 1: h/R = 0.6667 +- 0.0100"
    pile = pd.DataFrame({"x_px": [30.0, 10.0, 20.0], "y_px": [90.0, 90.0, 40.0]})
    drawn, notes = shapes(pile, px_per_m=1000.0, width=100)
    assert drawn == [
        {"type": "polyline", "points": [[10.0, 90.0], [20.0, 40.0], [30.0, 90.0]], "label": "heap outline"}
    ]
    assert notes == ["heap outline: 20.0 mm wide, 50.0 mm high"]


@pytest.mark.slow
def test_check_of_a_printed_target_scene_answers_without_a_scale(tmp_path):
    """A rise scene scaled by a ChArUco board has no px_per_m before its analysis: Check still answers (the
    berry in pixels, a note), with ``px_per_m`` null rather than a NaN no JSON can hold."""
    from pipeline.kinds.rise.synth import render_preset

    folder = render_preset(tmp_path / "board", seed=3, preset="board")
    srv = CalibrationServer(Calibration(folder), 0)
    thread = threading.Thread(target=srv.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True)
    thread.start()
    try:
        status, answer = _post(srv, "/check", {"frame": 10})
    finally:
        srv.shutdown()
        srv.server_close()
    assert status == 200, answer
    assert answer["px_per_m"] is None and answer["scale_rel_err"] is None
    assert answer["notes"][0].startswith("1 berry found; radius") and " px on this scale" in answer["notes"][0]
    assert "printed target" in answer["notes"][1]


def test_check_of_a_photo_beyond_the_budget_runs_downscaled_and_draws_at_full_size(tmp_path, monkeypatch):
    """A photo larger than the analyses' budget is checked as the analysis measures it, at 1/k scale; the
    shapes come back in the photo's own pixels, the lengths in mm on its scale."""
    from pipeline.calibrate.check import check
    from pipeline.core import media
    from pipeline.kinds.float.synth import FloatSpec, render_float

    folder = render_float(tmp_path / "float", FloatSpec(seed=2))  # 960 x 400
    scene = load_scene(folder)
    rgb = cv2.cvtColor(cv2.imread(str(scene.media)), cv2.COLOR_BGR2RGB)
    full = check(scene, [(rgb, 0.0)], "float.png")
    monkeypatch.setattr(media, "MAX_IMAGE_PIXELS", 150_000)  # k = 2
    half = check(scene, [(rgb, 0.0)], "float.png")
    assert "checked at 1/2 scale" in half["notes"][-1]
    circles = lambda a: sorted((s["x"], s["y"], s["r"]) for s in a["shapes"] if s["type"] == "circle")  # noqa: E731
    assert len(circles(half)) == len(circles(full)) > 0
    for h, f in zip(circles(half), circles(full)):
        assert np.allclose(h, f, atol=1.5)
    mm = lambda a: float(a["notes"][0].split("radius ")[1].split(" mm")[0])  # noqa: E731
    assert mm(half) == pytest.approx(mm(full), abs=0.05)  # the median radius in mm on the photo's scale
