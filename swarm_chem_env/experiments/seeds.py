"""The seed ranges reserved for evaluation, in one place.

A result is scored on *fresh* seeds: swarms no training or search run started from. Each range
below is half-open ``[start, stop)``. The learners train on :data:`TRAIN_SEED_BASE` · (seed + 1)
+ k (``train/rspg_bond_design.py``, ``train/marl_bond_design.py``), the searches on small
integers; :func:`check_disjoint` proves a set of training seeds stays outside a range.

The values are the ones the committed results were made with (``design_full_size.py``'s
10 000 + k; the bridge benchmarks' 10⁶ + k, 2·10⁶ + k, 3·10⁶ + k and 4·10⁶ + k; the amortised
learner's fine-tuning swarms 500 000 + k): changing one would change every committed table.

One overlap is kept for that reason: the bridge ranges start at 10⁶ … 4·10⁶, which are also the
first training seeds of learner seeds 0 … 3 (``bridge_design.py`` trains with seed 1 on the
``bridge:D`` targets, and scores its moves from 2·10⁶ + k on ``bridge:moves``). New evaluations
use :data:`MARL_EVAL` or :data:`DESIGN_EVAL`, which no learner seed below 1999 reaches.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

__all__ = ["SeedRange", "DESIGN_EVAL", "FINETUNE", "BRIDGE_FRESH", "BRIDGE_MOVES",
           "BRIDGE_PERMOVE", "BRIDGE_RECONNECT", "MARL_EVAL", "EVAL_SEED0", "FINETUNE_SEED0",
           "TRAIN_SEED_BASE", "RESERVED", "eval_seeds", "check_disjoint", "SeedOverlapError"]


class SeedOverlapError(ValueError):
    """Training seeds that fall inside a reserved evaluation range."""


@dataclass(frozen=True)
class SeedRange:
    """The half-open seed range ``[start, stop)`` reserved for one purpose."""

    name: str
    start: int
    stop: int

    def seeds(self, n: int, offset: int = 0) -> list[int]:
        """The first ``n`` seeds of the range (from ``start + offset``): episode k of an
        evaluation starts from ``start + offset + k``."""
        if not (isinstance(n, int) and n >= 0 and isinstance(offset, int) and offset >= 0):
            raise ValueError(f"{self.name}.seeds: expected counts n >= 0, offset >= 0, found "
                             f"n={n!r}, offset={offset!r}")
        if self.start + offset + n > self.stop:
            raise ValueError(f"{self.name}.seeds: expected at most {self.stop - self.start} "
                             f"seeds in [{self.start}, {self.stop}), found n={n}, "
                             f"offset={offset}; fix: fewer evaluation episodes")
        return [self.start + offset + k for k in range(n)]

    def __contains__(self, seed: object) -> bool:
        return isinstance(seed, int) and self.start <= seed < self.stop


#: the design benchmarks' fresh seeds (``design_full_size``, ``design_learners``,
#: ``design_amortised``, ``design_composition``, ``design_schedules``, ``design_benchmark``)
DESIGN_EVAL = SeedRange("DESIGN_EVAL", 10_000, 100_000)
#: the amortised learner's fine-tuning swarms (500 000 + learner seed)
FINETUNE = SeedRange("FINETUNE", 500_000, 600_000)
#: the bridge benchmarks: success against distance, reconnection after the moves, and the
#: swarms the per-move design runs from
BRIDGE_FRESH = SeedRange("BRIDGE_FRESH", 1_000_000, 1_100_000)
BRIDGE_MOVES = SeedRange("BRIDGE_MOVES", 2_000_000, 2_100_000)
BRIDGE_PERMOVE = SeedRange("BRIDGE_PERMOVE", 3_000_000, 3_100_000)
#: the reconnection-against-distance runs (``bridge_reconnect.py``)
BRIDGE_RECONNECT = SeedRange("BRIDGE_RECONNECT", 4_000_000, 4_100_000)
#: multi-agent evaluation episodes: far above every training seed of the learners (10⁶ ·
#: (seed + 1) + k stays below it for seed < 1999), below 2³¹ (an int32 seed everywhere)
MARL_EVAL = SeedRange("MARL_EVAL", 2_000_000_000, 2_100_000_000)

#: the first design evaluation seed (``benchmarks/design_full_size.py``'s ``EVAL_SEED0``)
EVAL_SEED0 = DESIGN_EVAL.start
FINETUNE_SEED0 = FINETUNE.start
#: the learners' training swarms are seeded ``TRAIN_SEED_BASE * (seed + 1) + k``
TRAIN_SEED_BASE = 1_000_000

RESERVED = (DESIGN_EVAL, FINETUNE, BRIDGE_FRESH, BRIDGE_MOVES, BRIDGE_PERMOVE, BRIDGE_RECONNECT,
            MARL_EVAL)


def eval_seeds(n: int, reserved: SeedRange = DESIGN_EVAL, offset: int = 0) -> list[int]:
    """The ``n`` evaluation seeds of ``reserved`` (default: the design benchmarks' 10 000 + k)."""
    return reserved.seeds(n, offset)


def check_disjoint(training: Iterable[int], reserved: SeedRange = MARL_EVAL) -> None:
    """Raise :class:`SeedOverlapError` if any training seed lies in ``reserved``."""
    bad = sorted({int(s) for s in training if int(s) in reserved})
    if bad:
        raise SeedOverlapError(
            f"expected training seeds outside the reserved {reserved.name} range "
            f"[{reserved.start}, {reserved.stop}), found {bad[:5]}"
            f"{' ...' if len(bad) > 5 else ''}; fix: train on other seeds (the evaluation "
            "ranges are in swarm_chem_env.experiments.seeds)")
