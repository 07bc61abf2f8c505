"""A rebalancer written in Python: each idle vehicle goes to the origin of the oldest
unserved request nobody else is heading to (greedy, oldest first), compared with the
built-in one-to-one rebalancing of the Speed-up method and with none.

    python python/examples/custom_rebalancer.py [--data ../shared/data]

The callback sees the idle vehicles (ids and nodes), the unserved requests and the
dispatcher's own proposal, as numpy arrays, and returns (vehicle, node) pairs; ridepool
checks the answer (idle vehicles only, each once, nodes of the network) and the auditor checks
the run.
"""

import argparse
import pathlib

import ridepool

ap = argparse.ArgumentParser()
ap.add_argument("--data", default="../shared/data")
args = ap.parse_args()

data = pathlib.Path(args.data)
if (data / "manhattan").is_dir():
    base = ridepool.Scenario(
        network=str(data / "manhattan"),
        requests=str(data / "nyc-2016-01" / "requests_10.csv"),
        window="07:30-08:30", vehicles=300, capacity=4, max_wait_s=120, max_delay_s=240,
        method="speedup",
    )
else:
    base = ridepool.Scenario(vehicles=60, max_wait_s=120, max_delay_s=240, method="speedup")


def oldest_first(view):
    """Idle vehicles, in id order, to the oldest unserved requests' origins."""
    idle = view["idle"]["vehicle"]
    order = view["unserved"]["time_s"].argsort()
    origins = view["unserved"]["origin"][order]
    return list(zip(idle.tolist(), origins.tolist()))  # zip stops at the shorter


rows = []
for label, sim in [
    ("none", ridepool.Simulation(base.replace(techniques={"rebalancer": "none"}))),
    ("one-to-one (built in)", ridepool.Simulation(base)),
    ("oldest-first (Python)", ridepool.Simulation(base, rebalance=oldest_first)),
]:
    run = sim.run()
    s = run.summary
    rows.append((label, s["service_rate"], s["mean_wait_s"], s["rebalancing_km"], s["audit_violations"]))

print(f"{'rebalancer':24s} {'service':>8s} {'wait s':>8s} {'rebal km':>9s} {'audit':>6s}")
for label, rate, wait, km, audit in rows:
    print(f"{label:24s} {rate:8.4f} {wait:8.1f} {km:9.1f} {audit:6d}")
