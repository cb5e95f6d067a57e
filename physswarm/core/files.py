"""Output files written whole or not at all, and claimed by one run at a time.

`replacing` writes through a temporary file next to the target and renames it into place, so
a reader never sees half a file; a write that fails (a full disk) removes the temporary file.
`Claim` holds an exclusive lock (``flock``) on a file for as long as a run writes somewhere: a
second run given the same output folder or video refuses at once instead of writing over the
first. The kernel drops the lock when its process ends, however it ends, so a run that was
killed leaves no lock that would block the next one. `staged` does for a folder of files
(a report) what `replacing` does for one. A failure names the path the user gave, never a
temporary one, and `advice` says what to do about it.
"""

from __future__ import annotations

import errno
import fcntl
import os
import shutil
from contextlib import contextmanager
from pathlib import Path


class InUse(OSError):
    """Another process holds the claim on a path."""


@contextmanager
def replacing(path: Path, suffix: str = ".tmp"):
    """Yield a temporary path beside `path` to write (hidden, named for this process, so that
    processes writing one file at once do not share it; ending in `suffix`, for writers that
    choose the format by it); it replaces `path` when the block succeeds and is removed when
    it fails."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}{suffix}")
    try:
        yield tmp
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        if exc.filename is None or os.fspath(exc.filename) == os.fspath(tmp):
            # name the file not written, not the temporary one (or none, as a full disk does)
            raise OSError(exc.errno, exc.strerror, str(path)) from exc
        raise
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_atomic(path: Path, text: str) -> None:
    """Write `text` to `path` (making its folder), whole or not at all."""
    make_folders(Path(path).parent)
    with replacing(path) as tmp:
        tmp.write_text(text)


def advice(exc: OSError, elsewhere: str = "write elsewhere") -> str | None:
    """What to do about a failed write, for the line that reports it: free some space (a full
    disk) or `elsewhere` (a read-only file system, a file where a folder should be); None for
    an error this cannot tell."""
    if exc.errno in (errno.ENOSPC, errno.EDQUOT):
        return f"free some space there, or {elsewhere}"
    if exc.errno in (errno.EROFS, errno.ENOTDIR):
        return elsewhere
    return None


def in_the_way(path: Path) -> Path | None:
    """The file (not a folder) at `path` or above it that stops `path` being a folder, if any."""
    for each in (Path(path), *Path(path).parents):
        if each.exists():
            return None if each.is_dir() else each
    return None


class Claim:
    """An exclusive lock on the file `path` (created if missing), held until `release`.

    Raises `InUse` naming `what` when another process holds it. A lock file (`lock_file`)
    holds the holder's process number and is removed on release; otherwise the file is one
    the holder writes, and stays.
    """

    def __init__(self, path: Path, what: str, lock_file: bool = True):
        self.path, self.lock_file = Path(path), lock_file
        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = _read(fd) if lock_file else ""
                os.close(fd)
                raise InUse(f"{what} is in use by another run"
                            + (f" (process {holder})" if holder else "")) from None
            # The holder before us may have removed or renamed the file after we opened it:
            # then our lock is on a file nobody else will look at, and we try again.
            try:
                same = os.fstat(fd).st_ino == os.stat(self.path).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        if lock_file:
            os.ftruncate(fd, 0)
            os.write(fd, f"{os.getpid()}\n".encode())
        self._fd = fd

    def release(self) -> None:
        """Drop the lock (idempotent); a lock file is removed first, while still held."""
        if self._fd is None:
            return
        if self.lock_file:
            self.path.unlink(missing_ok=True)
        os.close(self._fd)
        self._fd = None


def _read(fd: int) -> str:
    try:
        return os.pread(fd, 32, 0).decode(errors="replace").strip()
    except OSError:
        return ""


#: The lock file a run holds in its output folder.
FOLDER_LOCK = ".lock"


def make_folders(folder: Path) -> list[Path]:
    """Create `folder` and any missing parents; returns those created, innermost first."""
    folder = Path(folder)
    if (blocker := in_the_way(folder)) is not None:  # mkdir would say only "File exists"
        raise NotADirectoryError(errno.ENOTDIR, "a file, not a folder", str(blocker))
    created = []
    for parent in [folder, *folder.parents]:
        if parent.is_dir():
            break
        created.append(parent)
    folder.mkdir(parents=True, exist_ok=True)
    return created


def remove_empty(folders: list[Path]) -> None:
    """Remove `folders` (innermost first, as `make_folders` gives them) while they are empty."""
    for folder in folders:
        try:
            folder.rmdir()
        except OSError:
            return  # not empty: it and its parents stay


@contextmanager
def claimed_folder(folder: Path):
    """Create `folder` if needed and hold it for one run; on leaving, release it and remove
    the folders created here if nothing was written into them."""
    created = make_folders(folder)
    try:
        claim = Claim(Path(folder) / FOLDER_LOCK, f"output folder '{folder}'")
        try:
            yield Path(folder)
        finally:
            claim.release()
    finally:
        remove_empty(created)


@contextmanager
def staged(folder: Path):
    """Yield a hidden folder beside `folder` to write many files into. When the block
    succeeds they move into `folder` (made if missing; each file replaces its namesake, by a
    rename); when it fails they go, with the folders made for them: nothing is left half
    written, and an error names the path in `folder`, not the hidden one."""
    folder = Path(folder)
    created = make_folders(folder.parent)
    stage = folder.with_name(f".{folder.name}.{os.getpid()}.tmp")
    done = False
    try:
        stage.mkdir()
        yield stage
        _move_into(stage, folder)
        done = True
    except OSError as exc:
        named = os.fspath(exc.filename) if exc.filename is not None else str(stage)
        if not named.startswith(str(stage)):
            raise
        raise OSError(exc.errno, exc.strerror, str(folder) + named[len(str(stage)):]) from exc
    finally:
        shutil.rmtree(stage, ignore_errors=True)
        if not done:
            remove_empty(created)


def _move_into(stage: Path, folder: Path) -> None:
    if not folder.exists():
        os.rename(stage, folder)
        return
    for item in sorted(stage.rglob("*")):  # a folder before what it holds
        target = folder / item.relative_to(stage)
        if item.is_dir():
            target.mkdir(exist_ok=True)
        else:
            os.replace(item, target)
