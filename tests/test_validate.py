"""The claim battery: verdicts on known values, malformed claims files, and a small battery run
end to end into a report that a browser opens."""

import json

import numpy as np
import pytest

import browser

from physswarm.analysis import claims, verdicts
from physswarm.cli import main as cli
from physswarm.batch.store import Store
from physswarm.analysis.validate import Battery, evaluate

# 33 modules 20 cells from the light: p = 0 and p = 8 are told apart with 3 seeds on both
SMALL = 'R = 3, width = 50, height = 40, start = [38, 20], light_source = [18, 20]'
CLAIMS = f"""
[defaults]
seeds = 3
quick_seeds = 3
min_seeds = 3
steps = 1500

[[claim]]
id = "p0-sooner"
source = "Fig. 7"
text = "p = 0 reaches the light sooner than p = 8"
world = "light"
set = {{ {SMALL} }}
metric = "steps_to_light"
relation = "less"
samples = [{{ p = 0 }}, {{ p = 8 }}]
paper = [557, 1738]
series = "shape_index"
quick = true

[[claim]]
id = "p0-slower-wrong"
source = "Fig. 7"
text = "deliberately wrong: p = 0 reaches the light later than p = 8"
world = "light"
set = {{ {SMALL} }}
metric = "steps_to_light"
relation = "greater"
samples = [{{ p = 0 }}, {{ p = 8 }}]

[[claim]]
id = "too-few-seeds"
source = "Fig. 7"
text = "needs more seeds than it has"
world = "light"
set = {{ {SMALL} }}
metric = "steps_to_light"
relation = "less"
samples = [{{ p = 0 }}, {{ p = 8 }}]
min_seeds = 10

[[claim]]
id = "reaches"
source = "Fig. 8"
text = "reaches the light as one group in most seeds"
world = "light"
set = {{ {SMALL} }}
metric = "reached_as_one_group"
relation = "rate_above"
than = 0.2
samples = [{{ p = 8 }}]
panel = 10
"""


def _claim(relation, **kw):
    base = dict(id="c", source="s", text="t", relation=relation, samples=(), steps=1, seeds=5,
                quick_seeds=5, min_seeds=5)
    return claims.Claim(**{**base, **kw})


def test_an_ordered_claim_holds_fails_or_is_inconclusive_by_its_interval():
    fast, slow = [250, 255, 260, 262, 270], [990, 1000, 1050, 1100, 1105]
    assert verdicts.judge(_claim("less"), [fast, slow]).verdict == "holds"
    assert verdicts.judge(_claim("greater"), [fast, slow]).verdict == "fails"
    overlapping = [[1000, 1100, 900, 1200, 950], [1010, 1090, 950, 1150, 980]]
    assert verdicts.judge(_claim("less"), overlapping).verdict == "inconclusive"
    v = verdicts.judge(_claim("less"), [fast, slow])
    assert v.effect == "median ratio" and v.low < v.estimate < v.high < 1
    assert v.estimate == pytest.approx(260 / 1050)


def test_too_few_seeds_is_inconclusive_never_a_guess():
    v = verdicts.judge(_claim("less", min_seeds=6), [[1, 2, 3, 4, 5], [10, 20, 30, 40, 50]])
    assert v.verdict == "inconclusive" and "needs 6" in v.note


def test_a_no_effect_claim_holds_inside_its_margin_and_fails_wholly_outside():
    rng = np.random.default_rng(0)
    base = 1000 + rng.normal(0, 10, 10)
    assert verdicts.judge(_claim("equivalent", margin=0.2, min_seeds=5),
                          [base, base * 1.03]).verdict == "holds"
    assert verdicts.judge(_claim("equivalent", margin=0.2, min_seeds=5),
                          [base, base * 1.6]).verdict == "fails"
    assert verdicts.judge(_claim("equivalent", margin=0.2, min_seeds=5),
                          [base, base * 1.03, base * 1.6]).verdict == "fails"  # any sample


def test_trends_thresholds_and_rates():
    up = [[1, 2, 1.5, 1.2, 1.1], [3, 3.5, 2.9, 3.1, 3.3], [5, 6, 5.5, 5.2, 5.9]]
    trend = _claim("increasing", along=(1, 2, 3))
    assert verdicts.judge(trend, up).verdict == "holds"
    assert verdicts.judge(_claim("decreasing", along=(1, 2, 3)), up).verdict == "fails"
    assert verdicts.judge(_claim("below", than=0.0), [[-0.9, -0.8, -0.95, -0.85, -0.9]]
                          ).verdict == "holds"
    rate = verdicts.judge(_claim("rate_above", than=0.5), [[1, 1, 1, 1, 1, 1, 1, 1, 1, 1]])
    assert rate.verdict == "holds" and rate.low == pytest.approx(0.6915, abs=1e-3)  # exact CI
    assert verdicts.judge(_claim("rate_above", than=0.5), [[0] * 10]).verdict == "fails"
    assert verdicts.judge(_claim("rate_above", than=0.5), [[1, 0, 1, 0, 1]]
                          ).verdict == "inconclusive"


@pytest.mark.parametrize("text, names", [
    ("[[claim]]\nid = 'x'\n", "claim 'x', key 'source': missing"),
    (CLAIMS.replace('relation = "greater"', 'relation = "bigger"'),
     "claim 'p0-slower-wrong', key 'relation': 'bigger'"),
    (CLAIMS.replace('metric = "reached_as_one_group"', 'metric = "speed"'),
     "claim 'reaches', key 'metric': 'speed'"),
    (CLAIMS.replace("samples = [{ p = 8 }]", "samples = [{ p = -8 }]"),
     "claim 'reaches', key 'samples': world key 'p' = -8"),
    (CLAIMS.replace("than = 0.2\n", ""), "claim 'reaches', key 'than': relation 'rate_above'"),
    (CLAIMS.replace('id = "reaches"', 'id = "reaches"\ncolour = "red"'),
     "claim 'reaches', key 'colour': unknown key"),
    (CLAIMS.replace('id = "too-few-seeds"', 'id = "p0-sooner"'), "'p0-sooner': the id is used twice"),
    ("[[claim]\n", "is not valid TOML"),
])
def test_a_malformed_claims_file_is_a_one_line_error_naming_the_claim_and_key(tmp_path, text,
                                                                               names, capsys):
    path = tmp_path / "claims.toml"
    path.write_text(text)
    with pytest.raises(claims.ClaimError) as info:
        claims.load(path)
    assert names in str(info.value) and "\n" not in str(info.value)
    assert cli.main(["validate", "--claims", str(path), "--out", str(tmp_path / "report"),
                     "--store", str(tmp_path / "store")]) == 2
    assert not (tmp_path / "report").exists() and not (tmp_path / "store").exists()
    assert names in capsys.readouterr().err


def test_the_papers_claims_file_loads_and_covers_the_papers_figures_and_tables():
    paper = claims.load()
    sources = {c.source.split(":")[0] for c in paper}
    for needed in ("Table 1", "Table 2", "Table 3", "Fig. 5B", "Fig. 6", "Fig. 7", "Fig. 7C",
                   "Fig. 8", "Fig. 9", "Fig. 10A", "Fig. 10B"):
        assert needed in sources
    quick = [c.id for c in paper if c.quick]
    assert {"fig6-p8-rounder", "fig7-p0-sooner", "fig9-grows"} <= set(quick)
    # claims that need the standard case share its runs
    standard = {k.digest for c in paper for sample in c.keys("physics", [0]) for k in sample
                if k.params["R"] == 5 and k.world == "light" and k.params["p"] == 8
                and k.params["r"] == 1 and k.params["l"] == 10}
    assert len(standard) == 1


@pytest.fixture(scope="module")
def small_report(tmp_path_factory):
    folder = tmp_path_factory.mktemp("validate")
    path = folder / "claims.toml"
    path.write_text(CLAIMS)
    store = folder / "store"
    code = cli.main(["validate", "--claims", str(path), "--store", str(store), "--out",
                     str(folder / "report"), "--workers", "2"])
    assert code == 0
    return folder


def test_a_small_battery_gives_the_expected_verdicts_and_tables(small_report):
    results = json.loads((small_report / "report" / "claims.json").read_text())
    by_id = {r["id"]: r for r in results}
    for substrate in ("lattice", "physics"):
        assert by_id["p0-sooner"]["substrates"][substrate]["verdict"]["verdict"] == "holds"
        assert by_id["p0-slower-wrong"]["substrates"][substrate]["verdict"]["verdict"] == "fails"
        assert by_id["too-few-seeds"]["substrates"][substrate]["verdict"]["verdict"] == \
            "inconclusive"
    assert by_id["p0-sooner"]["physics_lattice"]["estimate"] > 0
    rows = (small_report / "report" / "claims.csv").read_text().splitlines()
    assert len(rows) == 1 + 4 * 2
    # the page names the controller its runs ran
    assert "<p>Controller turing, run by physswarm" in \
        (small_report / "report" / "index.html").read_text()


def test_the_report_is_rebuilt_from_the_store_alone_and_reruns_nothing(small_report, tmp_path,
                                                                       capsys):
    store = Store(small_report / "store")
    before = sorted(p.name for p in (small_report / "store" / "runs").iterdir())
    assert cli.main(["report", str(small_report / "store"), "--out", str(tmp_path / "again")]) == 0
    assert (tmp_path / "again" / "claims.json").read_text() == \
        (small_report / "report" / "claims.json").read_text()
    assert sorted(p.name for p in (small_report / "store" / "runs").iterdir()) == before
    battery = Battery(CLAIMS, "claims.toml", ("lattice", "physics"), False, None)
    assert store.missing(battery.keys()) == []  # everything the battery needs is stored
    rebuilt = json.loads(json.dumps(evaluate(battery, store)))
    assert rebuilt == json.loads((tmp_path / "again" / "claims.json").read_text())


def test_the_documentation_page_of_a_battery_is_written_from_its_report_folder(small_report,
                                                                            tmp_path):
    page = tmp_path / "battery.md"
    assert cli.main(["docs", "battery", str(small_report / "report"), "--out", str(page)]) == 0
    text = page.read_text()
    results = json.loads((small_report / "report" / "claims.json").read_text())
    for substrate in ("lattice", "physics"):
        held = sum(r["substrates"][substrate]["verdict"]["verdict"] == "holds" for r in results)
        assert f"- **{substrate}**: of {len(results)} claims, {held} holds," in text
    assert all(f"| {r['source']}: {r['text']} |" in text for r in results)
    assert "| command | `physswarm" in text  # the report's own provenance


def test_the_report_opens_in_a_browser_with_every_image_and_video_playing(small_report,
                                                                          tmp_path):
    report = small_report / "report"
    found = browser.probe(tmp_path, report / "index.html")
    assert len(found["images"]) >= 4 and all(i["ok"] for i in found["images"]), found["images"]
    assert len(found["videos"]) == 2  # light, on each substrate
    assert all(v["readyState"] >= 2 for v in found["videos"]), found["videos"]

    pixels = browser.screenshot(tmp_path, report / "index.html")
    assert pixels.std() > 0.05  # not a blank page
    assert (pixels.mean(axis=2) < 0.5).mean() > 0.005  # text and figures drawn on it


def test_the_program_claims_load_and_are_refused_on_disks_before_anything_runs(tmp_path, capsys):
    program = claims.load("program")  # bundled, by name
    assert len(program) == 13 and {c.source for c in program} == {"program"}
    assert cli.main(["validate", "--claims", "program", "--out",
                     str(tmp_path / "report"), "--store", str(tmp_path / "store")]) == 2
    err = capsys.readouterr().err
    assert "claim 'program-slower': world key 'compat'" in err and err.count("\n") == 1
    assert not (tmp_path / "report").exists() and not (tmp_path / "store").exists()


TINY = f"""
[defaults]
seeds = 2
quick_seeds = 2
min_seeds = 2
steps = 60

[[claim]]
id = "reaches"
source = "Fig. 8"
text = "reaches the light in some seeds"
world = "light"
set = {{ {SMALL} }}
metric = "reached_light"
relation = "rate_above"
than = 0.2
samples = [{{ R = 3 }}]
quick = true
"""


def test_a_battery_with_another_controller_gives_it_to_every_run_and_says_so(tmp_path, capsys):
    """--controller reaches every run as its world key: other keys than the claims' own
    controller's, the same as the default's when it is the default; the record keeps it, and
    the report and the terminal name it."""
    def battery(controller=None):
        return Battery(TINY, "tiny.toml", ("lattice",), True, None, controller)

    own, other, named = battery().keys(), battery("baseline").keys(), battery("turing").keys()
    assert {k.params["controller"] for k in other} == {"baseline"}
    assert not {k.digest for k in own} & {k.digest for k in other}
    assert [k.digest for k in named] == [k.digest for k in own]
    path = tmp_path / "tiny.toml"
    path.write_text(TINY)
    store = tmp_path / "store"
    assert cli.main(["validate", "--claims", str(path), "--substrate", "lattice", "--controller",
                     "baseline", "--no-videos", "--workers", "1", "--store", str(store),
                     "--out", str(tmp_path / "report")]) == 0
    assert "controller: baseline, given to every run" in capsys.readouterr().out
    assert json.loads((store / "battery.json").read_text())["controller"] == "baseline"
    assert "Controller baseline," in (tmp_path / "report" / "index.html").read_text()
    assert cli.main(["report", str(store), "--out", str(tmp_path / "again")]) == 0
    assert "controller: baseline" in capsys.readouterr().out
    assert len(list((store / "runs").iterdir())) == 2  # the report ran nothing


def test_a_battery_controller_is_refused_where_a_claim_sets_its_own_or_is_unknown(tmp_path,
                                                                                  capsys):
    own = TINY.replace("samples = [{ R = 3 }]", 'samples = [{ R = 3, controller = "turing" }]')
    with pytest.raises(claims.ClaimError, match="claim 'reaches'.+sets the controller"):
        claims.loads(own, "own.toml", controller="baseline")
    assert claims.loads(own, "own.toml")[0].samples[0].world.controller == "turing"
    path = tmp_path / "tiny.toml"
    path.write_text(TINY)
    assert cli.main(["validate", "--claims", str(path), "--controller", "nope", "--out",
                     str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "nope" in err and not (tmp_path / "r").exists()
