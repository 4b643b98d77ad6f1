"""What a designer has seen, and the one rule that ranks it.

Every design method — the searches of :mod:`.search` and the learners of :mod:`.learners` —
ranks what it evaluated by one rule, :func:`ranking_key`: **higher mean graded score, then
higher mean exact score, then more episodes, then the smaller class id** (``by="exact"``: the
two means swapped). A search evaluates every class on the same seeds, so the episodes never
break a tie there; a learner re-draws its good classes, and among equal means the one seen more
often is the surer proposal.

A learner keeps a **tally**: ``{(target spec, key): TallyEntry}``, one entry per class (key: the
class id), per schedule (a tuple of class ids, one per decision) or per composition design
(:func:`design_key`), added to episode by episode with :func:`record`. The best entry of each
target is its :class:`Proposal` (:func:`best_proposals`; :func:`best_classes` gives them as the
JSON objects of the learners' ``summary.json``). A search's
:class:`~.search.Evaluation` gives the same record (:meth:`~.search.Evaluation.proposal`), and
:func:`record_evaluation` tallies one (a learner driven by a search, episode by episode).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

__all__ = ["CLASS_SPAN", "Proposal", "TallyEntry", "TallyKey", "best_classes", "best_proposals",
           "design_key", "ranked_keys", "ranking_key", "record", "record_evaluation"]

#: a tally key: (target spec, class id | schedule's class ids | composition design key)
TallyKey = tuple[str, int | tuple[int, ...]]

#: a composition's index times this, plus the class id: one int per (counts, class)
CLASS_SPAN = 2**40


def ranking_key(graded: float, exact: float, episodes: int, class_id, by: str = "graded"
                ) -> tuple:
    """The one ranking rule, as a sort key (ascending = best first): higher mean ``graded``,
    then higher mean ``exact`` (``by="exact"``: exact first), then more ``episodes``, then the
    smaller ``class_id`` (a schedule's tuple of class ids: compared decision by decision)."""
    first, second = (exact, graded) if by == "exact" else (graded, exact)
    return (-first, -second, -episodes, class_id)


@dataclass
class TallyEntry:
    """One class's (schedule's, design's) episodes so far: their count and score sums, and its
    canonical setting (per decision for a schedule)."""

    episodes: int
    graded_sum: float
    exact_sum: float
    bound: list
    orbitals: list
    design: dict | None = None  # a composition design: {"composition": ..., "action": ...}

    @property
    def graded(self) -> float:
        """The mean graded score."""
        return self.graded_sum / self.episodes

    @property
    def exact(self) -> float:
        """The mean exact score."""
        return self.exact_sum / self.episodes

    def add(self, graded: float, exact: float) -> None:
        """One more episode."""
        self.episodes += 1
        self.graded_sum += graded
        self.exact_sum += exact

    def key(self, class_id, by: str = "graded") -> tuple:
        """Its :func:`ranking_key`."""
        return ranking_key(self.graded, self.exact, self.episodes, class_id, by)

    def _as_list(self) -> list:
        head = [self.episodes, self.graded_sum, self.exact_sum, self.bound, self.orbitals]
        return head if self.design is None else [*head, self.design]

    # the list form of the earlier tallies, ``[n, Σ graded, Σ exact, bound, orbitals]`` (and the
    # design), for the callers that unpack an entry
    def __iter__(self) -> Iterator[Any]:
        return iter(self._as_list())

    def __getitem__(self, i):
        return self._as_list()[i]

    def __len__(self) -> int:
        return 5 if self.design is None else 6


@dataclass(frozen=True)
class Proposal:
    """What a designer proposes for a target: a canonical setting (or a schedule of them, or a
    composition with one), its mean scores and the episodes behind them."""

    bound: Any  # per species; None for a schedule
    orbitals: Any
    class_id: Any  # int, or a schedule's list of class ids
    graded: float
    exact: float
    episodes: int
    schedule: list | None = None  # [{"bound", "orbitals", "class_id"}, ...] per decision
    composition: dict | None = None  # a composition design's counts
    action: list | None = None  # ... and its action

    def as_dict(self) -> dict:
        """The JSON object of a learner's summary (the key order of ``summary.json``)."""
        scores = {"graded": self.graded, "exact": self.exact, "episodes": self.episodes}
        if self.schedule is not None:
            return {"schedule": self.schedule, "class_id": self.class_id, **scores}
        head = {"bound": self.bound, "orbitals": self.orbitals, "class_id": self.class_id}
        if self.composition is not None:
            head.update(composition=self.composition, action=self.action)
        return {**head, **scores}


def _proposal(key, entry: TallyEntry) -> Proposal:
    """The proposal of the tally entry under ``key`` (a class id, schedule or design key)."""
    scores = {"graded": entry.graded, "exact": entry.exact, "episodes": entry.episodes}
    if entry.design is not None:  # a composition design: its counts, the constraint class alone
        return Proposal(entry.bound, entry.orbitals, key % CLASS_SPAN, **scores,
                        composition=entry.design["composition"], action=entry.design["action"])
    if isinstance(key, tuple):
        steps = [{"bound": b, "orbitals": o, "class_id": c}
                 for b, o, c in zip(entry.bound, entry.orbitals, key, strict=True)]
        return Proposal(None, None, list(key), **scores, schedule=steps)
    return Proposal(entry.bound, entry.orbitals, key, **scores)


def ranked_keys(classes: dict, target: str, by: str = "graded") -> list:
    """The tally keys of ``target`` in ``classes``, best first by :func:`ranking_key`."""
    return sorted((k for k in classes if k[0] == target),
                  key=lambda k: classes[k].key(k[1], by))


def best_proposals(classes: dict, by: str = "graded") -> dict[str, Proposal]:
    """Per target of the tally ``classes``, the :class:`Proposal` of its best entry by
    :func:`ranking_key`."""
    best: dict[str, tuple] = {}
    for (t, cid), entry in classes.items():
        key = entry.key(cid, by)
        if t not in best or key < best[t][0]:
            best[t] = (key, cid, entry)
    return {t: _proposal(cid, entry) for t, (_, cid, entry) in best.items()}


def best_classes(classes: dict, by: str = "graded") -> dict[str, dict]:
    """Per target, its best entry's proposal as a JSON object (:meth:`Proposal.as_dict`):
    ``{"bound", "orbitals", "class_id", "graded", "exact", "episodes"}``; a schedule's is
    ``{"schedule": [{"bound", "orbitals", "class_id"}...], "class_id": [...], ...}``, a
    composition design's adds ``"composition"`` and ``"action"``."""
    return {t: p.as_dict() for t, p in best_proposals(classes, by).items()}


def record(classes: dict, info: dict, schedule: list[dict] | None = None) -> None:
    """Add one episode's scores (its last decision's ``info``) to its class's tally entry;
    with ``schedule`` (every decision's info, D > 1) to its schedule's: the tuple of the
    decisions' classes; an episode of a composition design to its (counts, class)'s."""
    design = None
    if "composition" in info:  # composition + constraints: one design per (counts, class)
        key = (info["target"], design_key(info))
        b, o = list(info["bound"]), [list(r) for r in info["orbitals"]]
        design = {"composition": dict(info["composition"]), "action": list(info["action"])}
    elif schedule is None:
        key = (info["target"], int(info["class_id"]))
        b, o = list(info["bound"]), [list(r) for r in info["orbitals"]]
    else:
        key = (info["target"], tuple(int(i["class_id"]) for i in schedule))
        b = [list(i["bound"]) for i in schedule]
        o = [[list(r) for r in i["orbitals"]] for i in schedule]
    entry = classes.get(key)
    if entry is None:
        entry = classes[key] = TallyEntry(0, 0.0, 0.0, b, o, design)
    entry.add(info["graded"], info["exact"])


def record_evaluation(classes: dict, target: str, evaluation) -> int:
    """Add a search's :class:`~.search.Evaluation` (one class on k seeds) to the tally
    ``classes`` under ``target``: one episode per seed, as :func:`record` adds an episode.
    Returns the episodes added (k)."""
    for r in evaluation.results:
        record(classes, {"target": target, "class_id": r.class_id, "bound": r.bound,
                         "orbitals": r.orbitals, "graded": r.graded, "exact": r.exact})
    return len(evaluation.results)


def design_key(info: dict) -> int:
    """The tally key of a composition-design episode: its counts (mixed radix, base the robot
    budget + 1) times :data:`CLASS_SPAN`, plus its class id."""
    counts = list(info["composition"].values())
    base = sum(counts) + 1
    idx = 0
    for c in counts:
        idx = idx * base + int(c)
    return idx * CLASS_SPAN + int(info["class_id"])
