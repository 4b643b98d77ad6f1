"""The MARL results: learned controllers on ``water-mini`` against the paper's GibbsPolicy.

A thin command line over :mod:`swarm_chem_env.marl.protocol` (its docstring says what is run
and written). Resumable: a run whose folder holds ``policy.pt`` is not trained again, an
evaluation whose ``eval.json`` matches is not rerun — kill it and start it again at will::

    python benchmarks/marl_protocol.py --out docs/results/marl              # the committed results
    python benchmarks/marl_protocol.py --plan tiny --out /tmp/marl_tiny      # the CI smoke size
    python benchmarks/marl_protocol.py --only ippo-deepsets,bc-deepsets ...  # a subset (parallel)

``--only`` trains just the named configurations (two processes with disjoint ``--only`` lists
share the work of one plan); the tables are written when every run of the plan is present.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import time

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

from swarm_chem_env.marl.protocol import PLANS, run  # noqa: E402


def _one_thread() -> None:
    """One torch thread: small matrices on a shared machine run slower with more."""
    try:
        import torch
    except ImportError:
        return
    torch.set_num_threads(1)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="benchmarks/marl_protocol.py", description=__doc__.split(
        "\n")[0])
    p.add_argument("--plan", choices=sorted(PLANS), default="full")
    p.add_argument("--out", default="docs/results/marl")
    p.add_argument("--only", default="", help="comma-separated configuration names to train")
    a = p.parse_args(argv)
    plan = PLANS[a.plan]
    if a.only:
        names = set(filter(None, a.only.split(",")))
        unknown = names - {s.name for s in plan.specs}
        if unknown:
            p.error(f"--only: unknown configuration(s) {sorted(unknown)}; the plan has "
                    f"{[s.name for s in plan.specs]}")
        plan = dataclasses.replace(plan, specs=tuple(s for s in plan.specs if s.name in names),
                                   transfer=())
    _one_thread()
    t0 = time.perf_counter()
    run(plan, a.out)
    print(f"wall {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
