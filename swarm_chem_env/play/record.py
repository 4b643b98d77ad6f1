"""Recording the app's frames to a ``.gif`` / ``.mp4`` as they are drawn.

A :class:`Recorder` streams frames to :func:`swarm_chem_env.render.write_video` running in a
thread of its own, through a short queue: an MP4 never holds more than the queue in memory (a
GIF is kept by Pillow until the file is closed, so GIF recordings stop at ``limit`` frames).
If the writer falls behind, :meth:`Recorder.add` waits for it; if the writer fails (imageio
missing, a full disk), the recording stops and :attr:`Recorder.error` says why.
"""

from __future__ import annotations

import queue
import threading
from pathlib import Path

import numpy as np

__all__ = ["Recorder"]

GIF_LIMIT = 900  # frames (36 s at 25 fps)
MP4_LIMIT = 27_000  # frames (18 min at 25 fps)


class Recorder:
    """Frames to ``path`` (``.gif`` or ``.mp4``) at ``fps``; every ``scale``-th pixel kept."""

    def __init__(self, path: str | Path, fps: float, scale: int = 1, limit: int | None = None):
        self.path = Path(path)
        self.fps = float(fps)
        self.scale = max(1, int(scale))
        gif = self.path.suffix.lower() == ".gif"
        self.limit = int(limit) if limit is not None else (GIF_LIMIT if gif else MP4_LIMIT)
        self.count = 0
        self.error: BaseException | None = None
        self._q: queue.Queue = queue.Queue(maxsize=16)
        self._closed = False
        self._thread = threading.Thread(target=self._run, name="swarm-chem-play-video",
                                        daemon=True)
        self._thread.start()

    def _frames(self):
        while True:
            f = self._q.get()
            if f is None:
                return
            yield f

    def _run(self) -> None:
        from ..render import write_video

        try:
            write_video(self._frames(), self.path, fps=self.fps)
        except BaseException as exc:  # noqa: BLE001 - reported by the app
            self.error = exc
            while True:  # let a waiting add() go on
                try:
                    self._q.get_nowait()
                except queue.Empty:
                    break

    @property
    def full(self) -> bool:
        return self.count >= self.limit

    def add(self, frame: np.ndarray) -> bool:
        """Queue a copy of ``frame`` (downscaled); False if the recording cannot take it."""
        if self._closed or self.error is not None or self.full or not self._thread.is_alive():
            return False
        s = self.scale
        try:
            self._q.put(np.ascontiguousarray(frame[::s, ::s]), timeout=30)
        except queue.Full:
            self.error = TimeoutError("the video writer stopped taking frames")
            return False
        self.count += 1
        return True

    def finish(self, wait: bool = True, timeout: float | None = 120.0) -> None:
        """End the stream (the file is complete once the writer thread ends)."""
        if not self._closed:
            self._closed = True
            if self._thread.is_alive():
                try:
                    self._q.put(None, timeout=30)
                except queue.Full:
                    self.error = self.error or TimeoutError("the video writer is stuck")
        if wait:
            self.join(timeout)

    def join(self, timeout: float | None = None) -> bool:
        self._thread.join(timeout)
        return not self._thread.is_alive()

    @property
    def done(self) -> bool:
        return self._closed and not self._thread.is_alive()
