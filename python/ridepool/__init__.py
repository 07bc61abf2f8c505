"""ridepool from Python: ride-pooling dispatch and city-scale simulation.

The engine is ridepool's Rust core (exact RTV dispatch with the HiGHS solver, no licence);
this package runs it and hands results back as pandas DataFrames and numpy arrays.

    import ridepool
    s = ridepool.Scenario(vehicles=60, method="speedup")          # the TOML file's keys
    run = ridepool.simulate(s)                                     # releases the GIL
    run.summary["service_rate"], run.requests.head(), run.epochs.epoch_s.mean()

    sim = ridepool.Simulation(s, rebalance=my_rebalancer, accept=my_acceptance_rule)
    while not sim.done:
        stats = sim.step()                                         # one epoch
        fleet = sim.vehicles()                                     # dict of numpy arrays
    run = sim.finish()

Scenario keys, values and error messages are those of `ridepool simulate --config`
(docs/formats.md, "Scenario files"); a bad key or value raises ``ValueError`` with the CLI's
message.
"""

from __future__ import annotations

import io
import json
import os
import sys
import time
from typing import Any, Callable, Iterable, Optional, Sequence, Tuple, Union

import numpy as np
import pandas as pd

from . import _ridepool

__version__ = _ridepool.__version__

__all__ = ["Scenario", "Run", "Simulation", "simulate", "experiment", "__version__"]

PathLike = Union[str, os.PathLike]


class Scenario:
    """A validated scenario: ``Scenario(**keys)`` or ``Scenario.from_toml(path)``.

    Keys are the scenario file's (``vehicles``, ``capacity``, ``max_wait_s``, ``method``,
    ``network``, ``requests``, ``window``, nested ``dispatch={...}``, ``demand={...}``, ...);
    absent keys take the embedded default scenario's values. Relative paths are relative to
    the working directory here, and to the file's folder in ``from_toml``.
    """

    def __init__(self, **keys: Any) -> None:
        clean = _drop_none(keys)
        for k in ("requests", "initial_positions"):
            if isinstance(clean.get(k), os.PathLike):
                clean[k] = os.fspath(clean[k])
        self._data = json.loads(_ridepool.scenario_from_json(json.dumps(clean)))

    @classmethod
    def from_toml(cls, path: PathLike) -> "Scenario":
        """Reads a scenario file exactly as ``ridepool simulate --config`` does."""
        s = cls.__new__(cls)
        s._data = json.loads(_ridepool.scenario_from_toml(os.fspath(path)))
        return s

    def to_dict(self) -> dict:
        """Every key with its value (defaults filled in)."""
        return json.loads(json.dumps(self._data))

    def replace(self, **keys: Any) -> "Scenario":
        """A copy with some keys changed (validated again)."""
        d = self.to_dict()
        d.update(keys)
        return Scenario(**d)

    def _json(self) -> str:
        return json.dumps(self._data)

    def __getitem__(self, key: str) -> Any:
        return self._data[key]

    def __repr__(self) -> str:
        d = self._data
        return (
            f"Scenario(network={d['network']!r}, window={d['window']!r}, vehicles={d['vehicles']}, "
            f"capacity={d['capacity']}, method={d['method']!r}, max_wait_s={d['max_wait_s']}, "
            f"max_delay_s={d['max_delay_s']}, seed={d['seed']})"
        )


def _drop_none(d: Any) -> Any:
    if isinstance(d, dict):
        return {k: _drop_none(v) for k, v in d.items() if v is not None}
    return d


def _scenario(s: Union[Scenario, PathLike, dict, None]) -> Scenario:
    if isinstance(s, Scenario):
        return s
    if s is None:
        return Scenario()
    if isinstance(s, dict):
        return Scenario(**s)
    return Scenario.from_toml(s)


class Run:
    """A finished run: ``summary`` (dict, as ``summary.json``), ``requests`` and ``epochs``
    (DataFrames, as ``requests.csv`` and ``epochs.csv``)."""

    def __init__(self, summary: str, requests: str, epochs: str) -> None:
        self.summary: dict = json.loads(summary)
        self.requests: pd.DataFrame = _frame(requests)
        self.epochs: pd.DataFrame = _frame(epochs)

    def __repr__(self) -> str:
        s = self.summary
        return (
            f"Run({s['method']}, {s['vehicles']} vehicles x {s['capacity']}: "
            f"{s['n_served']}/{s['n_requests']} served, service rate {s['service_rate']:.4f}, "
            f"mean wait {s['mean_wait_s'] or float('nan'):.1f} s)"
        )


def _frame(csv_text: str) -> pd.DataFrame:
    try:
        return pd.read_csv(io.StringIO(csv_text), engine="pyarrow", dtype_backend="pyarrow")
    except (ImportError, ValueError, TypeError):
        return pd.read_csv(io.StringIO(csv_text))


class _Progress:
    """One line on stderr, rewritten (tqdm-style), or nothing."""

    def __init__(self, enabled: bool, what: str) -> None:
        self.enabled = enabled and sys.stderr is not None
        self.what = what
        self.last = 0.0
        self.t0 = time.monotonic()

    def _line(self, text: str, throttle: bool = True) -> None:
        now = time.monotonic()
        if not self.enabled or (throttle and now - self.last < 0.2):
            return
        self.last = now
        sys.stderr.write(f"\r{self.what} {text} | {now - self.t0:.0f} s\x1b[K")
        sys.stderr.flush()

    @staticmethod
    def _clock(t: float) -> str:
        s = int(t)
        return f"{s // 3600:02d}:{s % 3600 // 60:02d}:{s % 60:02d}"

    def epoch(self, t: float, served: int, ended: int, total: int, epoch_s: float) -> None:
        self._line(
            f"{self._clock(t)} | ended {ended}/{total} ({100 * ended / max(total, 1):.0f} %) | "
            f"served {served} | epoch {epoch_s:.3f} s"
        )

    def step(self, t: float, epoch_s: float) -> None:
        self._line(f"{self._clock(t)} | epoch {epoch_s:.3f} s")

    def cell(self, done: int, total: int, name: str) -> None:
        self._line(f"{done}/{total} cells | last: {name}", throttle=False)

    def close(self) -> None:
        if self.enabled:
            sys.stderr.write("\n")


def simulate(
    scenario: Union[Scenario, PathLike, dict, None] = None,
    *,
    out: Optional[PathLike] = None,
    progress: bool = True,
) -> Run:
    """Runs a scenario (a ``Scenario``, a TOML path or a dict of keys) to its end.

    The GIL is released while it runs; ``progress=False`` silences the progress line;
    ``out`` also writes the files ``ridepool simulate --out`` writes.
    """
    s = _scenario(scenario)
    bar = _Progress(progress, "simulate")
    try:
        summary, requests, epochs = _ridepool.simulate(
            s._json(), os.fspath(out) if out is not None else None, bar.epoch
        )
    finally:
        bar.close()
    return Run(summary, requests, epochs)


def experiment(
    grid: PathLike,
    out: Optional[PathLike] = None,
    *,
    jobs: int = 1,
    resume: bool = False,
    progress: bool = True,
) -> pd.DataFrame:
    """Runs a grid file (as ``ridepool experiment --grid``) into ``out`` (default
    ``out/<grid file's stem>``) with ``jobs`` workers; returns ``results.csv`` as a DataFrame
    (one row per cell). ``resume=True`` continues an interrupted grid."""
    if out is None:
        out = os.path.join("out", os.path.splitext(os.path.basename(os.fspath(grid)))[0])
    bar = _Progress(progress, "experiment")
    try:
        path = _ridepool.experiment(os.fspath(grid), os.fspath(out), jobs, resume, bar.cell)
    finally:
        bar.close()
    return pd.read_csv(path)


_DTYPES = {
    "id": np.int64, "vehicle": np.int64, "node": np.int64, "next_node": np.int64,
    "origin": np.int64, "destination": np.int64, "load": np.int64, "capacity": np.int64,
    "assigned": np.int64, "time_s": np.float64, "lat": np.float64, "lon": np.float64,
    "rebalancing": np.bool_, "idle": np.bool_, "expected": np.float64,
    "expected_next": np.float64, "interval_s": np.float64,
}


def _arrays(d: dict) -> dict:
    """Columns as numpy arrays with fixed dtypes (also when empty)."""
    return {k: np.asarray(v, dtype=_DTYPES.get(k)) for k, v in d.items()}


class Simulation:
    """A run stepped epoch by epoch.

    ``accept(request) -> bool`` decides whether each arriving request enters the pool
    (``request`` is a dict: ``id``, ``time_s``, ``origin``, ``destination``, ``seats``, ``now_s``);
    declined requests end as ``declined``.

    ``rebalance(view) -> [(vehicle, node), ...] | None`` chooses targets for idle vehicles
    after each assignment, replacing the dispatcher's own moves (``None`` keeps them).
    ``view`` holds ``time_s`` and dicts of numpy arrays: ``idle`` (``vehicle``, ``node``),
    ``unserved`` (``id``, ``time_s``, ``origin``, ``destination``) and ``proposed`` (the
    dispatcher's moves, ``vehicle``, ``node``); when the scenario has a ``history``, also
    ``forecast``: per node cluster its representative ``node`` and the ``expected`` number of
    requests in the current and the next interval (``expected_next``, ``interval_s``), from
    the same model proactive rebalancing uses. Node ids are the network's.

    An answer that names a vehicle that is not idle, a vehicle twice or a node not in the
    network raises ``ValueError`` naming them; that epoch is completed with the dispatcher's
    own moves, so the state stays consistent (and audited).
    """

    def __init__(
        self,
        scenario: Union[Scenario, PathLike, dict, None] = None,
        *,
        accept: Optional[Callable[[dict], bool]] = None,
        rebalance: Optional[Callable[[dict], Optional[Iterable[Tuple[int, int]]]]] = None,
    ) -> None:
        self.scenario = _scenario(scenario)
        wrapped = None
        if rebalance is not None:

            def wrapped(view: dict) -> Optional[list]:
                view = dict(view)
                for k in ("idle", "unserved", "proposed", "forecast"):
                    if k in view:
                        view[k] = _arrays(view[k])
                answer = rebalance(view)
                if answer is None:
                    return None
                if isinstance(answer, dict):
                    answer = answer.items()
                return [(int(v), int(n)) for v, n in answer]

        self._sim = _ridepool.Simulation(self.scenario._json(), accept, wrapped)

    @property
    def done(self) -> bool:
        """Whether every request has ended."""
        return self._sim.done

    @property
    def time(self) -> float:
        """The current epoch time, seconds of day."""
        return self._sim.time

    def step(self) -> dict:
        """Runs one epoch; returns its statistics (the row of ``epochs.csv``)."""
        return json.loads(self._sim.step())

    def run(self, *, progress: bool = True) -> "Run":
        """Steps to the end and finishes."""
        bar = _Progress(progress, "simulate")
        try:
            while not self.done:
                e = self.step()
                bar.step(self.time, e["epoch_s"])
        finally:
            bar.close()
        return self.finish()

    def vehicles(self) -> dict:
        """The fleet now, as numpy arrays: ``id``, ``node`` (last reached), ``next_node``,
        ``lat``, ``lon``, ``load``, ``capacity``, ``assigned``, ``rebalancing``, ``idle``."""
        return _arrays(self._sim.vehicles())

    def pool(self) -> dict:
        """Open requests not yet picked up, as numpy arrays: ``id``, ``time_s``, ``origin``,
        ``destination``, ``vehicle`` (assigned, or -1)."""
        return _arrays(self._sim.pool())

    def finish(self, *, out: Optional[PathLike] = None) -> Run:
        """Ends the run and returns it (``out`` also writes its files)."""
        return Run(*self._sim.finish(os.fspath(out) if out is not None else None))
