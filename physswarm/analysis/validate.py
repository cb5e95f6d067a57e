"""The validation battery: every claim of a claims file, on each substrate, run and judged.

    plan (claims x substrates x seeds) -> run keys -> store (the executor runs what is missing)
        -> values per claim -> verdicts -> claims.json, claims.csv, index.html

`run_battery` runs what a battery needs and records the battery in the store
(``STORE/battery.json``), so `evaluate` and the report can be rebuilt from the store alone.
"""

from __future__ import annotations

import csv
import errno
import io
import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from physswarm.analysis import claims as claimlib
from physswarm.analysis import verdicts
from physswarm.core import specfile
from physswarm.runner.run import SUBSTRATES
from physswarm.scenario import world as worlds
from physswarm.batch.executor import Executor, Media, execute
from physswarm.core.files import write_atomic
from physswarm.batch.store import RunKey, Store

BATTERY_FILE = "battery.json"


@dataclass(frozen=True)
class Battery:
    """Which claims, on which substrates, with how many seeds."""

    claims_text: str
    claims_path: str
    substrates: tuple[str, ...]
    quick: bool
    seeds: int | None  # None: each claim's own
    controller: str | None = None  # None: each claim's worlds' own (the default controller)

    def claims(self) -> list[claimlib.Claim]:
        every = claimlib.loads(self.claims_text, self.claims_path, self.controller)
        return [c for c in every if c.quick] if self.quick else every

    def check(self) -> None:
        """A malformed claims file, or a claim that cannot run on one of the substrates (a
        lattice-only key on disks), or a quick battery of a file without a quick claim, is a
        one-line `ClaimError` before anything runs."""
        if not self.claims():
            raise claimlib.ClaimError(f"no claim of '{self.claims_path}' is quick (quick = "
                                      f"true): run it without --quick")
        for claim in self.claims():
            for sample in claim.samples:
                for substrate in self.substrates:
                    if refused := worlds.refused_keys(sample.world, substrate):
                        raise claimlib.ClaimError(
                            f"claim '{claim.id}': world key '{refused[0]}' has no meaning on "
                            f"the {substrate} substrate (run this claims file with --substrate "
                            f"lattice)")

    def seed_list(self, claim: claimlib.Claim) -> list[int]:
        return claim.seed_list(self.quick, self.seeds)

    def keys(self) -> list[RunKey]:
        return [key for claim in self.claims() for substrate in self.substrates
                for sample in claim.keys(substrate, self.seed_list(claim)) for key in sample]

    def as_dict(self) -> dict:
        return {"claims_text": self.claims_text, "claims_path": self.claims_path,
                "substrates": list(self.substrates), "quick": self.quick, "seeds": self.seeds,
                "controller": self.controller}


def media_runs(battery: Battery) -> dict[RunKey, tuple[int, ...]]:
    """The runs filmed for the report, with the steps to snapshot: seed 0 of the first
    sample of each world, on each substrate; and seed 0 of every sample of a claim with a
    `panel` step, snapshotted there."""
    chosen: dict[object, tuple[RunKey, tuple[int, ...]]] = {}
    for claim in battery.claims():
        for substrate in battery.substrates:
            first_seed = [keys[0] for keys in claim.keys(substrate, [0])]
            if claim.panel is not None:
                for key in first_seed:
                    chosen[key.digest] = (key, (claim.panel,))
            chosen.setdefault((claim.world_name, substrate), (first_seed[0], ()))
    runs: dict[RunKey, tuple[int, ...]] = {}
    for key, steps in chosen.values():
        runs[key] = tuple(sorted({*runs.get(key, ()), *steps}))
    return runs


def run_battery(battery: Battery, store: Store, executor: Executor,
                media: Media | None = None, progress: bool | None = None) -> dict:
    """Run every run the battery needs that the store lacks (and film its media runs);
    returns its record (the command, the seconds the runs took here), which it keeps in the
    store for `recorded_battery`. A store that already held every run may be read-only: then
    the record is not kept there, and a line says so."""
    started = time.perf_counter()
    ran = execute(battery.keys(), store, executor, progress=progress, label="validate")
    if media is not None:
        ran += execute(list(media_runs(battery)), store, executor, media=media,
                       progress=progress, label="videos")
    elapsed = time.perf_counter() - started
    record = {**battery.as_dict(), "command": " ".join(["physswarm", *sys.argv[1:]]),
              "seconds": elapsed, "finished": time.strftime("%Y-%m-%d %H:%M:%S %Z")}
    path = store.root / BATTERY_FILE
    try:
        write_atomic(path, json.dumps(record, indent=2) + "\n")
    except OSError as exc:
        if ran or exc.errno not in (errno.EROFS, errno.EACCES, errno.EPERM):
            raise
        print(f"physswarm: the store held every run; its record '{path}' is not updated "
              f"({exc.strerror}), so 'physswarm report {store.root}' shows the battery it "
              f"last recorded", file=sys.stderr)
    return record


_BATTERY_FIELDS = {
    "claims_text": specfile.string(required=True), "claims_path": specfile.string(required=True),
    "substrates": specfile.listing(
        specfile.Field((str,), f"a substrate physswarm runs ({', '.join(SUBSTRATES)})",
                       check=lambda v: v in SUBSTRATES),
        "a list of distinct substrates", required=True, empty=False, distinct=True),
    "quick": specfile.flag(required=True),
    "seeds": specfile.Field((int, type(None)), f"null (each claim's own) or a whole number "
                                               f"1..{specfile.MOST_SEEDS}", required=True,
                            check=lambda v: v is None or 1 <= v <= specfile.MOST_SEEDS),
    "controller": specfile.Field((str, type(None)), "null (the claims' own worlds) or the "
                                                    "controller every run was given"),
    "command": specfile.string(required=True), "finished": specfile.string(required=True),
    "seconds": specfile.number(0, required=True),
}

#: The keys of a store's battery.json (the reference lists them from here).
SCHEMA = {"the file": _BATTERY_FIELDS}

def recorded_battery(store: Store) -> tuple[Battery, dict]:
    """The battery last run into `store`, and its record (command, time taken), checked
    against its schema and its claims file before anything is written."""
    path = store.root / BATTERY_FILE
    if not path.is_file():
        raise claimlib.ClaimError(f"no validation battery recorded in '{store.root}' "
                                  f"(run 'physswarm validate --store {store.root}' first)")
    spec = specfile.SpecFile("battery", str(path), claimlib.ClaimError, "JSON")
    record = spec.json(spec.read(path), _BATTERY_FIELDS, "a validation battery's record",
                       recognise=lambda data: "claims_text" in data)
    battery = Battery(record["claims_text"], record["claims_path"], tuple(record["substrates"]),
                      record["quick"], record["seeds"], record.get("controller"))
    battery.check()
    return battery, record


def _summary(values) -> dict:
    v = np.asarray(values, float)
    if v.size == 0:
        return {"n": 0}
    q1, median, q3 = np.percentile(v, [25, 50, 75])
    return {"n": int(v.size), "median": float(median), "q1": float(q1), "q3": float(q3),
            "values": [float(x) for x in v]}


def evaluate(battery: Battery, store: Store) -> list[dict]:
    """Per claim: its samples' values, medians and quartiles, the verdict on each substrate,
    the physics / lattice ratio of its first sample, and the run time it took."""
    results = []
    for claim in battery.claims():
        seeds = battery.seed_list(claim)
        entry = {"id": claim.id, "source": claim.source, "text": claim.text,
                 "relation": claim.relation, "world": claim.world_name,
                 "samples": [s.label for s in claim.samples],
                 "metrics": [s.metric for s in claim.samples], "paper": claim.paper,
                 "seeds": len(seeds), "min_seeds": claim.min_seeds, "substrates": {}}
        seconds = 0.0
        for substrate in battery.substrates:
            values = claim.values(store, substrate, seeds)
            seconds += sum(store.seconds(k) for sample in claim.keys(substrate, seeds)
                           for k in sample)
            entry["substrates"][substrate] = {
                "verdict": verdicts.judge(claim, values).as_dict(),
                "samples": [_summary(v) for v in values],
                "unreached": _unreached(claim, store, substrate, seeds),
            }
        entry["seconds"] = seconds
        if {"lattice", "physics"} <= set(battery.substrates):
            first = [entry["substrates"][s]["samples"][0].get("values", []) for s in
                     ("physics", "lattice")]
            ratio = verdicts.substrate_ratio(*first)
            entry["physics_lattice"] = None if ratio is None else dict(
                zip(("estimate", "low", "high"), ratio))
        results.append(entry)
    return results


def _unreached(claim, store: Store, substrate: str, seeds: list[int]) -> list[int]:
    """Per sample, how many runs of a steps-to-the-light claim never reached it."""
    if not any(s.metric == "steps_to_light" for s in claim.samples):
        return []
    return [sum(store.get(k).summary["steps_to_light"] is None for k in keys)
            for keys in claim.keys(substrate, seeds)]


CSV_FIELDS = ("id", "source", "text", "substrate", "verdict", "effect", "estimate", "low",
              "high", "p_value", "note", "medians", "paper", "physics_lattice", "seconds")


def write_tables(results: list[dict], out: Path) -> None:
    """DIR/claims.json (everything) and DIR/claims.csv (a row per claim and substrate)."""
    write_atomic(out / "claims.json", json.dumps(results, indent=2) + "\n")
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=CSV_FIELDS, lineterminator="\n")
    writer.writeheader()
    for r in results:
        for substrate, s in r["substrates"].items():
            v = s["verdict"]
            ratio = r.get("physics_lattice")
            writer.writerow({
                "id": r["id"], "source": r["source"], "text": r["text"], "substrate": substrate,
                "verdict": v["verdict"], "effect": v["effect"], "estimate": v["estimate"],
                "low": v["low"], "high": v["high"], "p_value": v["p_value"], "note": v["note"],
                "medians": " ".join(f"{x.get('median', float('nan')):.4g}"
                                    for x in s["samples"]),
                "paper": "" if r["paper"] is None else " ".join(map(str, r["paper"])),
                "physics_lattice": "" if not ratio else f"{ratio['estimate']:.3f}",
                "seconds": f"{r['seconds']:.1f}"})
    write_atomic(out / "claims.csv", buffer.getvalue())
