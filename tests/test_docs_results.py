"""The results pages are written by a command from what runs wrote (`physswarm docs battery`,
`twin`, `robustness`), each with its provenance; bad input is one line and writes nothing. The
committed robustness page is what its command gives from the committed CSVs."""

import importlib.util
import json
import shutil
from pathlib import Path

import pytest

from physswarm.cli.main import main

DOCS = Path(__file__).parent.parent / "docs"


def _verdict(verdict):
    return {"verdict": verdict, "effect": 0.5, "estimate": 1.2, "low": 1.1, "high": 1.3,
            "p_value": 0.01, "note": ""}


def _claim(id_, lattice, physics, medians=(1042.0, 379.0)):
    samples = [{"n": 10, "median": m, "q1": m, "q3": m, "values": [m] * 10} for m in medians]
    return {"id": id_, "source": "Fig. 7", "text": f"claim {id_}", "relation": "less",
            "world": "light", "samples": ["p = 0", "p = 8"], "metrics": ["steps_to_light"] * 2,
            "paper": [557, 1738], "seeds": 10, "min_seeds": 5, "seconds": 12.0,
            "substrates": {"lattice": {"verdict": _verdict(lattice), "samples": samples,
                                       "unreached": [0, 0]},
                           "physics": {"verdict": _verdict(physics), "samples": samples,
                                       "unreached": [0, 0]}},
            "physics_lattice": {"estimate": 1.46, "low": 1.39, "high": 1.51}}


@pytest.fixture
def report(tmp_path):
    folder = tmp_path / "report"
    folder.mkdir()
    claims = [_claim("a", "holds", "holds"), _claim("b", "fails", "inconclusive"),
              _claim("c", "inconclusive", "holds")]
    (folder / "claims.json").write_text(json.dumps(claims))
    (folder / "provenance.json").write_text(json.dumps(
        {"command": "physswarm validate --out report", "finished": "2026-01-02 03:04:05 UTC",
         "seconds": 3600.5, "version": "0.1.0", "code": "lattice abc; physics def"}))
    return folder


def test_the_battery_page_counts_the_verdicts_and_shows_each_claim_with_its_provenance(
        report, tmp_path):
    page = tmp_path / "docs" / "battery.md"
    assert main(["docs", "battery", str(report), "--out", str(page)]) == 0
    text = page.read_text()
    assert "- **lattice**: of 3 claims, 1 holds, 1 fails, 1 inconclusive." in text
    assert "- **physics**: of 3 claims, 2 holds, 0 fails, 1 inconclusive." in text
    row = next(line for line in text.splitlines() if line.startswith("| Fig. 7: claim b |"))
    assert row == ("| Fig. 7: claim b | 557, 1738 | 1042, 379 | **fails** | 1042, 379 | "
                   "**inconclusive** | 1.46 [1.39-1.51] |")
    assert "| command | `physswarm validate --out report` |" in text
    assert "| finished | 2026-01-02 03:04:05 UTC |" in text
    for field in ("page written", "at commit", "on", "by"):
        assert f"| {field} |" in text
    assert text.startswith("# Validation battery\n") and "with the controller" not in text
    record = json.loads((report / "provenance.json").read_text())
    (report / "provenance.json").write_text(json.dumps({**record, "controller": "tolerant"}))
    assert main(["docs", "battery", str(report), "--out", str(page)]) == 0
    text = page.read_text()
    assert text.startswith("# Validation battery: `tolerant`\n")
    assert "checked on lattice and physics with the controller `tolerant` by" in text


def test_against_an_earlier_report_each_claim_shows_its_verdicts_and_the_ratio_of_medians(
        report, tmp_path):
    before = tmp_path / "before"
    before.mkdir()
    claims = [_claim("a", "holds", "inconclusive", medians=(521.0, 379.0)),
              _claim("b", "fails", "inconclusive")]
    (before / "claims.json").write_text(json.dumps(claims))
    page = tmp_path / "battery.md"
    assert main(["docs", "battery", str(report), "--before", str(before), "--out",
                 str(page)]) == 0
    text = page.read_text().split("## Against the earlier report")[1]
    record = json.loads((report / "provenance.json").read_text())
    (report / "provenance.json").write_text(json.dumps({**record, "controller": "tolerant"}))
    assert main(["docs", "battery", str(report), "--before", str(before), "--out",
                 str(tmp_path / "tolerant.md")]) == 0
    heading = ("## Against the claims' own controllers\n\nHere \"before\" is the report of "
               "the same claims with the claims' own controllers")
    assert heading in (tmp_path / "tolerant.md").read_text()
    rows = [line for line in text.splitlines() if line.startswith("| Fig. 7: claim")]
    # claim c is not in the earlier report; the first sample's every seed doubled: x 2
    assert rows == ["| Fig. 7: claim a | lattice | holds | holds | 521 | 1042 | x 2 [2, 2] |",
                    "| Fig. 7: claim a | physics | inconclusive | holds | 521 | 1042 | x 2 [2, 2] |",
                    "| Fig. 7: claim b | lattice | fails | fails | 1042 | 1042 | x 1 [1, 1] |",
                    "| Fig. 7: claim b | physics | inconclusive | inconclusive | 1042 | 1042 | "
                    "x 1 [1, 1] |"]
    assert main(["docs", "battery", str(report), "--before", str(tmp_path / "none"), "--out",
                 str(tmp_path / "other.md")]) == 2
    assert not (tmp_path / "other.md").exists()


def test_the_earlier_report_is_named_under_the_heading_when_said(report, tmp_path, capsys):
    before = tmp_path / "before"
    before.mkdir()
    (before / "claims.json").write_text(json.dumps([_claim("a", "holds", "holds")]))
    page = tmp_path / "battery.md"
    assert main(["docs", "battery", str(report), "--before", str(before), "--before-is",
                 "the code before the solver change", "--out", str(page)]) == 0
    assert ("## Against the earlier report\n\nHere \"before\" is the code before the solver "
            "change, and \"now\" this page's.\n\n| claim |") in page.read_text()
    capsys.readouterr()
    assert main(["docs", "battery", str(report), "--before-is", "x", "--out",
                 str(tmp_path / "alone.md")]) == 2
    assert "--before-is" in capsys.readouterr().err and not (tmp_path / "alone.md").exists()


@pytest.mark.parametrize("broken", ["[]", "{}", "not json", None])
def test_a_folder_that_is_not_a_report_is_one_line_and_writes_nothing(broken, tmp_path, capsys):
    folder = tmp_path / "report"
    folder.mkdir()
    if broken is not None:
        (folder / "claims.json").write_text(broken)
    page = tmp_path / "battery.md"
    assert main(["docs", "battery", str(folder), "--out", str(page)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "claims.json" in err
    assert not page.exists()


def test_the_twin_page_holds_the_twins_tables_and_the_command_that_measured_them(tmp_path):
    folder = tmp_path / "twin"
    folder.mkdir()
    table = "| row | program steps |\n|---|---|\n| standard | 1804 [1437-1958] |\n"
    (folder / "twin.md").write_text(table + "\n1 of 1 rows match\n")
    page = tmp_path / "twin.md"
    assert main(["docs", "twin", str(folder), "--command", "physswarm twin p.js --out twin/",
                 "--out", str(page)]) == 0
    text = page.read_text()
    assert "| standard | 1804 [1437-1958] |" in text and "1 of 1 rows match" in text
    assert "## The ablation" not in text  # no ablation.md in the folder
    assert "| measured by | `physswarm twin p.js --out twin/` |" in text
    (folder / "ablation.md").write_text("| configuration | x clean |\n|---|---|\n| all | 1.70 |\n")
    assert main(["docs", "twin", str(folder), "--command", "c", "--out", str(page)]) == 0
    assert "## The ablation" in page.read_text() and "| all | 1.70 |" in page.read_text()


def test_the_robustness_page_shows_where_each_claim_breaks_per_world(tmp_path):
    folder = tmp_path / "robustness"
    folder.mkdir()
    (folder / "robustness-face_miss_rate-breaks.csv").write_text(
        "imperfection,world,substrate,claim,holds_to,breaks_at\n"
        "face_miss_rate,light,lattice,reaches the light,0.4,\n"
        "face_miss_rate,light,lattice,one group,0.0,0.05\n"
        "face_miss_rate,light,physics,reaches the light,0.4,\n"
        "face_miss_rate,light,physics,one group,0.05,0.1\n")
    page = tmp_path / "results" / "robustness.md"
    assert main(["docs", "robustness", str(folder), "--command", "physswarm robustness x",
                 "--out", str(page)]) == 0
    text = page.read_text()
    assert "## `light`" in text
    row = next(line for line in text.splitlines() if line.startswith("| `face_miss_rate` |"))
    assert row.endswith("| holds / holds | 0.05 / 0.1 |")
    assert "![" not in text  # no plot in the folder, none shown


def test_the_robustness_page_names_the_controllers_when_the_folder_has_several(tmp_path):
    """Files named by their controller (robustness-KEY-CONTROLLER-breaks.csv) are read by their
    columns; with two controllers each row says whose it is, and the *holds* claim is told."""
    folder = tmp_path / "robustness"
    folder.mkdir()
    for controller, cell in (("turing", "0.05"), ("tolerant", "")):
        (folder / f"robustness-face_miss_rate-{controller}-breaks.csv").write_text(
            "imperfection,controller,world,substrate,claim,holds_to,breaks_at\n"
            f"face_miss_rate,{controller},light,lattice,holds,0.0,{cell}\n")
    page = tmp_path / "results" / "robustness.md"
    assert main(["docs", "robustness", str(folder), "--command", "c", "--out", str(page)]) == 0
    text = page.read_text()
    assert "| `face_miss_rate` (tolerant) |" in text and "| `face_miss_rate` (turing) |" in text
    assert "*holds*, the largest group at the end at least 0.9" in text
    assert text.index("(tolerant)") < text.index("(turing)")
    (folder / "robustness-face_miss_rate-tolerant-breaks.csv").unlink()
    assert main(["docs", "robustness", str(folder), "--command", "c", "--out", str(page)]) == 0
    assert "| `face_miss_rate` |" in page.read_text()  # one controller: the rows as before


def test_the_committed_robustness_page_is_what_its_command_gives_from_the_committed_csvs(
        tmp_path):
    committed = (DOCS / "results" / "robustness.md").read_text()
    shutil.copytree(DOCS / "robustness", tmp_path / "docs" / "robustness")
    page = tmp_path / "docs" / "results" / "robustness.md"
    command = committed.split("| measured by | `")[1].split("` |")[0]
    assert main(["docs", "robustness", str(tmp_path / "docs" / "robustness"), "--command",
                 command, "--out", str(page)]) == 0
    # the same but for the foot (when, at which commit, by which command the page was written)
    assert page.read_text().split("## Provenance")[0] == committed.split("## Provenance")[0], (
        "docs/results/robustness.md is stale: run physswarm docs robustness docs/robustness "
        "--command '...' --out docs/results/robustness.md")


def test_the_performance_page_holds_each_benchmarks_output_with_its_command(tmp_path, capsys):
    folder = tmp_path / "bench"
    folder.mkdir()
    (folder / "bench_lattice.txt").write_text("case  ms/step\nstandard  1.170\n")
    (folder / "bench_video.txt").write_text("")
    record = {"commit": "abc123", "machine": "a test machine", "benchmarks": [
        {"name": "bench_lattice", "command": "python tests/benchmarks/bench_lattice.py",
         "about": "Lattice speed.", "started": "2026-01-01 00:00 UTC", "seconds": 40.0,
         "status": 0},
        {"name": "bench_video", "command": "python tests/benchmarks/bench_video.py",
         "about": "Cost of a video.", "started": "2026-01-01 00:01 UTC", "seconds": 1.0,
         "status": 1}]}
    (folder / "benchmarks.json").write_text(json.dumps(record))
    page = tmp_path / "performance.md"
    assert main(["docs", "performance", str(folder), "--out", str(page)]) == 0
    text = page.read_text()
    assert "## bench_lattice\n\nLattice speed.\n\n    python tests/benchmarks/bench_lattice.py" in text
    assert "```text\ncase  ms/step\nstandard  1.170\n```" in text
    assert "**It failed (exit status 1).**" in text
    assert "| measured at commit | abc123 |" in text and "compared with" not in text
    record["against"] = "the code at abc (`/old/venv/bin/python`)"
    (folder / "benchmarks.json").write_text(json.dumps(record))
    assert main(["docs", "performance", str(folder), "--out", str(page)]) == 0
    assert "| compared with | the code at abc (`/old/venv/bin/python`) |" in page.read_text()
    record["benchmarks"][0]["commit"] = "def456"  # ran again on its own (run_all.py --only)
    (folder / "benchmarks.json").write_text(json.dumps(record))
    assert main(["docs", "performance", str(folder), "--out", str(page)]) == 0
    assert "Started 2026-01-01 00:00 UTC at commit def456, took 40.0 s." in page.read_text()
    (folder / "benchmarks.json").write_text("{}")
    assert main(["docs", "performance", str(folder), "--out", str(tmp_path / "p2.md")]) == 2
    assert "run_all.py" in capsys.readouterr().err and not (tmp_path / "p2.md").exists()


def test_benchmarks_run_again_on_their_own_replace_only_theirs_in_the_record():
    spec = importlib.util.spec_from_file_location(
        "run_all", Path(__file__).parent / "benchmarks" / "run_all.py")
    run_all = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(run_all)
    before = {"commit": "old", "machine": "m", "against": None, "benchmarks": [
        {"name": "bench_lattice", "seconds": 1.0}, {"name": "bench_physics", "seconds": 2.0}]}
    now = {"commit": "new", "machine": "m", "against": "/old/python",
           "benchmarks": [{"name": "bench_physics", "seconds": 3.0}]}
    merged = run_all._merged(before, now, ["bench_physics"])
    assert [(b["name"], b["seconds"], b["commit"]) for b in merged["benchmarks"]] == [
        ("bench_lattice", 1.0, "old"), ("bench_physics", 3.0, "new")]
    assert merged["against"] == "/old/python"
