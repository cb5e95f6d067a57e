"""Run the benchmarks the performance page quotes, one after another, and keep what each printed.

    python tests/benchmarks/run_all.py --out bench/ [--only bench_lattice bench_video]
        [--against ../old/.venv/bin/python --against-label "the code at abc123"]
    physswarm docs performance bench/ --out docs/results/performance.md

Writes DIR/NAME.txt (a benchmark's standard output) and DIR/benchmarks.json: each benchmark's
command, what it measures (its docstring's first paragraph), when it started, how long it took
and its exit status, with the commit and the machine. Run it on a quiet machine: every figure
is a time. A benchmark that fails is recorded as failed, and the others still run. With
``--against PYTHON`` the physics benchmark also measures that interpreter's checkout (the code
before a change) in turns with this one and prints the ratios; the record names it.
"""

from __future__ import annotations

import argparse
import ast
import datetime
import json
import subprocess
import sys
import time
from pathlib import Path

from physswarm.cli.docs_results import commit, machine

HERE = Path(__file__).parent
ROOT = HERE.parent.parent
#: The physics benchmark lives in its substrate's package.
MODULES = {"bench_physics": "physswarm.substrates.physics.benchmark"}
#: (benchmark, its arguments): those the performance page's figures come from.
BENCHMARKS = [
    ("bench_lattice", []),
    ("bench_physics", []),
    ("bench_video", ["--substrate", "lattice"]),
    ("bench_check", []),
    ("bench_stability", []),
    ("bench_validate", []),
]


def _source(name: str) -> Path:
    module = MODULES.get(name)
    return HERE / f"{name}.py" if module is None else ROOT / (module.replace(".", "/") + ".py")


def _argv(name: str) -> list[str]:
    """How a benchmark is started, after the interpreter: a module or a script."""
    module = MODULES.get(name)
    return ["-m", module] if module else [f"tests/benchmarks/{name}.py"]


def about(name: str) -> str:
    """The first paragraph of a benchmark's docstring, on one line."""
    text = ast.get_docstring(ast.parse(_source(name).read_text())) or ""
    return " ".join(text.split("\n\n")[0].split())


def run(name: str, args: list[str], out: Path) -> dict:
    command = ["python", *_argv(name), *args]
    started = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    clock = time.perf_counter()
    with open(out / f"{name}.txt", "w") as output:
        status = subprocess.run([sys.executable, *_argv(name), *args],
                                stdout=output, cwd=ROOT).returncode
    return {"name": name, "command": " ".join(command), "about": about(name),
            "started": started, "seconds": round(time.perf_counter() - clock, 1),
            "status": status}


def _merged(before: dict, now: dict, names: list[str]) -> dict:
    """The record of a folder in which only the benchmarks `names` ran again: the others as
    `before` had them, each benchmark with the commit and machine it ran at."""
    def stamped(record):
        return [{**b, **{k: b.get(k, record.get(k)) for k in ("commit", "machine")}}
                for b in record["benchmarks"]]
    again = {b["name"]: b for b in stamped(now)}
    order = [name for name, _ in BENCHMARKS]
    kept = [b for b in stamped(before) if b["name"] not in again]
    found = sorted(kept + list(again.values()), key=lambda b: order.index(b["name"]))
    return {**now, "benchmarks": found}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--only", nargs="+", choices=[name for name, _ in BENCHMARKS])
    parser.add_argument("--against", metavar="PYTHON",
                        help="another checkout's interpreter for the physics benchmark to "
                             "compare with, side by side")
    parser.add_argument("--against-label", metavar="TEXT",
                        help="what that checkout is, for the page (e.g. 'the code at abc123')")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    measured_at = commit()  # before any run: the code measured, not edits made meanwhile
    against = {"bench_physics": ["--against", args.against]} if args.against else {}
    found = [run(name, extra + against.get(name, []), args.out) for name, extra in BENCHMARKS
             if not args.only or name in args.only]
    against_what = args.against and (f"{args.against_label} (`{args.against}`)"
                                      if args.against_label else f"`{args.against}`")
    record = {"commit": measured_at, "machine": machine(), "benchmarks": found,
              "against": against_what}
    kept = args.out / "benchmarks.json"
    if args.only and kept.exists():  # the folder's other benchmarks stay, with their commit
        before = json.loads(kept.read_text())
        record = _merged(before, record, args.only)
    (args.out / "benchmarks.json").write_text(json.dumps(record, indent=2) + "\n")
    for b in found:
        print(f"{b['name']}: {'done' if b['status'] == 0 else 'FAILED'} in {b['seconds']} s")


if __name__ == "__main__":
    main()
