"""The 3-D presets against the 2-D ones: molecules, the target census and the fraction of the
ideal count, from a ``swarm-chem reproduce`` store of the 3-D presets.

    swarm-chem reproduce water-3d methane-3d polyamines-3d --runs 20 --out runs/reproduce-3d
    python benchmarks/three_d_results.py runs/reproduce-3d --out docs/results/three_d

For each 3-D experiment in the store it reads every run's last iteration (``final.json``: the
paper's metrics and the census) and reports, as mean ± half-width of the 99 % Student-t
interval over the runs (:func:`swarm_chem_env.experiments.t_interval`): the molecules, the
complete target molecules (the census count of water's H2O, methane's CH4, polyamines'
C2H8N2), each as a fraction of the ideal count (every robot in one; 60, 36, 15), the remaining
bonds and the velocity error, with the runs that made the ideal census, beside the 2-D
preset's row of the reference summary (default ``docs/results/summary.csv``, the paper's
100-run protocol). Writes ``table.md``, ``table.csv`` and ``results.json`` to ``--out`` and
copies the store's ``summary.md`` / ``summary.csv`` / ``fig_metrics.png`` /
``fig_snapshots.png`` there (``swarm-chem summarize`` writes them); the last line printed is
one JSON object.
"""

from __future__ import annotations

import argparse
import csv
import json
import shutil
from pathlib import Path

from swarm_chem_env import load_config
from swarm_chem_env.chemistry import formula
from swarm_chem_env.experiments import t_interval
from swarm_chem_env.experiments.cache import portable
from swarm_chem_env.experiments.tables import Column, fmt_ci, write_csv, write_markdown
from swarm_chem_env.reproduce.store import list_runs, load_experiment

TARGETS = {"water": {"H": 2, "O": 1}, "methane": {"C": 1, "H": 4},
           "polyamines": {"C": 2, "H": 8, "N": 2}}
CONFIDENCE = 0.99


def target_of(name: str) -> tuple[str, dict[str, int]]:
    """(the 2-D preset, the target formula's atoms) of a 3-D preset name."""
    base = name.removesuffix("-3d")
    if base == name or base not in TARGETS:
        raise SystemExit(f"{name}: expected one of {[k + '-3d' for k in TARGETS]}")
    return base, TARGETS[base]


def ideal(config, atoms: dict[str, int]) -> int:
    """The most target molecules the swarm's robots can make."""
    have = {s.symbol: s.count for s in config.species}
    return min(have.get(sym, 0) // k for sym, k in atoms.items())


def reference_rows(path: Path) -> dict[str, dict]:
    with open(path, newline="") as fh:
        return {r["experiment"]: r for r in csv.DictReader(fh)}


def experiment_row(store: Path, name: str, ref: dict[str, dict]) -> dict:
    base, atoms = target_of(name)
    e = load_experiment(store, name)
    cfg = load_config(name)
    full = ideal(cfg, atoms)
    target = formula(atoms)
    finals = [f["final"] for f in e.finals]
    census = [f["census"].get(target, 0) for f in e.finals]
    mol = t_interval([f["molecules"] for f in finals], CONFIDENCE)
    cen = t_interval(census, CONFIDENCE)
    rem = t_interval([f["remaining_bonds"] for f in finals], CONFIDENCE)
    vel = t_interval([f["velocity_error"] for f in finals], CONFIDENCE)
    formulas: dict[str, float] = {}
    for f in e.finals:
        for k, v in f["census"].items():
            formulas[k] = formulas.get(k, 0.0) + v / len(e.finals)
    row = {"experiment": name, "runs": len(e.runs), "seeds": f"{min(e.seeds)}–{max(e.seeds)}",
           "steps": e.steps, "ideal": full, "target": target,
           "molecules": mol.point, "molecules_ci": mol.half_width,
           "molecules_fraction": mol.point / full,
           "target_complete": cen.point, "target_complete_ci": cen.half_width,
           "target_fraction": cen.point / full,
           "runs_with_ideal_census": sum(c == full for c in census),
           "remaining_bonds": rem.point, "remaining_bonds_ci": rem.half_width,
           "velocity_error": vel.point, "velocity_error_ci": vel.half_width,
           "mean_census": {k: round(v, 3) for k, v in sorted(formulas.items(),
                                                              key=lambda kv: -kv[1])}}
    r2 = ref.get(base)
    if r2 is not None:
        m2 = float(r2["molecules_mean"])
        row.update({"ref_experiment": base, "ref_runs": int(r2["n_runs"]),
                    "ref_molecules": m2, "ref_molecules_ci": float(r2["molecules_ci"]),
                    "ref_molecules_fraction": m2 / ideal(load_config(base), atoms),
                    "ref_remaining_bonds": float(r2["remaining_bonds_mean"]),
                    "ref_remaining_bonds_ci": float(r2["remaining_bonds_ci"]),
                    "ref_velocity_error": float(r2["velocity_error_mean"]),
                    "ref_velocity_error_ci": float(r2["velocity_error_ci"])})
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("store", type=Path, help="a `swarm-chem reproduce --out` directory")
    ap.add_argument("--reference", type=Path, default=Path("docs/results/summary.csv"),
                    help="the 2-D summary.csv to compare with")
    ap.add_argument("--out", type=Path, default=Path("docs/results/three_d"))
    args = ap.parse_args()
    if not args.reference.is_file():
        ap.error(f"--reference {args.reference}: no such file; expected the summary.csv of "
                 "`swarm-chem reproduce` on the 2-D presets")
    names = [name for name in TARGETS if list_runs(args.store, f"{name}-3d")]
    if not names:
        ap.error(f"{args.store}: no stored runs of {[k + '-3d' for k in TARGETS]}")
    ref = reference_rows(args.reference)
    rows = [experiment_row(args.store, f"{n}-3d", ref) for n in names]
    args.out.mkdir(parents=True, exist_ok=True)

    def ci(r, key, digits=2):
        return "—" if key not in r else fmt_ci(r[key], r[key + "_ci"], digits)

    def frac(r, key):
        return "—" if key not in r else f"{r[key]:.3f}"

    cells = [{"experiment": r["experiment"], "runs": r["runs"],
              "molecules (3-D)": ci(r, "molecules"), "molecules (2-D)": ci(r, "ref_molecules"),
              "of ideal (3-D)": frac(r, "molecules_fraction"),
              "of ideal (2-D)": frac(r, "ref_molecules_fraction"),
              "target complete (3-D)": f"{ci(r, 'target_complete')} {r['target']}",
              "runs with the ideal census": f"{r['runs_with_ideal_census']} of {r['runs']}",
              "remaining bonds (3-D)": ci(r, "remaining_bonds"),
              "remaining bonds (2-D)": ci(r, "ref_remaining_bonds"),
              "velocity error (3-D)": ci(r, "velocity_error"),
              "velocity error (2-D)": ci(r, "ref_velocity_error")} for r in rows]
    flat = [{k: v for k, v in r.items() if k != "mean_census"} for r in rows]
    notes = [f"Mean over the runs at the last iteration ± half-width of the {CONFIDENCE:.0%} "
             "Student-t interval; 2-D: the paper's protocol (100 runs, seeds 1–100).",
             "ideal: every robot in a target molecule (water 60 H2O, methane 36 CH4, "
             "polyamines 15 C2H8N2); target complete: the census count of that formula.",
             *[f"{r['experiment']}: mean census {r['mean_census']}" for r in rows]]
    write_csv(args.out / "table.csv", flat)
    write_markdown(args.out / "table.md", cells, [Column(k) for k in cells[0]],
                   caption=f"3-D presets ({rows[0]['runs']} runs × {rows[0]['steps']} "
                           "iterations) against the 2-D presets", notes=notes)
    for fig in ("fig_metrics.png", "fig_snapshots.png", "summary.md", "summary.csv"):
        if (args.store / fig).is_file():
            shutil.copyfile(args.store / fig, args.out / fig)
    res = {"store": portable(args.store), "reference": portable(args.reference),
           "confidence": CONFIDENCE, "rows": rows}
    (args.out / "results.json").write_text(json.dumps(res, indent=2) + "\n")
    print((args.out / "table.md").read_text())
    print(json.dumps({"experiments": len(rows), "out": portable(args.out)}))


if __name__ == "__main__":
    main()
