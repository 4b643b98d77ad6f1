"""Frames per second of ``swarm-chem play``, headless, on one core.

The app (:class:`swarm_chem_env.play.App`) runs the water preset (180 robots) at ``--speed``
simulation steps per frame (default 10) and draws every frame at the default window size
(960x640: the arena rasterised at 600x640 plus the side panel), with no window: each frame is
``tick()`` (the steps) + ``frame()`` (``render_frame``, the anchor/drag overlays, the panel lines
that changed). Two phases: early (from iteration 0, robots spread out) and settled (after
``--settle`` steps, molecules formed: more bonds to draw, larger neighbourhoods). Each figure is
the best of ``--repeats`` timed blocks of ``--frames`` frames (the machine is shared; the best is
the least disturbed); the split into simulation and drawing comes from the same blocks. A third
row (``+blit``) repeats the settled phase with the window loop's blit of each frame to a display
surface (``pygame.image.frombuffer`` + ``blit`` + ``flip``, SDL's dummy driver unless
``SDL_VIDEODRIVER`` says otherwise).

One core: numba runs single-threaded (``NUMBA_NUM_THREADS=1``) and, where the OS allows, the
process is pinned to one CPU. The goal is >= 30 fps.

    python benchmarks/bench_play.py              # table
    python benchmarks/bench_play.py --json       # table, then one JSON object as last line
"""

from __future__ import annotations

import os

os.environ["NUMBA_NUM_THREADS"] = "1"  # before numba is imported: single-thread figures
os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402

from swarm_chem_env.play import App  # noqa: E402

GOAL_FPS = 30.0


def pin_one_core() -> int | None:
    """Pin this process to one CPU (the first it may use); the CPU, or None if not possible."""
    if not hasattr(os, "sched_setaffinity"):
        return None
    cpu = min(os.sched_getaffinity(0))
    os.sched_setaffinity(0, {cpu})
    return cpu


def timed_block(app: App, frames: int, screen=None) -> tuple[float, float, float]:
    """(wall, simulation, drawing) seconds of ``frames`` frames (drawing includes the blit to
    ``screen`` when given, as the window loop does it)."""
    pg = app.pg
    sim_t = draw_t = 0.0
    t0 = time.perf_counter()
    for _ in range(frames):
        a = time.perf_counter()
        app.tick()
        b = time.perf_counter()
        frame = app.frame()
        if screen is not None:
            screen.blit(pg.image.frombuffer(frame, app.size, "RGB"), (0, 0))
            pg.display.flip()
        c = time.perf_counter()
        sim_t += b - a
        draw_t += c - b
    return time.perf_counter() - t0, sim_t, draw_t


def measure(app: App, frames: int, repeats: int, screen=None) -> dict:
    best = min((timed_block(app, frames, screen) for _ in range(repeats)),
               key=lambda r: r[0])
    wall, sim_t, draw_t = best
    return {"fps": frames / wall, "ms_per_frame": 1e3 * wall / frames,
            "sim_ms_per_frame": 1e3 * sim_t / frames, "draw_ms_per_frame": 1e3 * draw_t / frames,
            "steps_per_s": frames * app.speed / wall}


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--preset", default="water")
    p.add_argument("--speed", type=int, default=10, help="steps per frame (default 10)")
    p.add_argument("--frames", type=int, default=150, help="frames per timed block")
    p.add_argument("--repeats", type=int, default=3, help="timed blocks; the best is kept")
    p.add_argument("--settle", type=int, default=3000, help="steps before the settled phase")
    p.add_argument("--size", default="960x640", help="frame size WxH (default 960x640)")
    p.add_argument("--json", action="store_true", help="print one JSON object as last line")
    args = p.parse_args(argv)
    size = tuple(int(s) for s in args.size.lower().split("x"))
    cpu = pin_one_core()
    app = App(args.preset, seed=1, speed=args.speed, size=size, background=False)
    app.paused = True
    for _ in range(5):  # compile / warm the caches without moving the swarm
        app.sim.step()
        app.frame()
    app.sim.reset(1)
    app.paused = False
    early = measure(app, args.frames, args.repeats)
    app.sim.run(args.settle)
    settled = measure(app, args.frames, args.repeats)
    pg = app.pg
    pg.display.init()  # the window loop's blit, on SDL's dummy video driver (no real window)
    screen = pg.display.set_mode(app.size)
    blit = measure(app, args.frames, args.repeats, screen)
    pg.display.quit()
    n = app.sim.n
    print(f"swarm-chem play, {args.preset} ({n} robots), {args.speed} steps/frame, "
          f"{size[0]}x{size[1]}, one core (cpu {cpu}), best of {args.repeats} x "
          f"{args.frames} frames")
    print(f"{'phase':<10}{'fps':>8}{'ms/frame':>10}{'sim ms':>9}{'draw ms':>9}{'steps/s':>10}")
    for name, r in (("early", early), ("settled", settled), ("+blit", blit)):
        print(f"{name:<10}{r['fps']:>8.1f}{r['ms_per_frame']:>10.2f}"
              f"{r['sim_ms_per_frame']:>9.2f}{r['draw_ms_per_frame']:>9.2f}"
              f"{r['steps_per_s']:>10.0f}")
    worst = min(early["fps"], settled["fps"])
    print(f"goal >= {GOAL_FPS:.0f} fps: {'met' if worst >= GOAL_FPS else 'NOT met'} "
          f"(slowest phase {worst:.1f} fps)")
    out = {"preset": args.preset, "robots": n, "speed": args.speed, "size": list(size),
           "cpu": cpu, "frames": args.frames, "repeats": args.repeats, "settle": args.settle,
           "early": early, "settled": settled, "settled_blit": blit,
           "video_driver": os.environ.get("SDL_VIDEODRIVER"), "fps": worst, "goal_fps": GOAL_FPS,
           "goal_met": worst >= GOAL_FPS}
    if args.json:
        print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
