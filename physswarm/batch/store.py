"""The run store: every finished run, keyed by everything that determines its result.

A run is a pure function of its `RunKey` (the resolved world, substrate, seed, steps, stop rule
and a hash of the code it executes, `physswarm.batch.closure`), so a run in the store is never run again, and a batch
that was killed resumes by asking the store what is missing. Each run lives in its own folder,
``STORE/runs/<digest>/`` with ``key.json``, ``summary.json`` and ``metrics.csv``, moved into
place whole (a folder renamed into the store), so a reader never sees half a run; nothing
else writes results. An interrupted run is never stored.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import uuid
from dataclasses import dataclass
from pathlib import Path

from physswarm.batch.closure import code_version
from physswarm.core import registry
from physswarm.core.metrics import read_metrics
from physswarm.scenario.world import World

DEFAULT_STORE = Path("runs") / "store"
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
        params = dict(world.params)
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


class Store:
    """A folder of finished runs, one sub-folder per `RunKey` digest."""

    def __init__(self, root: Path | str = DEFAULT_STORE):
        self.root = Path(root)
        if self.root.exists() and not self.root.is_dir():
            raise StoreError(f"store '{self.root}' exists and is not a folder")

    def folder(self, key: RunKey) -> Path:
        return self.root / "runs" / key.digest

    def has(self, key: RunKey, files: tuple[str, ...] = ()) -> bool:
        """Is the run stored (with these media files too)?"""
        folder = self.folder(key)
        return all((folder / name).is_file() for name in ("summary.json", *files))

    def missing(self, keys: list[RunKey], files: tuple[str, ...] = ()) -> list[RunKey]:
        """The keys not yet in the store (or stored without `files`), each once, in order."""
        return [key for key in dict.fromkeys(keys) if not self.has(key, files)]

    def put(self, key: RunKey, summary_json: str, metrics_csv: str, seconds: float,
            media: Path | None = None) -> None:
        """Store a finished run and the seconds it took: its outputs (and a folder of media
        files, moved in) appear in the store at once, or not at all."""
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
            if final.exists():  # a rerun for its media, or the same run finished elsewhere
                shutil.rmtree(final)
            os.rename(tmp, final)
        except OSError as exc:
            raise StoreError(f"cannot write to store '{self.root}': {exc.strerror or exc}") from None
        finally:
            shutil.rmtree(tmp, ignore_errors=True)

    def get(self, key: RunKey) -> StoredRun:
        folder = self.folder(key)
        try:
            summary = json.loads((folder / "summary.json").read_text())
            rows = read_metrics(folder / "metrics.csv")
        except (OSError, ValueError) as exc:
            raise StoreError(f"run '{folder}' in the store cannot be read: {exc}") from None
        return StoredRun(key, summary, rows)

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
