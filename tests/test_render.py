"""Tests for the numpy rasteriser, the pygame viewer, video writing, animate and the matplotlib
snapshot."""

from __future__ import annotations

import numpy as np
import pytest

from swarm_chem_env.render import (
    BACKGROUND_COLOR,
    BOND_COLOR,
    SPECIES_COLORS,
    TEXT_COLOR,
    WALL_COLOR,
    Snapshot,
    Viewer,
    animate,
    plot_snapshot,
    render_frame,
    snapshot_frames,
    species_colors,
    world_to_pixel,
    write_video,
)

W = 5.0
RADII = np.array([0.053, 0.06, 0.065, 0.07])  # metres, per species type
NAMES = ("hydrogen", "oxygen", "nitrogen", "carbon")
S, M = 4, 4


def empty_bonds(n: int) -> tuple[np.ndarray, np.ndarray]:
    return -np.ones((n, S, M), dtype=np.int32), np.zeros((n, S), dtype=np.int32)


def add_bond(bonds, counts, species, i, j) -> None:
    """Directed bond i -> j (only i lists j)."""
    k = species[j]
    bonds[i, k, counts[i, k]] = j
    counts[i, k] += 1


def water_scene(n_water: int = 20, seed: int = 0):
    """Hand-built H2O molecules at random places, some directed, some mutual bonds."""
    rng = np.random.default_rng(seed)
    n = 3 * n_water
    species = np.array([1] * n_water + [0] * (2 * n_water), dtype=np.int32)
    pos = np.zeros((n, 2))
    bonds, counts = empty_bonds(n)
    centres = rng.uniform(-W + 0.5, W - 0.5, size=(n_water, 2))
    for o in range(n_water):
        h1, h2 = n_water + 2 * o, n_water + 2 * o + 1
        pos[o] = centres[o]
        pos[h1] = centres[o] + [0.3, 0.0]
        pos[h2] = centres[o] + [-0.15, 0.26]
        add_bond(bonds, counts, species, o, h1)
        add_bond(bonds, counts, species, o, h2)
        add_bond(bonds, counts, species, h1, o)  # mutual for h1, directed only for h2
    bounded = np.ones(n, dtype=bool)
    return pos, species, bonds, counts, bounded


def frame(pos, species, bonds, counts, **kw):
    kw.setdefault("half_width", W)
    kw.setdefault("radii", RADII)
    return render_frame(pos, species, bonds, counts, **kw)


def test_shape_dtype_and_background():
    pos, spc, b, c, sat = water_scene()
    img = frame(pos, spc, b, c, bounded=sat, size=(320, 240))
    assert img.shape == (240, 320, 3)
    assert img.dtype == np.uint8
    assert tuple(img[0, 0]) == BACKGROUND_COLOR


def test_empty_swarm_draws_only_walls():
    b, c = empty_bonds(0)
    img = frame(np.zeros((0, 2)), np.zeros(0, np.int32), b, c, size=(200, 200))
    assert img.shape == (200, 200, 3)
    colours = {tuple(p) for p in img.reshape(-1, 3)}
    assert colours == {BACKGROUND_COLOR, WALL_COLOR}


@pytest.mark.parametrize("kind", [0, 1, 2, 3])
def test_robot_at_centre_colours_centre_pixel(kind):
    b, c = empty_bonds(1)
    img = frame(np.zeros((1, 2)), np.array([kind]), b, c, size=(600, 600))
    assert tuple(img[300, 300]) == SPECIES_COLORS[kind]
    assert tuple(world_to_pixel([0.0, 0.0], half_width=W, size=(600, 600))) == (300, 300)


def test_robot_colour_follows_custom_colors_and_position():
    b, c = empty_bonds(2)
    pos = np.array([[2.0, 1.0], [-3.0, -2.5]])
    colours = [(1, 2, 3), (10, 200, 30), (0, 0, 0), (0, 0, 0)]
    img = frame(pos, np.array([0, 1]), b, c, colors=colours, radii=[0.2] * 4)
    for p, kind in zip(pos, (0, 1), strict=True):
        r, col = world_to_pixel(p, half_width=W)
        assert tuple(img[r, col]) == colours[kind]


def test_pixel_radius_follows_metres_with_minimum():
    b, c = empty_bonds(1)
    size = (600, 600)
    scale = (600 - 2 * 24) / (2 * W)  # the arena square is 552 px for a 600 x 600 frame
    big = frame(np.zeros((1, 2)), np.array([1]), b, c, radii=[0.1, 0.5, 0.1, 0.1], size=size)
    red = np.all(big == SPECIES_COLORS[1], axis=-1)
    rim = np.all(big == np.rint(np.array(SPECIES_COLORS[1]) * 0.6), axis=-1)
    area = (red | rim).sum()
    assert area == pytest.approx(np.pi * (0.5 * scale) ** 2, rel=0.03)
    # radius clamped to 1.5 px; a robot on a pixel centre then covers the 3 x 3 block around it
    on_pixel_centre = np.array([[0.5 / scale, -0.5 / scale]])
    tiny = frame(on_pixel_centre, np.array([1]), b, c, radii=[0.0] * 4, size=size)
    assert np.all(tiny == SPECIES_COLORS[1], axis=-1).sum() == 9
    assert np.all(tiny[299:302, 299:302] == SPECIES_COLORS[1])


def test_bond_colours_midpoint_and_directed_pairs_drawn_once():
    pos = np.array([[-3.0, 0.7], [2.5, -1.3]])
    spc = np.array([1, 0], dtype=np.int32)
    b, c = empty_bonds(2)
    add_bond(b, c, spc, 1, 0)  # only robot 1 lists robot 0 (directed)
    img = frame(pos, spc, b, c)
    r, col = world_to_pixel(pos.mean(axis=0), half_width=W)
    assert tuple(img[r, col]) == BOND_COLOR
    # mutual listing is the same unordered pair: identical picture
    add_bond(b, c, spc, 0, 1)
    assert np.array_equal(frame(pos, spc, b, c), img)
    # entries beyond bond_counts are padding and ignored
    b2, c2 = empty_bonds(2)
    b2[1, 1, 0] = 0
    no_bond = frame(pos, spc, b2, c2)
    assert tuple(no_bond[r, col]) == BACKGROUND_COLOR


def test_walls_on_border():
    b, c = empty_bonds(0)
    size = (400, 400)
    img = frame(np.zeros((0, 2)), np.zeros(0, np.int32), b, c, size=size)
    for point in ([W, 0.0], [-W, 0.0], [0.0, W], [0.0, -W], [W, W], [-W, -W], [2.0, W]):
        r, col = world_to_pixel(point, half_width=W, size=size)
        assert tuple(img[r, col]) == WALL_COLOR, point
    inner = world_to_pixel([W - 0.2, 0.0], half_width=W, size=size)
    outer = world_to_pixel([W + 0.2, 0.0], half_width=W, size=size)
    assert tuple(img[inner[0], inner[1]]) == BACKGROUND_COLOR
    assert tuple(img[outer[0], outer[1]]) == BACKGROUND_COLOR


def test_bounded_marker_changes_centre():
    b, c = empty_bonds(1)
    free = frame(np.zeros((1, 2)), np.array([1]), b, c, bounded=np.array([False]))
    sat = frame(np.zeros((1, 2)), np.array([1]), b, c, bounded=np.array([True]))
    assert tuple(free[300, 300]) == SPECIES_COLORS[1]
    assert tuple(sat[300, 300]) != SPECIES_COLORS[1]


def test_deterministic():
    pos, spc, b, c, sat = water_scene(seed=3)
    vel = np.random.default_rng(1).normal(size=pos.shape)
    kw = dict(bounded=sat, step=17, text="molecules 20", velocities=vel, species_names=NAMES)
    first = frame(pos, spc, b, c, **kw)
    second = frame(pos.copy(), spc.copy(), b.copy(), c.copy(), **kw)
    assert np.array_equal(first, second)


def test_text_changes_only_top_band():
    pos, spc, b, c, sat = water_scene()
    plain = frame(pos, spc, b, c, bounded=sat)
    with_step = frame(pos, spc, b, c, bounded=sat, step=42)
    with_text = frame(pos, spc, b, c, bounded=sat, step=42, text="molecules 58  remaining 2")
    changed = np.any(plain != with_step, axis=-1)
    assert changed.any()
    rows = np.nonzero(changed.any(axis=1))[0]
    assert rows.max() < 24  # the text band
    assert_text_drawn(plain, with_step, 5, 6, len("step 42"), TEXT_COLOR)
    assert (np.any(with_text != plain, axis=-1)).sum() > changed.sum()
    assert not np.array_equal(frame(pos, spc, b, c, step=41), frame(pos, spc, b, c, step=42))


def assert_text_drawn(before, after, row, col, n_chars, color, bg=BACKGROUND_COLOR):
    """``after`` differs from ``before`` only by text of ``n_chars`` characters drawn at (row,
    col) in ``color`` over ``bg``: inside the text box (12 px per character, 14 px rows plus 2
    for descenders), every changed pixel is a blend of ``bg`` and ``color``, and some are fully
    ``color`` (the anti-aliased glyphs' cores, or every glyph pixel of the bitmap font)."""
    changed = np.any(before != after, axis=-1)
    rr, cc = np.nonzero(changed)
    assert rr.size
    assert rr.min() >= row and rr.max() < row + 16
    assert cc.min() >= col and cc.max() < col + 12 * n_chars
    px = after[changed].astype(np.float64)
    fg, back = np.array(color, np.float64), np.array(bg, np.float64)
    t = (px - back) @ (fg - back) / ((fg - back) @ (fg - back))  # 0: bg, 1: the colour
    assert np.all((t > 0) & (t <= 1 + 1e-9))
    assert np.abs(back + t[:, None] * (fg - back) - px).max() <= 2.0  # on the bg-colour line
    assert np.any(np.all(after[changed] == color, axis=-1))


def test_legend_in_bottom_band():
    # one oxygen robot at the centre: the legend lists the species present, so it needs a robot
    b, c = empty_bonds(1)
    args = (np.zeros((1, 2)), np.array([1], np.int32), b, c)
    plain = frame(*args)
    legend = frame(*args, species_names=NAMES)
    changed = np.any(plain != legend, axis=-1)
    assert changed.any()
    assert np.nonzero(changed.any(axis=1))[0].min() >= 600 - 24
    assert np.any(np.all(legend[576:] == SPECIES_COLORS[1], axis=-1))


def band_has(img, rgb) -> bool:
    """Whether the bottom (legend) band of a 600 px frame holds a pixel of colour ``rgb``."""
    return bool(np.any(np.all(img[576:] == rgb, axis=-1)))


def test_legend_lists_only_present_species():
    pos, spc, b, c, sat = water_scene()  # hydrogen and oxygen robots; no nitrogen, no carbon
    img = frame(pos, spc, b, c, bounded=sat, species_names=NAMES)
    assert band_has(img, SPECIES_COLORS[0]) and band_has(img, SPECIES_COLORS[1])
    assert not band_has(img, SPECIES_COLORS[2]) and not band_has(img, SPECIES_COLORS[3])
    # exactly the picture of a two-species table: the absent types leave no trace
    two = render_frame(
        pos, spc, b[:, :2], c[:, :2], half_width=W, radii=RADII[:2], bounded=sat,
        species_names=NAMES[:2],
    )  # fmt: skip
    assert np.array_equal(img, two)
    # a carbon-only swarm: carbon's square comes first, where hydrogen's would be
    b1, c1 = empty_bonds(1)
    carbon = frame(np.zeros((1, 2)), np.array([3]), b1, c1, species_names=NAMES)
    box = carbon[576 + 5 + 1 : 576 + 5 + 13, 6 + 1 : 6 + 13]
    assert np.all(box == SPECIES_COLORS[3])
    assert not any(band_has(carbon, SPECIES_COLORS[k]) for k in (0, 1, 2))
    # nobody present: an empty legend band
    b0, c0 = empty_bonds(0)
    none = frame(np.zeros((0, 2)), np.zeros(0, np.int32), b0, c0, species_names=NAMES)
    assert np.all(none[576:] == BACKGROUND_COLOR)
    # the Viewer draws through render_frame: same legend
    viewer = Viewer(W, RADII, NAMES)
    assert np.array_equal(viewer.frame(pos, spc, b, c, sat), img)


def test_plot_snapshot_legend_lists_only_present_species():
    pytest.importorskip("matplotlib")
    from matplotlib.figure import Figure

    pos, spc, b, c, sat = water_scene()

    def labels(species):
        ax = Figure().add_subplot()
        plot_snapshot(ax, pos, species, b, c, half_width=W, radii=RADII, species_names=NAMES)
        return [t.get_text() for t in ax.get_legend().get_texts()]

    assert labels(spc) == ["hydrogen", "oxygen"]
    assert labels(np.full_like(spc, 3)) == ["carbon"]
    assert labels(np.arange(len(spc)) % 4) == list(NAMES)


def test_species_colors_palette():
    assert species_colors(4) == list(SPECIES_COLORS[:4])
    many = species_colors(20)
    assert len(many) == 20 > len(SPECIES_COLORS)
    assert len(set(many)) == len(many)
    assert all(0 <= v <= 255 for rgb in many for v in rgb)
    b, c = empty_bonds(1)
    radii = np.full(20, 0.2)
    img = render_frame(
        np.zeros((1, 2)),
        np.array([17]),
        -np.ones((1, 20, 1), np.int32),
        np.zeros((1, 20), np.int32),
        half_width=W,
        radii=radii,
    )
    assert tuple(img[300, 300]) == many[17]


@pytest.mark.parametrize(
    "change, match",
    [
        (dict(positions=np.zeros((3, 4))), "positions"),
        (dict(species=np.zeros(2, np.int32)), "species"),
        (dict(species=np.array([0, 4, 1])), "radii"),
        (dict(bonds=-np.ones((3, 4), np.int32)), "bonds"),
        (dict(bond_counts=np.zeros((3, 3), np.int32)), "bond_counts"),
        (dict(bond_counts=np.full((3, 4), 9, np.int32)), "bond_counts"),
        (dict(radii=np.zeros((2, 2))), "radii"),
        (dict(radii=[0.1, -1, 0.1, 0.1]), "radii"),
        (dict(colors=[(1, 2, 3)]), "colors"),
        (dict(colors=[(1, 2, 300)] * 4), "colors"),
        (dict(bounded=np.ones(2, bool)), "bounded"),
        (dict(velocities=np.zeros((3, 3))), "velocities"),
        (dict(size=(600,)), "size"),
        (dict(size=(10, 10)), "size"),
        (dict(half_width=0.0), "half_width"),
        (dict(species_names=["a"]), "species_names"),
    ],
)
def test_bad_inputs_raise_value_error(change, match):
    b, c = empty_bonds(3)
    kw = dict(
        positions=np.zeros((3, 2)),
        species=np.array([0, 1, 1]),
        bonds=b,
        bond_counts=c,
        half_width=W,
        radii=RADII,
    )
    kw.update(change)
    args = [kw.pop(k) for k in ("positions", "species", "bonds", "bond_counts")]
    with pytest.raises(ValueError, match=match):
        render_frame(*args, **kw)


def test_bond_to_missing_robot_raises():
    b, c = empty_bonds(2)
    b[0, 0, 0] = 5
    c[0, 0] = 1
    with pytest.raises(ValueError, match="robot id 5"):
        frame(np.zeros((2, 2)), np.array([0, 0]), b, c)


def test_write_video_gif_roundtrip(tmp_path):
    iio = pytest.importorskip("imageio.v3")
    pos, spc, b, c, sat = water_scene()
    frames = [frame(pos + 0.3 * k, spc, b, c, bounded=sat, step=k, size=(96, 80)) for k in range(3)]
    out = write_video(iter(frames), tmp_path / "movie.gif", fps=10)
    assert out.exists()
    back = iio.imread(out, index=None)
    assert back.shape[0] == 3
    assert back.shape[1:3] == (80, 96)
    assert not np.array_equal(back[0][..., :3], back[2][..., :3])
    # our few flat colours survive the GIF palette
    assert np.abs(back[1][..., :3].astype(int) - frames[1].astype(int)).max() <= 8


def test_write_video_rejects_bad_frames(tmp_path):
    pytest.importorskip("imageio")
    good = np.zeros((32, 32, 3), np.uint8)
    with pytest.raises(ValueError, match="uint8"):
        write_video([good.astype(np.float32)], tmp_path / "a.gif")
    with pytest.raises(ValueError, match="same size"):
        write_video([good, np.zeros((16, 32, 3), np.uint8)], tmp_path / "b.gif")
    assert not (tmp_path / "b.gif").exists()
    with pytest.raises(ValueError, match="no frames"):
        write_video([], tmp_path / "c.gif")
    with pytest.raises(ValueError, match="suffix"):
        write_video([good], tmp_path / "d.avi")


def test_viewer_frame_matches_render_frame():
    pos, spc, b, c, sat = water_scene()
    viewer = Viewer(W, RADII, NAMES, size=(200, 160))
    got = viewer.frame(pos, spc, b, c, sat, step=3, text="hi")
    want = render_frame(
        pos, spc, b, c, half_width=W, radii=RADII, bounded=sat, step=3, text="hi",
        size=(200, 160), species_names=NAMES,
    )  # fmt: skip
    assert np.array_equal(got, want)
    with pytest.raises(ValueError, match="species_names"):
        Viewer(W, RADII, NAMES[:2])


def test_viewer_human_mode_dummy_driver(monkeypatch):
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    pygame = pytest.importorskip("pygame")
    pos, spc, b, c, sat = water_scene()
    viewer = Viewer(W, RADII, NAMES, size=(120, 100))
    assert not viewer.is_open
    img = viewer.frame(pos, spc, b, c, sat, step=1)
    assert viewer.show(img) is True
    assert viewer.is_open
    shown = pygame.surfarray.array3d(pygame.display.get_surface()).swapaxes(0, 1)
    assert np.array_equal(shown, img)
    with pytest.raises(ValueError, match="expected"):
        viewer.show(np.zeros((10, 10, 3), np.uint8))
    viewer.close()
    viewer.close()
    assert not viewer.is_open


def test_viewer_human_mode_without_pygame(monkeypatch):
    import builtins

    real_import = builtins.__import__

    def no_pygame(name, *args, **kwargs):
        if name == "pygame" or name.startswith("pygame."):
            raise ImportError("No module named 'pygame'")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_pygame)
    viewer = Viewer(W, RADII, NAMES, size=(100, 100))
    with pytest.raises(ImportError, match=r"swarm_chem_env\[media\]"):
        viewer.show(np.zeros((100, 100, 3), np.uint8))


def test_plot_snapshot_draws_true_radii():
    pytest.importorskip("matplotlib")
    from matplotlib.figure import Figure

    pos, spc, b, c, sat = water_scene()
    fig = Figure(figsize=(3, 3))
    ax = fig.add_subplot()
    out = plot_snapshot(
        ax, pos, spc, b, c, half_width=W, radii=RADII, bounded=sat, title="water",
        species_names=NAMES,
    )  # fmt: skip
    assert out is ax
    assert ax.get_title() == "water"
    assert ax.get_xlim() == pytest.approx((-W - 0.1, W + 0.1))
    assert list(ax.get_xticks()) == [] and list(ax.get_yticks()) == []
    bonds, robots, dots = ax.collections
    assert len(bonds.get_segments()) == 2 * 20  # O-H1 (mutual) and O-H2 (directed), once each
    paths = robots.get_paths()
    assert len(paths) == len(pos)
    # circles are in data units (metres): each path's half extent is its species' radius
    half_extent = np.array([np.ptp(p.vertices[:, 0]) / 2 for p in paths])
    assert half_extent == pytest.approx(RADII[spc], rel=1e-3)
    centres = np.array([p.vertices.min(axis=0) + np.ptp(p.vertices, axis=0) / 2 for p in paths])
    assert centres == pytest.approx(pos, abs=1e-6)
    assert len(dots.get_paths()) == int(sat.sum())
    fig.canvas.draw()
    with pytest.raises(ValueError, match="positions"):
        plot_snapshot(ax, pos[:, :1], spc, b, c, half_width=W, radii=RADII)


def test_viewer_frame_from_state_duck_typed():
    from types import SimpleNamespace

    pos, spc, b, c, sat = water_scene()
    state = SimpleNamespace(
        positions=pos, velocities=np.ones_like(pos), species=spc, bonds=b, bond_counts=c,
        bounded=sat, step=9,
    )  # fmt: skip
    viewer = Viewer(W, RADII, NAMES, size=(200, 200))
    assert np.array_equal(viewer.frame_from_state(state), viewer.frame(pos, spc, b, c, sat, step=9))
    moving = viewer.frame_from_state(state, show_velocities=True)
    assert not np.array_equal(moving, viewer.frame_from_state(state))


# ---- animate ------------------------------------------------------------------------------------
def scene_snapshots(k: int):
    pos, spc, b, c, sat = water_scene()
    for t in range(k):
        yield Snapshot(pos + 0.3 * t, spc, b, c, sat, step=t, text=f"t {t}")


def test_animate_writes_gif_with_one_frame_per_input(tmp_path):
    iio = pytest.importorskip("imageio.v3")
    pulled = []

    def frames():
        for s in scene_snapshots(4):
            pulled.append(s.step)
            yield render_frame(*s[:4], half_width=W, radii=RADII, bounded=s.bounded, step=s.step,
                               size=(96, 80))  # fmt: skip

    out = animate(frames(), tmp_path / "a.gif", fps=10)
    assert out == tmp_path / "a.gif" and pulled == [0, 1, 2, 3]
    back = iio.imread(out, index=None)
    assert back.shape[:3] == (4, 80, 96)
    assert not np.array_equal(back[0][..., :3], back[3][..., :3])


def test_snapshot_frames_render_lazily_like_render_frame(tmp_path):
    iio = pytest.importorskip("imageio.v3")
    read = []

    def snapshots():
        for s in scene_snapshots(3):
            read.append(s.step)
            yield s

    frames = snapshot_frames(snapshots(), half_width=W, radii=RADII, species_names=NAMES,
                             size=(160, 120))  # fmt: skip
    assert read == []  # nothing is read before a frame is asked for
    first = next(frames)
    assert read == [0]
    s0 = next(scene_snapshots(1))
    want = render_frame(
        *s0[:4], half_width=W, radii=RADII, bounded=s0.bounded, step=0, text="t 0",
        size=(160, 120), species_names=NAMES,
    )  # fmt: skip
    assert np.array_equal(first, want)
    # tuples and mappings of the Snapshot fields work too; the rest of the stream goes to a gif
    rest = list(scene_snapshots(3))[1:]
    items = [tuple(rest[0]), rest[1]._asdict()]
    out = animate(
        snapshot_frames(items, half_width=W, radii=RADII, size=(160, 120)), tmp_path / "s.gif"
    )
    assert iio.imread(out, index=None).shape[:3] == (2, 120, 160)
    with pytest.raises(TypeError, match="Snapshot.from_state"):
        next(snapshot_frames([object()], half_width=W, radii=RADII))
    with pytest.raises(ValueError, match="species_names"):
        snapshot_frames([], half_width=W, radii=RADII, species_names=NAMES[:2])


def test_animate_checks_path_before_reading_frames(tmp_path):
    read = []

    def frames():
        read.append(1)
        yield np.zeros((32, 32, 3), np.uint8)

    with pytest.raises(ValueError, match="suffix"):
        animate(frames(), tmp_path / "a.avi")
    with pytest.raises(ValueError, match="fps"):
        animate(frames(), tmp_path / "a.gif", fps=0)
    assert read == []


def test_snapshot_from_state_copies_and_skips_velocities():
    from types import SimpleNamespace

    pos, spc, b, c, sat = water_scene()
    state = SimpleNamespace(
        positions=pos.copy(), velocities=np.ones_like(pos), species=spc, bonds=b, bond_counts=c,
        bounded=sat, step=9,
    )  # fmt: skip
    snap = Snapshot.from_state(state, text="hi")
    state.positions += 1.0  # the simulation steps on in place
    assert np.array_equal(snap.positions, pos)
    assert snap.step == 9 and snap.text == "hi" and snap.velocities is None
    assert np.array_equal(
        Snapshot.from_state(state, show_velocities=True).velocities, state.velocities
    )
    viewer = Viewer(W, RADII, NAMES, size=(200, 200))
    (got,) = snapshot_frames(
        [snap], half_width=W, radii=RADII, species_names=NAMES, size=(200, 200)
    )
    assert np.array_equal(got, viewer.frame(pos, spc, b, c, sat, step=9, text="hi"))


def test_write_video_without_imageio_names_the_install(monkeypatch, tmp_path):
    import builtins

    real_import = builtins.__import__

    def no_imageio(name, *args, **kwargs):
        if name == "imageio" or name.startswith("imageio."):
            raise ImportError("No module named 'imageio'")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_imageio)
    with pytest.raises(ImportError, match=r"pip install imageio.*swarm_chem_env\[media\]"):
        animate([np.zeros((32, 32, 3), np.uint8)], tmp_path / "a.gif")
    assert not (tmp_path / "a.gif").exists()


def test_viewer_without_pygame_names_the_installs(monkeypatch):
    import builtins

    real_import = builtins.__import__

    def no_pygame(name, *args, **kwargs):
        if name == "pygame" or name.startswith("pygame."):
            raise ImportError("No module named 'pygame'")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_pygame)
    viewer = Viewer(W, RADII, NAMES, size=(100, 100))
    with pytest.raises(ImportError) as err:
        viewer.show(np.zeros((100, 100, 3), np.uint8))
    assert "pip install pygame" in str(err.value)
    assert 'pip install -e ".[media]"' in str(err.value)
    assert not viewer.is_open


def test_render_package_imports_no_rl_stack_and_media_lazily():
    import ast
    from pathlib import Path

    import swarm_chem_env.render as pkg

    modules = sorted(Path(pkg.__file__).parent.glob("*.py"))
    assert {m.stem for m in modules} >= {
        "__init__", "font", "raster", "window", "video", "figures", "animate",
    }  # fmt: skip
    for path in modules:
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                names = [node.module or ""]
            else:
                continue
            roots = {n.split(".")[0] for n in names}
            assert not roots & {"gymnasium", "pettingzoo"}, (path.name, names)
            if node in tree.body:  # module level: the optional media packages stay lazy
                assert not roots & {"pygame", "imageio", "imageio_ffmpeg", "matplotlib"}, (
                    path.name, names,
                )  # fmt: skip


# ---- text ----------------------------------------------------------------------------------------


@pytest.fixture
def bitmap_font(monkeypatch):
    """Text drawn with the fallback 5x7 bitmap font (as without Pillow or the font file)."""
    from swarm_chem_env.render import font

    font._text_mask.cache_clear()
    monkeypatch.setattr(font, "_truetype", lambda: None)
    yield font
    font._text_mask.cache_clear()


def test_blit_text_keeps_the_grid_and_the_case():
    from swarm_chem_env.render.font import GLYPH_ADVANCE, _text_mask, blit_text, font_name

    assert font_name() == "DejaVu Sans Mono"  # matplotlib (a dependency) ships it
    blank = np.full((40, 130, 3), 255, np.uint8)
    img = blank.copy()
    end = blit_text(img, "Step gj", 10, 4, (30, 70, 150))
    assert end == 4 + 7 * GLYPH_ADVANCE
    assert_text_drawn(blank, img, 10, 4, 7, (30, 70, 150))
    # the characters that do not fit whole are left out; nothing fits: col comes back
    cut = blank.copy()
    assert blit_text(cut, "abcdefghijklmn", 0, 100, (0, 0, 0)) == 100 + 2 * GLYPH_ADVANCE
    assert blit_text(cut, "abc", 0, 125, (0, 0, 0)) == 125
    assert blit_text(cut, "abc", 50, 0, (0, 0, 0)) == 0
    # lower and upper case as given
    lower, upper = blank.copy(), blank.copy()
    blit_text(lower, "abc", 10, 4, (0, 0, 0))
    blit_text(upper, "ABC", 10, 4, (0, 0, 0))
    assert not np.array_equal(lower, upper)
    # a text's mask is cached and read-only
    assert _text_mask("Step gj", 15) is _text_mask("Step gj", 15)
    assert not _text_mask("Step gj", 15).flags.writeable
    # the text is blended onto what is there: over a dark band it stays within that band
    dark = np.full((40, 130, 3), 40, np.uint8)
    on_dark = dark.copy()
    blit_text(on_dark, "Hi", 10, 4, (255, 255, 0))
    assert_text_drawn(dark, on_dark, 10, 4, 2, (255, 255, 0), bg=(40, 40, 40))


def test_the_bitmap_font_is_the_fallback(bitmap_font):
    assert bitmap_font.font_name() == "bitmap 5x7"
    blank = np.full((40, 130, 3), 255, np.uint8)
    img = blank.copy()
    assert bitmap_font.blit_text(img, "Step 42", 10, 4, TEXT_COLOR) == 4 + 7 * 12
    changed = np.any(img != blank, axis=-1)
    assert np.all(img[changed] == TEXT_COLOR)  # solid 2x2 blocks, no blending
    rr, cc = np.nonzero(changed)
    assert rr.min() >= 10 and rr.max() < 10 + 14 and cc.min() >= 4 and cc.max() < 4 + 84
    lower, upper = blank.copy(), blank.copy()
    bitmap_font.blit_text(lower, "abc", 0, 0, TEXT_COLOR)
    bitmap_font.blit_text(upper, "ABC", 0, 0, TEXT_COLOR)
    assert np.array_equal(lower, upper)  # capital shapes for both cases
    # frames still draw
    pos, spc, b, c, sat = water_scene()
    plain = frame(pos, spc, b, c, bounded=sat)
    assert_text_drawn(plain, frame(pos, spc, b, c, bounded=sat, step=7), 5, 6, 6, TEXT_COLOR)


# ---- the scene -----------------------------------------------------------------------------------


def test_scene_from_config_holds_the_fixed_parts():
    from swarm_chem_env import load_config
    from swarm_chem_env.render.raster import FrameLayout
    from swarm_chem_env.render.scene import Scene

    cfg = load_config("water")
    scene = Scene.from_config(cfg)
    assert scene.half_width == cfg.world.half_width
    assert scene.radii.tolist() == list(cfg.radii) and not scene.radii.flags.writeable
    assert scene.names == cfg.species_names and scene.symbols == cfg.symbols
    assert scene.colors.tolist() == [list(c) for c in species_colors(cfg.n_species)]
    assert scene.walls is None  # a square arena
    assert len(scene.wall_polygons()) == 1
    layout = FrameLayout(scene.half_width, (600, 600))
    assert np.array_equal(scene.radius_px(layout), np.maximum(scene.radii * layout.scale, 1.5))
    assert Scene.from_config(cfg, legend=False).names is None
    with pytest.raises(ValueError, match="species_names"):
        Scene.from_arrays(W, RADII, NAMES[:2])
    # the scene draws what render_frame draws
    pos, spc, b, c, sat = water_scene()
    s4 = Scene.from_arrays(W, RADII, NAMES)
    assert np.array_equal(
        s4.frame(pos, spc, b, c, sat, step=3, text="x", size=(200, 180)),
        frame(pos, spc, b, c, bounded=sat, step=3, text="x", size=(200, 180),
              species_names=NAMES),
    )  # fmt: skip


def test_one_wall_rule_polygons_replace_the_square():
    from swarm_chem_env.render.scene import Scene

    pytest.importorskip("matplotlib")
    from swarm_chem_env.play.draw import ArenaRenderer
    from swarm_chem_env.render.figures import new_figure

    pos, spc, b, c, sat = water_scene()
    poly = ((-4.0, -4.0), (4.0, -4.0), (0.0, 4.5))
    want = frame(pos, spc, b, c, bounded=sat, step=1, size=(300, 260), species_names=NAMES,
                 walls=[poly])  # fmt: skip
    square = frame(pos, spc, b, c, bounded=sat, step=1, size=(300, 260), species_names=NAMES)
    out = np.zeros_like(want)
    ArenaRenderer(W, RADII, NAMES, (poly,)).draw(out, pos, spc, b, c, sat, line="step 1")
    assert np.array_equal(out, want) and not np.array_equal(out, square)
    ArenaRenderer(W, RADII, NAMES, ()).draw(out, pos, spc, b, c, sat, line="step 1")
    assert np.array_equal(out, square)
    scene = Scene.from_arrays(W, RADII, NAMES, walls=[poly])
    arena = ArenaRenderer.from_scene(scene)
    arena.draw(out, pos, spc, b, c, sat, line="step 1")
    assert np.array_equal(out, want)
    assert np.array_equal(Viewer(W, RADII, NAMES, (300, 260), walls=[poly]).frame(
        pos, spc, b, c, sat, step=1), want)
    ax = new_figure((3, 3)).add_subplot()
    plot_snapshot(ax, pos, spc, b, c, half_width=W, radii=RADII, walls=[poly])
    assert [p.get_xy().shape[0] for p in ax.patches] == [4]  # one triangle (closed), no square


def test_a_built_scene_feeds_the_viewer_and_the_snapshot_frames():
    from swarm_chem_env.render.scene import Scene

    pos, spc, b, c, sat = water_scene()
    scene = Scene.from_arrays(W, RADII, NAMES)
    want = frame(pos, spc, b, c, bounded=sat, step=2, size=(200, 160), species_names=NAMES)
    viewer = Viewer.from_scene(scene, (200, 160))
    assert np.array_equal(viewer.frame(pos, spc, b, c, sat, step=2), want)
    got = next(snapshot_frames([Snapshot(pos, spc, b, c, sat, step=2)], scene=scene,
                               size=(200, 160)))  # fmt: skip
    assert np.array_equal(got, want)
    with pytest.raises(ValueError, match="either scene"):
        snapshot_frames([], scene=scene, radii=RADII)
    with pytest.raises(ValueError, match="half_width and radii"):
        snapshot_frames([])
