"""Grading: per-row messages for malformed submissions, tolerances, practice sets with hidden truth."""

from __future__ import annotations

import json
import stat

import pandas as pd
import pytest

from pipeline.classroom.grading import (
    grade_rows,
    grade_value,
    measurement_reference,
    merged_tolerances,
    read_submissions,
    unit_of,
)
from pipeline.kinds import KINDS


def quantities(kind):
    return KINDS[kind].quantities


@pytest.fixture
def results(tmp_path):
    """A results folder with one rise measurement (values as the pipeline writes them)."""
    m = {
        "kind": "rise",
        "scene": "tank 1",
        "runtime_s": 1.0,
        "warnings": [],
        "v_T_m_s": 0.25,
        "v_T_m_s_err": 0.001,
        "tau_s_s": 0.2,
        "tau_s_s_err": 0.01,
        "radius_m": 0.007,
        "radius_m_err": 0.0002,
    }
    (tmp_path / "results" / "tank 1").mkdir(parents=True)
    (tmp_path / "results" / "tank 1" / "measurement.json").write_text(json.dumps(m))
    return tmp_path / "results"


def write(path, text):
    path.write_text(text, encoding="utf-8")
    return path


def test_units_from_key_names():
    assert [unit_of(k) for k in ("v_T_m_s", "tau_s_s", "radius_m", "angle_deg", "density_ratio", "x_px")] == [
        "m/s",
        "s",
        "m",
        "deg",
        "1",
        "px",
    ]


def test_grade_value_tolerance_and_z():
    assert grade_value("v_T_m_s", 0.26, 0.25, 0.001)["pass"]  # 4 % < 5 %
    far = grade_value("v_T_m_s", 0.27, 0.25, 0.001)
    assert not far["pass"] and far["z"] == pytest.approx(20.0)
    # their uncertainty counts up to tol |ref| / 2 only: 8 % off with +-0.01 declared fails on a precise measurement,
    # passes on an uncertain one (z 1.7 against +-0.01 measured)
    assert not grade_value("v_T_m_s", 0.27, 0.25, 0.001, submitted_err=0.01)["pass"]
    assert grade_value("v_T_m_s", 0.27, 0.25, 0.01, submitted_err=0.01)["pass"]
    assert grade_value("v_T_m_s", 0.27, 0.25, 0.001, tolerance={"default": 0.1})["pass"]


def test_every_malformed_row_gets_its_message_and_good_rows_are_graded(tmp_path, results):
    subs = write(
        tmp_path / "subs.csv",
        "\n".join(
            [
                "student,scene,quantity,value,uncertainty,unit",
                "ann,tank 1,v_T_m_s,0.251,0.002,m/s",  # 2 good
                "ann,tank 9,v_T_m_s,0.25,,",  # 3 unknown scene
                "ann,tank 1,tau_s_s,fast,,",  # 4 non-numeric
                "ann,tank 1,v_T_m_s,0.3,,",  # 5 duplicate of row 2
                "ben,tank 1,v_T_m_s,25.1,,cm/s",  # 6 wrong unit
                "ben,tank 1,speed,1,,",  # 7 unknown quantity
                "ben,tank 1,radius_m,0.007,-1,",  # 8 negative uncertainty
                "ben,tank 1,tau_s_s,0.3,,",  # 9 graded, fails
                "cy,tank 1,v_T_m_s,25.0,,",  # 10 graded, fails, looks like cm/s
                "cy,tank 1,radius_m,inf,,",  # 11 not finite
                "cy,tank 1,v_T_m_s,0.25,,furlong/fortnight",  # 12 unknown unit (duplicate is not reached)
            ]
        )
        + "\n",
    )
    g = grade_rows(read_submissions(subs), measurement_reference(results), quantities)
    assert len(g) == 11
    by_row = dict(zip(range(2, 13), g.to_dict("records")))
    assert by_row[2]["status"] == "graded" and by_row[2]["pass"] and by_row[2]["reference"] == 0.25
    expect = {
        3: "unknown scene 'tank 9'",
        4: "value 'fast' is not a finite number",
        5: "duplicate of subs.csv line 2",
        6: "not 'cm/s' (25.1 cm/s = 0.251 m/s)",
        7: "unknown quantity 'speed'",
        8: "uncertainty '-1'",
        11: "value 'inf'",
        12: "unknown unit 'furlong/fortnight'",
    }
    for row, text in expect.items():
        assert by_row[row]["status"] == "error" and text in by_row[row]["message"], (row, by_row[row]["message"])
        assert by_row[row]["message"].startswith(f"subs.csv line {row}: ")
    assert by_row[9]["status"] == "graded" and not by_row[9]["pass"]
    assert "looks like cm/s" in by_row[10]["message"] and not by_row[10]["pass"]


def test_read_submissions_names_missing_columns(tmp_path):
    from pipeline.core.errors import CranberryError

    with pytest.raises(CranberryError, match="lacks column.*quantity"):
        read_submissions(write(tmp_path / "bad.csv", "student,scene,value\na,b,1\n"))


def test_tolerance_override_file(tmp_path):
    from pipeline.core.errors import CranberryError

    merged = merged_tolerances(write(tmp_path / "tol.yaml", "v_T_m_s: 0.2\n"))
    assert merged["v_T_m_s"] == 0.2 and merged["tau_s_s"] == merged_tolerances(None)["tau_s_s"]
    with pytest.raises(CranberryError, match="tolerance of 'v_T_m_s'"):
        merged_tolerances(write(tmp_path / "bad.yaml", "v_T_m_s: lots\n"))


def test_cli_grades_csv_and_scene_yaml_student(cranberry, tmp_path, results):
    scenes = tmp_path / "videos"
    (scenes / "tank 1").mkdir(parents=True)
    (scenes / "tank 1" / "rise.mp4").write_bytes(b"\0")
    write(scenes / "tank 1" / "scene.yaml", "kind: rise\nmedia: rise.mp4\npx_per_m: 2000\nstudent: {v_T_m_s: 0.2}\n")
    subs = write(tmp_path / "subs.csv", "student,scene,quantity,value\nZoë Ünal,tank 1,v_T_m_s,0.249\nZoë Ünal,x,y,z\n")
    proc = cranberry(
        "grade", str(subs), "--results", str(results), "--scenes", str(scenes), "--out", str(tmp_path / "g")
    )
    assert proc.returncode == 0, proc.stderr
    assert "subs.csv line 3: unknown scene 'x'" in proc.stdout
    g = pd.read_csv(tmp_path / "g" / "grades.csv")
    assert set(g["student"]) == {"Zoë Ünal", "scene.yaml"}
    assert g.loc[g["student"] == "scene.yaml", "pass"].tolist() == [False]  # 0.2 vs 0.25
    pages = sorted((tmp_path / "g" / "feedback").glob("*.html"))
    assert len(pages) == 2
    html = next(p for p in pages if p.name.startswith("zoe-unal")).read_text()
    assert "Zoë Ünal" in html and 'src="data:image/png;base64,' in html and "unknown scene" in html


@pytest.mark.slow
def test_practice_set_hidden_truth_and_grading(tmp_path):
    from pipeline.classroom.practice import grade_practice, make_practice_set, student_seed

    assert student_seed("ann", "rise", "s") == student_seed("ann", "rise", "s") != student_seed("ann", "rise", "t")
    roster = make_practice_set("rise", ["ann", "Bo Li"], tmp_path / "set", secret="s3cret")
    assert len(roster) == 2 and roster["scene"].is_unique
    truths = {}
    for scene in roster["scene"]:
        folder = tmp_path / "set" / "scenes" / scene
        assert (folder / "scene.yaml").is_file() and not (folder / "truth.json").exists()
        assert "synthetic" not in (folder / "scene.yaml").read_text()  # the berry id does not reveal the seed
        truths[scene] = json.loads((tmp_path / "set" / "hidden" / f"{scene}.json").read_text())
    a, b = truths.values()
    assert a["v_T_m_s"] != b["v_T_m_s"]  # different parameters per student
    hidden = tmp_path / "set" / "hidden"  # the truth and the secret are the instructor's alone
    assert stat.S_IMODE(hidden.stat().st_mode) == 0o700
    assert {stat.S_IMODE(p.stat().st_mode) for p in hidden.iterdir()} == {0o600}
    template = pd.read_csv(tmp_path / "set" / "submission_template.csv")
    assert set(template["quantity"]) >= {"v_T_m_s", "tau_s_s"}
    ann, bo = roster["scene"]
    subs = write(
        tmp_path / "subs.csv",
        "student,scene,quantity,value,uncertainty\n"
        f"ann,{ann},v_T_m_s,{truths[ann]['v_T_m_s'] * 1.02},\n"
        f"Bo Li,{bo},v_T_m_s,{truths[bo]['v_T_m_s'] * 1.3},0.001\n"
        f"Bo Li,{bo}/../{ann},v_T_m_s,1,\n",
    )
    g = grade_practice(subs, tmp_path / "set")
    assert g["pass"].tolist() == [True, False, False]
    assert g["status"].tolist() == ["graded", "graded", "error"]


def test_every_registered_quantity_has_a_tolerance_and_unit():
    from pipeline.classroom.grading import tolerances

    table = tolerances()
    missing = [q for k in KINDS.values() for q in k.quantities if q not in table]
    assert not missing, f"add these to pipeline/classroom/tolerances.yaml: {missing}"


def test_practice_set_for_another_kind(tmp_path):
    """The practice set goes through the registry: a pile set needs no pile-specific code here."""
    from pipeline.classroom.practice import grade_practice, make_practice_set

    roster = make_practice_set("pile", ["ann"], tmp_path / "set", secret="k")
    scene = roster["scene"][0]
    truth = json.loads((tmp_path / "set" / "hidden" / f"{scene}.json").read_text())
    subs = write(
        tmp_path / "subs.csv",
        "student,scene,quantity,value,unit\n"
        f"ann,{scene},angle_deg,{truth['angle_deg'] + 0.5},deg\nann,{scene},angle_deg,0.5,rad\n",
    )
    g = grade_practice(subs, tmp_path / "set")
    assert g["pass"].tolist() == [True, False]
    assert "must be submitted in deg" in g["message"][1] and "28.6479 deg" in g["message"][1]


def test_practice_cli_with_roster_file(cranberry, tmp_path):
    roster = write(tmp_path / "roster.csv", "student,email\nAnn,a@x\nBo Li,b@x\n")
    proc = cranberry("practice", "pile", "--students", str(roster), "--out", str(tmp_path / "set"), "--secret", "s")
    assert proc.returncode == 0, proc.stderr
    assert pd.read_csv(tmp_path / "set" / "roster.csv")["student"].tolist() == ["Ann", "Bo Li"]
    again = cranberry("practice", "pile", "--students", "Ann,Ann", "--out", str(tmp_path / "other"))
    assert again.returncode == 2 and "student ids appear twice: Ann" in again.stderr
    bad = cranberry("practice", "pile", "--students", "Ann", "--out", str(tmp_path / "x"), "--preset", "nope")
    assert bad.returncode == 2 and "unknown preset 'nope'" in bad.stderr


def test_a_huge_declared_uncertainty_does_not_pass_any_value():
    """The submitted uncertainty counts only up to tolerance x |reference| / Z_PASS."""
    tol = {"default": 0.05}
    gamed = grade_value("v_T_m_s", 0.50, 0.33, 0.001, submitted_err=10.0, tolerance=tol)
    assert not gamed["pass"] and gamed["uncertainty_counted"] == pytest.approx(0.05 * 0.33 / 2)
    honest = grade_value("v_T_m_s", 0.352, 0.33, 0.001, submitted_err=0.01, tolerance=tol)  # 6.7 % off, z 2.2
    assert not honest["pass"]
    inside = grade_value("v_T_m_s", 0.345, 0.33, 0.001, submitted_err=0.008, tolerance=tol)  # 4.5 %: tolerance
    assert inside["pass"] and inside["uncertainty_counted"] == 0.008


def test_spreadsheet_exports_trailing_commas_and_ragged_rows(tmp_path, results):
    """Trailing commas shift nothing; a row with cells beyond the header is its own error; lines name the file."""
    subs = write(
        tmp_path / "export.csv",
        "student,scene,quantity,value,uncertainty,\n"  # a trailing comma on the header
        "ann,tank 1,v_T_m_s,0.251,0.002,,\n"  # and on a row
        "ann,tank 1,radius_m,0.007,0.0001,extra,cells\n"  # ragged: two values beyond the header
        "\n"  # a blank line
        "bo,tank 1,v_T_m_s,0.25\n",  # short: no uncertainty
    )
    rows = read_submissions(subs)
    assert rows["_line"].tolist() == [2, 3, 5] and rows["value"].tolist() == ["0.251", "0.007", "0.25"]
    g = grade_rows(rows, measurement_reference(results), lambda kind: KINDS[kind].quantities)
    assert g["status"].tolist() == ["graded", "error", "graded"]
    assert g["message"][1].startswith("export.csv line 3: 7 cells for the 5 columns of the header")


def test_names_that_slug_and_hash_alike_get_their_own_files(tmp_path):
    """'annA +smITh.' and 'anNa .sMith?' share the slug and the first 6 hex digits of SHA-256: each still gets
    its own feedback page and practice scene (the whole digest then), the others keep their short names."""
    from pipeline.classroom.feedback import write_feedback
    from pipeline.classroom.html import safe_name, safe_names
    from pipeline.classroom.practice import scene_names

    twins = ["annA +smITh.", "anNa .sMith?"]
    assert safe_name(twins[0]) == safe_name(twins[1])  # the collision this guards against
    names = safe_names([*twins, "Bo Li"])
    assert len(set(names.values())) == 3 and names["Bo Li"] == safe_name("Bo Li")
    assert all(len(names[t].rsplit("-", 1)[1]) == 64 for t in twins)
    assert len(set(scene_names("rise", twins).values())) == 2
    grades = pd.DataFrame(
        [
            {"student": s, "scene": "tank 1", "quantity": "v_T_m_s", "unit": "m/s", "value": 0.25}
            | {"uncertainty": None, "reference": 0.25, "reference_err": 0.001, "difference": 0.0, "z": 0.0}
            | {"tolerance_rel": 0.05, "pass": True, "status": "graded", "message": ""}
            for s in twins
        ]
    )
    pages = write_feedback(grades, tmp_path / "feedback")
    assert len(set(pages)) == 2 and all(p.is_file() for p in pages)
    assert {p.read_text().count("Feedback for ") for p in pages} == {1}


def test_a_roster_row_with_more_cells_than_its_header_is_refused(tmp_path):
    """An unquoted comma in a name would shift it (pandas took the first cell as the index and dropped the
    other students); trailing commas and a quoted comma are fine."""
    from pipeline.commands.practice import read_students
    from pipeline.core.errors import CranberryError

    ok = write(tmp_path / "ok.csv", 'student,\nAnn,\n"Li, Bo",\n')
    assert read_students(str(ok)) == ["Ann", "Li, Bo"]
    bad = write(tmp_path / "bad.csv", 'student\n=HYPERLINK("http://x","y")\nAnn\nBo\n')
    with pytest.raises(CranberryError, match="line 2: 2 cells for the 1 columns") as info:
        read_students(str(bad))
    assert "bad.csv" in str(info.value)


def test_a_reference_the_scene_does_not_determine_grades_nothing(tmp_path):
    # a cluster fit that ran into its bounds (A = 0.02 +- 5e3): within 2 sigma of it every value would pass
    assert grade_value("A", 1.1, 0.885, 0.135)["pass"]  # a determined fit grades as before (24 % < 30 %)
    g = grade_value("A", 1.3, 0.02, 5039.0)
    assert not g["pass"] and g["z"] is None
    assert (
        g["message"]
        == "the scene does not determine 'A' (0.02 +- 5.04e+03, an uncertainty larger than the value): not graded"
    )
    assert not grade_value("A", 1.3, 1.07, float("nan"))["pass"]  # an uncertainty that could not be computed
    m = {"kind": "cluster", "scene": "drift", "runtime_s": 1.0, "warnings": [], "A": 0.02, "A_err": 5039.0}
    m |= {"bond": 9.5, "bond_err": 0.2, "n_berries": 25, "n_berries_err": 0.0}
    (tmp_path / "results" / "drift").mkdir(parents=True)
    (tmp_path / "results" / "drift" / "measurement.json").write_text(json.dumps(m))
    subs = write(tmp_path / "subs.csv", "student,scene,quantity,value\nann,drift,A,1.3\nann,drift,bond,9.4\n")
    rows = grade_rows(read_submissions(subs), measurement_reference(tmp_path / "results"), quantities)
    a, bond = rows.to_dict("records")
    assert a["status"] == "error" and not a["pass"] and "does not determine 'A'" in a["message"]
    assert a["message"].startswith("subs.csv line 2: ")
    assert bond["status"] == "graded" and bond["pass"]
