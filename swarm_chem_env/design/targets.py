"""Design targets for inverse design: what a swarm should assemble, and how close a state is.

Pure Python (numpy + networkx): no numba, no gymnasium.

Molecules and formulas (:func:`molecules`, :class:`Molecule`, :func:`formula`,
:func:`parse_formula`) live in :mod:`swarm_chem_env.design.molecules` and are re-exported here.

Targets and similarity
----------------------
Every target has ``matches(molecule) -> bool``, ``similarity(molecule) -> float`` in [0, 1] and
``describe() -> str``; ``spec`` is a string that :func:`parse_target` reads back to an equal
target. The multiset Jaccard index of two multisets a, b is J(a, b) = Σ_x min(a_x, b_x) /
Σ_x max(a_x, b_x).

* :class:`FormulaTarget` (``"H2O"``): matches iff the molecule's composition equals the
  target's. similarity = J(molecule composition, target composition), except 0 if the molecule
  lacks a type the target has (composition similarity, :func:`composition_similarity`).
* :class:`ShapeTarget` (``"ring:n"``, ``"chain:n"``, ``"star:n"``, optionally labelled
  ``"ring:6[C2O4]"``): the template is the cycle graph of n robots (n >= 3), the path of n robots
  (n >= 2) or one centre bonded to n − 1 leaves (n >= 3). matches iff the molecule graph is
  isomorphic to the template (``networkx.is_isomorphic``) and, if labelled, its composition
  equals the label's (the label fixes the composition only, not which robot sits where).
  similarity = J(degree multiset of the molecule graph, degree multiset of the template), times
  the composition similarity to the label if labelled. For a *connected* graph (every molecule
  is), equal degree multisets ⇔ isomorphic to the template for these three shapes, so
  similarity == 1 ⇔ matches.
* :class:`MixtureTarget` (``{"H2O": 0.5, "H2O2": 0.5}`` or ``"H2O:0.5,H2O2:0.5"``): components
  f (formula or shape targets) with weights w_f > 0 summing to 1 (± 1e-9): the fraction of
  robots that should sit in molecules of each component. A molecule is *assigned* to its
  best-similarity component (ties: the first listed). matches = matches some component;
  similarity = the best component similarity.

Scores
------
:func:`score` returns a :class:`TargetScore`. Let n be the number of robots of the swarm that
are not excluded (``exclude`` (n,) bool mask, e.g. anchors; default: none excluded), and for a
molecule m let |m| be its number of non-excluded members (excluded robots still belong to
molecules: their bonds and species count for matching and similarity, but they are not counted
as robots). Then

* single target T: ``exact`` = Σ_{m matches T} |m| / n, ``graded`` = Σ_m |m| · sim_T(m) / n;
* mixture with weights w_f: with a(m) the component molecule m is assigned to,
  x_f = Σ_{m: a(m) = f, m matches f} |m| / n and g_f = Σ_{m: a(m) = f} |m| · sim_f(m) / n;
  ``exact`` = Σ_f min(x_f, w_f) and ``graded`` = Σ_f min(g_f, w_f): a component filled beyond
  its weight earns no more than its weight.

Both lie in [0, 1] and exact <= graded (a match has similarity 1). Because a matching molecule
has similarity 1 to the matched component (the maximum), it is assigned to the first listed
component it matches, so x_f counts each robot at most once even when components overlap (e.g.
``"H2O"`` and ``"chain:3"`` both match H–O–H); with non-overlapping components (the usual case)
x_f is simply the robots in molecules matching f, over n. ``census`` counts the molecules by
formula (all molecules, excluded members or not), sorted by decreasing count, then formula.

Helpers for choosing swarms and for observations: :func:`composition_fits` (how many whole
target molecules given per-type robot counts make) and :func:`target_counts` (per-type counts,
shape code and size of a target).

Every malformed input raises one ``ValueError`` whose message says what was expected, what was
found and how to fix it.
"""

from __future__ import annotations

import math
import re
from collections import Counter
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import ClassVar

import networkx as nx
import numpy as np

from .._checks import check_int
from .molecules import (
    Molecule,
    check_composition,
    check_symbols,
    formula,
    molecules,
    parse_formula,
)

__all__ = [
    "SHAPE_CODES",
    "SHAPE_KINDS",
    "WEIGHT_TOLERANCE",
    "BRIDGE_SYMBOLS",
    "BridgeTarget",
    "CompositionFit",
    "FormulaTarget",
    "MixtureTarget",
    "Molecule",
    "OBJECTIVES",
    "Objective",
    "ShapeTarget",
    "Target",
    "TargetScore",
    "composition_fits",
    "composition_similarity",
    "formula",
    "molecules",
    "multiset_jaccard",
    "objective_class",
    "parse_formula",
    "parse_target",
    "score",
    "target_counts",
]

#: Minimum number of robots of each shape kind.
SHAPE_KINDS: dict[str, int] = {"ring": 3, "chain": 2, "star": 3}
#: Integer code of each target kind, for observations (see :func:`target_counts`).
SHAPE_CODES: dict[str, int] = {"formula": 0, "ring": 1, "chain": 2, "star": 3, "mixture": 4}
#: Mixture weights must sum to 1 within this tolerance.
WEIGHT_TOLERANCE = 1e-9

_SHAPE_ITEM_RE = re.compile(
    r"^(?P<kind>[a-z]+):(?P<n>[^:\[\]]*)(?P<label>\[[^\]]*\])?(?::(?P<w>[^:]*))?$"
)
_FORMULA_ITEM_RE = re.compile(r"^(?P<f>[^:]*)(?::(?P<w>[^:]*))?$")
_BRIDGE_RE = re.compile(r"^(?P<preset>bridge(?:-real)?):(?P<arg>.*)$")
#: the species symbols of the bridge presets (O-like, C-like, anchor), in type order
BRIDGE_SYMBOLS = ("O", "C", "X")




# --------------------------------------------------------------------------------------------
# Similarities
# --------------------------------------------------------------------------------------------


def multiset_jaccard(a: Mapping | Iterable, b: Mapping | Iterable) -> float:
    """Multiset Jaccard index J(a, b) = Σ_x min(a_x, b_x) / Σ_x max(a_x, b_x).

    ``a`` and ``b`` are mappings element -> multiplicity or iterables of elements (each
    occurrence counts once). Two empty multisets give 1.0.
    """
    ca = Counter(a) if not isinstance(a, Mapping) else Counter(dict(a))
    cb = Counter(b) if not isinstance(b, Mapping) else Counter(dict(b))
    keys = set(ca) | set(cb)
    num = sum(min(ca[x], cb[x]) for x in keys)
    den = sum(max(ca[x], cb[x]) for x in keys)
    return 1.0 if den == 0 else num / den


def composition_similarity(composition: Sequence[int], target: Sequence[int]) -> float:
    """Similarity of a molecule's composition to a target composition, in [0, 1].

    0 if the molecule lacks some type the target has (``target[k] > 0 == composition[k]``),
    otherwise the multiset Jaccard index Σ_k min(a_k, b_k) / Σ_k max(a_k, b_k). Equals 1 iff
    the compositions are equal.
    """
    a = check_composition("composition", composition)
    b = check_composition("target composition", target, len(a))
    if any(tb > 0 and ta == 0 for ta, tb in zip(a, b, strict=True)):
        return 0.0
    den = sum(max(x, y) for x, y in zip(a, b, strict=True))
    return 1.0 if den == 0 else sum(min(x, y) for x, y in zip(a, b, strict=True)) / den


# --------------------------------------------------------------------------------------------
# Targets
# --------------------------------------------------------------------------------------------


class Objective:
    """What a swarm should do — the one interface of every target kind.

    An objective has its ``spec`` (a string :func:`parse_target` reads back to an equal
    objective), ``describe()``, and declares the swarm it needs and how a finished run is scored:

    * ``objective_kind``: its name in :data:`OBJECTIVES` (the registry from kind to class);
    * ``scored_on``: ``"state"`` — a run's final state is scored (:func:`score`, through
      :meth:`score_molecules`); ``"run"`` — the run is scored on checks made while it runs (a
      bridge, :mod:`.bridge`), so no single state can be scored;
    * ``fixed_composition``: the per-type counts whose copies make the default design swarm
      (:func:`~.swarm.design_swarm`), or None where the caller must give the species (or, for a
      ``"run"`` objective, its own preset swarm is used).

    :func:`objective_class` maps a spec string (or a mapping, or an objective) to its class
    without building it, so callers choose swarm, runner and env by these declarations.
    """

    objective_kind: ClassVar[str] = ""
    scored_on: ClassVar[str] = "state"
    symbols: tuple[str, ...]

    @classmethod
    def claims(cls, spec: str) -> bool:
        """Whether a spec string names this kind by its prefix alone (the kinds with a prefix
        of their own; formulas, shapes and mixtures are told apart by parsing)."""
        return False

    @property
    def fixed_composition(self) -> tuple[int, ...] | None:
        """The per-type counts one copy of the objective needs (None: not fixed)."""
        return None

    def describe(self) -> str:  # pragma: no cover - abstract
        raise NotImplementedError

    @property
    def spec(self) -> str:  # pragma: no cover - abstract
        raise NotImplementedError

    def score_molecules(self, mols: Sequence[Molecule], exclude: np.ndarray, n: int,
                        symbols: tuple[str, ...]) -> TargetScore:  # pragma: no cover
        """The :class:`TargetScore` of a state's molecules (``scored_on == "state"``)."""
        raise NotImplementedError


class Target(Objective):
    """Base of the molecule targets (scored on a state): ``matches``, ``similarity``,
    ``describe`` and ``spec``."""

    def matches(self, molecule: Molecule) -> bool:  # pragma: no cover - abstract
        raise NotImplementedError

    def similarity(self, molecule: Molecule) -> float:  # pragma: no cover - abstract
        raise NotImplementedError

    def score_molecules(self, mols: Sequence[Molecule], exclude: np.ndarray, n: int,
                        symbols: tuple[str, ...]) -> TargetScore:
        return _score_molecules(self, mols, exclude, n, symbols)

    def _check_molecule(self, molecule: Molecule) -> None:
        if not isinstance(molecule, Molecule):
            raise ValueError(
                f"expected a Molecule (from molecules(...)), found {type(molecule).__name__}; "
                f"fix: pass one element of molecules(species, bonds, bond_counts, bounded)."
            )
        if len(molecule.composition) != len(self.symbols):
            raise ValueError(
                f"target {self.spec!r}: expected a molecule of {len(self.symbols)} species "
                f"types {self.symbols}, found a composition of length "
                f"{len(molecule.composition)}; fix: build the target with the swarm's symbols."
            )


def _describe_counts(comp: Sequence[int], symbols: Sequence[str]) -> str:
    return ", ".join(f"{c} {s}" for c, s in zip(comp, symbols, strict=True) if c)


@dataclass(frozen=True)
class FormulaTarget(Target):
    """Molecules of one formula, e.g. ``FormulaTarget("H2O", ("H", "O", "N", "C"))``.

    ``matches``: composition equal to the target's. ``similarity``: composition similarity
    (:func:`composition_similarity`): 0 if the molecule lacks a type of the formula, otherwise
    Σ_k min(a_k, b_k) / Σ_k max(a_k, b_k). The formula is stored normalised to Hill order.
    """

    formula: str
    symbols: tuple[str, ...]
    composition: tuple[int, ...] = field(init=False)

    objective_kind: ClassVar[str] = "formula"

    @property
    def fixed_composition(self) -> tuple[int, ...]:
        return self.composition

    def __post_init__(self) -> None:
        syms = check_symbols(self.symbols)
        comp = parse_formula(self.formula, syms)
        object.__setattr__(self, "symbols", syms)
        object.__setattr__(self, "composition", comp)
        object.__setattr__(self, "formula", formula(comp, syms))

    @property
    def size(self) -> int:
        """Robots in one target molecule."""
        return sum(self.composition)

    @property
    def spec(self) -> str:
        return self.formula

    def matches(self, molecule: Molecule) -> bool:
        """Whether the molecule's composition equals the formula's."""
        self._check_molecule(molecule)
        return molecule.composition == self.composition

    def similarity(self, molecule: Molecule) -> float:
        """Composition similarity in [0, 1]; 1 iff :meth:`matches`."""
        self._check_molecule(molecule)
        return composition_similarity(molecule.composition, self.composition)

    def describe(self) -> str:
        return (f"formula {self.formula} ({self.size} robots: "
                f"{_describe_counts(self.composition, self.symbols)})")


def _template(kind: str, n: int) -> nx.Graph:
    if kind == "ring":
        return nx.cycle_graph(n)
    if kind == "chain":
        return nx.path_graph(n)
    return nx.star_graph(n - 1)  # centre 0 and leaves 1..n-1: n nodes


@dataclass(frozen=True)
class ShapeTarget(Target):
    """Molecules of one bond-graph shape, optionally with a fixed composition.

    Parameters
    ----------
    kind : {"ring", "chain", "star"}
        ``ring``: cycle of n robots (n >= 3); ``chain``: path of n robots (n >= 2); ``star``:
        one centre bonded to n − 1 leaves, n robots in total (n >= 3; ``star:3`` is
        ``chain:3``).
    n : int
        Robots in the shape.
    symbols : tuple of str
        The swarm's species symbols.
    label : str or None
        Optional formula the molecule must also have (its counts must sum to n), e.g. ``"C2O4"``
        for ``"ring:6[C2O4]"``. It fixes the composition, not the placement of the species.

    Notes
    -----
    ``matches``: isomorphic to the template graph (``networkx.is_isomorphic``) and, if
    labelled, composition equal to the label's. ``similarity``: multiset Jaccard index of the
    degree multisets of the molecule graph and the template, times the composition similarity
    to the label if labelled. For a connected graph, an equal degree multiset forces the shape:
    all degrees 2 on n nodes is the n-cycle; two degrees 1 and n − 2 degrees 2 give n − 1 edges,
    a tree of maximum degree 2, the path; one degree n − 1 and n − 1 degrees 1 give a tree whose
    centre touches everyone, the star. So similarity == 1 ⇔ matches for every molecule.
    """

    kind: str
    n: int
    symbols: tuple[str, ...]
    label: str | None = None
    composition: tuple[int, ...] | None = field(init=False)

    objective_kind: ClassVar[str] = "shape"

    @property
    def fixed_composition(self) -> tuple[int, ...] | None:
        return self.composition  # a labelled shape's; None unlabelled
    template: nx.Graph = field(init=False, compare=False, hash=False, repr=False)

    def __post_init__(self) -> None:
        syms = check_symbols(self.symbols)
        object.__setattr__(self, "symbols", syms)
        if self.kind not in SHAPE_KINDS:
            raise ValueError(
                f"shape: expected a kind in {sorted(SHAPE_KINDS)}, found {self.kind!r}; fix: "
                f"write e.g. 'ring:6', 'chain:4' or 'star:5'."
            )
        lo = SHAPE_KINDS[self.kind]
        n = check_int(f"shape {self.kind}: the integer number of robots n", self.n, min=lo,
                      fix=f"write e.g. '{self.kind}:{max(lo, 4)}'.")
        object.__setattr__(self, "n", n)
        comp = None
        if self.label is not None:
            if not isinstance(self.label, str) or not self.label.strip():
                raise ValueError(
                    f"shape {self.kind}:{self.n}: expected a non-empty formula label such as "
                    f"'[C2O4]', found {self.label!r}; fix: drop the brackets or fill them in."
                )
            comp = parse_formula(self.label, syms)
            if sum(comp) != self.n:
                raise ValueError(
                    f"shape {self.kind}:{self.n}[{self.label}]: expected the label's counts to "
                    f"sum to n = {self.n}, found {sum(comp)}; fix: make the label a formula of "
                    f"{self.n} robots."
                )
            object.__setattr__(self, "label", formula(comp, syms))
        object.__setattr__(self, "composition", comp)
        object.__setattr__(self, "template", _template(self.kind, self.n))

    @property
    def size(self) -> int:
        """Robots in one target molecule."""
        return self.n

    @property
    def spec(self) -> str:
        return f"{self.kind}:{self.n}" + (f"[{self.label}]" if self.label else "")

    def matches(self, molecule: Molecule) -> bool:
        """Isomorphic to the template (and the label's composition, if labelled)."""
        self._check_molecule(molecule)
        if self.composition is not None and molecule.composition != self.composition:
            return False
        gm, gt = molecule.graph, self.template
        if gm.number_of_nodes() != gt.number_of_nodes():
            return False
        if gm.number_of_edges() != gt.number_of_edges():
            return False
        return bool(nx.is_isomorphic(gm, gt))

    def similarity(self, molecule: Molecule) -> float:
        """Degree-multiset Jaccard × label composition similarity; 1 iff :meth:`matches`."""
        self._check_molecule(molecule)
        s = multiset_jaccard((d for _, d in molecule.graph.degree()),
                             (d for _, d in self.template.degree()))
        if self.composition is not None:
            s *= composition_similarity(molecule.composition, self.composition)
        return s

    def describe(self) -> str:
        what = {"ring": "ring of", "chain": "chain of", "star": "star of"}[self.kind]
        text = f"{what} {self.n} robots"
        if self.kind == "star":
            text += f" (one centre, {self.n - 1} leaves)"
        if self.composition is not None:
            text += f", composition {self.label}"
        return text


@dataclass(frozen=True)
class MixtureTarget(Target):
    """A mixture of formula/shape targets with robot fractions.

    Parameters
    ----------
    components : tuple of FormulaTarget or ShapeTarget
        Distinct targets sharing one symbol table (no nested mixtures).
    weights : tuple of float
        Target fraction of robots per component, each > 0, summing to 1 (± 1e-9).

    Notes
    -----
    A molecule is assigned (:meth:`assign`) to the component of highest similarity, ties to the
    first listed. ``matches``: matches some component. ``similarity``: the best component
    similarity. Scores: see :func:`score`.
    """

    components: tuple[FormulaTarget | ShapeTarget, ...]
    weights: tuple[float, ...]

    objective_kind: ClassVar[str] = "mixture"

    def __post_init__(self) -> None:
        comps = tuple(self.components) if isinstance(self.components, Sequence) else None
        if not comps:
            raise ValueError(
                f"mixture: expected a non-empty sequence of formula or shape targets, found "
                f"{self.components!r}; fix: write e.g. {{'H2O': 0.5, 'H2O2': 0.5}}."
            )
        for c in comps:
            if not isinstance(c, (FormulaTarget, ShapeTarget)):
                raise ValueError(
                    f"mixture: expected formula or shape targets as components, found "
                    f"{type(c).__name__} {c!r}; fix: flatten nested mixtures into one."
                )
        syms = comps[0].symbols
        for c in comps[1:]:
            if c.symbols != syms:
                raise ValueError(
                    f"mixture: expected every component on the symbol table {syms}, found "
                    f"{c.spec!r} on {c.symbols}; fix: build all components with the same "
                    f"symbols."
                )
        seen: dict[FormulaTarget | ShapeTarget, int] = {}
        for i, c in enumerate(comps):
            if c in seen:
                raise ValueError(
                    f"mixture: expected distinct components, found {c.spec!r} at positions "
                    f"{seen[c]} and {i}; fix: merge them into one component and add weights."
                )
            seen[c] = i
        ws = _check_weights(self.weights, len(comps), [c.spec for c in comps])
        object.__setattr__(self, "components", comps)
        object.__setattr__(self, "weights", ws)

    @classmethod
    def from_mapping(cls, mapping: Mapping, symbols: Sequence[str]) -> MixtureTarget:
        """Mixture from ``{spec: weight}``; a spec is a formula, a shape or a target instance."""
        return _mixture_from_mapping(mapping, check_symbols(symbols))

    @property
    def symbols(self) -> tuple[str, ...]:  # type: ignore[override]
        return self.components[0].symbols

    @property
    def spec(self) -> str:
        return ",".join(f"{c.spec}:{w!r}" for c, w in zip(self.components, self.weights,
                                                            strict=True))

    def assign(self, molecule: Molecule) -> tuple[int, float]:
        """(index of the best-similarity component, ties to the first; its similarity)."""
        self._check_molecule(molecule)
        best, best_s = 0, -1.0
        for i, c in enumerate(self.components):
            s = c.similarity(molecule)
            if s > best_s:
                best, best_s = i, s
        return best, best_s

    def matches(self, molecule: Molecule) -> bool:
        """Whether the molecule matches some component."""
        self._check_molecule(molecule)
        return any(c.matches(molecule) for c in self.components)

    def similarity(self, molecule: Molecule) -> float:
        """Best component similarity."""
        return self.assign(molecule)[1]

    def describe(self) -> str:
        parts = [f"{100 * w:g}% {c.spec}" for c, w in zip(self.components, self.weights,
                                                           strict=True)]
        return "mixture of robots: " + " + ".join(parts)


@dataclass(frozen=True)
class BridgeTarget(Objective):
    """A bridge: anchor 0 and anchor 1 linked by one path of mutual bonds (paper Sec. IV-C).

    ``"bridge:D"`` / ``"bridge-real:D"``: the Gazebo or the real-robot bridge swarm with its two
    anchors ``D`` metres apart, fixed (:func:`.bridge.bridge_swarm` places them); ``"bridge:moves"``
    / ``"bridge-real:moves"``: the preset's own anchor places and moves
    (:data:`~swarm_chem_env.configs.presets.BRIDGE_MOVES`). A bridge is scored over a *run*, not
    on one state's molecules (``scored_on = "run"``, :mod:`.bridge`): :func:`score` refuses it;
    its swarm is its preset's (:func:`.bridge.bridge_swarm`).
    """

    preset: str
    distance: float | None = None  # None: the preset's places and moves

    symbols = BRIDGE_SYMBOLS
    objective_kind: ClassVar[str] = "bridge"
    scored_on: ClassVar[str] = "run"

    @classmethod
    def claims(cls, spec: str) -> bool:
        return isinstance(spec, str) and _BRIDGE_RE.match(spec.strip()) is not None

    def __post_init__(self) -> None:
        if self.preset not in ("bridge", "bridge-real"):
            raise ValueError(f"bridge target: expected the preset 'bridge' or 'bridge-real', "
                             f"found {self.preset!r}")
        d = self.distance
        if d is not None and not (isinstance(d, (int, float)) and math.isfinite(d) and d > 0):
            raise ValueError(f"bridge target: expected a distance > 0 metres, found {d!r}; fix: "
                             f"write e.g. 'bridge:1.5' (or 'bridge:moves')")

    @property
    def moves(self) -> bool:
        return self.distance is None

    @property
    def spec(self) -> str:
        return f"{self.preset}:{'moves' if self.moves else format(self.distance, 'g')}"

    def score_molecules(self, mols, exclude, n, symbols) -> TargetScore:
        raise ValueError(f"target {self.spec!r}: a bridge is scored over a run "
                         f"(swarm_chem_env.design.bridge), not molecule by molecule")

    def describe(self) -> str:
        where = ("the preset's anchor places and moves" if self.moves
                 else f"anchors {self.distance:g} m apart")
        return f"a bridge between the two anchors ({self.preset} swarm, {where})"


def _parse_bridge(spec: str, syms: tuple[str, ...]) -> BridgeTarget | None:
    m = _BRIDGE_RE.match(spec.strip())
    if m is None:
        return None
    if syms != BRIDGE_SYMBOLS:
        raise ValueError(f"target {spec!r}: a bridge target needs the bridge swarm (symbols "
                         f"{BRIDGE_SYMBOLS}), found the symbols {syms}; fix: build the swarm "
                         f"with design_swarm({spec!r})")
    arg = m["arg"].strip()
    if arg == "moves":
        return BridgeTarget(m["preset"])
    try:
        d = float(arg)
    except ValueError:
        raise ValueError(f"target {spec!r}: expected '{m['preset']}:D' with D the anchors' "
                         f"distance in metres, or '{m['preset']}:moves', found {arg!r}") from None
    return BridgeTarget(m["preset"], d)


def _check_weights(weights, k: int, names: Sequence[str]) -> tuple[float, ...]:
    if isinstance(weights, (str, bytes)) or not isinstance(weights, Sequence) or len(weights) != k:
        raise ValueError(
            f"mixture: expected {k} weights, one per component {list(names)}, found "
            f"{weights!r}; fix: give each component a robot fraction."
        )
    out = []
    for name, w in zip(names, weights, strict=True):
        if isinstance(w, bool) or not isinstance(w, (int, float, np.integer, np.floating)):
            raise ValueError(
                f"mixture: expected a number as the weight of {name!r}, found {w!r}; fix: use "
                f"a fraction such as 0.5."
            )
        wf = float(w)
        if not math.isfinite(wf) or wf <= 0:
            raise ValueError(
                f"mixture: expected a finite weight > 0 for {name!r}, found {w!r}; fix: drop "
                f"components you do not want instead of giving them weight 0."
            )
        out.append(wf)
    total = math.fsum(out)
    if abs(total - 1.0) > WEIGHT_TOLERANCE:
        raise ValueError(
            f"mixture: expected weights summing to 1 (± {WEIGHT_TOLERANCE:g}), found "
            f"{dict(zip(names, out, strict=True))} summing to {total!r}; fix: divide each weight "
            f"by {total!r}."
        )
    return tuple(out)


# --------------------------------------------------------------------------------------------
# Parsing
# --------------------------------------------------------------------------------------------

TargetLike = str | Mapping | Objective


def _split_item(item: str, whole: str) -> tuple[str, str | None]:
    """``"ring:6[C2O4]:0.5"`` -> ``("ring:6[C2O4]", "0.5")``; ``"H2O"`` -> ``("H2O", None)``."""
    s = item.strip()
    if not s:
        raise ValueError(
            f"target {whole!r}: expected a formula, a shape or 'spec:weight' items separated by "
            f"commas, found an empty item; fix: remove the stray comma."
        )
    if re.match(r"^[a-z]+:", s):
        m = _SHAPE_ITEM_RE.match(s)
        if m is None:
            raise ValueError(
                f"target {whole!r}: expected a shape 'kind:n' or 'kind:n[formula]', optionally "
                f"followed by ':weight', found {s!r}; fix: write e.g. 'ring:6[C2O4]:0.5'."
            )
        return s[: m.start("w") - 1] if m.group("w") is not None else s, m.group("w")
    m = _FORMULA_ITEM_RE.match(s)
    if m is None:
        raise ValueError(
            f"target {whole!r}: expected a formula optionally followed by ':weight', found "
            f"{s!r}; fix: write e.g. 'H2O' or 'H2O:0.5'."
        )
    return m.group("f").strip(), m.group("w")


def _parse_component(text: str, symbols: tuple[str, ...]) -> FormulaTarget | ShapeTarget:
    """A formula or shape spec (no weight) -> its target."""
    s = text.strip()
    if re.match(r"^[a-z]+:", s):
        m = _SHAPE_ITEM_RE.match(s)
        if m is None or m.group("w") is not None:
            raise ValueError(
                f"shape {text!r}: expected 'kind:n' or 'kind:n[formula]' with kind in "
                f"{sorted(SHAPE_KINDS)}, found {text!r}; fix: write e.g. 'ring:6' or "
                f"'chain:4[C2O2]'."
            )
        kind, n_text = m.group("kind"), m.group("n").strip()
        if kind not in SHAPE_KINDS:
            raise ValueError(
                f"shape {text!r}: expected a kind in {sorted(SHAPE_KINDS)}, found unknown kind "
                f"{kind!r}; fix: write e.g. 'ring:6', 'chain:4' or 'star:5'."
            )
        if not n_text.isdigit():
            raise ValueError(
                f"shape {text!r}: expected a whole number of robots after '{kind}:', found "
                f"{n_text!r}; fix: write e.g. '{kind}:{max(SHAPE_KINDS[kind], 4)}'."
            )
        label = m.group("label")
        return ShapeTarget(kind, int(n_text), symbols, None if label is None else label[1:-1])
    return FormulaTarget(s, symbols)


def _parse_weight(text: str, name: str, whole: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise ValueError(
            f"target {whole!r}: expected a number as the weight of {name!r}, found {text!r}; "
            f"fix: write e.g. '{name}:0.5'."
        ) from None


def _mixture_from_mapping(mapping: Mapping, symbols: tuple[str, ...]) -> MixtureTarget:
    if not mapping:
        raise ValueError(
            "mixture: expected a non-empty mapping {spec: weight}, found {}; fix: write e.g. "
            "{'H2O': 0.5, 'H2O2': 0.5}."
        )
    comps = []
    for key in mapping:
        if isinstance(key, (FormulaTarget, ShapeTarget)):
            if key.symbols != symbols:
                raise ValueError(
                    f"mixture: expected components on the symbol table {symbols}, found "
                    f"{key.spec!r} on {key.symbols}; fix: build it with the swarm's symbols."
                )
            comps.append(key)
        elif isinstance(key, str):
            comps.append(_parse_component(key, symbols))
        else:
            raise ValueError(
                f"mixture: expected formula or shape strings as keys, found {key!r}; fix: write "
                f"e.g. {{'H2O': 0.5, 'ring:6': 0.5}}."
            )
    return MixtureTarget(tuple(comps), tuple(mapping.values()))


def parse_target(spec: TargetLike, symbols: Sequence[str]) -> Objective:
    """A design target from its specification.

    Parameters
    ----------
    spec : str, mapping or Target
        * a formula: ``"H2O"``, ``"C2H8N2"``;
        * a shape: ``"ring:6"``, ``"chain:4"``, ``"star:5"``, labelled ``"chain:4[C2O2]"``;
        * a mixture string: comma-separated ``spec:weight`` items, e.g. ``"H2O:0.5,H2O2:0.5"``
          or ``"ring:6[C2O4]:0.5,CO2:0.5"`` (a single ``"H2O:1"`` is a one-component mixture);
        * a mapping ``{spec: weight}`` (a mixture);
        * a bridge: ``"bridge:1.5"``, ``"bridge-real:0.8"`` (anchors that many metres apart) or
          ``"bridge:moves"`` (the preset's anchor moves): :class:`BridgeTarget`, symbols
          :data:`BRIDGE_SYMBOLS` only;
        * a target instance, returned as is after checking its symbols.
    symbols : sequence of str
        The swarm's species symbols, one per type.

    Returns
    -------
    FormulaTarget, ShapeTarget, MixtureTarget or BridgeTarget

    Raises
    ------
    ValueError
        For every malformed spec: unknown symbols, bad shape kind or size, a label whose counts
        do not sum to n, missing or non-numeric weights, weights <= 0 or not summing to 1,
        duplicate components.
    """
    syms = check_symbols(symbols)
    if isinstance(spec, Objective):
        if spec.symbols != syms:
            raise ValueError(
                f"target {spec.spec!r}: expected the symbol table {syms}, found {spec.symbols}; "
                f"fix: rebuild the target with the swarm's symbols."
            )
        return spec
    if isinstance(spec, Mapping):
        return _mixture_from_mapping(spec, syms)
    if not isinstance(spec, str):
        raise ValueError(
            f"target: expected a string ('H2O', 'ring:6', 'H2O:0.5,H2O2:0.5'), a mapping "
            f"{{spec: weight}} or a target, found {type(spec).__name__} {spec!r}; fix: pass one "
            f"of those."
        )
    bridge = _parse_bridge(spec, syms)
    if bridge is not None:
        return bridge
    items = [_split_item(p, spec) for p in spec.split(",")]
    if len(items) == 1 and items[0][1] is None:
        return _parse_component(items[0][0], syms)
    missing = [t for t, w in items if w is None]
    if missing:
        raise ValueError(
            f"target {spec!r}: expected a weight for every component of a mixture, found none "
            f"for {missing}; fix: write 'spec:weight' items such as 'H2O:0.5,H2O2:0.5'."
        )
    comps = tuple(_parse_component(t, syms) for t, _ in items)
    weights = tuple(_parse_weight(w, t, spec) for t, w in items)
    return MixtureTarget(comps, weights)


#: the objective kinds: ``objective_kind`` -> class
OBJECTIVES: dict[str, type[Objective]] = {
    cls.objective_kind: cls for cls in (FormulaTarget, ShapeTarget, MixtureTarget, BridgeTarget)}


def objective_class(target) -> type[Objective]:
    """The class of the objective ``target`` names — an :class:`Objective` (its class), a
    mapping (a mixture), or a spec string (the kind whose prefix it has, else a molecule
    :class:`Target`) — without building it (no symbols needed): what a caller reads
    ``scored_on`` and ``objective_kind`` from to choose the swarm, runner and env."""
    if isinstance(target, Objective):
        return type(target)
    if isinstance(target, Mapping):
        return MixtureTarget
    for cls in OBJECTIVES.values():
        if cls.claims(target):
            return cls
    return Target


# --------------------------------------------------------------------------------------------
# Scoring
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class TargetScore:
    """How well a swarm state realises a target (definitions in the module docstring).

    Attributes
    ----------
    exact : float
        In [0, 1]: fraction of the counted robots in molecules matching the target (mixtures:
        Σ_f min(x_f, w_f)).
    graded : float
        In [0, 1]: Σ |m| · similarity / n (mixtures: Σ_f min(g_f, w_f)); >= ``exact``.
    n_molecules : int
        Number of molecules in the state.
    census : dict of str to int
        Molecules per formula, by decreasing count, then formula.
    n_robots : int
        The n the fractions are over (robots not excluded).
    exact_by_component, graded_by_component : tuple of float
        x_f and g_f per mixture component, uncapped (a 1-tuple for a single target).
    """

    exact: float
    graded: float
    n_molecules: int
    census: dict[str, int] = field(hash=False)
    n_robots: int = 0
    exact_by_component: tuple[float, ...] = ()
    graded_by_component: tuple[float, ...] = ()


def score(target: TargetLike, species, bonds, bond_counts, bounded, symbols: Sequence[str],
          exclude=None) -> TargetScore:
    """Score a swarm state against a target.

    Parameters
    ----------
    target : str, mapping or Target
        Anything :func:`parse_target` accepts.
    species, bonds, bond_counts, bounded
        The state, as in :func:`molecules`.
    symbols : sequence of str, length S
        Chemical symbol per species type.
    exclude : (n,) bool array, optional
        Robots left out of n and of the molecule sizes |m| (e.g. static anchors); they still
        belong to molecules for matching and similarity.

    Returns
    -------
    TargetScore
        single target T: exact = Σ_{m matches T} |m| / n, graded = Σ_m |m| · sim_T(m) / n;
        mixture: exact = Σ_f min(x_f, w_f), graded = Σ_f min(g_f, w_f) with x_f, g_f over the
        molecules assigned to component f (best similarity, ties to the first listed), x_f
        counting only those that match f.
    """
    mols = molecules(species, bonds, bond_counts, bounded)
    n_all, n_types = np.asarray(bonds).shape[:2]
    syms = check_symbols(symbols, n_types)
    tgt = parse_target(target, syms)
    if tgt.scored_on != "state":
        raise ValueError(f"score: target {tgt.spec!r} is a bridge, scored over a run, not on one "
                         f"state; fix: use swarm_chem_env.design.bridge (run_bridge_episodes) or "
                         f"swarm_chem_env/BridgeDesign-v0")
    if exclude is None:
        ex = np.zeros(n_all, dtype=bool)
    else:
        ex = np.asarray(exclude)
        if ex.shape != (n_all,) or ex.dtype.kind != "b":
            raise ValueError(
                f"exclude: expected a boolean mask of shape ({n_all},), found shape {ex.shape} "
                f"dtype {ex.dtype}; fix: pass e.g. species == anchor_type."
            )
    n = int(n_all - ex.sum())
    if n == 0:
        raise ValueError(
            f"score: expected at least one counted robot, found n = {n_all} robots with "
            f"{int(ex.sum())} excluded; fix: exclude fewer robots (or score a non-empty swarm)."
        )
    return tgt.score_molecules(mols, ex, n, syms)


def _score_molecules(tgt: Target, mols: Sequence[Molecule], ex: np.ndarray, n: int,
                     syms: tuple[str, ...]) -> TargetScore:
    """:func:`score`'s figures for a parsed (non-bridge) target from the state's molecules,
    ``ex`` the excluded robots' mask and ``n`` the robots counted."""
    comps = tgt.components if isinstance(tgt, MixtureTarget) else (tgt,)
    x = [0] * len(comps)
    g = [0.0] * len(comps)
    tally: Counter[str] = Counter()
    for m in mols:
        tally[formula(m.composition, syms)] += 1
        size = int(np.count_nonzero(~ex[list(m.members)]))
        if isinstance(tgt, MixtureTarget):
            f, s = tgt.assign(m)
        else:
            f, s = 0, tgt.similarity(m)
        g[f] += size * s
        if comps[f].matches(m):
            x[f] += size
    xs = tuple(v / n for v in x)
    gs = tuple(v / n for v in g)
    if isinstance(tgt, MixtureTarget):
        exact = math.fsum(min(a, w) for a, w in zip(xs, tgt.weights, strict=True))
        graded = math.fsum(min(a, w) for a, w in zip(gs, tgt.weights, strict=True))
    else:
        exact, graded = xs[0], gs[0]
    census = dict(sorted(tally.items(), key=lambda kv: (-kv[1], kv[0])))
    return TargetScore(exact=min(1.0, max(0.0, exact)), graded=min(1.0, max(0.0, graded)),
                       n_molecules=len(mols), census=census, n_robots=n,
                       exact_by_component=xs, graded_by_component=gs)


def score_many(targets: Sequence[TargetLike], species, bonds, bond_counts, bounded,
               symbols: Sequence[str]) -> list[TargetScore]:
    """One swarm state scored against several targets (its molecules found once): the
    :func:`score` of each, in order — what hindsight relabeling needs, every episode's end
    state scored against every target of a goal-conditioned learner."""
    mols = molecules(species, bonds, bond_counts, bounded)
    n_all, n_types = np.asarray(bonds).shape[:2]
    syms = check_symbols(symbols, n_types)
    ex = np.zeros(n_all, dtype=bool)
    out = []
    for target in targets:
        tgt = parse_target(target, syms)
        if tgt.scored_on != "state":
            raise ValueError(f"score_many: target {tgt.spec!r} is a bridge, scored over a run, "
                             f"not on one state; fix: leave bridge targets out")
        out.append(tgt.score_molecules(mols, ex, n_all, syms))
    return out


# --------------------------------------------------------------------------------------------
# Helpers for swarm choice and observations
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class CompositionFit:
    """How many whole target molecules a swarm's robot counts can make.

    Attributes
    ----------
    molecules : int
        Whole target molecules the counts allow (composition only; whether the bond rule then
        builds them is another matter).
    robots_used : int
        ``molecules`` × target size.
    total : int
        Robots in the swarm (Σ counts).
    max_exact : float
        ``robots_used / total``: the best ``exact`` score the swarm can reach (0 if total is 0).
    leftover : tuple of int or None
        Robots of each type left over; None for an unlabelled shape (any robots fit it).
    limiting : tuple of int
        Type indices that run out first (empty for an unlabelled shape).
    """

    molecules: int
    robots_used: int
    total: int
    max_exact: float
    leftover: tuple[int, ...] | None
    limiting: tuple[int, ...]


def composition_fits(target: Target, counts_per_type: Sequence[int]) -> CompositionFit:
    """Whole target molecules that robots of the given per-type counts can make.

    Parameters
    ----------
    target : FormulaTarget or ShapeTarget
        A formula or labelled shape (m = min over the target's types k of counts[k] // c_k), or
        an unlabelled shape (m = total // n: any robots may form it).
    counts_per_type : sequence of int, length S
        Robots of each species type.

    Raises
    ------
    ValueError
        For a mixture (call it per component: ``target.components``) or bad counts.
    """
    if isinstance(target, MixtureTarget) or not isinstance(target, (FormulaTarget, ShapeTarget)):
        raise ValueError(
            f"composition_fits: expected a FormulaTarget or ShapeTarget, found "
            f"{type(target).__name__}; fix: for a mixture, call it per component "
            f"(target.components)."
        )
    counts = check_composition("counts_per_type", counts_per_type, len(target.symbols))
    total = sum(counts)
    comp = target.composition
    if comp is None:
        m = total // target.n
        leftover, limiting = None, ()
    else:
        per = {k: counts[k] // c for k, c in enumerate(comp) if c > 0}
        m = min(per.values())
        leftover = tuple(a - m * c for a, c in zip(counts, comp, strict=True))
        limiting = tuple(k for k, v in per.items() if v == m)
    used = m * target.size
    return CompositionFit(molecules=m, robots_used=used, total=total,
                          max_exact=used / total if total else 0.0, leftover=leftover,
                          limiting=limiting)


def target_counts(target: Target, S: int) -> tuple[np.ndarray, int, int]:
    """Per-type counts, shape code and size of a target, for an RL observation.

    Parameters
    ----------
    target : Target
    S : int
        Length of the counts vector, >= the number of types of the target's symbol table
        (extra entries are zero).

    Returns
    -------
    counts : (S,) int64 array
        The formula's counts (a labelled shape: the label's; an unlabelled shape or a mixture:
        zeros).
    shape_code : int
        :data:`SHAPE_CODES`: 0 formula, 1 ring, 2 chain, 3 star, 4 mixture.
    size : int
        Robots per target molecule (a mixture: 0).
    """
    if not isinstance(target, Target):
        raise ValueError(
            f"target_counts: expected a target (parse_target(...)), found "
            f"{type(target).__name__}; fix: call parse_target(spec, symbols) first."
        )
    s_types = len(target.symbols)
    S = check_int("target_counts: S (the number of species slots)", S, min=s_types,
                  fix=f"pass the observation's number of species slots (the target has "
                      f"{s_types} types).")
    counts = np.zeros(S, dtype=np.int64)
    if isinstance(target, MixtureTarget):
        return counts, SHAPE_CODES["mixture"], 0
    if isinstance(target, FormulaTarget):
        counts[:s_types] = target.composition
        return counts, SHAPE_CODES["formula"], target.size
    if target.composition is not None:
        counts[:s_types] = target.composition
    return counts, SHAPE_CODES[target.kind], target.size
