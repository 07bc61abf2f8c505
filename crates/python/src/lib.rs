//! `ridepool._ridepool`, the extension module behind the `ridepool` Python package
//! (`python/ridepool/__init__.py` turns what it returns into dicts, pandas DataFrames and numpy
//! arrays). It is a thin layer over the library crates, like the CLI:
//!
//! * scenarios cross as JSON text: [`scenario_from_toml`] reads a file exactly as
//!   `ridepool simulate --config` does, [`scenario_from_json`] takes the keys of a Python dict
//!   (the TOML's keys, unknown ones rejected, the same validation);
//! * [`simulate`] and [`experiment`] run without the GIL, reporting progress to a Python
//!   callable once per epoch (per cell), where Ctrl-C is honoured;
//! * [`Simulation`] steps a run epoch by epoch, with Python callables as the acceptance rule
//!   and the rebalancer ([`ridepool_sim::hooks`]); their answers are validated like any
//!   solver's and the auditor checks the run.
//!
//! Errors are `ValueError`s carrying the CLI's message (the error and its causes, joined by
//! `: `), except that an exception raised inside a user callback propagates as itself.

use pyo3::exceptions::{PyKeyboardInterrupt, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use ridepool_demand::history::HistoryModel;
use ridepool_demand::Request;
use ridepool_dispatch::{Dispatcher, VehicleId};
use ridepool_network::{NodeId, RoadNetwork, Seconds};
use ridepool_sim::engine::{EpochLoop, RunParams};
use ridepool_sim::hooks::{HookError, Hooks, RebalanceView};
use ridepool_sim::{load, output, Scenario, SimResult};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// The error and its causes on one line, as the CLI prints them.
fn chain(e: &dyn std::error::Error) -> String {
    let mut parts = vec![e.to_string()];
    let mut src = e.source();
    while let Some(s) = src {
        let text = s.to_string();
        if !parts.last().is_some_and(|p| p.contains(&text)) {
            parts.push(text);
        }
        src = s.source();
    }
    parts.join(": ")
}

fn value_error(e: impl std::error::Error) -> PyErr {
    PyValueError::new_err(chain(&e))
}

fn to_json<T: serde::Serialize>(v: &T) -> PyResult<String> {
    serde_json::to_string(v).map_err(value_error)
}

/// A scenario file, read and validated as `simulate --config` reads it (relative paths
/// against the file's folder); the scenario as JSON.
#[pyfunction]
fn scenario_from_toml(path: &str) -> PyResult<String> {
    let s = Scenario::from_file(Path::new(path)).map_err(value_error)?;
    s.validate().map_err(value_error)?;
    to_json(&s)
}

/// A scenario from JSON keys (those of the TOML file; absent keys take the embedded default
/// scenario's values), validated; the scenario as JSON.
#[pyfunction]
fn scenario_from_json(json: &str) -> PyResult<String> {
    let s = parse_scenario(json)?;
    to_json(&s)
}

fn parse_scenario(json: &str) -> PyResult<Scenario> {
    let value: serde_json::Value = serde_json::from_str(json).map_err(value_error)?;
    let s: Scenario = serde_json::from_value(value)
        .map_err(|e| PyValueError::new_err(format!("scenario: {e}")))?;
    s.validate().map_err(value_error)?;
    Ok(s)
}

/// The embedded default scenario as JSON.
#[pyfunction]
fn default_scenario() -> PyResult<String> {
    to_json(&Scenario::default())
}

/// A run's three outputs as text: `summary.json`, `requests.csv`, `epochs.csv`.
fn outputs(res: &SimResult) -> PyResult<(String, String, String)> {
    let csv = |b: Vec<u8>| String::from_utf8(b).map_err(value_error);
    Ok((
        serde_json::to_string_pretty(&res.summary).map_err(value_error)?,
        csv(output::csv_bytes(&res.requests).map_err(value_error)?)?,
        csv(output::csv_bytes(&res.epochs).map_err(value_error)?)?,
    ))
}

/// Writes a run's files (and its report) into `out`.
fn write_outputs(out: &Path, res: &SimResult) -> PyResult<()> {
    output::write(out, res).map_err(value_error)?;
    ridepool_experiment::report::simulation_report(out, res).map_err(value_error)?;
    Ok(())
}

/// Runs a scenario (JSON) to its end without the GIL; `progress(time_s, served, ended,
/// total, epoch_s)` is called after each epoch. Returns the outputs as text; `out` also
/// writes them as `simulate --out` does.
#[pyfunction]
#[pyo3(signature = (scenario, out=None, progress=None))]
fn simulate(
    py: Python<'_>,
    scenario: &str,
    out: Option<PathBuf>,
    progress: Option<Py<PyAny>>,
) -> PyResult<(String, String, String)> {
    let s = parse_scenario(scenario)?;
    let stop = AtomicBool::new(false);
    let interrupted = AtomicBool::new(false);
    let res = py.detach(|| -> PyResult<SimResult> {
        let inputs = load::load(&s).map_err(value_error)?;
        let mut report = |p: &ridepool_sim::Progress| {
            Python::attach(|py| {
                if py.check_signals().is_err() {
                    interrupted.store(true, Ordering::SeqCst);
                    stop.store(true, Ordering::SeqCst);
                    return;
                }
                if let Some(cb) = &progress {
                    let args = (p.time.as_secs_f64(), p.served, p.ended, p.total, p.epoch_s);
                    if let Err(e) = cb.call1(py, args) {
                        e.restore(py);
                        stop.store(true, Ordering::SeqCst);
                    }
                }
            })
        };
        ridepool_sim::simulate(&s, &inputs, &stop, &mut report).map_err(value_error)
    })?;
    if let Some(e) = PyErr::take(py) {
        return Err(e);
    }
    if interrupted.load(Ordering::SeqCst) {
        return Err(PyKeyboardInterrupt::new_err("simulation interrupted"));
    }
    if let Some(dir) = out {
        write_outputs(&dir, &res)?;
    }
    outputs(&res)
}

/// Runs a grid file into `out` with `jobs` workers, without the GIL; `progress(done, total,
/// name)` is called as cells finish. Returns the path of `results.csv`.
#[pyfunction]
#[pyo3(signature = (grid, out, jobs=1, resume=false, progress=None))]
fn experiment(
    py: Python<'_>,
    grid: PathBuf,
    out: PathBuf,
    jobs: usize,
    resume: bool,
    progress: Option<Py<PyAny>>,
) -> PyResult<String> {
    use ridepool_experiment::{grid as g, report, runner, Note, RunOptions};
    let cells = g::read(&grid).map_err(value_error)?;
    let total = cells.len();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let opts = RunOptions {
        out: out.clone(),
        jobs: jobs.max(1),
        resume,
        threads: 0,
    };
    let outcomes = py.detach(|| {
        let note = |n: Note| {
            let name = match n {
                Note::Finished(_, name, _) | Note::Skipped(_, name) => name,
                _ => return,
            };
            let k = done.fetch_add(1, Ordering::SeqCst) + 1;
            Python::attach(|py| {
                if py.check_signals().is_err() {
                    stop.store(true, Ordering::SeqCst);
                    return;
                }
                if let Some(cb) = &progress {
                    if let Err(e) = cb.call1(py, (k, total, name.to_string())) {
                        e.restore(py);
                        stop.store(true, Ordering::SeqCst);
                    }
                }
            });
        };
        runner::run(&cells, &opts, &stop, &note)
    });
    if let Some(e) = PyErr::take(py) {
        return Err(e);
    }
    let outcomes = outcomes.map_err(value_error)?;
    if outcomes.len() < total {
        return Err(PyKeyboardInterrupt::new_err(format!(
            "experiment interrupted: {} of {total} cells done (rerun with resume=True)",
            outcomes.len()
        )));
    }
    report::grid_report(&out, &outcomes, None).map_err(value_error)?;
    Ok(out.join("results.csv").to_string_lossy().into_owned())
}

/// Python callables as the loop's acceptance rule and rebalancer.
struct PyHooks<'a, 'py> {
    py: Python<'py>,
    accept: Option<&'a Py<PyAny>>,
    rebalance: Option<&'a Py<PyAny>>,
    net: &'a RoadNetwork,
    history: Option<&'a HistoryModel>,
    /// The exception a callback raised, re-raised as itself.
    raised: Option<PyErr>,
}

impl PyHooks<'_, '_> {
    fn fail(&mut self, what: &str, e: PyErr) -> HookError {
        let msg = format!("{what} callback raised {e}");
        self.raised = Some(e);
        HookError(msg)
    }
}

impl Hooks for PyHooks<'_, '_> {
    fn accept(&mut self, r: &Request, now: Seconds) -> Result<bool, HookError> {
        let Some(cb) = self.accept else {
            return Ok(true);
        };
        let py = self.py;
        let call = || -> PyResult<bool> {
            let d = PyDict::new(py);
            d.set_item("id", r.id.0)?;
            d.set_item("time_s", r.time.as_secs_f64())?;
            d.set_item("origin", self.net.external_id(r.origin))?;
            d.set_item("destination", self.net.external_id(r.destination))?;
            d.set_item("seats", r.seats)?;
            d.set_item("now_s", now.as_secs_f64())?;
            cb.call1(py, (d,))?.extract::<bool>(py)
        };
        call().map_err(|e| self.fail("accept", e))
    }

    fn steers_rebalancing(&self) -> bool {
        self.rebalance.is_some()
    }

    fn rebalance(
        &mut self,
        view: &RebalanceView<'_>,
    ) -> Result<Option<Vec<(VehicleId, NodeId)>>, HookError> {
        let Some(cb) = self.rebalance else {
            return Ok(None);
        };
        let (py, net) = (self.py, self.net);
        let call = || -> PyResult<Option<Vec<(u32, i64)>>> {
            let d = PyDict::new(py);
            d.set_item("time_s", view.now.as_secs_f64())?;
            let idle = PyDict::new(py);
            idle.set_item(
                "vehicle",
                view.idle.iter().map(|v| v.0 .0).collect::<Vec<_>>(),
            )?;
            idle.set_item(
                "node",
                view.idle
                    .iter()
                    .map(|v| net.external_id(v.1))
                    .collect::<Vec<_>>(),
            )?;
            d.set_item("idle", idle)?;
            let un = PyDict::new(py);
            un.set_item(
                "id",
                view.unserved.iter().map(|r| r.id.0).collect::<Vec<_>>(),
            )?;
            un.set_item(
                "time_s",
                view.unserved
                    .iter()
                    .map(|r| r.time.as_secs_f64())
                    .collect::<Vec<_>>(),
            )?;
            un.set_item(
                "origin",
                view.unserved
                    .iter()
                    .map(|r| net.external_id(r.origin))
                    .collect::<Vec<_>>(),
            )?;
            un.set_item(
                "destination",
                view.unserved
                    .iter()
                    .map(|r| net.external_id(r.destination))
                    .collect::<Vec<_>>(),
            )?;
            d.set_item("unserved", un)?;
            let pr = PyDict::new(py);
            pr.set_item(
                "vehicle",
                view.proposed
                    .iter()
                    .map(|m| m.vehicle.0)
                    .collect::<Vec<_>>(),
            )?;
            pr.set_item(
                "node",
                view.proposed
                    .iter()
                    .map(|m| net.external_id(m.target))
                    .collect::<Vec<_>>(),
            )?;
            d.set_item("proposed", pr)?;
            if let Some(h) = self.history {
                d.set_item("forecast", forecast(py, h, net, view.now)?)?;
            }
            cb.call1(py, (d,))?.extract::<Option<Vec<(u32, i64)>>>(py)
        };
        let answer = call().map_err(|e| self.fail("rebalance", e))?;
        let Some(pairs) = answer else {
            return Ok(None);
        };
        pairs
            .into_iter()
            .map(|(v, node)| {
                let n = net.node_by_external(node).ok_or_else(|| {
                    HookError(format!(
                        "rebalancer: vehicle {v}: node {node} is not in the network"
                    ))
                })?;
                Ok((VehicleId(v), n))
            })
            .collect::<Result<Vec<_>, HookError>>()
            .map(Some)
    }
}

/// The history model's forecast for the interval containing `now` and the next one: per
/// node cluster its representative node and the expected number of requests
/// (`E[n] = Σ_i P(n ≥ i)`).
fn forecast<'py>(
    py: Python<'py>,
    h: &HistoryModel,
    net: &RoadNetwork,
    now: Seconds,
) -> PyResult<Bound<'py, PyDict>> {
    let k = h.clusters().k();
    let expected = |t: Seconds| -> Vec<f64> {
        let xi = h.interval_of(t);
        (0..k).map(|c| h.marginals(c, xi).iter().sum()).collect()
    };
    let d = PyDict::new(py);
    d.set_item(
        "node",
        (0..k)
            .map(|c| net.external_id(h.representative(c)))
            .collect::<Vec<_>>(),
    )?;
    d.set_item("expected", expected(now))?;
    d.set_item("expected_next", expected(now + h.interval()))?;
    d.set_item("interval_s", h.interval().as_secs_f64())?;
    Ok(d)
}

/// What a stepped run owns: its scenario, inputs, dispatcher, parameters, and the history
/// model when the scenario names one (for the rebalancer's forecast, whatever the method).
struct Owner {
    scenario: Scenario,
    inputs: load::Loaded,
    dispatcher: Dispatcher,
    params: RunParams,
    history: Option<HistoryModel>,
}

type MaybeLoop<'a> = Option<EpochLoop<'a>>;

self_cell::self_cell!(
    struct Cell {
        owner: Owner,
        #[not_covariant]
        dependent: MaybeLoop,
    }
);

/// A run stepped epoch by epoch, with optional Python callables deciding acceptance
/// (`accept(request) -> bool`) and rebalancing (`rebalance(view) -> [(vehicle, node)] | None`).
#[pyclass(unsendable, module = "ridepool._ridepool")]
struct Simulation {
    cell: Cell,
    accept: Option<Py<PyAny>>,
    rebalance: Option<Py<PyAny>>,
    started: Instant,
    finished: bool,
}

#[pymethods]
impl Simulation {
    #[new]
    #[pyo3(signature = (scenario, accept=None, rebalance=None))]
    fn new(
        py: Python<'_>,
        scenario: &str,
        accept: Option<Py<PyAny>>,
        rebalance: Option<Py<PyAny>>,
    ) -> PyResult<Self> {
        let s = parse_scenario(scenario)?;
        let owner = py.detach(|| -> PyResult<Owner> {
            let inputs = load::load(&s).map_err(value_error)?;
            let dispatcher = ridepool_sim::dispatcher_for(&s, &inputs).map_err(value_error)?;
            let params = ridepool_sim::run_params(&s, &inputs).map_err(value_error)?;
            let history = match (&inputs.history, &s.history) {
                (Some(h), _) => Some(h.clone()),
                (None, Some(spec)) => Some(
                    load::load_history(&s, spec, &inputs.net, inputs.window, &mut |_| {})
                        .map_err(value_error)?,
                ),
                (None, None) => None,
            };
            Ok(Owner {
                scenario: s,
                inputs,
                dispatcher,
                params,
                history,
            })
        })?;
        let cell = Cell::new(owner, |o| {
            Some(EpochLoop::new(
                o.inputs.run_inputs(),
                &o.dispatcher,
                &o.params,
            ))
        });
        Ok(Simulation {
            cell,
            accept,
            rebalance,
            started: Instant::now(),
            finished: false,
        })
    }

    /// Whether every request has ended (the window is over).
    #[getter]
    fn done(&mut self) -> bool {
        self.cell
            .with_dependent_mut(|_, lp| lp.as_ref().is_none_or(|l| l.all_ended() || l.overran()))
    }

    /// The current epoch time, seconds of day.
    #[getter]
    fn time(&mut self) -> f64 {
        self.cell.with_dependent_mut(|o, lp| {
            lp.as_ref()
                .map_or(o.params.window.end, |l| l.now())
                .as_secs_f64()
        })
    }

    /// Runs one epoch; returns its row of `epochs.csv` as JSON.
    fn step(&mut self, py: Python<'_>) -> PyResult<String> {
        let (accept, rebalance) = (self.accept.as_ref(), self.rebalance.as_ref());
        self.cell.with_dependent_mut(|o, lp| {
            let lp = lp
                .as_mut()
                .ok_or_else(|| PyValueError::new_err("the simulation is finished"))?;
            if lp.all_ended() || lp.overran() {
                return Err(PyValueError::new_err(
                    "the simulation is done: every request has ended (call finish())",
                ));
            }
            let mut hooks = PyHooks {
                py,
                accept,
                rebalance,
                net: &o.inputs.net,
                history: o.history.as_ref(),
                raised: None,
            };
            let result = lp.step_with(&mut hooks);
            if let Err(e) = result {
                return Err(hooks
                    .raised
                    .take()
                    .unwrap_or_else(|| PyValueError::new_err(e.0)));
            }
            to_json(&lp.last_epoch())
        })
    }

    /// The fleet now: per vehicle its id, last node reached, next node, position, load,
    /// capacity, requests assigned but not picked up, and whether it is rebalancing or idle.
    fn vehicles<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.cell.with_dependent_mut(|o, lp| {
            let lp = lp
                .as_ref()
                .ok_or_else(|| PyValueError::new_err("the simulation is finished"))?;
            let net = &o.inputs.net;
            let now = lp.now();
            let vs = lp.vehicles();
            let d = PyDict::new(py);
            d.set_item("id", vs.iter().map(|v| v.id.0).collect::<Vec<_>>())?;
            d.set_item(
                "node",
                vs.iter()
                    .map(|v| net.external_id(v.pos))
                    .collect::<Vec<_>>(),
            )?;
            d.set_item(
                "next_node",
                vs.iter()
                    .map(|v| net.external_id(v.next_node(now).0))
                    .collect::<Vec<_>>(),
            )?;
            d.set_item(
                "lat",
                vs.iter().map(|v| net.coord(v.pos).lat).collect::<Vec<_>>(),
            )?;
            d.set_item(
                "lon",
                vs.iter().map(|v| net.coord(v.pos).lon).collect::<Vec<_>>(),
            )?;
            d.set_item(
                "load",
                vs.iter().map(|v| v.onboard.len()).collect::<Vec<_>>(),
            )?;
            d.set_item(
                "capacity",
                vs.iter().map(|v| v.capacity as u32).collect::<Vec<_>>(),
            )?;
            d.set_item(
                "assigned",
                vs.iter().map(|v| v.assigned.len()).collect::<Vec<_>>(),
            )?;
            d.set_item(
                "rebalancing",
                vs.iter()
                    .map(|v| v.rebalancing && !v.plan.is_empty())
                    .collect::<Vec<_>>(),
            )?;
            d.set_item(
                "idle",
                vs.iter()
                    .map(|v| v.plan.is_empty() && v.onboard.is_empty())
                    .collect::<Vec<_>>(),
            )?;
            Ok(d)
        })
    }

    /// The pool now: requests waiting or assigned but not picked up (id, time, origin,
    /// destination, assigned vehicle or -1).
    fn pool<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.cell.with_dependent_mut(|o, lp| {
            let lp = lp
                .as_ref()
                .ok_or_else(|| PyValueError::new_err("the simulation is finished"))?;
            let net = &o.inputs.net;
            let pool: Vec<_> = lp.pool().collect();
            let d = PyDict::new(py);
            d.set_item("id", pool.iter().map(|(r, _)| r.id.0).collect::<Vec<_>>())?;
            d.set_item(
                "time_s",
                pool.iter()
                    .map(|(r, _)| r.time.as_secs_f64())
                    .collect::<Vec<_>>(),
            )?;
            d.set_item(
                "origin",
                pool.iter()
                    .map(|(r, _)| net.external_id(r.origin))
                    .collect::<Vec<_>>(),
            )?;
            d.set_item(
                "destination",
                pool.iter()
                    .map(|(r, _)| net.external_id(r.destination))
                    .collect::<Vec<_>>(),
            )?;
            d.set_item(
                "vehicle",
                pool.iter()
                    .map(|(_, v)| v.map_or(-1, |v| v.0 as i64))
                    .collect::<Vec<_>>(),
            )?;
            Ok(d)
        })
    }

    /// Ends the run (complete if every request has ended) and returns its outputs as text;
    /// `out` also writes them as `simulate --out` does.
    #[pyo3(signature = (out=None))]
    fn finish(&mut self, out: Option<PathBuf>) -> PyResult<(String, String, String)> {
        if self.finished {
            return Err(PyValueError::new_err("finish() was already called"));
        }
        let started = self.started;
        let res = self.cell.with_dependent_mut(|o, lp| {
            lp.take().map(|l| {
                let complete = l.all_ended();
                let mut r = l.finish(complete, started);
                ridepool_sim::fill_summary(&o.scenario, &o.inputs, &mut r);
                r
            })
        });
        self.finished = true;
        let res = res.ok_or_else(|| PyValueError::new_err("the simulation is finished"))?;
        if let Some(dir) = out {
            write_outputs(&dir, &res)?;
        }
        outputs(&res)
    }
}

/// The module.
#[pymodule]
fn _ridepool(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(scenario_from_toml, m)?)?;
    m.add_function(wrap_pyfunction!(scenario_from_json, m)?)?;
    m.add_function(wrap_pyfunction!(default_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(experiment, m)?)?;
    m.add_class::<Simulation>()?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
