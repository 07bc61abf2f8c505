#!/usr/bin/env python3
"""Per-cell summary of the assignment ILP over a grid's epochs.csv files (Markdown table).

    python3 scripts/ilp_summary.py out/paper-table1-nodes [filter]

For each cell: epochs that had an ILP, how many were integral at the LP (after triangle cuts
included), solved to proven optimality, or stopped by a MIP time or node limit (the incumbent
then kept), and the gap to the LP bound in the limited epochs (median / max).
"""
import csv
import pathlib
import re
import statistics
import sys

COMPONENTS = re.compile(
    r"(\d+) components by the solver \((\d+) with an integral LP(?:, \d+ of them after cuts)?\)"
)


def lp_integral(status):
    """Every part of the epoch's ILP was settled by its LP: the whole problem's LP was
    integral, or (components solved apart) every component's was."""
    # "Optimal (integral LP)", or "Optimal (integral LP with N cuts)" after triangle cuts.
    if status.startswith("Optimal (integral LP"):
        return True
    m = COMPONENTS.search(status)
    return bool(m) and m.group(1) == m.group(2) and not is_limited(status)


def is_limited(status):
    """A MIP time, node or solution limit stopped (a component of) the epoch's ILP."""
    return any(k in status for k in ("TimeLimit", "SolutionLimit", "IterationLimit", "stopped"))


root = pathlib.Path(sys.argv[1])
flt = sys.argv[2] if len(sys.argv) > 2 else ""
print("| cell | ILP epochs | integral LP | proven optimal (MIP) | MIP limit bound | gap median / max (limited epochs) |")
print("|---|---|---|---|---|---|")
for d in sorted((root / "cells").iterdir()):
    if flt not in d.name or not (d / "epochs.csv").exists():
        continue
    rows = [r for r in csv.DictReader(open(d / "epochs.csv")) if r["ilp_status"] != "Empty"]
    integral = sum(lp_integral(r["ilp_status"]) for r in rows)
    limited = [r for r in rows if is_limited(r["ilp_status"])]
    optimal = len(rows) - integral - len(limited)
    gaps = sorted(float(r["ilp_gap"]) for r in limited)
    g = f"{statistics.median(gaps):.2%} / {gaps[-1]:.2%}" if gaps else "–"
    name = d.name.replace("max_wait_s=", "Ω=").replace("_max_delay_s=", "/")
    print(f"| {name} | {len(rows)} | {integral} | {optimal} | {len(limited)} | {g} |")
