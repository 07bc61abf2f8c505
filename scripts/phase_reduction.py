#!/usr/bin/env python3
"""Time of each method against `original` per phase, from a grid's results.csv (Markdown).

    python3 scripts/phase_reduction.py out/paper-table1-nodes/results.csv

Per (vehicles, capacity, Ω/Δ): RV + RTV seconds (the phases the paper's speed-ups target),
ILP + rebalancing seconds, and the reductions of `speedup` and `proactive` against `original`.
"""
import csv
import sys

rows = list(csv.DictReader(open(sys.argv[1])))
key = lambda r: (int(r["capacity"]), float(r["max_wait_s"]), int(r["vehicles"]))
by = {}
for r in rows:
    by.setdefault(key(r), {})[r["method"]] = r
print("| vehicles | cap | Ω/Δ | method | RV+RTV original (s) | RV+RTV method (s) | reduction | ILP+rebal. original (s) | ILP+rebal. method (s) |")
print("|---|---|---|---|---|---|---|---|---|")
red = {}
for k in sorted(by):
    m = by[k]
    if "original" not in m:
        continue
    o = m["original"]
    ph = lambda r: float(r["rv_s"]) + float(r["rtv_s"])
    il = lambda r: float(r["ilp_s"]) + float(r["rebalance_s"])
    for name in ("speedup", "proactive"):
        if name not in m:
            continue
        r = m[name]
        x = 1 - ph(r) / ph(o)
        red.setdefault((name, k[1]), []).append(x)
        print(f"| {k[2]} | {k[0]} | {o['max_wait_s']}/{o['max_delay_s']} | {name} | {ph(o):.1f} | {ph(r):.1f} | {x:.1%} | {il(o):.1f} | {il(r):.1f} |")
print()
for (name, w), xs in sorted(red.items()):
    print(f"* {name}, Ω = {w:.0f} s: mean RV+RTV reduction {sum(xs)/len(xs):.1%} over {len(xs)} cells")
