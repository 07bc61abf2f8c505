"""Two dispatch methods on Manhattan (the paper's Original and Speed-up), side by side:
service rate and mean wait per 10 minutes, plotted with matplotlib.

    python python/examples/compare_methods.py [--data ../shared/data] [--out methods.png]

Without the real data it runs on the embedded default grid city.
"""

import argparse
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import ridepool  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("--data", default="../shared/data")
ap.add_argument("--out", default="methods.png")
args = ap.parse_args()

data = pathlib.Path(args.data)
if (data / "manhattan").is_dir():
    base = ridepool.Scenario(
        network=str(data / "manhattan"),
        requests=str(data / "nyc-2016-01" / "requests_10.csv"),
        window="07:30-08:30", vehicles=500, capacity=4, max_wait_s=120, max_delay_s=240,
    )
else:
    base = ridepool.Scenario(vehicles=60, max_wait_s=120, max_delay_s=240)

runs = {m: ridepool.simulate(base.replace(method=m)) for m in ("original", "speedup")}

fig, (a, b, c) = plt.subplots(1, 3, figsize=(13, 3.8))
for name, run in runs.items():
    r = run.requests
    r["slot"] = (r.request_time_s // 600) * 600 / 3600
    per = r.groupby("slot").agg(service=("status", lambda s: (s == "served").mean()),
                                wait=("wait_s", "mean"))
    a.plot(per.index, per.service, marker="o", label=name)
    b.plot(per.index, per.wait, marker="o", label=name)
    c.plot(run.epochs.time_s / 3600, run.epochs.epoch_s, label=name)
    print(f"{name:9s} {run}")
a.set(title="service rate per 10 min", xlabel="hour of day", ylim=(0, 1.02))
b.set(title="mean wait (s) per 10 min", xlabel="hour of day")
c.set(title="dispatch time per epoch (s)", xlabel="hour of day", yscale="log")
for ax in (a, b, c):
    ax.grid(alpha=0.3)
    ax.legend()
fig.tight_layout()
fig.savefig(args.out, dpi=120)
print("figure:", args.out)
