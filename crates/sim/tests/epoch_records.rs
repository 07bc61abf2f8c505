//! Every figure the dispatcher computes per epoch reaches `epochs.csv`, under its own name and
//! with its own value; the run totals reach `summary.json`.

use ridepool_dispatch::EpochStats;
use ridepool_network::Seconds;
use ridepool_sim::metrics::{EpochRecord, LoopFacts, Summary};
use ridepool_sim::output;
use serde_json::{Map, Value};

/// An `EpochStats` whose every number is distinct (so a field wired to the wrong column shows).
fn distinct_stats() -> (EpochStats, Map<String, Value>) {
    let Value::Object(mut fields) = serde_json::to_value(EpochStats::default()).expect("json")
    else {
        panic!("EpochStats is not a struct")
    };
    for (i, (_, v)) in fields.iter_mut().enumerate() {
        let n = 101 + 7 * i as u64;
        *v = match v {
            Value::Bool(_) => Value::Bool(true),
            Value::String(_) => Value::String(format!("status-{n}")),
            Value::Array(_) => serde_json::json!([n, n + 1]),
            Value::Number(_) => serde_json::json!(n),
            other => panic!("unexpected field type {other:?}"),
        };
    }
    let stats: EpochStats = serde_json::from_value(Value::Object(fields.clone())).expect("back");
    (stats, fields)
}

#[test]
fn every_epoch_statistic_is_a_column_of_epochs_csv_with_its_value() {
    let (stats, fields) = distinct_stats();
    let rec = EpochRecord::new(Seconds::new(28_800), stats, LoopFacts::default());
    let bytes = output::csv_bytes(&[rec]).expect("csv");
    let mut rd = csv::Reader::from_reader(bytes.as_slice());
    let header: Vec<String> = rd
        .headers()
        .expect("header")
        .iter()
        .map(str::to_string)
        .collect();
    let row: Vec<String> = rd
        .records()
        .next()
        .expect("row")
        .expect("row")
        .iter()
        .map(str::to_string)
        .collect();
    for (name, value) in &fields {
        let col = header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("EpochStats field `{name}` is not a column of epochs.csv"));
        let cell = &row[col];
        let ok = match value {
            Value::Bool(b) => cell == &b.to_string(),
            Value::String(s) => cell == s,
            Value::Array(a) => {
                cell == &a
                    .iter()
                    .map(|x| x.to_string())
                    .collect::<Vec<_>>()
                    .join(";")
            }
            Value::Number(n) => {
                let n = n.as_u64().expect("u64");
                // The two digests are written as 16 hex digits.
                cell.parse::<f64>().ok() == Some(n as f64) || cell == &format!("{n:016x}")
            }
            _ => false,
        };
        assert!(
            ok,
            "column `{name}` holds {cell}, the statistic was {value}"
        );
    }
}

#[test]
fn run_totals_of_the_should_be_zero_counters_reach_the_summary() {
    let (stats, _) = distinct_stats();
    let epochs: Vec<EpochRecord> = (0..3)
        .map(|i| {
            EpochRecord::new(
                Seconds::new(28_800 + 30 * i),
                stats.clone(),
                LoopFacts::default(),
            )
        })
        .collect();
    let s = Summary::from_records(&[], &epochs, Seconds::new(86_400));
    let per = |x: usize| 3 * x as u64;
    assert_eq!(s.rtv_truncated, per(stats.rtv_truncated));
    assert_eq!(s.unserviceable, per(stats.unserviceable));
    assert_eq!(s.infeasible_base, per(stats.infeasible_base));
    assert_eq!(s.lost_assigned, per(stats.lost_assigned));
    assert_eq!(s.lost_trips, per(stats.lost_trips));
    assert_eq!(s.search_nodes, 3 * stats.search_nodes);
    assert_eq!(s.rv_checks, per(stats.rv_checks));
    assert_eq!(s.n_epochs, 3);
    let json = serde_json::to_value(&s).expect("json");
    for key in [
        "rtv_truncated",
        "unserviceable",
        "infeasible_base",
        "lost_assigned",
        "lost_trips",
    ] {
        assert!(json.get(key).is_some(), "summary.json lacks `{key}`");
    }
}
