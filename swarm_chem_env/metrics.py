"""Swarm metrics of Rezeck & Chaimowicz, computed exactly as the authors' code computes them.

The paper (Section "Experiments and Results", subsection "Diversity of patterns", and the caption
of its analysis figure) evaluates every run with three per-iteration metrics: "the average
velocity error for each group of robots, the number of remaining bonds, and molecules formed by
the swarm", where "a molecule [is] a group of robots that bonds together and has no remaining
bonds". The paper gives no formulas; this module follows what the authors' code does, as written
down in spec §4 (``reference-model.md``, "Metric definitions"):

1. **Average velocity error** (``consensus_metric``). For robot i let G_i = [i] + every id in i's
   bond lists (all partner types, in list order). With the mean velocity v̄_i over G_i,
   e_i = (1/|G_i|) Σ_{k∈G_i} ‖v_k − v̄_i‖ (Euclidean norms), and the metric is (1/n) Σ_i e_i over
   **all** robots. An unbonded robot has G_i = [i], hence e_i = 0, but it still counts in n.
   It measures deviation from the *local bond-group* mean, not from a species mean.
2. **Remaining bonds** (``miss_bounding_metric``): Σ_i (bound_i − |B_i|), counted per robot.
3. **Number of molecules** (``number_of_molecules_metric``): repeatedly take the lowest-id
   unvisited robot and grow a set by following **outgoing** bond lists only, adding robots not
   yet visited. The visited set is global, so a later start that reaches a robot visited by an
   earlier start neither adds it nor merges with that earlier set. A set counts as one molecule
   iff every member is ``bounded`` (saturated).

Directed-bond subtleties. The bond rule (spec §2.3) builds each robot's lists independently, so
bonds are directed: i may list j while j does not list i. The metrics take the lists as they
are:

- A bond that should be mutual but is missing on both sides counts **twice** in remaining bonds
  (once per robot); a one-sided bond i → j leaves j's slot open and counts once.
- The molecule traversal follows directed edges, so the groups are not the connected components
  of the undirected bond graph. A saturated robot whose outgoing partners were all visited by
  earlier starts forms a singleton group that *counts as a molecule* (a robot with no bonds at
  all is never saturated, because bound >= 1). At iteration 0 every neighbour "has room"
  (all previous partitions are empty), so many one-sided H→H and H→O bonds saturate their
  owners. That is why water reports about 70 "molecules" at iteration 0 (spec §4 quotes 72,
  §6 a 4-seed mean of 67.5), more than its maximum of 60; the count collapses at iteration 1.
- For the (essentially mutual) bonds of a settled state, the count equals the number of
  connected components of the bond graph whose members are all saturated.

Public API:

- :func:`swarm_metrics` -> ``(velocity_error, remaining_bonds, molecules)``, one compiled pass.
- :func:`molecule_labels` -> each robot's group from the same traversal, plus which groups count.
- :func:`census` -> saturated molecules counted per formula (Hill order), via :func:`formula`;
  its compiled core :func:`molecule_codes` counts integer-coded compositions.
- :func:`saturation_by_species`, :func:`bond_graph_is_mutual`: diagnostics.

**The metrics table.** :data:`METRICS` declares the per-iteration columns once — name, dtype,
format, label, one-line meaning — and every user loops over it: the simulator's per-iteration
array, the CLI's CSV and JSON, the sweep store, the report's table and figure panels and the
env's infos. :func:`register_metric` adds a column (e.g. a design target's score) computed from
the simulator after every step; that one call is the whole change.

The wrappers validate their inputs (the layout of :class:`~swarm_chem_env.state.SwarmState`:
bonds ``(n, S, M)`` padded with -1, bond_counts ``(n, S)``, bounded ``(n,)`` bool, bound
``(n,)``, velocities ``(n, 2)`` or ``(n, 3)``)
and raise one ``ValueError`` saying what was expected, what was found and how to fix it. The
``*_kernel`` functions skip validation; callers in a hot loop may use them with contiguous
arrays of the exact dtypes (float64 velocities, int32 bonds/bond_counts/bound, bool bounded).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass

import numba
import numpy as np

from ._checks import check_bond_lists, check_per_robot
from .chemistry import formula

__all__ = [
    "METRICS",
    "MetricColumn",
    "MetricTable",
    "register_metric",
    "unregister_metric",
    "bond_graph_is_mutual",
    "census",
    "census_codes_fit",
    "metrics_csv",
    "code_formula",
    "formula",
    "group_compositions",
    "molecule_labels",
    "molecule_labels_kernel",
    "molecule_codes",
    "saturation_by_species",
    "swarm_metrics",
    "swarm_metrics_kernel",
    "tally_codes",
]


# --------------------------------------------------------------------------------------------
# The metrics table: every per-iteration column, declared once
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class MetricColumn:
    """One per-iteration metric.

    ``dtype`` is ``"int"`` or ``"float"``; ``fmt`` a format spec for tables (``".2f"``);
    ``label`` the axis/table label; ``doc`` its one-line meaning. ``compute(sim) -> number``
    evaluates an added metric on the simulator after each step; the built-in columns have none
    (one compiled pass computes them). With ``shared=True`` it is called ``compute(sim, cache)``,
    ``cache`` a dict made fresh for each iteration's metrics and handed to every such column, so
    that columns built on one quantity compute it once (the bridge's two columns share the
    anchor path). ``paper`` marks the paper's three metrics, the ones its table and Fig. 4
    report.
    """

    name: str
    dtype: str
    fmt: str
    label: str
    doc: str
    compute: Callable | None = None
    paper: bool = False
    applies: Callable | None = None  # applies(config) -> bool; None: every swarm
    builtin: bool = False
    shared: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.isidentifier():
            raise ValueError(f"metric name: expected an identifier, found {self.name!r}")
        if self.dtype not in ("int", "float"):
            raise ValueError(f"metric {self.name!r}: dtype expected 'int' or 'float', found "
                             f"{self.dtype!r}")
        try:
            format(1.5 if self.dtype == "float" else 1, self.fmt)
        except (ValueError, TypeError):
            raise ValueError(f"metric {self.name!r}: fmt {self.fmt!r} is not a format spec for "
                             f"a {self.dtype}, e.g. '.3f' or 'd'") from None
        if self.compute is not None and not callable(self.compute):
            raise ValueError(f"metric {self.name!r}: compute expected a callable(sim) -> "
                             f"number, found {self.compute!r}")

    def evaluate(self, sim, cache: dict):
        """This column's value on the simulator's current state, as its Python type; ``cache``:
        the iteration's shared dict (see the class docstring)."""
        value = self.compute(sim, cache) if self.shared else self.compute(sim)
        return self.cast(value)

    def cast(self, value):
        """``value`` as this column's Python type."""
        return int(value) if self.dtype == "int" else float(value)

    def format(self, value) -> str:
        return format(self.cast(value), self.fmt)


class MetricTable:
    """The ordered metric columns (``iteration`` first); iterate, index by name, or
    :meth:`register` more."""

    def __init__(self, columns: Sequence[MetricColumn]):
        self._cols: dict[str, MetricColumn] = {}
        for c in columns:
            self.register(c)

    def register(self, column: MetricColumn) -> MetricColumn:
        if not isinstance(column, MetricColumn):
            raise TypeError(f"register: expected a MetricColumn, found {column!r}")
        if column.name in self._cols:
            raise ValueError(f"metric {column.name!r} is already registered; unregister it "
                             "first or choose another name")
        self._cols[column.name] = column
        return column

    def unregister(self, name: str) -> None:
        col = self._cols.get(name)
        if col is None:
            raise KeyError(f"no metric {name!r}; metrics are {self.names}")
        if col.compute is None or col.builtin:
            raise ValueError(f"metric {name!r} is built in and cannot be removed")
        del self._cols[name]

    def __iter__(self) -> Iterator[MetricColumn]:
        return iter(tuple(self._cols.values()))

    def __len__(self) -> int:
        return len(self._cols)

    def __getitem__(self, name: str) -> MetricColumn:
        try:
            return self._cols[name]
        except KeyError:
            raise KeyError(f"no metric {name!r}; metrics are {self.names}") from None

    def __contains__(self, name) -> bool:
        return name in self._cols

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self._cols)

    @property
    def paper(self) -> tuple[MetricColumn, ...]:
        """The paper's three metrics, in table order."""
        return tuple(c for c in self._cols.values() if c.paper)

    @property
    def extra(self) -> tuple[MetricColumn, ...]:
        """The registered (computed, not built-in) columns."""
        return tuple(c for c in self._cols.values() if c.compute is not None and not c.builtin)

    def for_config(self, config, extra: Sequence[MetricColumn] | None = None
                   ) -> tuple[MetricColumn, ...]:
        """The columns that apply to a swarm (a config, or anything ``load_config`` takes; the
        bridge metrics need two anchors). ``extra``: the added columns to use instead of the
        ones registered in this process (the built-in columns always come first); each is
        checked to be a :class:`MetricColumn` with a new name."""
        from .configs import SwarmConfig, load_config

        if not isinstance(config, SwarmConfig):
            config = load_config(config)
        cols = self._cols.values() if extra is None else \
            [c for c in self._cols.values() if c.compute is None or c.builtin] + \
            _checked_extra(extra, self._cols)
        return tuple(c for c in cols if c.applies is None or c.applies(config))

    def row_dict(self, row, columns=None) -> dict:
        """One row of a metrics array as ``{name: value}`` with each column's type; ``columns``:
        the row's column names (default: every column of the table)."""
        cols = self if columns is None else [self[c] for c in columns]
        return {c.name: c.cast(v) for c, v in zip(cols, row, strict=False)}


def _checked_extra(extra, table: dict) -> list[MetricColumn]:
    """``extra`` added columns as a list, or one clear error."""
    out, seen = [], set()
    for c in extra:
        if not isinstance(c, MetricColumn) or c.compute is None:
            raise TypeError(f"metrics: expected MetricColumn values with a compute, found {c!r}; "
                            "fix: build them with MetricColumn(..., compute=f)")
        builtin = table.get(c.name)
        if c.name in seen or (builtin is not None and (builtin.compute is None or
                                                       builtin.builtin)):
            raise ValueError(f"metrics: the column name {c.name!r} is taken (built in or given "
                             "twice); fix: choose another name")
        seen.add(c.name)
        out.append(c)
    return out


METRICS = MetricTable([
    MetricColumn("iteration", "int", "d", "iteration",
                 "index of the iteration just run (0 for the first)"),
    MetricColumn("velocity_error", "float", ".2f", "velocity error (m/s)",
                 "mean over robots of the spread of velocities within each robot's bond group "
                 "(spec §4.1)", paper=True),
    MetricColumn("remaining_bonds", "int", ".2f", "remaining bonds",
                 "Σ over robots of bound − bonds held (spec §4.2)", paper=True),
    MetricColumn("molecules", "int", ".2f", "molecules",
                 "bond groups of the directed traversal whose robots are all saturated "
                 "(spec §4.3)", paper=True),
])


def _two_anchors(config) -> bool:
    return sum(s.count for s in config.species if s.anchor) >= 2


def _anchor_path(sim, cache: dict) -> int:
    """The anchor path length of the current state, computed once per iteration's metrics (kept
    in that iteration's ``cache``) for both bridge columns."""
    if "anchor_path" not in cache:
        st = sim.state
        a = sim.anchor_ids
        cache["anchor_path"] = int(anchor_path_kernel(st.bonds, st.bond_counts, a[0], a[1]))
    return cache["anchor_path"]


def _chain_length(sim, cache: dict) -> int:
    return max(0, _anchor_path(sim, cache))


def _connected(sim, cache: dict) -> int:
    return int(_anchor_path(sim, cache) >= 0)


METRICS.register(MetricColumn(
    "connected", "int", ".2f", "anchors connected",
    "1 if a path of mutual bonds links anchor 0 and anchor 1 (the bridge), else 0",
    compute=_connected, applies=_two_anchors, builtin=True, shared=True))
METRICS.register(MetricColumn(
    "chain_length", "int", ".2f", "chain length",
    "robots on the shortest mutual-bond path between anchors 0 and 1, anchors excluded "
    "(0 when not connected)", compute=_chain_length, applies=_two_anchors, builtin=True,
    shared=True))


def register_metric(name: str, compute: Callable, *, dtype: str = "float", fmt: str = ".3f",
                    label: str | None = None, doc: str = "",
                    applies: Callable | None = None, shared: bool = False) -> MetricColumn:
    """Add a per-iteration metric ``compute(sim) -> number`` to :data:`METRICS` (evaluated after
    every step of every simulator it ``applies`` to — default all — and carried by every
    consumer of the table). ``shared=True``: it is called ``compute(sim, cache)`` with the
    iteration's dict shared by such columns (see :class:`MetricColumn`)."""
    return METRICS.register(MetricColumn(name, dtype, fmt, label or name.replace("_", " "), doc,
                                         compute, applies=applies, shared=shared))


def unregister_metric(name: str) -> None:
    """Remove a metric added by :func:`register_metric`."""
    METRICS.unregister(name)


# --------------------------------------------------------------------------------------------
# Compiled kernels (no validation: exact dtypes, C-contiguous)
# --------------------------------------------------------------------------------------------


@numba.njit(cache=True)
def mutual_bond(bonds, bond_counts, u, v):
    """Whether robot ``v`` lists ``u`` among its partners (so that u → v, as listed by u, is a
    mutual bond)."""
    for k in range(bonds.shape[1]):
        for m in range(bond_counts[v, k]):
            if bonds[v, k, m] == u:
                return True
    return False


@numba.njit(cache=True)
def anchor_path_kernel(bonds, bond_counts, a, b):
    """The number of robots strictly between ``a`` and ``b`` on the shortest path of mutual bonds
    (i–j iff i lists j and j lists i), breadth first; −1 if there is no such path."""
    n = bonds.shape[0]
    S = bonds.shape[1]
    dist = np.full(n, -1, np.int64)
    queue = np.empty(n, np.int64)
    dist[a] = 0
    queue[0] = a
    head = 0
    tail = 1
    while head < tail:
        u = queue[head]
        head += 1
        if u == b:
            return dist[u] - 1
        for k in range(S):
            for m in range(bond_counts[u, k]):
                v = bonds[u, k, m]
                if dist[v] >= 0:
                    continue
                if mutual_bond(bonds, bond_counts, u, v):
                    dist[v] = dist[u] + 1
                    queue[tail] = v
                    tail += 1
    return -1


@numba.njit(cache=True)
def _traverse(bonds, bond_counts, bounded, labels, is_molecule, stack):
    """Directed, globally-visited traversal of spec §4.3; fills ``labels``/``is_molecule``.

    ``labels`` must be pre-filled with -1 (= unvisited). Returns the number of groups; group g's
    flag is ``is_molecule[g]``. Each robot is pushed at most once, so the cost is O(n * S * M).
    """
    n = bonds.shape[0]
    n_types = bonds.shape[1]
    n_groups = 0
    for start in range(n):
        if labels[start] >= 0:
            continue
        g = n_groups
        n_groups += 1
        labels[start] = g
        all_saturated = True
        top = 0
        stack[top] = start
        top += 1
        while top > 0:
            top -= 1
            u = stack[top]
            if not bounded[u]:
                all_saturated = False
            for k in range(n_types):
                for m in range(bond_counts[u, k]):
                    v = bonds[u, k, m]
                    # Visited by this start or an earlier one: never re-added, never merged.
                    if labels[v] < 0:
                        labels[v] = g
                        stack[top] = v
                        top += 1
        is_molecule[g] = all_saturated
    return n_groups


@numba.njit(cache=True)
def molecule_labels_kernel(bonds, bond_counts, bounded):
    """Unvalidated core of :func:`molecule_labels`: ``(labels int32 (n,), is_molecule (g,))``."""
    n = bonds.shape[0]
    labels = np.full(n, -1, dtype=np.int32)
    is_molecule = np.zeros(n, dtype=np.bool_)
    stack = np.empty(n, dtype=np.int32)
    n_groups = _traverse(bonds, bond_counts, bounded, labels, is_molecule, stack)
    return labels, is_molecule[:n_groups].copy()


@numba.njit(cache=True)
def group_compositions(species, bonds, bond_counts, bounded, n_types):
    """Unvalidated: the groups of :func:`molecule_labels_kernel` and each group's composition,
    ``(labels (n,), is_molecule (g,), composition (g, n_types) int64)``: robots of each type
    per group."""
    labels, is_mol = molecule_labels_kernel(bonds, bond_counts, bounded)
    comp = np.zeros((is_mol.shape[0], n_types), np.int64)
    for i in range(species.shape[0]):
        comp[labels[i], species[i]] += 1
    return labels, is_mol, comp


@numba.njit(cache=True)
def swarm_metrics_kernel(velocities, bonds, bond_counts, bounded, bound):
    """Unvalidated core of :func:`swarm_metrics`: ``(velocity_error, remaining, molecules)``."""
    n = bonds.shape[0]
    n_types = bonds.shape[1]

    # 1. Average velocity error over bond groups G_i = [i] + B_i (duplicates kept, as the code).
    # In 3-D the z term is added to the squared norm (in 2-D it is +0.0: the same bits).
    three = velocities.shape[1] == 3
    error_sum = 0.0
    for i in range(n):
        size = 1
        mx = velocities[i, 0]
        my = velocities[i, 1]
        mz = velocities[i, 2] if three else 0.0
        for k in range(n_types):
            for m in range(bond_counts[i, k]):
                j = bonds[i, k, m]
                mx += velocities[j, 0]
                my += velocities[j, 1]
                if three:
                    mz += velocities[j, 2]
                size += 1
        mx /= size
        my /= size
        mz /= size
        dz2 = (velocities[i, 2] - mz) ** 2 if three else 0.0
        e = np.sqrt((velocities[i, 0] - mx) ** 2 + (velocities[i, 1] - my) ** 2 + dz2)
        for k in range(n_types):
            for m in range(bond_counts[i, k]):
                j = bonds[i, k, m]
                dz2 = (velocities[j, 2] - mz) ** 2 if three else 0.0
                e += np.sqrt((velocities[j, 0] - mx) ** 2 + (velocities[j, 1] - my) ** 2 + dz2)
        error_sum += e / size
    velocity_error = error_sum / n if n > 0 else 0.0

    # 2. Remaining bonds, per robot (a missing mutual bond counts on both sides).
    remaining = 0
    for i in range(n):
        held = 0
        for k in range(n_types):
            held += bond_counts[i, k]
        remaining += bound[i] - held

    # 3. Molecules: directed traversal, groups whose members are all saturated.
    labels = np.full(n, -1, dtype=np.int32)
    is_molecule = np.zeros(n, dtype=np.bool_)
    stack = np.empty(n, dtype=np.int32)
    n_groups = _traverse(bonds, bond_counts, bounded, labels, is_molecule, stack)
    molecules = 0
    for g in range(n_groups):
        if is_molecule[g]:
            molecules += 1
    return velocity_error, remaining, molecules


@numba.njit(cache=True)
def molecule_codes(species, bonds, bond_counts, bounded, n_types, base):
    """Unvalidated core of :func:`census`: distinct composition codes of the saturated groups
    and their counts.

    A group with ``c[k]`` robots of type k has code Σ_k c[k]·base^(S−1−k); with base = n + 1
    (every c[k] <= n) the code is unique, and it fits int64 while base**S < 2**62 (see
    :func:`census_codes_fit`). Returns ``(codes (u,) int64 ascending, counts (u,) int64)``.
    """
    _, is_mol, comp = group_compositions(species, bonds, bond_counts, bounded, n_types)
    g = is_mol.shape[0]
    m = 0
    for j in range(g):
        if is_mol[j]:
            m += 1
    codes = np.empty(m, np.int64)
    m = 0
    for j in range(g):
        if is_mol[j]:
            c = 0
            for k in range(n_types):
                c = c * base + comp[j, k]
            codes[m] = c
            m += 1
    codes.sort()
    u = 0
    for j in range(m):
        if j == 0 or codes[j] != codes[j - 1]:
            u += 1
    uniq = np.empty(u, np.int64)
    cnt = np.zeros(u, np.int64)
    u = -1
    for j in range(m):
        if j == 0 or codes[j] != codes[j - 1]:
            u += 1
            uniq[u] = codes[j]
        cnt[u] += 1
    return uniq, cnt


@numba.njit(cache=True)
def _mutual_counts(bonds, bond_counts):
    """(number of directed bonds, number whose reverse exists in any of the partner's lists)."""
    n = bonds.shape[0]
    n_types = bonds.shape[1]
    total = 0
    mutual = 0
    for i in range(n):
        for k in range(n_types):
            for m in range(bond_counts[i, k]):
                j = bonds[i, k, m]
                total += 1
                found = False
                for kk in range(n_types):
                    for mm in range(bond_counts[j, kk]):
                        if bonds[j, kk, mm] == i:
                            found = True
                            break
                    if found:
                        break
                if found:
                    mutual += 1
    return total, mutual


# --------------------------------------------------------------------------------------------
# Input validation
# --------------------------------------------------------------------------------------------


def _check_bonds(bonds, bond_counts) -> tuple[np.ndarray, np.ndarray]:
    """Validate (:func:`.._checks.check_bond_lists`) and convert ``bonds (n, S, M)`` and
    ``bond_counts (n, S)`` to contiguous int32."""
    b, c = check_bond_lists(bonds, bond_counts)
    return np.ascontiguousarray(b, np.int32), np.ascontiguousarray(c, np.int32)


def _check_per_robot(name: str, a, n: int, kind: str) -> np.ndarray:
    arr = check_per_robot(name, a, n, kind)
    return np.ascontiguousarray(arr, np.bool_ if kind == "bool" else np.int32)


def _check_velocities(velocities, n: int) -> np.ndarray:
    v = np.asarray(velocities)
    if v.ndim != 2 or v.shape[0] != n or v.shape[1] not in (2, 3):
        raise ValueError(
            f"velocities: expected shape (n, 2) or (n, 3) with n = {n} (n from bonds), found "
            f"{v.shape}; fix: pass one 2-D (or 3-D) velocity row per robot, in robot-id order."
        )
    if v.dtype.kind not in "fiu":
        raise ValueError(
            f"velocities: expected a real-valued array, found dtype {v.dtype}; "
            f"fix: convert with .astype(np.float64)."
        )
    return np.ascontiguousarray(v, dtype=np.float64)


def _check_species(species, n: int, n_types: int) -> np.ndarray:
    sp = _check_per_robot("species", species, n, "int")
    if n and (sp.min() < 0 or sp.max() >= n_types):
        bad = int(np.flatnonzero((sp < 0) | (sp >= n_types))[0])
        raise ValueError(
            f"species: expected type indices in [0, {n_types}), found species[{bad}] = "
            f"{sp[bad]}; fix: species[i] indexes the species table (bonds.shape[1] types)."
        )
    return sp


# --------------------------------------------------------------------------------------------
# Public wrappers
# --------------------------------------------------------------------------------------------


def swarm_metrics(velocities, bonds, bond_counts, bounded, bound) -> tuple[float, int, int]:
    """The paper's three per-iteration metrics, exactly as the authors' code (spec §4).

    Args:
        velocities: ``(n, 2)`` (or ``(n, 3)`` in 3-D) float, m/s.
        bonds: ``(n, S, M)`` int, bond lists per partner type, padded with -1.
        bond_counts: ``(n, S)`` int, valid entries per list.
        bounded: ``(n,)`` bool, saturated flags.
        bound: ``(n,)`` int, per-robot total capacity.

    Returns:
        ``(velocity_error, remaining_bonds, molecules)`` as ``(float, int, int)``.
    """
    b, c = _check_bonds(bonds, bond_counts)
    n = b.shape[0]
    v = _check_velocities(velocities, n)
    sat = _check_per_robot("bounded", bounded, n, "bool")
    cap = _check_per_robot("bound", bound, n, "int")
    if n and cap.min() < 0:
        raise ValueError(
            f"bound: expected non-negative capacities, found min {cap.min()}; "
            f"fix: bound[i] is config.species[species[i]].bound."
        )
    err, remaining, molecules = swarm_metrics_kernel(v, b, c, sat, cap)
    return float(err), int(remaining), int(molecules)


def molecule_labels(bonds, bond_counts, bounded) -> tuple[np.ndarray, np.ndarray]:
    """Groups of the molecule traversal (spec §4.3), for census and rendering.

    Returns:
        ``labels``: ``(n,)`` int32, robot i's group index; groups are numbered in the order of
        their starting robot (lowest unvisited id first), so ``labels[0] == 0``.
        ``is_molecule``: ``(n_groups,)`` bool, whether every member of the group is saturated.
        ``is_molecule.sum()`` equals the ``molecules`` of :func:`swarm_metrics`.
    """
    b, c = _check_bonds(bonds, bond_counts)
    sat = _check_per_robot("bounded", bounded, b.shape[0], "bool")
    return molecule_labels_kernel(b, c, sat)


def _csv_value(v: float) -> str:
    v = float(v)
    if v.is_integer():
        return str(int(v))
    return repr(v)  # shortest string that round-trips; 'nan' / 'inf' for non-finite values


def metrics_csv(metrics, columns: Sequence[str]) -> str:
    """Metric rows ``(steps, len(columns))`` as CSV text with the header ``columns``: the one
    writer of ``swarm-chem simulate --csv`` and a sweep's ``metrics.csv.gz``. Integer values are
    written as integers, other values as the shortest decimal that reads back to the same
    float64 (``repr``), so the same rows give the same bytes."""
    m = np.asarray(metrics, dtype=np.float64)
    cols = tuple(columns)
    if m.ndim != 2 or m.shape[1] != len(cols):
        raise ValueError(f"metrics: expected shape (steps, {len(cols)}) for the columns "
                         f"{','.join(cols)}, found {m.shape}")
    lines = [",".join(cols)]
    lines.extend(",".join(_csv_value(v) for v in row) for row in m.tolist())
    return "\n".join(lines) + "\n"


def census_codes_fit(n_robots: int, n_types: int) -> bool:
    """Whether :func:`molecule_codes` can code the compositions of ``n_robots`` robots of
    ``n_types`` types in int64 (``(n + 1) ** S < 2**62``); otherwise :func:`census` falls back to
    a per-group Python tally."""
    return (int(n_robots) + 1) ** int(n_types) < 2**62


def code_formula(code: int, base: int, symbols: Sequence[str]) -> str:
    """The Hill-order formula of one :func:`molecule_codes` code (types sharing a symbol
    pooled)."""
    atoms: dict[str, int] = {}
    rest = int(code)
    for k in range(len(symbols) - 1, -1, -1):
        rest, c = divmod(rest, base)
        if c:
            atoms[symbols[k]] = atoms.get(symbols[k], 0) + c
    return formula(atoms)


def tally_codes(codes: np.ndarray, counts: np.ndarray,
                formula_of: Callable[[int], str]) -> dict[str, int]:
    """``{formula: count}`` from :func:`molecule_codes`'s output, sorted by decreasing count, then
    formula; ``formula_of(code)`` names a code (a cache of :func:`code_formula`)."""
    tally: dict[str, int] = {}
    for code, c in zip(codes.tolist(), counts.tolist(), strict=True):
        f = formula_of(code)
        tally[f] = tally.get(f, 0) + c
    if len(tally) < 2:
        return tally
    return dict(sorted(tally.items(), key=lambda kv: (-kv[1], kv[0])))


def _census_by_groups(species, bonds, bond_counts, bounded, symbols) -> dict[str, int]:
    """:func:`census` for validated inputs, group by group in Python: the fallback where the
    integer codes of :func:`molecule_codes` would overflow (and the reference the tests hold the
    compiled path to)."""
    n_types = bonds.shape[1]
    labels, is_molecule = molecule_labels_kernel(bonds, bond_counts, bounded)
    n_groups = is_molecule.shape[0]
    # per-group composition by type index: (n_groups, S)
    comp = np.bincount(labels.astype(np.int64) * n_types + species,
                       minlength=n_groups * n_types).reshape(n_groups, n_types)
    tally: Counter[str] = Counter()
    for g in np.flatnonzero(is_molecule):
        atoms: dict[str, int] = {}
        for k in np.flatnonzero(comp[g]):
            atoms[symbols[k]] = atoms.get(symbols[k], 0) + int(comp[g, k])
        tally[formula(atoms)] += 1
    return dict(sorted(tally.items(), key=lambda kv: (-kv[1], kv[0])))


def census(species, bonds, bond_counts, bounded, symbols: Sequence[str]) -> dict[str, int]:
    """Saturated molecules (the groups counted by the molecule metric) per formula.

    Args:
        species: ``(n,)`` int type index per robot.
        bonds, bond_counts, bounded: as in :func:`swarm_metrics`.
        symbols: chemical symbol per species type, ``len(symbols) == S`` (e.g.
            ``("H", "O", "N", "C")``); types sharing a symbol are pooled.

    Returns:
        ``{formula: count}`` in Hill order (:func:`formula`), sorted by decreasing count, then
        formula. The counts sum to the ``molecules`` of :func:`swarm_metrics`.

    One compiled pass (:func:`molecule_codes`) codes each molecule's composition as an integer;
    Python only names the few distinct codes. A swarm too large for int64 codes
    (:func:`census_codes_fit`) is tallied group by group instead, with the same result.
    """
    b, c = _check_bonds(bonds, bond_counts)
    n, n_types, _ = b.shape
    sat = _check_per_robot("bounded", bounded, n, "bool")
    sp = _check_species(species, n, n_types)
    syms = tuple(symbols)
    if len(syms) != n_types or not all(isinstance(s, str) and s for s in syms):
        raise ValueError(
            f"symbols: expected {n_types} non-empty chemical symbols, one per species type "
            f"(bonds.shape[1]), found {list(syms)!r}; fix: pass tuple(s.symbol for s in "
            f"config.species)."
        )
    if not census_codes_fit(n, n_types):
        return _census_by_groups(sp, b, c, sat, syms)
    base = n + 1
    codes, counts = molecule_codes(sp, b, c, sat, n_types, base)
    return tally_codes(codes, counts, lambda code: code_formula(code, base, syms))


def saturation_by_species(species, bounded, n_species: int) -> np.ndarray:
    """Fraction of robots of each type that are saturated: ``(n_species,)`` float64.

    A type with no robots gives ``nan``.
    """
    sat = np.asarray(bounded)
    if sat.ndim != 1:
        raise ValueError(
            f"bounded: expected shape (n,), found {sat.shape}; fix: pass one flag per robot."
        )
    n = sat.shape[0]
    sat = _check_per_robot("bounded", sat, n, "bool")
    if int(n_species) != n_species or n_species < 1:
        raise ValueError(
            f"n_species: expected a positive integer, found {n_species!r}; "
            f"fix: pass config.n_species."
        )
    sp = _check_species(species, n, int(n_species))
    total = np.bincount(sp, minlength=n_species).astype(np.float64)
    done = np.bincount(sp, weights=sat.astype(np.float64), minlength=n_species)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(total > 0, done / np.where(total > 0, total, 1.0), np.nan)


def bond_graph_is_mutual(bonds, bond_counts) -> float:
    """Fraction of directed bonds i -> j such that j also lists i (in any of its lists).

    1.0 means the bond graph is symmetric; ``nan`` when there are no bonds at all. A settled
    state of the authors' model is essentially 1.0 (spec §6); iteration 0 is far below.
    """
    b, c = _check_bonds(bonds, bond_counts)
    total, mutual = _mutual_counts(b, c)
    return float(mutual) / total if total else float("nan")
