//! Grid files: a `[base]` scenario, a `[grid]` of keys with lists of values whose cells are
//! the cartesian product, and an optional `[sweep]` that varies one factor at a time around
//! `[base]` within each grid cell.
//!
//! ```toml
//! [base]
//! window = "08:00-08:10"
//! [grid]
//! method = ["original", "speedup"]
//! vehicles = [20, 40]
//! "max_wait_s,max_delay_s" = [[120, 240], [300, 600]]   # paired values
//! "dispatch.rtv_budget_ms" = [0, 50]                   # dotted keys reach sub-tables
//! ```
//! Keys are taken in alphabetical order (the last varies fastest). Keys are scenario keys; each
//! cell is checked as a whole [`Scenario`] (unknown keys and bad
//! values are errors that name the key).
//!
//! A sensitivity analysis (one factor at a time) adds a `[sweep]`:
//! ```toml
//! [sweep]
//! "dispatch.proactive.p_min" = [0.5, 0.9]
//! "dispatch.proactive.alpha_m" = [200, 800]
//! ```
//! For every `[grid]` cell (the *setting*) it runs the setting as given (the sweep's *base
//! point*, folder suffix `base`) and then, for each sweep key in alphabetical order, one cell
//! per listed value with only that key changed. A listed value that gives the base point's
//! scenario again is not run twice. [`Cell::sweep`] says which factor a cell varies, so the
//! report can draw each metric against each parameter.

use ridepool_sim::config::TomlError;
use ridepool_sim::{Scenario, Summary};
use std::path::{Path, PathBuf};
use toml::{Table, Value};

/// A grid problem.
#[derive(Debug, thiserror::Error)]
pub enum GridError {
    /// Unreadable or malformed file.
    #[error("{path}: {problem}")]
    File {
        /// File.
        path: PathBuf,
        /// What is wrong.
        problem: String,
    },
    /// A grid key whose values are unusable.
    #[error("{path}: grid key `{key}`: {problem}")]
    Key {
        /// File.
        path: PathBuf,
        /// Key.
        key: String,
        /// What is wrong.
        problem: String,
    },
}

/// What happened to one cell.
#[derive(Clone, Debug)]
pub struct CellOutcome {
    /// The cell.
    pub cell: Cell,
    /// Its summary.
    pub summary: Summary,
    /// Whether it was skipped (already done).
    pub resumed: bool,
}

/// One cell: its varying values and the full scenario. Grid keys are taken in alphabetical
/// order, the last varying fastest; the cell's folder name lists them in that order.
#[derive(Clone, Debug)]
pub struct Cell {
    /// `(key, value)` pairs that define the cell, in grid order.
    pub values: Vec<(String, String)>,
    /// Folder name.
    pub name: String,
    /// The scenario.
    pub scenario: Scenario,
    /// In a `[sweep]`: the setting and the factor this cell varies (`None` outside a sweep).
    pub sweep: Option<SweepPoint>,
}

/// Where a cell sits in a one-factor-at-a-time sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepPoint {
    /// The setting: the cell's `[grid]` values, `key=value` joined by spaces (`base` if none).
    pub setting: String,
    /// The varied factor and its value as written, or `None` at the base point.
    pub factor: Option<(String, String)>,
    /// The value of every sweep key in this cell (from its scenario, defaults included), for
    /// placing the base point on each parameter's axis.
    pub at: Vec<(String, String)>,
}

fn set_path(t: &mut Table, dotted: &str, v: Value) {
    let mut parts: Vec<&str> = dotted.split('.').collect();
    let last = parts.pop().unwrap_or(dotted);
    let mut cur = t;
    for p in parts {
        let e = cur
            .entry(p.to_string())
            .or_insert_with(|| Value::Table(Table::new()));
        if !e.is_table() {
            *e = Value::Table(Table::new());
        }
        let Value::Table(next) = e else { return };
        cur = next;
    }
    cur.insert(last.to_string(), v);
}

fn show(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

fn sanitize(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '.' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Reads a grid file and expands its cells. Relative paths in `[base]` are taken relative to
/// the current directory (as for `simulate`).
pub fn read(path: &Path) -> Result<Vec<Cell>, GridError> {
    let ferr = |p: String| GridError::File {
        path: path.to_path_buf(),
        problem: p,
    };
    let text = std::fs::read_to_string(path).map_err(|e| ferr(e.to_string()))?;
    let doc: Table = text
        .parse::<Table>()
        .map_err(|e| ferr(TomlError::new(&text, &e).to_string()))?;
    for k in doc.keys() {
        if k != "base" && k != "grid" && k != "sweep" {
            return Err(ferr(format!(
                "unknown table `{k}` (expected [base], [grid] and [sweep])"
            )));
        }
    }
    let base = match doc.get("base") {
        Some(Value::Table(t)) => t.clone(),
        Some(_) => return Err(ferr("`base` must be a table".into())),
        None => Table::new(),
    };
    let grid = match doc.get("grid") {
        Some(Value::Table(t)) => t.clone(),
        Some(_) => return Err(ferr("`grid` must be a table".into())),
        None => Table::new(),
    };
    if doc.contains_key("sweep") && !doc.contains_key("base") {
        return Err(ferr("a [sweep] needs a [base] to vary around".into()));
    }
    let grid = axes(path, &grid)?;
    let sweep = match doc.get("sweep") {
        Some(Value::Table(t)) => axes(path, t)?,
        Some(_) => return Err(ferr("`sweep` must be a table".into())),
        None => Vec::new(),
    };
    if let Some((names, _)) = sweep
        .iter()
        .find(|(names, _)| names.iter().any(|n| grid.iter().any(|g| g.0.contains(n))))
    {
        return Err(GridError::Key {
            path: path.to_path_buf(),
            key: names.join(","),
            problem: "is in both [grid] and [sweep]".into(),
        });
    }
    let sweep_keys: Vec<String> = sweep.iter().flat_map(|a| a.0.clone()).collect();
    let mut cells = Vec::new();
    let total: usize = grid.iter().map(|a| a.1.len()).product();
    for idx in 0..total {
        let mut rest = idx;
        let mut table = base.clone();
        let mut values = Vec::new();
        // Last axis varies fastest.
        let mut picks = vec![0; grid.len()];
        for (a, axis) in grid.iter().enumerate().rev() {
            picks[a] = rest % axis.1.len();
            rest /= axis.1.len();
        }
        for (a, (names, tuples)) in grid.iter().enumerate() {
            for (n, v) in names.iter().zip(&tuples[picks[a]]) {
                set_path(&mut table, n, v.clone());
                values.push((n.clone(), show(v)));
            }
        }
        let setting = build(path, &table, values.clone())?;
        if sweep.is_empty() {
            cells.push(setting);
            continue;
        }
        let label = if values.is_empty() {
            "base".to_string()
        } else {
            shown_pairs(&values)
        };
        let base_text = scenario_toml(&setting.scenario);
        let point = |scenario: &Scenario, factor: Option<(String, String)>| SweepPoint {
            setting: label.clone(),
            factor,
            at: sweep_keys
                .iter()
                .map(|k| (k.clone(), value_at(scenario, k)))
                .collect(),
        };
        let mut base_cell = setting.clone();
        if !values.is_empty() {
            base_cell.name = format!("{}_base", join_name(&values));
        }
        base_cell.sweep = Some(point(&base_cell.scenario, None));
        cells.push(base_cell);
        for (names, tuples) in &sweep {
            for tuple in tuples {
                let mut t = table.clone();
                let mut vals = values.clone();
                for (n, v) in names.iter().zip(tuple) {
                    set_path(&mut t, n, v.clone());
                    vals.push((n.clone(), show(v)));
                }
                let shown: Vec<String> = vals[values.len()..]
                    .iter()
                    .map(|(_, v)| v.clone())
                    .collect();
                let mut cell = build(path, &t, vals)?;
                if scenario_toml(&cell.scenario) == base_text {
                    continue;
                }
                let factor = (names.join(","), shown.join(","));
                cell.sweep = Some(point(&cell.scenario, Some(factor)));
                cells.push(cell);
            }
        }
    }
    Ok(cells)
}

/// The axes of a `[grid]` or `[sweep]` table: key names and the list of value tuples.
type Axes = Vec<(Vec<String>, Vec<Vec<Value>>)>;

fn axes(path: &Path, table: &Table) -> Result<Axes, GridError> {
    let mut axes: Axes = Vec::new();
    for (key, vals) in table {
        let kerr = |p: &str| GridError::Key {
            path: path.to_path_buf(),
            key: key.clone(),
            problem: p.into(),
        };
        let Value::Array(list) = vals else {
            return Err(kerr("must be a list of values"));
        };
        if list.is_empty() {
            return Err(kerr("empty list"));
        }
        let names: Vec<String> = key.split(',').map(|s| s.trim().to_string()).collect();
        let mut tuples = Vec::new();
        for v in list {
            if names.len() == 1 {
                tuples.push(vec![v.clone()]);
            } else {
                match v {
                    Value::Array(t) if t.len() == names.len() => tuples.push(t.clone()),
                    _ => {
                        return Err(kerr(&format!(
                            "each value must be a list of {} values",
                            names.len()
                        )))
                    }
                }
            }
        }
        axes.push((names, tuples));
    }
    Ok(axes)
}

/// One cell from its scenario table, checked as a whole scenario.
fn build(path: &Path, table: &Table, values: Vec<(String, String)>) -> Result<Cell, GridError> {
    let ferr = |p: String| GridError::File {
        path: path.to_path_buf(),
        problem: p,
    };
    let shown = shown_pairs(&values);
    let text = toml::to_string(table).map_err(|e| ferr(e.to_string()))?;
    let mut scenario =
        Scenario::from_toml(&text).map_err(|p| ferr(format!("cell {shown}: {p}")))?;
    // Paths in a grid file are relative to its folder, as in a scenario file.
    scenario.resolve_relative_to(path.parent().unwrap_or(Path::new("")));
    scenario
        .validate()
        .map_err(|e| ferr(format!("cell {shown}: {e}")))?;
    let name = join_name(&values);
    Ok(Cell {
        values,
        name,
        scenario,
        sweep: None,
    })
}

/// `key=value` pairs as a reader sees them, space-separated (setting labels, error messages).
fn shown_pairs(values: &[(String, String)]) -> String {
    values
        .iter()
        .map(|(k, v)| format!("{k}={v}"))
        .collect::<Vec<_>>()
        .join(" ")
}

/// A folder name from `key=value` pairs (`base` when there are none).
fn join_name(values: &[(String, String)]) -> String {
    if values.is_empty() {
        return "base".to_string();
    }
    values
        .iter()
        .map(|(k, v)| format!("{}={}", sanitize(k), sanitize(v)))
        .collect::<Vec<_>>()
        .join("_")
}

/// A scenario's TOML text: what a cell's `scenario.toml` holds and what `resume` compares.
pub(crate) fn scenario_toml(s: &Scenario) -> String {
    toml::to_string(s).unwrap_or_default()
}

/// The value of a dotted scenario key in a scenario (defaults included), as shown in names.
fn value_at(s: &Scenario, dotted: &str) -> String {
    let Ok(Value::Table(t)) = Value::try_from(s) else {
        return String::new();
    };
    let mut cur = &t;
    let mut parts = dotted.split('.').peekable();
    while let Some(p) = parts.next() {
        match cur.get(p) {
            Some(Value::Table(next)) if parts.peek().is_some() => cur = next,
            Some(v) if parts.peek().is_none() => return show(v),
            _ => return String::new(),
        }
    }
    String::new()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(text: &str) -> (tempfile::TempDir, PathBuf) {
        let d = tempfile::tempdir().expect("tmp");
        let p = d.path().join("g.toml");
        std::fs::write(&p, text).expect("write");
        (d, p)
    }

    #[test]
    fn expands_products_pairs_and_dotted_keys() {
        let (_d, p) = write(
            "[base]\nwindow = \"08:00-08:05\"\n[grid]\nvehicles = [20, 40]\n\"max_wait_s,max_delay_s\" = [[120, 240], [300, 600]]\n\"dispatch.rtv_budget_ms\" = [0, 5]\n",
        );
        let cells = read(&p).expect("cells");
        assert_eq!(cells.len(), 8);
        // Keys in alphabetical order, the last (vehicles) varying fastest.
        assert_eq!(cells[0].scenario.vehicles, 20);
        assert_eq!(cells[1].scenario.vehicles, 40);
        assert_eq!(cells[1].scenario.dispatch.rtv_budget_ms, 0);
        assert_eq!(cells[2].scenario.max_delay_s, 600.0);
        assert_eq!(cells[4].scenario.dispatch.rtv_budget_ms, 5);
        assert_eq!(cells[7].scenario.max_delay_s, 600.0);
        assert!(
            cells[0]
                .name
                .starts_with("dispatch.rtv_budget_ms=0_max_wait_s=120"),
            "{}",
            cells[0].name
        );
        assert_eq!(cells[0].scenario.window, "08:00-08:05");
        assert!(cells.iter().all(|c| c.name.contains("vehicles=")));
        let names: std::collections::HashSet<_> = cells.iter().map(|c| &c.name).collect();
        assert_eq!(names.len(), 8);
    }

    #[test]
    fn vehicles_alone_gives_two_default_cells() {
        let (_d, p) = write("[grid]\nvehicles = [20, 40]\n");
        let cells = read(&p).expect("cells");
        assert_eq!(cells.len(), 2);
        assert_eq!(cells[0].scenario.window, Scenario::default().window);
    }

    #[test]
    fn bad_grids_name_the_key() {
        let (_d, p) = write("[grid]\ncolour = [1, 2]\n");
        let e = read(&p).expect_err("unknown").to_string();
        assert!(e.contains("colour"), "{e}");
        let (_d, p) = write("[grid]\nvehicles = 3\n");
        assert!(read(&p)
            .expect_err("scalar")
            .to_string()
            .contains("grid key `vehicles`"));
        let (_d, p) = write("[grid]\n\"max_wait_s,max_delay_s\" = [[300]]\n");
        assert!(read(&p).is_err());
        let (_d, p) = write("[grid]\n\"max_wait_s,max_delay_s\" = [[300, 100]]\n");
        assert!(read(&p)
            .expect_err("Δ<Ω")
            .to_string()
            .contains("max_delay_s"));
        let (_d, p) = write("[bsae]\nx = 1\n");
        assert!(read(&p).expect_err("table").to_string().contains("bsae"));
    }

    #[test]
    fn a_sweep_varies_one_factor_at_a_time_around_the_base() {
        let (_d, p) = write(
            "[base]\nwindow = \"08:00-08:05\"\n[base.dispatch.proactive]\np_min = 0.75\n\
             [grid]\nvehicles = [20, 40]\n[sweep]\n\"dispatch.proactive.p_min\" = [0.5, 0.75, 0.9]\n\
             \"dispatch.proactive.alpha_m\" = [200.0]\n",
        );
        let cells = read(&p).expect("cells");
        // Per setting: the base point, alpha 200, p_min 0.5 and 0.9 (0.75 is the base point).
        assert_eq!(
            cells.len(),
            8,
            "{:?}",
            cells.iter().map(|c| &c.name).collect::<Vec<_>>()
        );
        let names: Vec<&str> = cells.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names[0], "vehicles=20_base");
        assert_eq!(names[1], "vehicles=20_dispatch.proactive.alpha_m=200.0");
        assert_eq!(names[2], "vehicles=20_dispatch.proactive.p_min=0.5");
        assert_eq!(names[3], "vehicles=20_dispatch.proactive.p_min=0.9");
        assert_eq!(names[4], "vehicles=40_base");
        let base = cells[0].sweep.as_ref().expect("sweep point");
        assert_eq!(base.setting, "vehicles=20");
        assert_eq!(base.factor, None);
        // The base point knows every factor's value, the default α included.
        assert!(base.at.contains(&(
            "dispatch.proactive.alpha_m".to_string(),
            "400.0".to_string()
        )));
        assert!(base
            .at
            .contains(&("dispatch.proactive.p_min".to_string(), "0.75".to_string())));
        let varied = cells[3].sweep.as_ref().expect("sweep point");
        assert_eq!(
            varied.factor,
            Some(("dispatch.proactive.p_min".to_string(), "0.9".to_string()))
        );
        assert_eq!(cells[3].scenario.dispatch.proactive.p_min, 0.9);
        assert_eq!(cells[3].scenario.dispatch.proactive.alpha_m, 400.0);
        assert_eq!(cells[1].scenario.dispatch.proactive.alpha_m, 200.0);
        assert_eq!(cells[1].scenario.dispatch.proactive.p_min, 0.75);
        assert_eq!(cells[5].scenario.vehicles, 40);
        let unique: std::collections::HashSet<_> = names.iter().collect();
        assert_eq!(unique.len(), names.len());
    }

    #[test]
    fn bad_sweeps_are_refused() {
        let (_d, p) = write("[base]\n[grid]\nvehicles = [1, 2]\n[sweep]\nvehicles = [3]\n");
        assert!(read(&p)
            .expect_err("both")
            .to_string()
            .contains("both [grid] and [sweep]"));
        let (_d, p) = write("[sweep]\nvehicles = [3]\n");
        assert!(read(&p)
            .expect_err("no base")
            .to_string()
            .contains("[base]"));
        let (_d, p) = write("[base]\n[sweep]\n\"dispatch.proactive.p_min\" = [1.5]\n");
        assert!(read(&p)
            .expect_err("bad value")
            .to_string()
            .contains("p_min"));
    }
}
