"""The results pages of the documentation site, written from what runs wrote: the validation
battery from a report folder (`physswarm validate --out DIR`), the twin and its ablation from a
`physswarm twin --out DIR` folder, the robustness curves from a `physswarm robustness --out DIR`
folder, the performance tables from the folder `tests/benchmarks/run_all.py` wrote. Each page
ends with its provenance: what it was written from (and that source's own command and date
where it records them), and when, at which commit, on which machine and by which command the
page was written. No figure on them is typed by hand."""

from __future__ import annotations

import csv
import datetime
import json
import os
import platform
import shlex
import subprocess
import sys
from pathlib import Path

import numpy as np

from physswarm.analysis.verdicts import FAILS, HOLDS, INCONCLUSIVE, compare
from physswarm.cli.common import UsageError
from physswarm.cli.docs_reference import table

VERDICTS = (HOLDS, FAILS, INCONCLUSIVE)


# --- provenance ------------------------------------------------------------------------------

def commit() -> str:
    """The commit of the checkout physswarm runs from (with "+ changes" if it has any)."""
    root = Path(__file__).resolve().parents[2]
    try:
        head = subprocess.run(["git", "-C", str(root), "rev-parse", "--short=12", "HEAD"],
                              capture_output=True, text=True, timeout=30)
        dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain",
                                "--untracked-files=no"], capture_output=True, text=True,
                               timeout=30)
    except (OSError, subprocess.SubprocessError):
        return "not known (git not found)"
    if head.returncode != 0:
        return "not known (not a git checkout)"
    return head.stdout.strip() + (" + uncommitted changes" if dirty.stdout.strip() else "")


def machine() -> str:
    """The CPU model, the cores, the OS and Python: enough to compare timings."""
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return (f"{model}, {os.cpu_count()} cores, {platform.system()} {platform.release()}, "
            f"Python {platform.python_version()}")


def provenance(source: str, measured: list[tuple[str, str]]) -> str:
    """The page's foot: what it was written from (`measured`: that source's own record) and
    how it was written."""
    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    rows = [*measured, ("page written", now), ("at commit", commit()), ("on", machine()),
            ("by", f"`{shlex.join(['physswarm', *sys.argv[1:]])}`")]
    return (f"\n## Provenance\n\nWritten from {source}.\n\n"
            + table(("", ""), rows))


def _read(path: Path, what: str) -> str:
    try:
        return path.read_text()
    except OSError as exc:
        raise UsageError(f"{what} '{path}' cannot be read: {exc.strerror or exc}") from None


# --- the validation battery ------------------------------------------------------------------

def _median_list(samples: list[dict]) -> str:
    return ", ".join(f"{s['median']:.4g}" if "median" in s else "-" for s in samples)


def _ratio(entry: dict) -> str:
    ratio = entry.get("physics_lattice")
    if not ratio:
        return ""
    return f"{ratio['estimate']:.2f} [{ratio['low']:.2f}-{ratio['high']:.2f}]"


def battery_rows(results: list[dict], substrates: list[str]) -> list[tuple]:
    rows = []
    for r in results:
        paper = "" if r.get("paper") is None else ", ".join(f"{v:g}" for v in r["paper"])
        row = [f"{r['source']}: {r['text']}", paper]
        for s in substrates:
            found = r["substrates"][s]
            row += [_median_list(found["samples"]), f"**{found['verdict']['verdict']}**"]
        rows.append((*row, _ratio(r)) if {"lattice", "physics"} <= set(substrates) else tuple(row))
    return rows


def _counts(results: list[dict], substrates: list[str]) -> str:
    lines = []
    for s in substrates:
        found = [r["substrates"][s]["verdict"]["verdict"] for r in results]
        counts = ", ".join(f"{found.count(v)} {v}" for v in VERDICTS)
        lines.append(f"- **{s}**: of {len(found)} claims, {counts}.")
    return "\n".join(lines) + "\n"


def _claims(report: Path) -> tuple[list[dict], list[str]]:
    """(the claims of a report's claims.json, its substrates)."""
    try:
        results = json.loads(_read(report / "claims.json", "report file"))
        return results, list(results[0]["substrates"])
    except (ValueError, LookupError, TypeError, AttributeError):
        raise UsageError(f"'{report / 'claims.json'}' is not the claims.json of a validation "
                         f"report (physswarm validate --out DIR)") from None


def _against(results: list[dict], before: list[dict], substrates: list[str],
             heading: tuple[str, str]) -> str:
    """Each claim's verdict and first-sample median, earlier and now, per substrate both
    reports have, with the ratio now / earlier of the medians (or their difference) and its
    95% bootstrap interval over the seeds."""
    earlier = {r["id"]: r for r in before}
    shared = [s for s in substrates if s in before[0]["substrates"]]
    rows = []
    for r in results:
        if r["id"] not in earlier:
            continue
        for s in shared:
            now, then = r["substrates"][s], earlier[r["id"]]["substrates"][s]
            a, b = (np.asarray(x["samples"][0].get("values", []), float) for x in (now, then))
            change = ""
            if a.size and b.size:
                effect, estimate, low, high, _ = compare(a, b)
                change = (f"{'x ' if effect == 'median ratio' else '+'}{estimate:.3g} "
                          f"[{low:.3g}, {high:.3g}]")
            rows.append((f"{r['source']}: {r['text']}", s, then["verdict"]["verdict"],
                         now["verdict"]["verdict"], _median_list(then["samples"][:1]),
                         _median_list(now["samples"][:1]), change))
    header = ("claim", "substrate", "verdict before", "verdict now", "first sample before",
              "now", "now / before (or now - before) [95%]")
    title, note = heading
    return f"## {title}\n\n" + (f"{note}\n\n" if note else "") + table(header, rows)


def _provenance(report: Path) -> dict:
    if (report / "provenance.json").is_file():
        return json.loads(_read(report / "provenance.json", "report file"))
    return {}


def _heading(record: dict, before: dict, before_is: str | None = None) -> tuple[str, str]:
    """The comparison's (heading, line under it): against another controller's report, it
    names that one ("before" is then the other controller, not an earlier model); `before_is`
    says in words what the earlier report is."""
    if record.get("controller") == before.get("controller"):
        return "Against the earlier report", ("" if before_is is None else
                                              f"Here \"before\" is {before_is}, and \"now\" "
                                              f"this page's.")
    other = before.get("controller")
    name = "the claims' own controllers" if other is None else f"`{other}`"
    return (f"Against {name}", f"Here \"before\" is the report of the same claims with "
            f"{name}, and \"now\" this page's.")


def battery_page(report: Path, before: Path | None = None, before_is: str | None = None) -> str:
    results, substrates = _claims(report)
    record = _provenance(report)
    against = "" if before is None else "\n" + _against(
        results, _claims(before)[0], substrates,
        _heading(record, _provenance(before), before_is))
    header = ["claim", "paper"] + [f"{s} {h}" for s in substrates for h in ("medians", "verdict")]
    if {"lattice", "physics"} <= set(substrates):
        header.append("physics / lattice, first sample [95%]")
    measured = [(k, f"`{record[k]}`" if k == "command" else str(record[k]))
                for k in ("command", "finished", "seconds", "version", "code") if k in record]
    controller = record.get("controller")
    title = "Validation battery" + (f": `{controller}`" if controller else "")
    by = f" with the controller `{controller}`" if controller else ""
    return (f"# {title}\n\nEvery claim of the paper's claims file, checked on "
            f"{' and '.join(substrates)}{by} by `physswarm validate` (95% intervals; how a verdict "
            f"is reached: [Validating the paper](../tutorials/validate.md)). Medians are per "
            f"sample, in the claim's order.\n\n" + _counts(results, substrates) + "\n"
            + table(tuple(header), battery_rows(results, substrates)) + against
            + provenance(f"the report folder `{report.name}/` (`claims.json`)",
                         measured or [("the battery's command", "not recorded in the folder")]))


# --- the twin and its ablation ---------------------------------------------------------------

def twin_page(folder: Path, command: str) -> str:
    """From DIR/twin.md (and DIR/ablation.md, if the ablation ran there too)."""
    twin = _read(folder / "twin.md", "twin table")
    parts = [("twin.md", "The lattice with every behaviour of the program on, against the "
              "program itself, row by row (medians over the seeds, [min-max]; \"match\": the "
              "lattice's median steps and median mean shape index within the rows file's "
              "tolerances of the program's).", twin)]
    if (folder / "ablation.md").is_file():
        parts.append(("ablation.md", "Each behaviour alone on the paper's clean rules, and the "
                      "preset with all but that one (\"x clean\": median steps against the clean "
                      "rules').", _read(folder / "ablation.md", "ablation table")))
    body = "".join(f"## {'The comparison' if name == 'twin.md' else 'The ablation'}\n\n{what}"
                   f"\n\n{text.strip()}\n\n" for name, what, text in parts)
    measured = [("measured by", f"`{command}`")]
    return ("# Twin and ablation\n\nThe lattice as the published program's twin "
            "(`compat = \"program\"`; [The published program and its twin]"
            "(../explanation/program-twin.md)).\n\n" + body
            + provenance(f"the folder `{folder.name}/` that `physswarm twin` wrote", measured))


# --- the robustness curves -------------------------------------------------------------------

def _breaks(path: Path) -> list[dict]:
    try:
        rows = list(csv.DictReader(_read(path, "robustness file").splitlines()))
        [(r["world"], r["substrate"], r["claim"], r["breaks_at"]) for r in rows]
    except (KeyError, csv.Error):
        raise UsageError(f"'{path}' is not a -breaks.csv of physswarm robustness") from None
    return rows


def breaks_tables(found: dict[tuple[str, str | None], list[dict]]) -> str:
    """Per world, a table: an imperfection (and controller, when the folder has several) a
    row, a claim a column, "lattice / physics" in each cell (the first level at which the
    claim no longer holds, or "holds" at every level). `found`: (imperfection, controller)
    -> its breaks rows (the controller None for a file written before it was named)."""
    from physswarm.hardware import imperfect as hardware

    several = len({controller for _, controller in found}) > 1
    worlds = list(dict.fromkeys(r["world"] for rows in found.values() for r in rows))
    text = ""
    for world in worlds:
        claims = list(dict.fromkeys(r["claim"] for rows in found.values() for r in rows
                                    if r["world"] == world))
        substrates = list(dict.fromkeys(r["substrate"] for rows in found.values() for r in rows
                                        if r["world"] == world))
        rows = []
        for (key, controller), breaks in found.items():
            mine = {(r["claim"], r["substrate"]): r["breaks_at"] or "holds" for r in breaks
                    if r["world"] == world}
            what = hardware.KEYS[key].help if key in hardware.KEYS else ""
            rows.append((f"`{key}` ({controller or '?'})" if several else f"`{key}`", what, *(" / ".join(mine.get((c, s), "-") for s in substrates)
                                              for c in claims)))
        text += (f"## `{world}`\n\nThe first level at which a claim no longer holds "
                 f"({' / '.join(substrates)}; \"holds\": at every level tried):\n\n"
                 + table(("imperfection", "what it is", *claims), rows) + "\n")
    return text


def _found_breaks(folder: Path) -> dict[tuple[str, str | None], list[dict]]:
    """(imperfection, controller) -> the rows of its -breaks.csv in `folder`, in the hardware
    keys' order, then the controllers'. A file names both in its columns (one written before
    the controller column: its name gives the key, the controller is None)."""
    from physswarm.hardware import imperfect as hardware

    found = {}
    for path in sorted(folder.glob("robustness-*-breaks.csv")):
        rows = _breaks(path)
        named = path.name[len("robustness-"):-len("-breaks.csv")]
        key = rows[0]["imperfection"] if rows and "imperfection" in rows[0] else next(
            (k for k in sorted(hardware.KEYS, key=len, reverse=True)
             if named.startswith(f"{k}-")), named)
        found[key, rows[0].get("controller") if rows else None] = rows
    order = list(hardware.KEYS)
    return dict(sorted(found.items(), key=lambda item: (
        order.index(item[0][0]) if item[0][0] in order else len(order), item[0][0],
        item[0][1] or "")))


def robustness_page(folder: Path, command: str, out: Path) -> str:
    found = _found_breaks(folder)
    keys = list(dict.fromkeys(key for key, _ in found))
    if not keys:
        raise UsageError(f"'{folder}' holds no robustness-KEY-CONTROLLER-breaks.csv (physswarm "
                         f"robustness --out DIR writes them)")
    plots = "".join(f"### `{key}`\n\n![robustness curves of {key}]"
                    f"({os.path.relpath(folder / f'robustness-{key}.png', out.parent)})\n\n"
                    for key in keys if (folder / f"robustness-{key}.png").is_file())
    measured = [("measured by", f"`{command}`")]
    from physswarm.analysis import robustness as curves
    from physswarm.core.metrics import HOLDS_SHARE

    controllers = sorted({controller for _, controller in found if controller})
    title = "Robustness curves" + (f": {' against '.join(controllers)}"
                                   if len(controllers) > 1 else "")
    return (f"# {title}\n\nEach imperfection of [the hardware model]"
            "(../explanation/hardware.md) over its levels, from perfect hardware on. A claim "
            f"holds at a level when at least {curves.HOLDS_FRACTION:.0%} of the seeds meet it: "
            "*reaches the light*; *one group*, ending as one group of active modules; *round*, "
            f"the mean shape index at most {curves.SHAPE_MARGIN:g} above perfect hardware's; "
            f"and, without light, *grows*, the active modules gaining at least "
            f"{curves.GROWTH_SHARE:.0%} of what they gain with perfect hardware"
            + (f"; *holds*, the largest group at the end at least {HOLDS_SHARE:g} of the "
               f"modules that have not failed (a dormant one counts as lost)" if any(
                   r["claim"] == "holds" for rows in found.values() for r in rows) else "")
            + ".\n\n"
            + breaks_tables(found) + "## The curves\n\n" + plots
            + provenance(f"the CSVs and plots in `{folder.name}/`", measured))


# --- performance ----------------------------------------------------------------------------

def _at(benchmark: dict) -> str:
    """Where a benchmark ran again on its own (``run_all.py --only``): its own commit."""
    return f" at commit {benchmark['commit']}" if "commit" in benchmark else ""


def performance_page(folder: Path) -> str:
    """From DIR/benchmarks.json and each benchmark's DIR/NAME.txt, as
    ``python tests/benchmarks/run_all.py --out DIR`` writes them."""
    try:
        record = json.loads(_read(folder / "benchmarks.json", "benchmark record"))
        found = [(b["name"], b["command"], b["about"], b["started"] + _at(b), b["seconds"],
                  b["status"]) for b in record["benchmarks"]]
    except (ValueError, LookupError, TypeError):
        raise UsageError(f"'{folder / 'benchmarks.json'}' is not the record of "
                         f"tests/benchmarks/run_all.py") from None
    sections = []
    for name, command, what, started, seconds, status in found:
        output = _read(folder / f"{name}.txt", "benchmark output").rstrip()
        state = "" if status == 0 else f" **It failed (exit status {status}).**"
        sections.append(f"## {name}\n\n{what}\n\n    {command}\n\nStarted {started}, took "
                        f"{seconds} s.{state}\n\n```text\n{output}\n```\n")
    return ("# Performance\n\nWhat a step, a video, the invariant check and a battery cost, as "
            "the benchmarks in `tests/benchmarks/` printed them (speed is measured there, never "
            "in the tests). How the lattice makes its steps fast is explained in [How the "
            "lattice runs its moves](../explanation/lattice-moves.md).\n\n" + "\n".join(sections)
            + provenance(f"the folder `{folder.name}/` that `tests/benchmarks/run_all.py` wrote",
                         [("measured at commit", str(record.get("commit"))),
                          ("measured on", str(record.get("machine")))]
                         + ([("compared with", record["against"])]
                            if record.get("against") else [])))


# --- writing a page --------------------------------------------------------------------------

def write_page(out: Path, text: str) -> None:
    from physswarm.core.files import write_atomic

    if out.suffix != ".md":
        raise UsageError(f"--out '{out}' must be a Markdown file (.md)")
    out.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(out, text)
