"""The side panel's lines, built from a :class:`~.session.Session`.

:func:`panel_lines` is what the panel shows for the session now: the status (preset, seed, robots,
frame rate, the message), the census, the metrics, the bond-rule matrix with the selection
highlighted, and the target (what is being typed, the request's progress or result, a running
schedule's phase, the score).
:class:`~.draw.Panel` draws them (only the lines that changed).
"""

from __future__ import annotations

import math

from .bridge_demand import BridgeScore
from .draw import BOUND_MARK, CELL_MARK, DIM, FG, GOOD, HEAD, ROW_MARK, WARN, Line

__all__ = ["PANEL_CHARS", "PANEL_W", "panel_lines", "rules_lines", "target_lines", "wrap"]

#: the side panel's width in pixels (the window gives it half its width when narrower than 2x)
PANEL_W = 360
#: characters on one panel line
PANEL_CHARS = (PANEL_W - 16) // 12


def wrap(text: str, width: int = PANEL_CHARS, limit: int = 3) -> list[str]:
    """``text`` in lines of at most ``width`` characters (long words cut), the first ``limit``."""
    words, out, cur = text.split(), [], ""
    for w in words:
        while len(w) > width:
            if cur:
                out.append(cur)
                cur = ""
            out.append(w[:width])
            w = w[width:]
        if not cur:
            cur = w
        elif len(cur) + 1 + len(w) <= width:
            cur += " " + w
        else:
            out.append(cur)
            cur = w
    if cur:
        out.append(cur)
    return out[:limit]


def panel_lines(session, fps: str = "-", typing: str | None = None) -> list[Line]:
    """The side panel's lines for ``session`` now; ``fps`` is the frame rate's text, ``typing``
    the target being typed (None: not typing)."""
    sim, st, c = session.sim, session.sim.state, session.sim.config
    lines = [Line("SWARM-CHEM PLAY", HEAD),
             Line(f"{c.name[:16]}  seed {st.seed}"[:PANEL_CHARS]),
             Line(f"robots {st.n}  fps {fps}")]
    msg = session.message_line
    if msg is not None:
        lines += [Line(t, msg[1]) for t in wrap(msg[0], limit=2)]
    else:
        lines.append(Line("? keys", DIM))
    lines += [Line(), Line("CENSUS", HEAD)]
    lines += _census_lines(sim.census())
    lines += _metrics_lines(session.last_metrics)
    lines += [Line(), Line("BOND RULES  (row > column)", HEAD)]
    lines += rules_lines(session)
    lines.append(Line())
    lines += target_lines(session, typing)
    return lines


def _census_lines(census: dict[str, int]) -> list[Line]:
    out = []
    items = sorted(census.items(), key=lambda kv: (-kv[1], kv[0]))
    for f, n in items[:5]:
        out.append(Line(f"{f[:18]:<18}{n:>6}"))
    if len(items) > 5:
        rest = sum(n for _, n in items[5:])
        out.append(Line(f"+{len(items) - 5} more{rest:>{PANEL_CHARS - 12}}", DIM))
    if not items:
        out.append(Line("no molecules yet", DIM))
    return out


def _metrics_lines(m) -> list[Line]:
    out = [Line(f"molecules {m.molecules}  remaining {m.remaining_bonds}"),
           Line(f"velocity error {m.velocity_error:.3f}")]
    if "connected" in m.extra:
        conn = "yes" if m.extra["connected"] else "no"
        out.append(Line(f"bridge {conn}  chain {m.extra.get('chain_length', 0)}",
                        GOOD if m.extra["connected"] else FG))
    return out


def rules_lines(session) -> list[Line]:
    """The bond-rule matrix (capacities row > column, then the bound), the selected row and the
    partner's cell marked."""
    c = session.sim.config
    cons = session.sim.bond_constraints
    orb, bound = cons.orbitals, cons.bound
    syms = c.symbols
    S = c.n_species
    out = [Line("    " + "".join(f"{s[:2]:>3}" for s in syms) + " | B", DIM)]
    for i in range(S):
        text = (f"{i + 1 if i < 9 else ' '} {syms[i][:2]:<2}"
                + "".join(f"{int(v):>3}" for v in orb[i]) + f" |{int(bound[i]):>2}")
        fg = FG if c.species[i].count > 0 else DIM
        if i == session.selected:
            p = 4 + 3 * session.partner
            b0 = 4 + 3 * S + 2
            out.append(Line(text, fg, ROW_MARK, ((p + 1, p + 3, CELL_MARK),
                                                 (b0, b0 + 2, BOUND_MARK))))
        else:
            out.append(Line(text, fg))
    names = c.species_names
    out.append(Line(f"sel {names[session.selected][:9]} > {names[session.partner][:9]}", DIM))
    return out


def _constraint_text(config, names, bound, orbitals) -> list[str]:
    syms = dict(zip(config.species_names, config.symbols, strict=True))
    out = []
    for a, n in enumerate(names):
        caps = " ".join(f"{syms[m][:2]}{int(orbitals[a][k])}" for k, m in enumerate(names))
        out.append(f" {syms[n][:2]}: B{int(bound[a])}  {caps}")
    return out


def target_lines(session, typing: str | None = None) -> list[Line]:
    """The TARGET block: what is typed, or the target, its request and its score."""
    out = [Line("TARGET  (t to type)", HEAD)]
    if typing is not None:
        out.append(Line(f"> {typing[-(PANEL_CHARS - 3):]}_", FG, ROW_MARK))
        out.append(Line("Enter asks, Esc cancels", DIM))
        return out
    if session.target is None:
        out.append(Line("none: t, then H2O, ring:6", DIM))
        return out
    out.append(Line(session.target.spec[:PANEL_CHARS]))
    sch = session.schedule
    if sch is not None:
        phase, _, rest = sch.status(session.sim.state.step).partition(", ")
        out.append(Line(f"schedule: {phase}"[:PANEL_CHARS], GOOD))
        out.append(Line(rest[:PANEL_CHARS], DIM))
    if session.job is not None:
        out += _job_lines(session.job, session.sim.config)
    sc = session.target_score
    if isinstance(sc, BridgeScore):
        out.append(Line("designed rules live", DIM))
        out.append(Line(f"now {'connected' if sc.connected else 'reach'} "
                        f"{sc.graded:.2f} chain {sc.chain}",
                        GOOD if sc.connected else HEAD))
    elif sc is not None:
        out.append(Line(f"now graded {sc.graded:.2f} exact {sc.exact:.2f}", HEAD))
    return out


def _job_lines(job, config) -> list[Line]:
    """A request's lines: its progress and best so far, its result, or why it failed."""
    names = job.names
    out = []
    if job.state == "running":
        out.append(Line(f"{job.method} {job.done}/{job.budget}  {job.wall_time:.0f}s"))
        best = job.best
        if best is not None:
            out.append(Line(f"best so far {best.graded:.2f}", DIM))
            if names is not None:
                out += [Line(t, DIM) for t in _constraint_text(config, names, best.bound,
                                                               best.orbitals)]
    elif job.state == "done":
        res = job._result
        est = job.score
        head = f"{job.method} done {job.wall_time:.0f}s"
        if est is not None and not math.isnan(est[0]):
            head += f"  est {est[0]:.2f}"
        out.append(Line(head, GOOD))
        out += [Line(t) for t in _constraint_text(config, names, res.best_bound,
                                                  res.best_orbitals)]
    elif job.state == "failed":
        out += [Line(t, WARN) for t in wrap(f"failed: {job.error}")]
    else:
        out.append(Line(job.state, DIM))
    return out
