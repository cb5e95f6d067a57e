"""The code a run executes, hashed: the part of a run's key that nobody keeps by hand.

A run executes the module of its substrate's backend, its controller's module and the runner,
and everything they import. `code_version` follows those imports through the source itself
(every ``import`` statement, at any depth of a module, so a lazy import counts too) and
hashes each first-party module it reaches: physswarm's, a plug-in's own package and any
module that is not part of an installed library (a ``myctl.py`` beside the user's world).
A library it reaches (numpy, Pymunk, numba, scipy) enters the hash by its installed version,
not its source. A change to the command line, the drawing or the analyses, which no run
imports, leaves every key as it is; so does a second bundled controller.
"""

from __future__ import annotations

import ast
import hashlib
import importlib.util
import sys
import sysconfig
from functools import lru_cache
from importlib.metadata import PackageNotFoundError, packages_distributions, version
from pathlib import Path

from physswarm.core import registry

#: What every simulated run executes besides its substrate and controller.
RUNNER = "physswarm.runner.run"
#: Libraries a run imports that cannot change its result: it draws a progress bar.
DISPLAY_ONLY = frozenset({"tqdm"})


@lru_cache(maxsize=None)
def code_version(controller: str = registry.DEFAULT_CONTROLLER,
                 substrate: str = registry.DEFAULT_SUBSTRATE, program: str | None = None) -> str:
    """Hash of the code a run of `controller` on `substrate` executes, and of the versions of
    the libraries it imports; for a substrate whose runs take a file (the published program),
    of that file's content too (so a copy anywhere keys the same runs) instead of the model."""
    backend = registry.substrate(substrate)
    backend_module = registry.substrate_module(substrate)
    modules, libraries = closure(_roots(controller, substrate))
    digest = hashlib.sha256()
    for name, path in modules:
        digest.update(f"{name}\n".encode())
        digest.update(path.read_bytes())
    folder = Path(importlib.util.find_spec(backend_module).origin).parent
    for data in backend.data_files:
        digest.update(f"{backend_module}/{data}\n".encode())
        digest.update((folder / data).read_bytes())
    if backend.takes_file and program is not None:  # by content alone
        digest.update(b"the file\n")
        digest.update(Path(program).read_bytes())
    for library in libraries:
        digest.update(f"{library}\n".encode())
    return digest.hexdigest()[:16]


def _roots(controller: str, substrate: str) -> tuple[str, ...]:
    """The modules a run starts from: its substrate's backend and, for a substrate physswarm
    steps itself, the runner and the controller."""
    roots = (registry.substrate_module(substrate),)
    if registry.substrate(substrate).build is not None:
        roots += (RUNNER, registry.controller_class(controller).__module__)
    return roots


@lru_cache(maxsize=None)
def closure(roots: tuple[str, ...]) -> tuple[tuple[tuple[str, Path], ...], tuple[str, ...]]:
    """((module name, source file) of every first-party module `roots` reach, sorted by name;
    ``name==version`` of every library they import, sorted)."""
    firsts = {root.split(".")[0] for root in roots}
    seen: dict[str, Path] = {}
    libraries: set[str] = set()
    todo = list(roots)
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        origin = _source(name)
        if origin is None:
            continue
        if name.split(".")[0] not in firsts and _installed(origin):
            libraries.add(name.split(".")[0])
            continue
        seen[name] = origin
        parts = name.split(".")
        todo += [".".join(parts[:i]) for i in range(1, len(parts))]  # its packages' __init__
        todo += _imports(name, origin)
    return (tuple(sorted(seen.items())),
            tuple(sorted(v for top in libraries - DISPLAY_ONLY for v in _versions(top))))


def library_versions() -> dict[str, str]:
    """Top-level library -> installed version, for every library a bundled run imports (the
    executor compares a Dask worker's with its own)."""
    found = {}
    for controller in registry.BUNDLED:
        for substrate in registry.known_substrates():
            for entry in closure(_roots(controller, substrate))[1]:
                library, _, installed = entry.partition("==")
                found[library] = installed
    return dict(sorted(found.items()))


def _source(name: str) -> Path | None:
    """The source file of module `name` (None: a built-in, a compiled extension, or absent)."""
    if name in sys.builtin_module_names or name.split(".")[0] in sys.stdlib_module_names:
        return None
    try:
        spec = importlib.util.find_spec(name)
    except (ImportError, ValueError):
        return None
    if spec is None or spec.origin is None or not spec.origin.endswith(".py"):
        if spec is not None and spec.origin and spec.origin not in ("built-in", "frozen"):
            return Path(spec.origin)  # a compiled library module: counted by its version
        return None
    return Path(spec.origin)


def _installed(origin: Path) -> bool:
    """Is `origin` part of an installed library (site-packages), not a first-party file?"""
    places = {sysconfig.get_paths()[k] for k in ("purelib", "platlib")}
    return any(origin.resolve().is_relative_to(Path(p).resolve()) for p in places)


def _imports(name: str, origin: Path) -> list[str]:
    """Every module an ``import`` statement of module `name` may load."""
    package = name if origin.name == "__init__.py" else name.rpartition(".")[0]
    found = []
    for node in ast.walk(ast.parse(origin.read_bytes(), str(origin))):
        if isinstance(node, ast.Import):
            found += [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                base = f"{anchor}.{base}" if base else anchor
            found.append(base)
            # `from package import module` loads the module; an attribute is not found
            found += [f"{base}.{alias.name}" for alias in node.names if alias.name != "*"]
    return [f for f in found if f and _exists(f)]


def _exists(name: str) -> bool:
    try:
        return importlib.util.find_spec(name) is not None
    except (ImportError, ValueError, AttributeError):
        return False


@lru_cache(maxsize=None)
def _distributions() -> dict[str, list[str]]:
    return packages_distributions()


def _versions(top: str) -> list[str]:
    names = _distributions().get(top) or [top]
    out = []
    for dist in names:
        try:
            out.append(f"{dist}=={version(dist)}")
        except PackageNotFoundError:
            out.append(f"{dist}==unknown")
    return out
