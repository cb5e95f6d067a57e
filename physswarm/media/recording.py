"""Recording a run: an Observer (see physswarm.runner.run) that writes a video and PNG snapshots.

The video gets a frame every `every` steps from step 0, and always the last step's frame, also
when the run stops at the light or is interrupted. Snapshots are PNG frames of chosen steps,
written as ``DIR/snapshot-000400.png``. A video or snapshot that cannot be written (a full
disk, a dead encoder) does not stop the run: the video is removed, and `errors` says what
failed, one line each.
"""

from __future__ import annotations

import sys
from pathlib import Path

from physswarm.media.render import Renderer, save_png
from physswarm.core.snapshot import Scene, Snapshot
from physswarm.media.video import VideoWriter

#: Default frame stride and rate: 200 steps per second of video (the standard light case, 600 to
#: 1700 steps, gives 3 to 9 s), and a frame (~5 ms) every 10 lattice steps (~1.5 ms each) keeps
#: the run with video within 1.5x of the run without (tests/benchmarks/bench_video.py).
DEFAULT_EVERY = 10
DEFAULT_FPS = 20.0


def snapshot_path(folder: Path, step: int) -> Path:
    """Where the snapshot of `step` goes in `folder`."""
    return Path(folder) / f"snapshot-{step:06d}.png"


class Recording:
    """Renders the steps that are wanted: video frames (every `every` steps) and snapshots.

    video:          an open VideoWriter, or None for snapshots only.
    snapshot_steps: steps to save as PNG in `snapshot_dir`.
    """

    def __init__(self, renderer: Renderer, video: VideoWriter | None = None,
                 every: int = DEFAULT_EVERY, snapshot_steps=(), snapshot_dir: Path | None = None):
        if every < 1:
            raise ValueError(f"frame stride {every} must be >= 1")
        if snapshot_steps and snapshot_dir is None:
            raise ValueError("snapshot steps given without a folder for them")
        self.renderer, self.video, self.every = renderer, video, every
        self.pending = set(snapshot_steps)
        self.snapshot_dir = None if snapshot_dir is None else Path(snapshot_dir)
        self.written: list[Path] = []
        self.errors: list[str] = []  # what could not be written, one line each
        self._closed = False
        # The last snapshot, its scene, and how many frames the video had before it: the
        # writer's own count, because a Ctrl-C can land right after a write, before anything
        # here could take note of it. One assignment, so that Ctrl-C cannot split it.
        self._last: tuple[Snapshot, Scene, int] | None = None

    def on_step(self, snapshot: Snapshot, scene: Scene) -> None:
        self._last = (snapshot, scene, 0 if self.video is None else self.video.frames)
        to_video = self.video is not None and snapshot.step % self.every == 0
        to_png = snapshot.step in self.pending
        if not (to_video or to_png):
            return
        frame = self.renderer.render(snapshot, scene)
        if to_png:
            path = snapshot_path(self.snapshot_dir, snapshot.step)
            self.pending.discard(snapshot.step)
            try:
                self.snapshot_dir.mkdir(parents=True, exist_ok=True)
                save_png(path, frame)
                self.written.append(path)
            except OSError as exc:
                self.errors.append(f"snapshot '{path}' not written: {exc}")
        if to_video:
            try:
                self.video.write(frame)
            except OSError as exc:
                self._drop_video(exc)

    def _drop_video(self, exc: OSError) -> None:
        self.errors.append(f"video '{self.video.path}' not written: {exc}")
        self.video.abort()
        self.video = None

    def close(self) -> None:
        """Add the last step's frame if the stride skipped it, finish the video, report misses
        (idempotent)."""
        if self._closed:
            return
        self._closed = True
        if self.video is not None:
            try:
                if self._last is not None and self.video.frames == self._last[2]:
                    self.video.write(self.renderer.render(*self._last[:2]))
            except OSError as exc:
                self._drop_video(exc)
            finally:  # even if that frame fails (or a second Ctrl-C comes), finish the file
                if self.video is not None:
                    try:
                        self.video.close()
                    except OSError as exc:
                        self.errors.append(f"video '{self.video.path}' not written: {exc}")
        if self.pending:
            ended = "" if self._last is None else f": the run ended at step {self._last[0].step}"
            missing = ", ".join(map(str, sorted(self.pending)))
            print(f"physswarm: notice: no snapshot for step(s) {missing}{ended}", file=sys.stderr)
