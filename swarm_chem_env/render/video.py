"""Writing frames to ``.gif`` / ``.mp4``: :func:`write_video`.

imageio (and imageio-ffmpeg for ``.mp4``) is an optional extra, imported only when a video is
written; without it :func:`write_video` raises ImportError with the install hint before it reads
any frame.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from .raster import check_frame

__all__ = ["write_video"]

_IMAGEIO_HINT = (
    "pip install imageio, or the media extra: pip install 'swarm_chem_env[media]' "
    '(from a checkout: pip install -e ".[media]")'
)


def write_video(frames: Iterable[np.ndarray], path, fps: float = 30) -> Path:
    """Write RGB frames to ``path`` (``.gif`` or ``.mp4``, chosen by suffix); returns the path.

    Frames are streamed: they are pulled from ``frames`` one at a time and handed to the writer
    (a generator of frames works, and nothing here stacks them).  MP4 frames go straight to
    ffmpeg; for GIF, imageio's Pillow writer keeps the frames (as Pillow images) until the file
    is closed, because Pillow writes an animated GIF in one call.  Every frame must be an
    (H, W, 3) uint8 array of the same size (ValueError otherwise; a partly written file is
    removed).  The suffix, ``fps`` and the imports are checked before the first frame is read.
    GIF needs imageio (``pip install 'swarm_chem_env[media]'``), MP4 also imageio-ffmpeg.  GIF
    stores frame durations in 10 ms units, so the fps of a GIF is approximate.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise ValueError(f"write_video writes .gif or .mp4 files, found suffix {path.suffix!r}")
    if isinstance(fps, bool) or not isinstance(fps, (int, float)) or not (0 < fps < 1000):
        raise ValueError(f"fps must be a number in (0, 1000), found {fps!r}")
    try:
        import imageio.v2 as iio2
        import imageio.v3 as iio3
    except ImportError as exc:
        raise ImportError(
            f"write_video needs imageio, which could not be imported ({exc}); install it: "
            f"{_IMAGEIO_HINT}"
        ) from exc
    if suffix == ".mp4":
        try:
            import imageio_ffmpeg  # noqa: F401
        except ImportError as exc:
            raise ImportError(
                "writing .mp4 needs imageio-ffmpeg: pip install imageio-ffmpeg "
                "(or write a .gif instead, which needs only imageio)"
            ) from exc

    iterator = iter(frames)
    try:
        first = next(iterator)
    except StopIteration:
        raise ValueError("write_video got no frames; pass at least one (H, W, 3) frame") from None
    first = check_frame(first, expected=None, index=0)
    shape = first.shape[:2]

    def checked():
        yield first
        for k, f in enumerate(iterator, start=1):
            yield check_frame(f, expected=shape, index=k)

    try:
        if suffix == ".gif":
            duration_ms = 1000.0 / fps
            with iio3.imopen(path, "w", plugin="pillow") as out:
                for f in checked():
                    out.write(f, is_batch=False, duration=duration_ms, loop=0)
        else:
            # macro_block_size=2: libx264 needs even sizes; avoids rescaling 600 px to 608 px
            out = iio2.get_writer(path, format="FFMPEG", fps=fps, macro_block_size=2)
            try:
                for f in checked():
                    out.append_data(f)
            except BaseException:
                # the legacy writer's __exit__ skips close() on error; close it before unlinking
                with contextlib.suppress(Exception):
                    out.close()
                raise
            out.close()
    except BaseException:
        path.unlink(missing_ok=True)
        raise
    return path
