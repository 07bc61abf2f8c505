//! Reading a run folder: `summary.json` (for the scenario, hence the network), `requests.csv`,
//! `epochs.csv`, and the trajectory files `simulate --trajectories on` writes
//! (`trajectories.csv.gz`, `plans.csv.gz`, `vehicles.csv`; format in
//! [`ridepool_sim::trajectory`]). Every problem names the file, the line and the field.

use crate::ReplayError;
use ridepool_demand::RequestId;
use ridepool_dispatch::{Stop, StopKind};
use ridepool_network::input::{CsvFile, InputError, Row};
use ridepool_network::{NodeId, RoadNetwork, Seconds};
use ridepool_sim::events::Purpose;
use ridepool_sim::trajectory::{Leg, PlanChange, Trajectories};
use ridepool_sim::{Scenario, Summary};
use std::path::{Path, PathBuf};

/// One request as the replay needs it.
#[derive(Clone, Debug, PartialEq)]
pub struct Req {
    /// Dense id (`requests.csv` `id`).
    pub id: u32,
    /// Request time.
    pub time: Seconds,
    /// Origin.
    pub origin: NodeId,
    /// Destination.
    pub destination: NodeId,
    /// Serving vehicle.
    pub vehicle: Option<u32>,
    /// Pickup time.
    pub pickup: Option<Seconds>,
    /// Drop-off time.
    pub dropoff: Option<Seconds>,
    /// Rejection time.
    pub rejected: Option<Seconds>,
    /// Declined on arrival by an acceptance rule (never waited).
    pub declined: bool,
}

/// One epoch as the replay needs it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EpochRow {
    /// Epoch time.
    pub time: Seconds,
    /// Requests in the pool.
    pub pool: u32,
    /// Dispatch computation time, s.
    pub epoch_s: f64,
}

/// A run folder, read.
pub struct Run {
    /// The folder.
    pub dir: PathBuf,
    /// `summary.json`.
    pub summary: Summary,
    /// The scenario the run used.
    pub scenario: Scenario,
    /// Its network (loaded again from the scenario, or from the path given).
    pub net: RoadNetwork,
    /// Requests by id.
    pub requests: Vec<Req>,
    /// Epochs in time order.
    pub epochs: Vec<EpochRow>,
    /// Legs, plans and start positions.
    pub traj: Trajectories,
}

impl Run {
    /// From the window's start to the last thing that happens (a vehicle arriving, a
    /// drop-off, a rejection).
    pub fn span(&self) -> (Seconds, Seconds) {
        let mut end = self.traj.start_time;
        for l in &self.traj.legs {
            end = end.max(l.end().1);
        }
        for r in &self.requests {
            for t in [r.dropoff, r.rejected].into_iter().flatten() {
                end = end.max(t);
            }
        }
        (self.traj.start_time, end)
    }

    /// Reads `dir`; `network` overrides the scenario's network path (e.g. when the run was
    /// made from another folder).
    pub fn read(dir: &Path, network: Option<&str>) -> Result<Run, ReplayError> {
        let summary_path = dir.join("summary.json");
        let text = std::fs::read_to_string(&summary_path).map_err(|e| ReplayError::Input {
            path: summary_path.clone(),
            problem: format!("{e} (is this a `ridepool simulate` output folder?)"),
        })?;
        let summary: Summary = serde_json::from_str(&text).map_err(|e| ReplayError::Input {
            path: summary_path.clone(),
            problem: format!("not a run summary: {e}"),
        })?;
        let mut scenario = summary.scenario.clone().ok_or_else(|| ReplayError::Input {
            path: summary_path.clone(),
            problem: "has no `scenario` (written by an older ridepool?)".into(),
        })?;
        if let Some(n) = network {
            scenario.network = n.to_string();
        }
        let traj_path = dir.join("trajectories.csv.gz");
        if !traj_path.exists() {
            return Err(ReplayError::NoTrajectories(dir.to_path_buf()));
        }
        let (net, _, _) =
            ridepool_sim::load::load_network(&scenario).map_err(|e| ReplayError::Network {
                spec: scenario.network.clone(),
                problem: e.to_string(),
            })?;
        let net = std::sync::Arc::try_unwrap(net).unwrap_or_else(|a| (*a).clone());
        let nodes = Nodes(&net);
        let (start, capacity, start_time) = read_vehicles(&dir.join("vehicles.csv"), &nodes)?;
        let traj = Trajectories {
            legs: read_legs(&traj_path, &nodes, start.len())?,
            plans: read_plans(&dir.join("plans.csv.gz"), &nodes, start.len())?,
            start,
            start_time,
            capacity,
            node_ids: net.nodes().map(|n| net.external_id(n)).collect(),
        };
        let requests = read_requests(&dir.join("requests.csv"), &nodes)?;
        let epochs = read_epochs(&dir.join("epochs.csv"))?;
        Ok(Run {
            dir: dir.to_path_buf(),
            summary,
            scenario,
            net,
            requests,
            epochs,
            traj,
        })
    }
}

/// Network ids → nodes, with errors that name the field.
struct Nodes<'a>(&'a RoadNetwork);

impl Nodes<'_> {
    fn get(&self, row: &Row<'_>, i: usize, text: &str) -> Result<NodeId, InputError> {
        let id: i64 = text
            .parse()
            .map_err(|e| row.error(i, format!("cannot parse node `{text}`: {e}")))?;
        self.0.node_by_external(id).ok_or_else(|| {
            row.error(
                i,
                format!("node {id} is not in the network (was the run made on another network? pass --network)"),
            )
        })
    }
}

fn secs(row: &Row<'_>, i: usize, text: &str) -> Result<Seconds, InputError> {
    let v: f64 = text
        .parse()
        .map_err(|e| row.error(i, format!("cannot parse time `{text}`: {e}")))?;
    if !v.is_finite() || v < 0.0 {
        return Err(row.error(i, format!("time `{text}` is not a non-negative number")));
    }
    Ok(Seconds::from_secs_f64(v))
}

fn opt_secs(row: &Row<'_>, i: usize) -> Result<Option<Seconds>, InputError> {
    let t = row.str(i)?;
    if t.is_empty() {
        Ok(None)
    } else {
        secs(row, i, t).map(Some)
    }
}

fn vehicle(row: &Row<'_>, i: usize, fleet: usize) -> Result<u32, InputError> {
    let v: u32 = row.parse(i)?;
    if (v as usize) < fleet {
        Ok(v)
    } else {
        Err(row.error(i, format!("vehicle {v} is not in the fleet of {fleet}")))
    }
}

/// Column positions by name, so that added columns do not break reading.
fn columns(f: &CsvFile, want: &[&str]) -> Result<Vec<usize>, InputError> {
    let got = f.headers().unwrap_or(&[]);
    want.iter()
        .map(|w| {
            got.iter()
                .position(|g| g == w)
                .ok_or_else(|| InputError::line(f.path(), 1, format!("missing column `{w}`")))
        })
        .collect()
}

fn read_vehicles(path: &Path, nodes: &Nodes<'_>) -> Result<(Vec<NodeId>, u8, Seconds), InputError> {
    let mut f = CsvFile::open(path, true)?;
    f.expect_headers(&["vehicle", "capacity", "start_node", "start_s"])?;
    let names = ["vehicle", "capacity", "start_node", "start_s"];
    let (mut start, mut cap, mut t0) = (Vec::new(), 0u8, Seconds::ZERO);
    while let Some(r) = f.next_row(&names, 4, 4)? {
        let v: usize = r.parse(0)?;
        if v != start.len() {
            return Err(r.error(0, format!("expected vehicle {}, found {v}", start.len())));
        }
        cap = r.parse(1)?;
        start.push(nodes.get(&r, 2, r.str(2)?)?);
        t0 = secs(&r, 3, r.str(3)?)?;
    }
    if start.is_empty() {
        return Err(InputError::file(path, "no vehicle"));
    }
    Ok((start, cap, t0))
}

fn read_legs(path: &Path, nodes: &Nodes<'_>, fleet: usize) -> Result<Vec<Leg>, InputError> {
    let names = [
        "vehicle", "purpose", "load", "depart_s", "nodes", "arrive_s",
    ];
    let mut f = CsvFile::open(path, true)?;
    f.expect_headers(&names)?;
    let mut legs = Vec::new();
    while let Some(r) = f.next_row(&names, 6, 6)? {
        let purpose = match r.str(1)? {
            "service" => Purpose::Service,
            "rebalancing" => Purpose::Rebalancing,
            p => return Err(r.error(1, format!("`{p}` is neither `service` nor `rebalancing`"))),
        };
        let ns = r
            .str(4)?
            .split(';')
            .map(|t| nodes.get(&r, 4, t))
            .collect::<Result<Vec<_>, _>>()?;
        let arrive = r
            .str(5)?
            .split(';')
            .map(|t| secs(&r, 5, t))
            .collect::<Result<Vec<_>, _>>()?;
        let depart = secs(&r, 3, r.str(3)?)?;
        if ns.len() < 2 || arrive.len() + 1 != ns.len() {
            return Err(r.error(
                5,
                format!(
                    "{} nodes need {} arrival times, found {}",
                    ns.len(),
                    ns.len().saturating_sub(1),
                    arrive.len()
                ),
            ));
        }
        let mut prev = depart;
        for &a in &arrive {
            if a < prev {
                return Err(r.error(5, "arrival times go backwards"));
            }
            prev = a;
        }
        legs.push(Leg {
            vehicle: vehicle(&r, 0, fleet)?,
            purpose,
            load: r.parse(2)?,
            depart,
            nodes: ns,
            arrive,
        });
    }
    Ok(legs)
}

fn read_plans(path: &Path, nodes: &Nodes<'_>, fleet: usize) -> Result<Vec<PlanChange>, InputError> {
    let names = ["time_s", "vehicle", "stops"];
    let mut f = CsvFile::open(path, true)?;
    f.expect_headers(&names)?;
    let mut plans = Vec::new();
    while let Some(r) = f.next_row(&names, 3, 3)? {
        let text = r.str(2)?;
        let mut stops = Vec::new();
        for s in text.split(';').filter(|s| !s.is_empty()) {
            let parts: Vec<&str> = s.split(':').collect();
            let bad = || r.error(2, format!("stop `{s}` is not `P|D:request:node:time_s`"));
            let [kind, req, node, time] = parts[..] else {
                return Err(bad());
            };
            stops.push(Stop {
                kind: match kind {
                    "P" => StopKind::Pickup,
                    "D" => StopKind::Dropoff,
                    _ => return Err(bad()),
                },
                request: RequestId(req.parse().map_err(|_| bad())?),
                node: nodes.get(&r, 2, node)?,
                time: secs(&r, 2, time)?,
            });
        }
        plans.push(PlanChange {
            time: secs(&r, 0, r.str(0)?)?,
            vehicle: vehicle(&r, 1, fleet)?,
            stops,
        });
    }
    Ok(plans)
}

fn read_requests(path: &Path, nodes: &Nodes<'_>) -> Result<Vec<Req>, InputError> {
    let want = [
        "id",
        "request_time_s",
        "origin",
        "destination",
        "vehicle",
        "pickup_s",
        "dropoff_s",
        "rejected_s",
        "status",
    ];
    let mut f = CsvFile::open(path, true)?;
    let at = columns(&f, &want)?;
    let names: Vec<String> = f.headers().unwrap_or(&[]).to_vec();
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    let n = names.len();
    let mut out = Vec::new();
    while let Some(r) = f.next_row(&names, n, n)? {
        let id: u32 = r.parse(at[0])?;
        if id as usize != out.len() {
            return Err(r.error(at[0], format!("expected id {}, found {id}", out.len())));
        }
        let v = r.str(at[4])?;
        let time = secs(&r, at[1], r.str(at[1])?)?;
        if out.last().is_some_and(|q: &Req| q.time > time) {
            return Err(r.error(
                at[1],
                "requests are not in time order (as `simulate` writes them)",
            ));
        }
        out.push(Req {
            id,
            time,
            origin: nodes.get(&r, at[2], r.str(at[2])?)?,
            destination: nodes.get(&r, at[3], r.str(at[3])?)?,
            vehicle: if v.is_empty() {
                None
            } else {
                Some(r.parse(at[4])?)
            },
            pickup: opt_secs(&r, at[5])?,
            dropoff: opt_secs(&r, at[6])?,
            rejected: opt_secs(&r, at[7])?,
            declined: r.str(at[8])? == "declined",
        });
    }
    Ok(out)
}

fn read_epochs(path: &Path) -> Result<Vec<EpochRow>, InputError> {
    let mut f = CsvFile::open(path, true)?;
    let at = columns(&f, &["time_s", "pool", "epoch_s"])?;
    let names: Vec<String> = f.headers().unwrap_or(&[]).to_vec();
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    let n = names.len();
    let mut out = Vec::new();
    while let Some(r) = f.next_row(&names, n, n)? {
        out.push(EpochRow {
            time: secs(&r, at[0], r.str(at[0])?)?,
            pool: r.parse(at[1])?,
            epoch_s: r.finite(at[2])?,
        });
    }
    Ok(out)
}
