"""The rise contact sheet (tracking.png): one mosaic axes with every crop's detection and time."""

import numpy as np
from matplotlib.patches import Circle

from pipeline.kinds.rise.contact_sheet import contact_sheet


def test_each_crop_is_pasted_with_its_circle_cross_and_time():
    rng = np.random.default_rng(0)
    sizes = [(30, 40), (36, 36), (20, 28)]  # crops at the picture's edge are smaller
    crops = [
        {"image": rng.integers(0, 255, (h, w, 3), dtype=np.uint8), "x": 10.0 + k, "y": 12.0, "r": 5.0, "t_s": 0.25 * k}
        for k, (h, w) in enumerate(sizes)
    ]
    fig = contact_sheet(crops, title="scene: detections", columns=2)
    (ax,) = fig.axes
    assert ax.get_title() == "scene: detections"
    (image,) = ax.get_images()
    mosaic = image.get_array()
    cell_h, cell_w = 36 + 4, 40 + 4  # the largest crop and the gap
    assert mosaic.shape[:2] == (2 * cell_h, 2 * cell_w)
    origins = [(0, 0), (0, cell_w), (cell_h, 0)]
    for c, (y0, x0) in zip(crops, origins):
        h, w = c["image"].shape[:2]
        assert np.array_equal(mosaic[y0 : y0 + h, x0 : x0 + w], c["image"])
    circles = [p for p in ax.patches if isinstance(p, Circle)]
    assert [(ci.center, ci.radius) for ci in circles] == [
        ((x0 + c["x"], y0 + c["y"]), 5.0) for c, (y0, x0) in zip(crops, origins)
    ]
    crosses = [line.get_xydata().tolist() for line in ax.get_lines()]
    assert crosses == [[[x0 + c["x"], y0 + c["y"]]] for c, (y0, x0) in zip(crops, origins)]
    assert [t.get_text() for t in ax.texts] == ["t = 0.000 s", "t = 0.250 s", "t = 0.500 s"]


def test_the_sheet_drawn_in_a_thread_is_the_saved_figures_file(tmp_path, monkeypatch):
    """draw_later renders the contact sheet in a second thread while the tracker goes on; its PNG bytes are
    those save_figure writes of the same sheet, and write_output writes them as they are."""
    import threading

    from pipeline._shared.plot import save_figure
    from pipeline.core.atomic import write_output
    from pipeline.kinds.rise import contact_sheet as module

    rng = np.random.default_rng(1)
    crops = [
        {"image": rng.integers(0, 255, (30, 30, 3), dtype=np.uint8), "x": 15.0, "y": 14.0, "r": 6.0, "t_s": 0.1 * k}
        for k in range(4)
    ]
    threads = []

    def recording(*args, **kwargs):
        threads.append(threading.current_thread().name)
        return contact_sheet(*args, **kwargs)

    monkeypatch.setattr(module, "contact_sheet", recording)
    png = module.draw_later(crops, "scene: detections")
    data = png()
    assert len(threads) == 1 and threads[0].startswith("contact-sheet")
    save_figure(contact_sheet(crops, title="scene: detections"), tmp_path / "saved.png")
    assert data == (tmp_path / "saved.png").read_bytes()
    write_output(tmp_path / "tracking.png", png)
    assert (tmp_path / "tracking.png").read_bytes() == data
