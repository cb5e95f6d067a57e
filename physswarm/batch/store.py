"""The run store: every finished run, keyed by everything that determines its result.

A run is a pure function of its `RunKey` (the resolved world, substrate, seed, steps, stop rule
and a hash of the code it executes, `physswarm.batch.closure`), so a run in the store is never run again, and a batch
that was killed resumes by asking the store what is missing. Each run lives in its own folder,
``STORE/runs/<digest>/`` with ``key.json``, ``summary.json`` and ``metrics.csv``, moved into
place whole (a folder renamed into the store), so a reader never sees half a run; nothing
else writes results. An interrupted run is never stored.

A stored run is never replaced: its key determines its bytes, so a second copy of it (the same
run finished elsewhere, or run again for its media files) only adds the files it lacks. A run
is read only if whole (`not_whole`); one that is not (a file cut short or lost by hand, a disk
error) is moved aside into ``STORE/corrupt/``, with one line saying so, and runs again.
"""

from __future__ import annotations

import errno
import hashlib
import json
import os
import shutil
import sys
import uuid
from dataclasses import dataclass
from pathlib import Path

from physswarm.batch.closure import code_version
from physswarm.core import registry
from physswarm.core.files import advice, in_the_way
from physswarm.core.metrics import read_metrics
from physswarm.scenario.world import World

DEFAULT_STORE = Path("runs") / "store"
#: The files every stored run has; media files (a video, snapshots) may come beside them.
RUN_FILES = ("key.json", "summary.json", "metrics.csv", "timing.json")
#: What a store's folder holds, path by path (the reference's store page lists it from here).
LAYOUT = (
    ("runs/", "the finished runs, a folder each"),
    ("runs/DIGEST/", "one finished run, named by the first 24 hex digits of the SHA-256 of its "
                     "key (`RunKey.digest`); never replaced once there"),
    ("runs/DIGEST/key.json", "the run's key: `world`, `params` (every world key resolved, with "
                             "the steps and stop rule the run uses), `substrate`, `seed`, `code` "
                             "(the hash of the code it executes), and `program` (the published "
                             "program's path, for its runs only; not part of the digest)"),
    ("runs/DIGEST/summary.json", "the run's summary, as `physswarm run` writes it"),
    ("runs/DIGEST/metrics.csv", "its metrics, one row per step up to the summary's `steps_run`"),
    ("runs/DIGEST/timing.json", "`{\"seconds\": S}`: the time the run took (the report's costs)"),
    ("runs/DIGEST/video.mp4", "the run's video, when a battery filmed it for its report: "
                              "added beside a stored run without changing it"),
    ("tmp/", "runs being written: each is renamed into `runs/` whole, so no reader sees half a run"),
    ("corrupt/DIGEST-TAG/", "a stored run found not whole (a file cut short or lost), moved "
                            "aside with one line saying why; the run runs again"),
    ("battery.json", "the validation battery last run into this store (its claims file's text, "
                     "substrates, seeds, command, time taken): `physswarm report STORE` reads it"),
)
ELSEWHERE = "give another --store"


class StoreError(OSError):
    """A store that cannot be read or written (one line naming the path)."""


@dataclass(frozen=True)
class RunKey:
    """What a run is a function of. `params` are the world's resolved keys, with `steps` and
    `stop_at_light` those the run uses; `code` is the hash of the code it executes
    (`physswarm.batch.closure`). A run of the published program (a substrate whose runs take a
    file) also names the file it runs; the file's content is in `code`, so its path is not part
    of the digest."""

    world: str
    params_json: str  # canonical JSON of the params (a dict is not hashable)
    substrate: str
    seed: int
    code: str
    program: str | None = None

    @classmethod
    def of(cls, world: World, substrate: str, seed: int, steps: int | None = None,
           stop_at_light: bool | None = None, program: Path | str | None = None) -> "RunKey":
        params = registry.run_params(world.params, substrate)
        if steps is not None:
            params["steps"] = steps
        if stop_at_light is not None:
            params["stop_at_light"] = stop_at_light
        if registry.substrate(substrate).takes_file != (program is not None):
            raise ValueError(f"a file is given for, and only for, a substrate whose runs take "
                             f"one (the program), not for '{substrate}'")
        program = None if program is None else str(Path(program).resolve())
        return cls(world=world.name, params_json=json.dumps(params, sort_keys=True),
                   substrate=substrate, seed=seed,
                   code=code_version(params["controller"], substrate, program), program=program)

    @property
    def params(self) -> dict:
        return json.loads(self.params_json)

    def to_world(self) -> World:
        return World(self.world, self.params)

    def as_dict(self) -> dict:
        named = {"world": self.world, "params": self.params, "substrate": self.substrate,
                 "seed": self.seed, "code": self.code}
        return named if self.program is None else {**named, "program": self.program}

    @property
    def digest(self) -> str:
        what = self.as_dict()
        what.pop("program", None)
        text = json.dumps(what, sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:24]


@dataclass(frozen=True)
class StoredRun:
    key: RunKey
    summary: dict
    rows: list[dict]


def not_whole(summary: dict, rows: list[dict]) -> str | None:
    """Why `rows` are not the whole run that `summary` records (None: they are): a finished
    run's summary, and a row for every step from the first (0, the start, in physswarm's runs;
    1 in the published program's, which records no start) to its `steps_run`, in order. A run
    that stopped at the light has fewer steps than its key's cap, and its `steps_run` says so."""
    steps_run = summary.get("steps_run")
    if not isinstance(steps_run, int) or summary.get("interrupted") is not False:
        return "its summary.json is not a finished run's"
    steps = [row.get("step") for row in rows]
    if not steps or steps[0] not in (0, 1) or steps != list(range(steps[0], steps_run + 1)):
        held = f"steps {steps[0]} to {steps[-1]}" if steps else "no step"
        return (f"its metrics.csv has {len(steps)} rows ({held}), its summary.json "
                f"{steps_run} steps")
    return None


class Store:
    """A folder of finished runs, one sub-folder per `RunKey` digest."""

    def __init__(self, root: Path | str = DEFAULT_STORE):
        self.root = Path(root)
        if (blocker := in_the_way(self.root)) is not None:
            raise StoreError(f"store '{self.root}': '{blocker}' is a file, not a folder")

    def folder(self, key: RunKey) -> Path:
        return self.root / "runs" / key.digest

    def has(self, key: RunKey, files: tuple[str, ...] = ()) -> bool:
        """Is the run stored whole (with these media files too)? One that is stored but not
        whole is moved aside (`set_aside`), so that it runs again."""
        folder = self.folder(key)
        if not folder.exists():
            return False
        try:
            self._read(key)
        except _NotWhole as exc:
            print(f"physswarm: {self.set_aside(key, str(exc))}; it runs again",
                  file=sys.stderr, flush=True)
            return False
        return all((folder / name).is_file() for name in files)

    def missing(self, keys: list[RunKey], files: tuple[str, ...] = ()) -> list[RunKey]:
        """The keys not yet in the store whole (or stored without `files`), each once, in
        order."""
        return [key for key in dict.fromkeys(keys) if not self.has(key, files)]

    def put(self, key: RunKey, summary_json: str, metrics_csv: str, seconds: float,
            media: Path | None = None) -> None:
        """Store a finished run and the seconds it took: its outputs (and a folder of media
        files, moved in) appear in the store at once, or not at all. A run already stored
        whole stays as it is (same key, same bytes) and gains only the media files."""
        final = self.folder(key)
        tmp = self.root / "tmp" / f"{key.digest}-{uuid.uuid4().hex[:8]}"
        try:
            tmp.mkdir(parents=True)
            (tmp / "key.json").write_text(json.dumps(key.as_dict(), indent=2) + "\n")
            (tmp / "summary.json").write_text(summary_json)
            (tmp / "metrics.csv").write_text(metrics_csv)
            (tmp / "timing.json").write_text(json.dumps({"seconds": seconds}) + "\n")
            if media is not None:
                for item in sorted(media.iterdir()):
                    shutil.move(str(item), tmp / item.name)
                media.rmdir()
            final.parent.mkdir(parents=True, exist_ok=True)
            if not self._moved_in(key, tmp):
                for item in sorted(tmp.iterdir()):  # each media file whole, by a rename
                    if item.name not in RUN_FILES:
                        os.replace(item, final / item.name)
        except StoreError:
            raise
        except OSError as exc:
            raise StoreError(f"cannot store run '{final}': {exc.strerror or exc} "
                             f"({advice(exc, ELSEWHERE) or ELSEWHERE})") from None
        finally:
            shutil.rmtree(tmp, ignore_errors=True)

    def _moved_in(self, key: RunKey, tmp: Path) -> bool:
        """Rename the run's folder `tmp` into the store, unless the run is there whole (then
        False); one there but not whole is moved aside first."""
        if self.folder(key).exists():
            try:
                self._read(key)
                return False
            except _NotWhole as exc:
                print(f"physswarm: {self.set_aside(key, str(exc))}", file=sys.stderr, flush=True)
        try:
            os.rename(tmp, self.folder(key))
            return True
        except OSError as exc:
            if exc.errno not in (errno.ENOTEMPTY, errno.EEXIST):
                raise
            return False  # another process stored it whole just now

    def set_aside(self, key: RunKey, why: str) -> str:
        """Move a stored run that is not whole into ``STORE/corrupt/`` (where it can be looked
        at); one line saying what was found and where it went."""
        folder = self.folder(key)
        aside = self.root / "corrupt" / f"{key.digest}-{uuid.uuid4().hex[:8]}"
        try:
            aside.parent.mkdir(exist_ok=True)
            os.rename(folder, aside)
        except FileNotFoundError:
            return f"run '{folder}' in the store was not whole ({why}); already moved aside"
        except OSError as exc:
            raise StoreError(f"run '{folder}' in the store is not whole ({why}) and cannot be "
                             f"moved aside: {exc.strerror or exc} (remove it by hand)") from None
        return f"run '{folder}' in the store was not whole ({why}): moved to '{aside}'"

    def _read(self, key: RunKey) -> StoredRun:
        folder = self.folder(key)
        try:
            text = (folder / "summary.json").read_text()
            rows = read_metrics(folder / "metrics.csv")
        except OSError as exc:
            raise _NotWhole(f"{exc.strerror}: {exc.filename}") from None
        except ValueError as exc:
            raise _NotWhole(str(exc)) from None
        try:
            summary = json.loads(text)
        except ValueError as exc:
            raise _NotWhole(f"its summary.json is not JSON: {exc}") from None
        if not isinstance(summary, dict):
            raise _NotWhole("its summary.json is not a finished run's")
        if (why := not_whole(summary, rows)) is not None:
            raise _NotWhole(why)
        return StoredRun(key, summary, rows)

    def get(self, key: RunKey, needs: tuple[str, ...] = ()) -> StoredRun:
        """The stored run of `key`, whole; one that is not is moved aside, and the error says
        to run the command again, which runs it anew. `needs`: summary fields the caller
        reads; a stored summary without one (written before the field existed) is an error
        saying so, never read as if it had it."""
        if not self.folder(key).exists():
            raise StoreError(f"run '{self.folder(key)}' is not in the store (run the command "
                             f"that makes it)")
        try:
            run = self._read(key)
        except _NotWhole as exc:
            raise StoreError(f"{self.set_aside(key, str(exc))}; run the command again to run "
                             f"it anew") from None
        if lacking := [name for name in needs if name not in run.summary]:
            raise StoreError(f"run '{self.folder(key)}' in the store has no '{lacking[0]}' in "
                             f"its summary.json (stored by an older physswarm under the same "
                             f"key): remove that folder, or {ELSEWHERE}, and run the command "
                             f"again")
        return run

    def seconds(self, key: RunKey) -> float:
        """How long the stored run took to run (0 if not recorded)."""
        try:
            return float(json.loads((self.folder(key) / "timing.json").read_text())["seconds"])
        except (OSError, ValueError, KeyError):
            return 0.0

    def keys(self) -> list[RunKey]:
        """Every run in the store (for rebuilding a report without its plan)."""
        found = []
        for folder in sorted((self.root / "runs").glob("*/key.json")):
            d = json.loads(folder.read_text())
            found.append(RunKey(d["world"], json.dumps(d["params"], sort_keys=True),
                                d["substrate"], d["seed"], d["code"], d.get("program")))
        return found


class _NotWhole(Exception):
    """A stored run that cannot be read whole (why, in a few words)."""


@dataclass(frozen=True)
class Pruned:
    """What `Store.prune` found: runs removed (or to remove), their bytes, runs it could not
    check (a plug-in controller or a program file not found here), which it keeps."""

    removed: int
    freed: int
    unchecked: int


def _size(folder: Path) -> int:
    return sum(f.stat().st_size for f in folder.rglob("*") if f.is_file())


def prune(store: Store, dry_run: bool = False) -> Pruned:
    """Remove the runs of `store` that no key of today's code can reach (their code hash is not
    what the same world, substrate and controller give now); with `dry_run`, only count them.
    Runs being written (``tmp/``) are another process's and are left alone."""
    removed = freed = unchecked = 0
    for folder in sorted((store.root / "runs").glob("*/")):
        try:
            d = json.loads((folder / "key.json").read_text())
            now = code_version(d["params"]["controller"], d["substrate"], d.get("program"))
        except (OSError, ValueError, KeyError, TypeError):
            unchecked += 1  # cannot say what today's key is: kept
            continue
        if now != d["code"]:
            removed, freed = removed + 1, freed + _size(folder)
            if not dry_run:
                shutil.rmtree(folder)
    return Pruned(removed, freed, unchecked)
