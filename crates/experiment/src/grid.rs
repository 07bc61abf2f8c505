//! Grid files: a `[base]` scenario and a `[grid]` of keys with lists of values; the cells are
//! the cartesian product.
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
        if k != "base" && k != "grid" {
            return Err(ferr(format!(
                "unknown table `{k}` (expected [base] and [grid])"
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
    // Each axis: key names and the list of value tuples.
    let mut axes: Vec<(Vec<String>, Vec<Vec<Value>>)> = Vec::new();
    for (key, vals) in &grid {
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
    let mut cells = Vec::new();
    let total: usize = axes.iter().map(|a| a.1.len()).product();
    for idx in 0..total {
        let mut rest = idx;
        let mut table = base.clone();
        let mut values = Vec::new();
        // Last axis varies fastest.
        let mut picks = vec![0; axes.len()];
        for (a, axis) in axes.iter().enumerate().rev() {
            picks[a] = rest % axis.1.len();
            rest /= axis.1.len();
        }
        for (a, (names, tuples)) in axes.iter().enumerate() {
            for (n, v) in names.iter().zip(&tuples[picks[a]]) {
                set_path(&mut table, n, v.clone());
                values.push((n.clone(), show(v)));
            }
        }
        let text = toml::to_string(&table).map_err(|e| ferr(e.to_string()))?;
        let scenario = Scenario::from_toml(&text).map_err(|p| {
            ferr(format!(
                "cell {}: {p}",
                values
                    .iter()
                    .map(|(k, v)| format!("{k}={v}"))
                    .collect::<Vec<_>>()
                    .join(" ")
            ))
        })?;
        let mut scenario = scenario;
        // Paths in a grid file are relative to its folder, as in a scenario file.
        scenario.resolve_relative_to(path.parent().unwrap_or(Path::new("")));
        scenario
            .validate()
            .map_err(|e| ferr(format!("cell {idx}: {e}")))?;
        let name = if values.is_empty() {
            "base".to_string()
        } else {
            values
                .iter()
                .map(|(k, v)| format!("{}={}", sanitize(k), sanitize(v)))
                .collect::<Vec<_>>()
                .join("_")
        };
        cells.push(Cell {
            values,
            name,
            scenario,
        });
    }
    Ok(cells)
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
}
