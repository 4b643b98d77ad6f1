"""The pygame window of ``render_mode="human"``: :class:`Viewer`.

pygame is an optional extra and is imported only when a window is first opened
(:meth:`Viewer.show`); without it that call raises ImportError with the install hint.  Drawing
frames (:meth:`Viewer.frame`) needs only numpy.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from typing import Any

import numpy as np

from .projection import View3D
from .raster import check_frame, check_size
from .scene import Scene

__all__ = ["Viewer", "PYGAME_HINT"]

PYGAME_HINT = (
    "pip install pygame, or the media extra: pip install 'swarm_chem_env[media]' "
    '(from a checkout: pip install -e ".[media]")'
)


class Viewer:
    """Draws one swarm's frames with fixed arena, radii, colours and size; shows them in a window.

    ``Viewer(config.world.half_width, config.radii, config.species_names)``.
    :meth:`frame` returns an RGB array (``render_mode="rgb_array"``); :meth:`show` displays one in
    a pygame window opened on first use (``render_mode="human"``).  The SDL video driver comes
    from the environment (``SDL_VIDEODRIVER=dummy`` runs headless).  :meth:`show` returns False
    once the user has closed the window; later calls are then no-ops.  A 3-D swarm (``dim=3``)
    turns with the step, and dragging with the left mouse button turns it further
    (:meth:`on_drag`).
    """

    def __init__(
        self,
        half_width: float,
        radii,
        species_names: Sequence[str],
        size: tuple[int, int] = (600, 600),
        *,
        colors=None,
        fps: float | None = None,
        title: str = "swarm_chem_env",
        walls=None,
        flag_anchors: bool = False,
        dim: int = 2,
    ):
        # the fixed drawing parameters, checked once
        self.scene = Scene.from_arrays(half_width, radii, species_names, colors=colors,
                                       walls=walls, dim=dim)
        self.drag = (0.0, 0.0)  # 3-D: the view turned by mouse drag (azimuth, elevation, rad)
        self.half_width = self.scene.half_width
        self.radii = self.scene.radii
        self.species_names = self.scene.names
        self.colors = self.scene.colors
        self.walls = None if self.scene.walls is None else list(self.scene.walls)
        self.size = check_size(size)
        if fps is not None and not (np.isfinite(fps) and fps > 0):
            raise ValueError(f"fps must be None or a number > 0, found {fps!r}")
        self.fps = fps
        self.title = title
        self.flag_anchors = bool(flag_anchors)
        self._pygame: Any = None
        self._screen: Any = None
        self._clock: Any = None
        self.user_closed = False

    @classmethod
    def from_scene(cls, scene: Scene, size: tuple[int, int] = (600, 600), **kwargs) -> Viewer:
        """The viewer of a built :class:`~swarm_chem_env.render.scene.Scene` (e.g.
        ``Viewer.from_scene(Scene.from_config(cfg), flag_anchors=True)``); ``kwargs``: ``fps``,
        ``title``, ``flag_anchors``."""
        return cls(scene.half_width, scene.radii, scene.names, size, colors=scene.colors,
                   walls=scene.walls, dim=scene.dim, **kwargs)

    def __repr__(self) -> str:
        return (
            f"Viewer(half_width={self.half_width}, species={self.species_names}, size={self.size})"
        )

    def frame(
        self,
        positions,
        species,
        bonds,
        bond_counts,
        bounded=None,
        *,
        step: int | None = None,
        text: str | None = None,
        velocities=None,
        legend: bool = True,
        flags=None,
    ) -> np.ndarray:
        """RGB frame (H, W, 3) uint8 of the given arrays (see :func:`render_frame`); a 3-D
        swarm through the view turning with ``step``, turned further by the window's mouse
        drags (:attr:`drag`)."""
        view = None
        if self.scene.dim == 3:
            view = View3D.at(step).turned(*self.drag)
        return self.scene.frame(positions, species, bonds, bond_counts, bounded, step=step,
                                text=text, size=self.size, velocities=velocities,
                                legend=legend, flags=flags, view=view)

    def frame_from_state(
        self, state, *, text: str | None = None, show_velocities: bool = False
    ) -> np.ndarray:
        """Frame of any object with ``positions, species, bonds, bond_counts, bounded, step``
        (and ``anchor``, flagged when the viewer flags anchors)."""
        return self.frame(
            state.positions,
            state.species,
            state.bonds,
            state.bond_counts,
            getattr(state, "bounded", None),
            step=getattr(state, "step", None),
            text=text,
            velocities=state.velocities if show_velocities else None,
            flags=getattr(state, "anchor", None) if self.flag_anchors else None,
        )

    def _open(self) -> None:
        os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
        try:
            import pygame
        except ImportError as exc:
            raise ImportError(
                f"render_mode='human' (Viewer.show) needs pygame, which could not be imported "
                f"({exc}); install it: {PYGAME_HINT}"
            ) from exc
        pygame.display.init()
        self._screen = pygame.display.set_mode(self.size)
        pygame.display.set_caption(self.title)
        self._clock = pygame.time.Clock()
        self._pygame = pygame

    def show(self, frame: np.ndarray) -> bool:
        """Display ``frame`` (H, W, 3) uint8 in the window; False if the user closed it."""
        if self.user_closed:
            return False
        img = check_frame(frame, expected=(self.size[1], self.size[0]), index=None)
        if self._screen is None:
            self._open()
        pg = self._pygame
        for event in pg.event.get():
            if event.type == pg.QUIT:
                self.close()
                self.user_closed = True
                return False
            if event.type == pg.MOUSEMOTION and event.buttons[0]:
                self.on_drag(*event.rel)
        surface = pg.surfarray.make_surface(np.ascontiguousarray(img.swapaxes(0, 1)))
        self._screen.blit(surface, (0, 0))
        pg.display.flip()
        if self.fps is not None:
            self._clock.tick(self.fps)
        return True

    def on_drag(self, dx: float, dy: float) -> None:
        """A mouse drag of (dx, dy) pixels turns a 3-D view: 0.5° per pixel, right turns the
        cube to the right, down tilts it towards the viewer (from the next frame on)."""
        k = math.radians(0.5)
        lim = math.radians(89.0)
        az, el = self.drag
        self.drag = (az + k * dx, el + k * dy)
        base = View3D.at(0).elevation
        self.drag = (self.drag[0], min(max(self.drag[1], -lim - base), lim - base))

    @property
    def is_open(self) -> bool:
        return self._screen is not None

    def close(self) -> None:
        """Close the window (if any).  Safe to call more than once."""
        if self._pygame is not None:
            self._pygame.display.quit()
        self._pygame = None
        self._screen = None
        self._clock = None

    def __enter__(self) -> Viewer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
