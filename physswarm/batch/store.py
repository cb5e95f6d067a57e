"""The run store: every finished run, keyed by everything that determines its result.

A run is a pure function of its `RunKey` (the resolved world, substrate, seed, steps, stop rule
and a hash of the model's source code), so a run in the store is never run again, and a batch
that was killed resumes by asking the store what is missing. Each run lives in its own folder,
``STORE/runs/<digest>/`` with ``key.json``, ``summary.json`` and ``metrics.csv``, moved into
place whole (a folder renamed into the store), so a reader never sees half a run; nothing
else writes results. An interrupted run is never stored.
"""

from __future__ import annotations

import hashlib
import inspect
import json
import os
import shutil
import uuid
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import physswarm
from physswarm.core import registry
from physswarm.core.metrics import read_metrics
from physswarm.scenario.world import World

DEFAULT_STORE = Path("runs") / "store"
#: The parts of physswarm whose source can change a run's result (not the CLI, drawing, the
#: executor or the analyses): a change to one of them gives the runs it serves new keys.
MODEL_SOURCES = ("__init__.py", "core/*.py", "hardware/*.py", "scenario/*.py", "runner/*.py",
                 "substrates/__init__.py")
#: ... and the bundled controllers (`physswarm.controllers`, wherever the package lives: beside
#: `physswarm/` in an installed package, at the top of a checkout in an editable one).
SUBSTRATE_SOURCES = {"lattice": ("substrates/lattice/*.py",), "physics": ("substrates/physics/*.py",)}
#: The published program's runs depend on the harness and on the program's own text (hashed
#: by content, so a copy elsewhere keys the same runs), not on the model.
PROGRAM_SOURCES = ("core/metrics.py", "substrates/program/*.py", "substrates/program/driver.js")


class StoreError(OSError):
    """A store that cannot be read or written (one line naming the path)."""


@lru_cache(maxsize=None)
def code_version(controller: str = registry.DEFAULT_CONTROLLER, substrate: str = "physics",
                 program: str | None = None) -> str:
    """Hash of the source of the model on `substrate`, and of a plug-in controller's module
    when it is not bundled; on the "program" substrate, of the harness and the `program`."""
    root = Path(physswarm.__file__).parent
    patterns = PROGRAM_SOURCES if substrate == "program" else (*MODEL_SOURCES,
                                                                *SUBSTRATE_SOURCES[substrate])
    files = [(str(f.relative_to(root)), f)
             for f in sorted({f for pattern in patterns for f in root.glob(pattern)})]
    if substrate == "program":  # by content alone: a copy anywhere keys the same runs
        files.append(("the program", Path(program)))
    else:
        from physswarm import controllers

        files += [(f"controllers/{f.name}", f)
                  for f in sorted(Path(controllers.__file__).parent.glob("*.py"))]
        if controller not in registry.BUNDLED:
            source = Path(inspect.getsourcefile(registry.controller_class(controller)))
            files.append((source.name, source))
    digest = hashlib.sha256()
    for name, path in files:
        digest.update(f"{name}\n".encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


@dataclass(frozen=True)
class RunKey:
    """What a run is a function of. `params` are the world's resolved keys, with `steps` and
    `stop_at_light` those the run uses. A run of the published program (substrate "program")
    also names the file it runs; the file's content is in `code`, so its path is not part of
    the digest."""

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
        if (substrate == "program") != (program is not None):
            raise ValueError("a program file is given for, and only for, the 'program' substrate")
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
