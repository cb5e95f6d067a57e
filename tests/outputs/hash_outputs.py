"""The outputs a user sees, hashed: a change of layout or of code that should not change results
must leave every hash here as it is.

    python tests/outputs/hash_outputs.py            # run the cases, compare with hashes.json
    python tests/outputs/hash_outputs.py --write    # run them and record hashes.json anew

Run from the repository root with physswarm installed. Each case is one ``physswarm run`` (so
the check goes through the same command a user types, whatever the package's layout); its
``summary.json`` and ``metrics.csv`` are hashed byte for byte, the order of ``params`` in the
summary included. A change that changes results on purpose (a physics default, a rule) records
the hashes anew with ``--write`` and says so in CHANGELOG.md. About 15 minutes on one core; the
test that runs it is opt-in (PHYSSWARM_SLOW=1, tests/test_outputs.py).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

HASHES = Path(__file__).with_name("hashes.json")
WORLDS = ("aggregate", "growth", "light", "replication", "reticulate", "wall_gap3", "wall_gap5")


def cases() -> dict[str, list[str]]:
    """Case name -> the arguments of its ``physswarm run`` after the world."""
    found = {}
    for world in WORLDS:
        for substrate in ("lattice", "physics"):
            for seed in (0, 1):
                found[f"{world}-{substrate}-s{seed}"] = [
                    world, "--substrate", substrate, "--seed", str(seed), "--steps", "300"]
    for substrate in ("lattice", "physics"):  # the standard case, run to the light
        found[f"light-to-light-{substrate}-s0"] = ["light", "--substrate", substrate]
    found["light-compat-program-lattice-s0"] = ["light", "--substrate", "lattice",
                                                "--set", "compat=program"]
    for substrate in ("lattice", "physics"):  # imperfect hardware: sensors, messages, failures
        found[f"light-imperfect-{substrate}-s0"] = [
            "light", "--substrate", substrate, "--steps", "300", "--set", "face_miss_rate=0.05",
            "--set", "msg_success_rate=0.9", "--set", "failure_rate=0.0003"]
    for substrate in ("lattice", "physics"):  # the other bundled controller, through its API
        found[f"baseline-light-{substrate}-s0"] = [
            "light", "--substrate", substrate, "--controller", "baseline", "--steps", "300"]
    found["baseline-light-imperfect-lattice-s0"] = [
        "light", "--substrate", "lattice", "--controller", "baseline", "--steps", "300",
        "--set", "face_miss_rate=0.05", "--set", "light_noise=5", "--set", "failure_rate=0.0003"]
    # the program's token exchange (first reader in scan order) through a lossy channel, and
    # on disks
    found["light-compat-program-imperfect-lattice-s0"] = [
        "light", "--substrate", "lattice", "--steps", "300", "--set", "compat=program",
        "--set", "msg_success_rate=0.9", "--set", "face_phantom_rate=0.05"]
    found["light-exchange-program-physics-s0"] = [
        "light", "--substrate", "physics", "--steps", "300", "--set", "exchange=program"]
    return found


def hash_case(args: list[str], folder: Path) -> dict[str, str]:
    subprocess.run([sys.executable, "-m", "physswarm", "run", *args, "--quiet", "--out",
                    str(folder)], check=True, env={**os.environ, "SDL_VIDEODRIVER": "dummy"})
    return {name: hashlib.sha256((folder / name).read_bytes()).hexdigest()
            for name in ("summary.json", "metrics.csv")}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help="record hashes.json anew")
    parser.add_argument("--only", help="run only the cases whose name contains this text")
    args = parser.parse_args(argv)
    chosen = {n: a for n, a in cases().items() if not args.only or args.only in n}
    expected = {} if args.write else json.loads(HASHES.read_text())
    found, differ = {}, []
    with tempfile.TemporaryDirectory() as tmp:
        for i, (name, case_args) in enumerate(chosen.items(), 1):
            found[name] = hash_case(case_args, Path(tmp) / name)
            same = args.write or found[name] == expected.get(name)
            print(f"[{i}/{len(chosen)}] {name}: {'ok' if same else 'DIFFERS'}", flush=True)
            if not same:
                differ.append(name)
    if args.write:
        kept = json.loads(HASHES.read_text()) if args.only and HASHES.exists() else {}
        HASHES.write_text(json.dumps({**kept, **found}, indent=2, sort_keys=True) + "\n")
        print(f"wrote {HASHES} ({len(found)} cases)")
        return 0
    if differ:
        print(f"{len(differ)} of {len(chosen)} cases differ: {', '.join(differ)}")
        return 1
    print(f"all {len(chosen)} cases hash as recorded")
    return 0


if __name__ == "__main__":
    sys.exit(main())
