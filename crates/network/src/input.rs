//! Reading delimited text input with precise, one-line errors (file, line, field).
//!
//! Shared by every importer in the workspace (networks here, trips in `ridepool-demand`): a
//! [`CsvFile`] yields records with their line numbers and typed field accessors whose errors
//! are [`InputError`]s. Nothing here panics on bad input.

use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;

/// What went wrong with an input file; `Display` is one line: `file:line: field `f`: problem`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct InputError {
    /// The file.
    pub path: PathBuf,
    /// 1-based line, when the problem is on a line.
    pub line: Option<u64>,
    /// Field (column name or key), when the problem is in one field.
    pub field: Option<String>,
    /// What is wrong.
    pub problem: String,
}

impl InputError {
    /// A problem with the file as a whole.
    pub fn file(path: impl Into<PathBuf>, problem: impl Into<String>) -> Self {
        InputError {
            path: path.into(),
            line: None,
            field: None,
            problem: problem.into(),
        }
    }
    /// A problem with one line.
    pub fn line(path: impl Into<PathBuf>, line: u64, problem: impl Into<String>) -> Self {
        InputError {
            path: path.into(),
            line: Some(line),
            field: None,
            problem: problem.into(),
        }
    }
    /// A problem with one field of one line.
    pub fn field(
        path: impl Into<PathBuf>,
        line: u64,
        field: impl Into<String>,
        problem: impl Into<String>,
    ) -> Self {
        InputError {
            path: path.into(),
            line: Some(line),
            field: Some(field.into()),
            problem: problem.into(),
        }
    }
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.path.display())?;
        if let Some(l) = self.line {
            write!(f, ":{l}")?;
        }
        if let Some(field) = &self.field {
            write!(f, ": field `{field}`")?;
        }
        // Keep the message on one line whatever the underlying error said.
        write!(f, ": {}", self.problem.replace('\n', " "))
    }
}

impl std::error::Error for InputError {}

/// A CSV file opened for reading, with header handling and line-aware records.
pub struct CsvFile {
    path: PathBuf,
    reader: csv::Reader<Box<dyn std::io::Read>>,
    headers: Option<Vec<String>>,
    record: csv::StringRecord,
}

/// One data row: its fields, 1-based line number and the column names to report.
pub struct Row<'a> {
    path: &'a Path,
    line: u64,
    record: &'a csv::StringRecord,
    names: &'a [&'a str],
}

impl CsvFile {
    /// Opens `path` (gzip-compressed if its name ends in `.gz`). With `header`, the first row
    /// is read as column names.
    pub fn open(path: &Path, header: bool) -> Result<Self, InputError> {
        let file = std::fs::File::open(path).map_err(|e| InputError::file(path, e.to_string()))?;
        let file: Box<dyn std::io::Read> = if path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("gz"))
        {
            Box::new(flate2::read::MultiGzDecoder::new(std::io::BufReader::new(
                file,
            )))
        } else {
            Box::new(file)
        };
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .trim(csv::Trim::All)
            .from_reader(file);
        let mut headers = None;
        let mut record = csv::StringRecord::new();
        if header {
            let got = reader
                .read_record(&mut record)
                .map_err(|e| csv_error(path, &e))?;
            if !got {
                return Err(InputError::file(path, "empty file: expected a header row"));
            }
            headers = Some(
                record
                    .iter()
                    .map(|s| s.trim_start_matches('\u{feff}').to_string())
                    .collect(),
            );
        }
        Ok(CsvFile {
            path: path.to_path_buf(),
            reader,
            headers,
            record,
        })
    }

    /// The header row, if one was read.
    pub fn headers(&self) -> Option<&[String]> {
        self.headers.as_deref()
    }

    /// The path this file was opened from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Requires the header to start with exactly these names (case-insensitive).
    pub fn expect_headers(&self, want: &[&str]) -> Result<(), InputError> {
        let got = self.headers.as_deref().unwrap_or(&[]);
        let ok =
            got.len() >= want.len() && want.iter().zip(got).all(|(w, g)| w.eq_ignore_ascii_case(g));
        if ok {
            Ok(())
        } else {
            Err(InputError::line(
                &self.path,
                1,
                format!(
                    "header must start with `{}`, found `{}`",
                    want.join(","),
                    got.join(",")
                ),
            ))
        }
    }

    /// Reads the next row and checks its column count lies in `min..=max`.
    /// `names` are used in error messages (by position).
    pub fn next_row<'a>(
        &'a mut self,
        names: &'a [&'a str],
        min: usize,
        max: usize,
    ) -> Result<Option<Row<'a>>, InputError> {
        loop {
            let got = self
                .reader
                .read_record(&mut self.record)
                .map_err(|e| csv_error(&self.path, &e))?;
            if !got {
                return Ok(None);
            }
            let line = self.record.position().map_or(0, |p| p.line());
            // Skip blank lines entirely.
            if self.record.len() == 1 && self.record[0].is_empty() {
                continue;
            }
            let n = self.record.len();
            if n < min || n > max {
                let want = if min == max {
                    format!("{min}")
                } else {
                    format!("{min} to {max}")
                };
                return Err(InputError::line(
                    &self.path,
                    line,
                    format!("expected {want} columns, found {n}"),
                ));
            }
            return Ok(Some(Row {
                path: &self.path,
                line,
                record: &self.record,
                names,
            }));
        }
    }
}

fn csv_error(path: &Path, e: &csv::Error) -> InputError {
    let line = e.position().map(|p| p.line());
    let problem = match e.kind() {
        csv::ErrorKind::Utf8 { .. } => "invalid UTF-8".to_string(),
        _ => e.to_string(),
    };
    InputError {
        path: path.to_path_buf(),
        line,
        field: None,
        problem,
    }
}

impl Row<'_> {
    /// 1-based line number of this row.
    pub fn line(&self) -> u64 {
        self.line
    }
    /// Number of fields.
    pub fn len(&self) -> usize {
        self.record.len()
    }
    /// Whether the row has no fields.
    pub fn is_empty(&self) -> bool {
        self.record.is_empty()
    }
    fn name(&self, i: usize) -> String {
        self.names
            .get(i)
            .map_or_else(|| format!("column {}", i + 1), |s| s.to_string())
    }
    /// The raw text of field `i`.
    pub fn str(&self, i: usize) -> Result<&str, InputError> {
        self.record
            .get(i)
            .ok_or_else(|| InputError::field(self.path, self.line, self.name(i), "missing"))
    }
    /// An error about field `i`.
    pub fn error(&self, i: usize, problem: impl Into<String>) -> InputError {
        InputError::field(self.path, self.line, self.name(i), problem)
    }
    /// Parses field `i` as `T`.
    pub fn parse<T: FromStr>(&self, i: usize) -> Result<T, InputError>
    where
        T::Err: fmt::Display,
    {
        let s = self.str(i)?;
        if s.is_empty() {
            return Err(self.error(i, "empty value"));
        }
        s.parse::<T>()
            .map_err(|e| self.error(i, format!("cannot parse `{s}`: {e}")))
    }
    /// Parses field `i` as a finite `f64`.
    pub fn finite(&self, i: usize) -> Result<f64, InputError> {
        let v: f64 = self.parse(i)?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.error(
                i,
                format!("value `{}` is not a finite number", self.str(i)?),
            ))
        }
    }
}

/// Column names `leading…, {prefix}0, …, {prefix}23`: the header of a per-hour table.
pub fn hour_columns(leading: &[&str], prefix: char) -> Vec<String> {
    leading
        .iter()
        .map(|s| s.to_string())
        .chain((0..24).map(|h| format!("{prefix}{h}")))
        .collect()
}
