"""What the project writes: atomic, formula-safe CSVs, private files owner-only."""

from __future__ import annotations

import stat

import pandas as pd

from pipeline.core.atomic import write_csv, write_json


def test_csv_cells_that_a_spreadsheet_would_run_are_neutralised(tmp_path):
    hostile = ['=HYPERLINK("http://x","y")', "@SUM(A1:A9)", "+1+1", "-2+3", "\tx"]
    frame = pd.DataFrame({"student": hostile + ["-1.5", "ann"], "value": [-1.5, 2, 3, 4, 5, -7.25, 8]})
    write_csv(tmp_path / "g.csv", frame)
    back = pd.read_csv(tmp_path / "g.csv", keep_default_na=False)
    assert all(cell.startswith("'") for cell in back["student"][:5])
    assert [cell[1:] for cell in back["student"][:4]] == hostile[:4]  # the text itself is kept
    assert back["student"][5:].tolist() == ["-1.5", "ann"]  # text that is a number stays a number
    assert back["value"].tolist() == [-1.5, 2, 3, 4, 5, -7.25, 8]  # numeric columns are never touched
    assert frame["student"][0] == hostile[0]  # the caller's frame is not modified


def test_private_json_is_owner_only(tmp_path):
    write_json(tmp_path / "secret.json", {"secret": "s"}, private=True)
    write_json(tmp_path / "open.json", {"a": 1})
    assert stat.S_IMODE((tmp_path / "secret.json").stat().st_mode) == 0o600
    assert stat.S_IMODE((tmp_path / "open.json").stat().st_mode) & 0o044  # group/other may read ordinary output
