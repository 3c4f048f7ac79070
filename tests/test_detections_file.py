"""``analyze --detections`` on a hand-edited or cut-short detections table: one line naming the file."""

from __future__ import annotations

import json
import signal

import pytest

from pipeline import cli
from pipeline.core import detections as det
from pipeline.core.detections import Detections
from pipeline.core.errors import CranberryError

GOOD = "frame,t_s,found,x_px,y_px,r_px\n0,0.0,True,10,20,5\n1,0.01,True,10,19,5\n2,0.02,False,,,\n"


def _table(tmp_path, text, info=None):
    path = tmp_path / "detections.csv"
    path.write_text(text)
    (tmp_path / "detections.json").write_text(json.dumps({"meta": {}} if info is None else info))
    return path


@pytest.mark.parametrize(
    "text, message",
    [
        ("frame,t_s\n0,0.0\n1,0.01\n", "lack the column(s) found, x_px, y_px, r_px"),
        (GOOD.replace("0,0.0,True,10", "0,0.0,True,ten"), "column x_px holds ten (row 2), not a finite number"),
        (GOOD.replace("0.01,True,10", "inf,True,10"), "column t_s holds inf (row 3)"),
        (GOOD.replace("0.01", "0.0").replace("0.02", "0.0"), "t_s do not grow with the frame number"),
        (GOOD.replace("2,0.02", ",0.02"), "no frame or t_s"),
    ],
    ids=("columns", "text", "infinite time", "one time", "no frame"),
)
def test_a_broken_detections_table_is_one_line(tmp_path, text, message):
    path = _table(tmp_path, text)
    with pytest.raises(CranberryError, match="detections.csv: .*" + message.replace("(", r"\(").replace(")", r"\)")):
        Detections.load(path, ("found", "x_px", "y_px", "r_px"))
    assert Detections.load(_table(tmp_path, GOOD), ("found", "x_px")).table.shape == (3, 6)
    with pytest.raises(CranberryError, match="must be a JSON object"):
        Detections.load(_table(tmp_path, GOOD, info=[1]))


def test_a_save_cut_short_leaves_no_pair_that_is_not_its_own(tmp_path, monkeypatch):
    """detections.json goes last: killed while the track step's figures are drawn, the older json is gone."""
    import pandas as pd

    _table(tmp_path, GOOD)  # an earlier run's pair

    def killed(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(det, "write_outputs", killed)
    with pytest.raises(KeyboardInterrupt):
        Detections(table=pd.read_csv(tmp_path / "detections.csv").iloc[:1]).save(tmp_path)
    assert not (tmp_path / "detections.json").exists()
    with pytest.raises(CranberryError, match="unreadable detections"):
        Detections.load(tmp_path / "detections.csv")


def test_sigterm_unwinds_as_ctrl_c_and_exits_143(monkeypatch, capsys):
    """A batch system's cancel (SIGTERM) runs the clean-up of Ctrl-C: 'terminated', exit 143."""
    import os

    previous = signal.getsignal(signal.SIGTERM)
    monkeypatch.setattr("pipeline.commands.summary.run", lambda args: os.kill(os.getpid(), signal.SIGTERM))
    try:
        assert cli.main(["summary", "--out", "x.csv"]) == 143
    finally:
        signal.signal(signal.SIGTERM, previous)
    assert capsys.readouterr().err.strip() == "cranberry summary: terminated"
