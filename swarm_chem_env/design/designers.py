"""The search methods as designers: one interface for what proposes classes to evaluate.

A :class:`Designer` is asked for up to k new canonical classes (:meth:`~Designer.ask`), the
caller evaluates them, and tells it the evaluations (:meth:`~Designer.tell`); ``ask`` returns
None once the designer has nothing more to propose, and ``note`` then says why it stopped
before its budget, if it did. :func:`swarm_chem_env.design.search.search` drives the
designers with one loop (the budget is theirs: each is built for ``n_classes``); three are
here:

- :class:`ExhaustiveDesigner`: every class of the space, in class-id order;
- :class:`RandomDesigner`: classes drawn uniformly (raw actions canonicalised, repeats
  skipped), fixed before any episode runs;
- :class:`TPEDesigner`: Optuna's TPE sampler, asked a batch at a time; a class already
  evaluated is told its value at once without spending budget.

The learners are designers too: the risk-seeking learner
(:class:`~.learners.rspg.Learner`, the search's ``rspg``) and the per-species learners
(:class:`~.learners.per_species.IndependentLearners`) sample a batch from their policy per
``ask`` and take their update step on ``tell``; :class:`SampleLedger` is the bookkeeping they
share (which class each sample fell in, what was told, the class budget).

Every method ranks what it evaluated by the one rule of :mod:`.tally`.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from typing import Any, Protocol

import numpy as np

from ..physics.constraints import Constraints
from .canonical import action_constraints, action_id, action_nvec, canonical, enumerate_classes

__all__ = ["MAX_DUPLICATES", "Candidate", "Designer", "ExhaustiveDesigner", "RandomDesigner",
           "SampleLedger", "TPEDesigner", "class_of_action"]

#: TPE stops after this many consecutive suggestions of already evaluated classes (random
#: after 100 times as many draws)
MAX_DUPLICATES = 2000

#: a class to evaluate: (class id, canonical setting)
Candidate = tuple[int, Constraints]


class Designer(Protocol):
    """Proposes canonical classes to evaluate and learns from their evaluations."""

    note: str | None  # why it stopped before its budget, if it did

    def ask(self, k: int) -> list[Candidate] | None:
        """Up to ``k`` distinct classes not proposed before (None: nothing more)."""

    def tell(self, evaluations: Sequence[Any]) -> None:
        """The evaluations (:class:`~.search.Evaluation`) of the classes last asked for."""


def class_of_action(action, S: int, max_bond: int, counts) -> Candidate:
    """``(class id, canonical setting)`` of a sampler's action (in range by construction):
    decoded and canonicalised once."""
    c = canonical(action_constraints(action, S, checked=True), counts)
    return action_id(c, max_bond), c


class _ListDesigner:
    """Proposes a list of classes fixed in advance, ``k`` at a time."""

    def __init__(self, classes: list[Candidate], note: str | None = None):
        self.classes, self.note, self._next = classes, note, 0

    def ask(self, k: int) -> list[Candidate] | None:
        if self._next >= len(self.classes):
            return None
        out = self.classes[self._next:self._next + k]
        self._next += len(out)
        return out

    def tell(self, evaluations: Sequence[Any]) -> None:
        pass  # the list is fixed: nothing to learn


class ExhaustiveDesigner(_ListDesigner):
    """Every class of ``enumerate_classes(S, max_bond, counts)``, in class-id order."""

    def __init__(self, S: int, max_bond: int, counts):
        settings = (Constraints(b, o) for b, o in enumerate_classes(S, max_bond, counts))
        super().__init__(sorted(((action_id(c, max_bond), c) for c in settings),
                                key=lambda c: c[0]))


class RandomDesigner(_ListDesigner):
    """``n_classes`` distinct classes (at most ``total``, the space's size when known), drawn
    as raw actions from ``numpy.random.default_rng(seed)`` and canonicalised."""

    def __init__(self, S: int, max_bond: int, counts, n_classes: int, total: int | None,
                 seed: int):
        rng = np.random.default_rng(seed)
        nvec = action_nvec(S, max_bond)
        chosen: list[Candidate] = []
        seen: set[int] = set()
        streak = 0
        note = None
        target_n = n_classes if total is None else min(n_classes, total)
        while len(chosen) < target_n:
            cid, setting = class_of_action(rng.integers(0, nvec), S, max_bond, counts)
            if cid in seen:
                streak += 1
                if streak >= 100 * MAX_DUPLICATES:
                    note = (f"random: {streak} draws in a row gave classes already drawn; "
                            f"stopped after {len(chosen)} classes")
                    break
                continue
            streak = 0
            seen.add(cid)
            chosen.append((cid, setting))
        if total is not None and len(chosen) == total and n_classes > total:
            note = f"random: every class ({total}) evaluated before the budget ran out"
        super().__init__(chosen, note)


class TPEDesigner:
    """Optuna's ``TPESampler(seed=seed, constant_liar=True)``: one ``suggest_int`` per
    MultiDiscrete entry (``bound[<species>]`` in 1..max_bond, ``orbitals[<a>-><b>]`` in
    0..max_bond, ``names`` the species); up to ``n_classes`` classes (at most ``total``)."""

    def __init__(self, S: int, max_bond: int, counts, n_classes: int, total: int | None,
                 seed: int, names: Sequence[str]):
        import optuna

        optuna.logging.set_verbosity(optuna.logging.WARNING)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            sampler = optuna.samplers.TPESampler(seed=seed, constant_liar=True)
        self.study = optuna.create_study(direction="maximize", sampler=sampler)
        self.params = []
        for i in range(S):
            self.params.append((f"bound[{names[i]}]", 1, max_bond))
            self.params.extend((f"orbitals[{names[i]}->{names[k]}]", 0, max_bond)
                               for k in range(S))
        self.S, self.max_bond, self.counts = S, max_bond, counts
        self.n_classes, self.total = n_classes, total
        self.remaining = n_classes if total is None else min(n_classes, total)
        self.values: dict[int, float] = {}  # class id -> mean graded, every class told
        self.note: str | None = None
        self._trials: list[tuple[Any, int]] = []
        self._new = 0
        self._stuck = False

    def _suggest(self):
        """One trial and the class of its suggestion."""
        import optuna

        trial = self.study.ask()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            raw = [trial.suggest_int(n, lo, hi) for n, lo, hi in self.params]
        action = [v - 1 if j % (self.S + 1) == 0 else v for j, v in enumerate(raw)]
        return trial, class_of_action(action, self.S, self.max_bond, self.counts)

    def ask(self, k: int) -> list[Candidate] | None:
        """Up to ``k`` new classes; a suggestion of a class already evaluated is told its value
        at once (free), one already in this batch once the batch is told."""
        if self.remaining <= 0 or self._stuck:
            return None
        want = min(k, self.remaining)
        new: dict[int, Constraints] = {}
        self._trials = []
        streak = 0
        while len(new) < want:
            trial, (cid, setting) = self._suggest()
            if cid in self.values:  # free: the study learns the value again
                self.study.tell(trial, self.values[cid])
            elif cid in new:  # already in this batch: told once the batch is evaluated
                self._trials.append((trial, cid))
            else:
                streak = 0
                self._trials.append((trial, cid))
                new[cid] = setting
                continue
            streak += 1
            if streak >= MAX_DUPLICATES:
                self._stuck = True
                break
        self._new = len(new)
        return list(new.items())

    def tell(self, evaluations: Sequence[Any]) -> None:
        for ev in evaluations:
            self.values[ev.class_id] = ev.graded
        for trial, cid in self._trials:
            self.study.tell(trial, self.values[cid])
        self._trials = []
        self.remaining -= self._new
        if self._stuck:
            self.note = (f"tpe: {MAX_DUPLICATES} suggestions in a row were classes already "
                         f"evaluated; stopped after {len(self.values)} classes")
        elif (self.total is not None and len(self.values) == self.total
              and self.n_classes > self.total):
            self.note = f"tpe: every class ({self.total}) evaluated before the budget ran out"


class SampleLedger:
    """The designer's side of a learner that samples a batch per round (:mod:`.learners`).

    :meth:`offer` takes the class of every sample of a batch, in sample order, and returns the
    distinct classes not evaluated yet (trimmed to what the budget still pays for): what
    ``ask`` returns. A sample in a class already evaluated is free: it is told that class's
    value. :meth:`told` stores the evaluations of what was offered and returns, per sample with
    a value, ``(sample index, evaluation)``: what the learner's update takes. With
    ``n_classes`` (the search's budget in classes; None: no limit) and ``total`` (classes in
    the space, None: unknown) it stops like :class:`TPEDesigner`: once the budget or the space
    is spent, or after :data:`MAX_DUPLICATES` samples in a row of evaluated classes, with a
    ``note`` naming ``name``.
    """

    def __init__(self, name: str, n_classes: int | None = None, total: int | None = None):
        self.name, self.n_classes, self.total = name, n_classes, total
        self.remaining = (None if n_classes is None
                          else n_classes if total is None else min(n_classes, total))
        self.values: dict[int, Any] = {}  # class id -> its evaluation, every class told
        self.note: str | None = None
        self._samples: list[int] = []
        self._streak = 0
        self._stuck = False

    def done(self) -> bool:
        """Nothing more to ask: the budget (or the space) is spent, or the sampler is stuck."""
        return self._stuck or (self.remaining is not None and self.remaining <= 0)

    def offer(self, classes: Sequence[Candidate]) -> list[Candidate]:
        """The distinct new classes of a batch whose samples fell in ``classes``."""
        self._samples = [cid for cid, _ in classes]
        new: dict[int, Constraints] = {}
        for cid, setting in classes:
            if cid in self.values or cid in new:
                continue
            if self.remaining is not None and len(new) >= self.remaining:
                continue  # the budget is spent: the sample gets no value, no update
            new[cid] = setting
        self._streak = 0 if new else self._streak + len(classes)
        self._stuck = self._streak >= MAX_DUPLICATES
        return list(new.items())

    def told(self, evaluations: Sequence[Any]) -> tuple[list[Any], list[tuple[int, Any]]]:
        """``(the evaluations of classes not told before, [(sample index, evaluation), ...]
        for every sample of the last batch whose class has a value)``."""
        fresh = [ev for ev in evaluations if ev.class_id not in self.values]
        for ev in fresh:
            self.values[ev.class_id] = ev
        if self.remaining is not None:
            self.remaining -= len(fresh)
        if self._stuck:
            self.note = (f"{self.name}: {MAX_DUPLICATES} samples in a row were classes already "
                         f"evaluated; stopped after {len(self.values)} classes")
        elif (self.total is not None and self.n_classes is not None
              and len(self.values) == self.total and self.n_classes > self.total):
            self.note = (f"{self.name}: every class ({self.total}) evaluated before the budget "
                         f"ran out")
        samples = [(i, self.values[cid]) for i, cid in enumerate(self._samples)
                   if cid in self.values]
        return fresh, samples
