//! Rebuilding a service's state from its event log: at restart (the service goes on from
//! there) and offline (`ridepool serve-replay`: the same dispatcher and auditor re-run the
//! log and write the simulator's outputs, so a live day can be studied like a simulated one).

use crate::core::{Core, Input, Setup};
use crate::gate::Gate;
use crate::ServeError;
use ridepool_network::Seconds;
use std::path::Path;

/// A state rebuilt from a log.
pub struct Restored {
    /// The facts of the logged inputs.
    pub gate: Gate,
    /// The state after the last record.
    pub core: Core,
    /// The first epoch's time.
    pub start: Seconds,
    /// Wall-clock mode: the first epoch's service time and Unix time (ms).
    pub wall: Option<(Seconds, i64)>,
    /// Records replayed.
    pub records: usize,
}

/// Replays `records` (the payloads of `log`) through a fresh [`Core`]; `None` for an empty
/// log. The first record must be the `start` written with this configuration.
pub fn rebuild(
    setup: &'static Setup,
    log: &Path,
    records: &[Vec<u8>],
) -> Result<Option<Restored>, ServeError> {
    let fail = |index: usize, problem: String| ServeError::Replay {
        path: log.into(),
        index,
        problem,
    };
    let inputs: Vec<Input> = records
        .iter()
        .enumerate()
        .map(|(i, r)| serde_json::from_slice(r).map_err(|e| fail(i, e.to_string())))
        .collect::<Result<_, _>>()?;
    let (start, wall) = match inputs.first() {
        None => return Ok(None),
        Some(Input::Start {
            time_ms,
            config,
            unix_ms,
        }) => {
            if *config != setup.config {
                return Err(fail(
                    0,
                    "the log was written with another configuration (network, scenario or --max-capacity); use the same ones or another data directory".into(),
                ));
            }
            let t = Seconds::from_millis(*time_ms);
            (t, unix_ms.map(|u| (t, u)))
        }
        Some(_) => return Err(fail(0, "the first record is not `start`".into())),
    };
    let mut core = Core::new(setup, start);
    let mut gate = Gate::new(setup, start);
    for (i, input) in inputs.iter().enumerate() {
        gate.check(input).map_err(|e| fail(i, e.to_string()))?;
        gate.note(input);
        core.apply(input).map_err(|e| fail(i, e.to_string()))?;
    }
    Ok(Some(Restored {
        gate,
        core,
        start,
        wall,
        records: inputs.len(),
    }))
}

/// `serve-replay`: the run a data directory's log describes, re-dispatched offline and
/// audited; a torn tail (left in place) is reported in the second value.
pub fn offline(
    setup: &'static Setup,
    dir: &Path,
) -> Result<(ridepool_sim::SimResult, Option<crate::log::TornTail>, usize), ServeError> {
    let (records, torn) = crate::log::EventLog::read(dir)?;
    let log = dir.join("events.log");
    let restored = rebuild(setup, &log, &records)?.ok_or_else(|| ServeError::Replay {
        path: log.clone(),
        index: 0,
        problem: "the log is empty".into(),
    })?;
    let n = restored.records;
    Ok((restored.core.finish(), torn, n))
}
