"""The Python package against the CLI and against itself: the same summary and requests as
`ridepool simulate`, stepping equals simulating, user rebalancers and acceptance rules take
effect and bad answers raise, bad scenarios raise the CLI's messages."""

import json
import subprocess

import numpy as np
import pandas as pd
import pytest

import ridepool

# Figures that measure the machine, not the run.
TIMING = {"wall_s", "startup_s", "oracle_build_s", "mean_epoch_s", "p95_epoch_s", "max_epoch_s", "phase_s"}


def cli_run(cli, toml, out):
    subprocess.run([str(cli), "simulate", "--config", str(toml), "--out", str(out)], check=True,
                   capture_output=True)
    return json.loads((out / "summary.json").read_text()), (out / "requests.csv").read_text()


def comparable(summary):
    return {k: v for k, v in summary.items() if k not in TIMING}


def test_same_summary_and_requests_as_the_cli(cli, small_toml, tmp_path):
    want_summary, want_requests = cli_run(cli, small_toml, tmp_path / "cli")
    run = ridepool.simulate(ridepool.Scenario.from_toml(small_toml), progress=False,
                            out=tmp_path / "py")
    assert comparable(run.summary) == comparable(want_summary)
    assert (tmp_path / "py" / "requests.csv").read_text() == want_requests
    assert len(run.requests) == want_summary["n_requests"]
    assert run.summary["audit_violations"] == 0
    assert isinstance(run.epochs, pd.DataFrame) and "epoch_s" in run.epochs.columns


def test_stepping_to_the_end_equals_simulate(small_toml):
    s = ridepool.Scenario.from_toml(small_toml)
    whole = ridepool.simulate(s, progress=False)
    sim = ridepool.Simulation(s)
    epochs = 0
    while not sim.done:
        stats = sim.step()
        epochs += 1
        assert stats["pool"] >= 0
        v = sim.vehicles()
        assert v["id"].dtype == np.int64 and len(v["id"]) == 60
        assert (v["load"] <= v["capacity"]).all()
        p = sim.pool()
        assert set(p) == {"id", "time_s", "origin", "destination", "vehicle"}
    stepped = sim.finish()
    assert epochs == whole.summary["n_epochs"] == len(stepped.epochs)
    pd.testing.assert_frame_equal(stepped.requests, whole.requests)
    assert comparable(stepped.summary) == comparable(whole.summary)
    with pytest.raises(ValueError, match="already"):
        sim.finish()


def test_a_python_rebalancer_changes_rebalancing_km_and_a_bad_one_raises(small_toml):
    s = ridepool.Scenario.from_toml(small_toml)
    plain = ridepool.simulate(s, progress=False)
    target = int(plain.requests.origin.iloc[0])  # a node of the network
    calls = []

    def to_one_node(view):
        calls.append(len(view["idle"]["vehicle"]))
        assert view["idle"]["vehicle"].dtype == np.int64
        return [(v, target) for v in view["idle"]["vehicle"]]

    steered = ridepool.Simulation(s, rebalance=to_one_node).run(progress=False)
    assert calls and max(calls) > 0
    assert steered.summary["audit_violations"] == 0
    assert steered.summary["rebalancing_km"] > 2 * plain.summary["rebalancing_km"] + 1

    def bad_node(view):
        return [(v, 123456789) for v in view["idle"]["vehicle"]]

    sim = ridepool.Simulation(s, rebalance=bad_node)
    with pytest.raises(ValueError, match=r"rebalancer: vehicle \d+: node 123456789 is not in the network"):
        while not sim.done:
            before = sim.time
            sim.step()
    # That epoch was completed with the dispatcher's own moves: the state is consistent.
    assert sim.time == before + s["epoch_s"]
    partial = sim.finish()
    assert partial.summary["audit_violations"] == 0 and not partial.summary["complete"]
    # A rebalancer that keeps the dispatcher's moves changes nothing.
    run = ridepool.Simulation(s, rebalance=lambda view: None).run(progress=False)
    pd.testing.assert_frame_equal(run.requests, plain.requests)

    def busy_vehicle(view):
        idle = set(view["idle"]["vehicle"].tolist())
        busy = [v for v in range(60) if v not in idle]
        return [(busy[0], target)] if busy else None

    sim = ridepool.Simulation(s, rebalance=busy_vehicle)
    with pytest.raises(ValueError, match=r"rebalancer: vehicle \d+ is not idle"):
        while not sim.done:
            sim.step()


def test_an_acceptance_rule_declines_requests_and_callback_exceptions_propagate(small_toml):
    s = ridepool.Scenario.from_toml(small_toml)
    run = ridepool.Simulation(s, accept=lambda r: r["id"] % 2 == 1).run(progress=False)
    declined = run.requests[run.requests.status == "declined"]
    assert len(declined) == run.summary["n_declined"] == (run.summary["n_requests"] + 1) // 2
    assert (declined.id % 2 == 0).all() and declined.vehicle.isna().all()
    assert run.summary["audit_violations"] == 0

    class Boom(Exception):
        pass

    def boom(r):
        raise Boom("pricing model failed")

    sim = ridepool.Simulation(s, accept=boom)
    with pytest.raises(Boom, match="pricing model failed"):
        while not sim.done:
            sim.step()


def test_bad_scenarios_raise_the_clis_messages(cli, tmp_path):
    def cli_error(*args):
        p = subprocess.run([str(cli), "simulate", *args, "--out", str(tmp_path / "o")],
                           capture_output=True, text=True)
        assert p.returncode != 0
        return p.stderr.strip().splitlines()[-1].removeprefix("error: ")

    with pytest.raises(ValueError) as e:
        ridepool.Scenario(vehicles=0)
    assert str(e.value) == cli_error("--vehicles", "0")

    with pytest.raises(ValueError) as e:
        ridepool.simulate(ridepool.Scenario(network="/no/such/network"), progress=False)
    assert str(e.value) == cli_error("--network", "/no/such/network")

    bad = tmp_path / "bad.toml"
    bad.write_text("vehicle = 3\n")
    with pytest.raises(ValueError) as e:
        ridepool.Scenario(vehicle=3)
    core = str(e.value).removeprefix("scenario: ")
    assert core.startswith("unknown field `vehicle`, expected one of")
    assert core in cli_error("--config", str(bad))
    with pytest.raises(ValueError) as e:
        ridepool.Scenario.from_toml(bad)
    assert str(e.value) == cli_error("--config", str(bad))


def test_experiment_returns_the_results_table(tmp_path):
    grid = tmp_path / "grid.toml"
    grid.write_text('[base]\nwindow = "08:00-08:05"\n[grid]\nvehicles = [20, 30]\n')
    table = ridepool.experiment(grid, tmp_path / "out", jobs=2, progress=False)
    assert len(table) == 2
    assert sorted(table.vehicles.tolist()) == [20, 30]
    assert (tmp_path / "out" / "results.md").exists()


def test_the_rebalancer_sees_the_history_models_forecast(small_toml, tmp_path):
    s = ridepool.Scenario.from_toml(small_toml)
    day = ridepool.simulate(s, progress=False).requests
    hist = tmp_path / "history.csv"
    day.rename(columns={"request_time_s": "time_s"})[["time_s", "origin", "destination"]].to_csv(
        hist, index=False)
    seen = []

    def look(view):
        seen.append((view["time_s"], view["forecast"]))
        return None

    ridepool.Simulation(s.replace(history={"files": [str(hist)]}), rebalance=look).run(progress=False)
    assert seen
    for t, f in seen:
        # One historical day equal to this run's demand: the expected count over all clusters
        # is the number of its requests in the interval containing t.
        step = float(f["interval_s"])
        lo = (t // step) * step
        want = ((day.request_time_s >= lo) & (day.request_time_s < lo + step)).sum()
        assert f["expected"].sum() == pytest.approx(want)
        assert len(f["node"]) == len(f["expected"]) == len(f["expected_next"])
