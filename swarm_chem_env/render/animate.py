"""One way to make a video of a swarm: :func:`animate`, and the snapshot adapter it is fed by.

:func:`animate` writes any iterable of RGB frames to a ``.gif``/``.mp4`` file, pulling one frame
at a time (a generator of frames is never stacked).  A simulation is turned into such frames by
:func:`snapshot_frames`, which renders each :class:`Snapshot` (positions, species, bonds, ...)
with :func:`~swarm_chem_env.render.scene.render_frame` when the writer asks for it::

    def snapshots():
        yield Snapshot.from_state(sim.state, text="start")
        for _ in range(steps):
            m = sim.step()
            yield Snapshot.from_state(sim.state, text=f"molecules {m.molecules}")

    animate(snapshot_frames(snapshots(), half_width=cfg.world.half_width,
                            radii=cfg.radii,
                            species_names=cfg.species_names), "run.gif", fps=20)

This is what ``envs.parallel.record_episode`` (an env + policy episode) and
``reproduce.report.write_run_video`` (the report's run video) do; each only decides which steps
become frames and what text they carry.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from .raster import check_size
from .scene import Scene
from .video import write_video

__all__ = ["Snapshot", "snapshot_frames", "animate"]


class Snapshot(NamedTuple):
    """The arrays one frame is drawn from (see :func:`render_frame` for shapes and meaning).

    ``bounded``, ``step``, ``text``, ``velocities`` and ``flags`` are optional; velocities are
    drawn as arrows and flagged robots (``flags`` (n,) bool, e.g. the anchors) with a red pennant
    when given.  :meth:`from_state` takes them from a ``SwarmState``-like object.
    """

    positions: np.ndarray
    species: np.ndarray
    bonds: np.ndarray
    bond_counts: np.ndarray
    bounded: np.ndarray | None = None
    step: int | None = None
    text: str | None = None
    velocities: np.ndarray | None = None
    flags: np.ndarray | None = None

    @classmethod
    def from_state(
        cls, state: Any, *, text: str | None = None, show_velocities: bool = False,
        flag_anchors: bool = False,
    ) -> Snapshot:
        """Snapshot (with copies of the arrays) of any object with ``positions, species, bonds,
        bond_counts`` and optionally ``bounded, step, velocities, anchor`` (e.g. ``sim.state``).

        The copies make a snapshot safe to keep while the simulation steps on.  Velocities are
        taken only with ``show_velocities=True``; ``flag_anchors=True`` flags the state's anchor
        robots (``state.anchor``).
        """
        bounded = getattr(state, "bounded", None)
        return cls(
            np.array(state.positions),
            np.array(state.species),
            np.array(state.bonds),
            np.array(state.bond_counts),
            None if bounded is None else np.array(bounded),
            getattr(state, "step", None),
            text,
            np.array(state.velocities) if show_velocities else None,
            np.array(state.anchor, bool) if flag_anchors and getattr(state, "anchor", None)
            is not None else None,
        )


def _as_snapshot(item: Any, index: int) -> Snapshot:
    if isinstance(item, Snapshot):
        return item
    try:
        if isinstance(item, Mapping):
            return Snapshot(**item)
        if isinstance(item, tuple):
            return Snapshot(*item)
    except TypeError as exc:
        raise TypeError(
            f"snapshot {index}: {exc}; expected the fields {Snapshot._fields}"
        ) from None
    raise TypeError(
        f"snapshot {index}: expected a Snapshot (or a tuple / mapping of its fields "
        f"{Snapshot._fields}), found {type(item).__name__}. Wrap a simulator state with "
        "Snapshot.from_state(state, text=...)."
    )


def snapshot_frames(
    snapshots: Iterable[Snapshot],
    *,
    half_width: float | None = None,
    radii=None,
    species_names: Sequence[str] | None = None,
    colors=None,
    size: tuple[int, int] = (600, 600),
    walls=None,
    scene: Scene | None = None,
) -> Iterator[np.ndarray]:
    """Lazily render each snapshot with :func:`render_frame` and the same drawing parameters.

    ``half_width``, ``radii`` (one per species type), ``species_names`` (legend of the types
    present), ``colors``, ``size`` and ``walls`` (polygons drawn instead of the square, as
    :func:`render_frame` takes them) are checked here, before any snapshot is read; each
    snapshot is drawn only when the returned iterator is advanced, so ``animate`` streams a
    simulation one frame at a time.  Items are :class:`Snapshot` (or tuples / mappings of its
    fields).  The fixed parameters make one :class:`~swarm_chem_env.render.scene.Scene`, built
    here once; or pass a built one as ``scene`` (e.g. ``Scene.from_config(cfg)``) instead of
    ``half_width``, ``radii``, ``species_names``, ``colors`` and ``walls``.
    """
    if scene is None:
        if half_width is None or radii is None:
            raise ValueError("snapshot_frames needs half_width and radii (or a scene), found "
                             f"half_width={half_width!r}, radii={radii!r}; fix: pass "
                             "half_width=cfg.world.half_width, radii=cfg.radii")
        scene = Scene.from_arrays(half_width, radii, species_names, colors=colors, walls=walls)
    elif any(v is not None for v in (half_width, radii, species_names, colors, walls)):
        raise ValueError("snapshot_frames takes either scene or half_width/radii/species_names/"
                         "colors/walls, found both; fix: pass only scene=")
    wh = check_size(size)

    def frames() -> Iterator[np.ndarray]:
        for k, item in enumerate(snapshots):
            s = _as_snapshot(item, k)
            yield scene.frame(s.positions, s.species, s.bonds, s.bond_counts, s.bounded,
                              step=s.step, text=s.text, size=wh, velocities=s.velocities,
                              flags=s.flags)

    return frames()


def animate(frames: Iterable[np.ndarray], path, *, fps: float = 30) -> Path:
    """Write ``frames`` ((H, W, 3) uint8 RGB arrays, all one size) to ``path``; returns the path.

    The format follows the suffix: ``.gif`` (needs imageio) or ``.mp4`` (also imageio-ffmpeg);
    see :func:`write_video` for the checks and the clean-up of a partly written file.  Frames are
    pulled one at a time, so a generator (e.g. :func:`snapshot_frames` over a running
    simulation) is never stacked in memory; the suffix, ``fps`` and the imports are checked
    before the first frame is pulled.  A generator given here is closed when writing ends, also
    on error.
    """
    iterator = iter(frames)
    try:
        return write_video(iterator, path, fps=fps)
    finally:
        close = getattr(iterator, "close", None)
        if callable(close):
            close()
