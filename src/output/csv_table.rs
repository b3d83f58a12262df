//! Reading the CSV tables pidsph writes (`runs.csv`, `timeseries.csv`, the shard tables, a
//! reference's `summary.csv`), for figures, merges and study scores.

use std::path::Path;

use crate::error::{Error, Result};
use crate::input_error;

/// A CSV table read whole: header and text cells.
pub struct Csv {
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

impl Csv {
    pub fn read(path: &Path) -> Result<Csv> {
        let mut reader = csv::Reader::from_path(path).map_err(|e| read_error(path, e))?;
        let header = reader
            .headers()
            .map_err(|e| read_error(path, e))?
            .iter()
            .map(String::from)
            .collect();
        let mut rows = Vec::new();
        for record in reader.records() {
            let record = record.map_err(|e| read_error(path, e))?;
            rows.push(record.iter().map(String::from).collect());
        }
        Ok(Csv { header, rows })
    }

    pub fn index(&self, column: &str) -> Option<usize> {
        self.header.iter().position(|h| h == column)
    }

    /// A numeric column (unparsable cells as NaN), if present.
    pub fn column(&self, column: &str) -> Option<Vec<f64>> {
        let k = self.index(column)?;
        Some(
            self.rows
                .iter()
                .map(|r| r.get(k).and_then(|v| v.parse().ok()).unwrap_or(f64::NAN))
                .collect(),
        )
    }

    /// `(x, y)` pairs of two numeric columns.
    pub fn pairs(&self, x: &str, y: &str) -> Option<Vec<(f64, f64)>> {
        Some(self.column(x)?.into_iter().zip(self.column(y)?).collect())
    }
}

/// The error of reading the table at `path`: a file that is not there, or one that is not a
/// table (not UTF-8, rows of other lengths than the header), is the user's input (exit code 2,
/// with the line); other I/O failures are the environment's.
pub fn read_error(path: &Path, e: csv::Error) -> Error {
    let line = |pos: &Option<csv::Position>| {
        pos.as_ref()
            .map(|p| format!("line {}: ", p.line()))
            .unwrap_or_default()
    };
    match e.kind() {
        csv::ErrorKind::Io(io) if io.kind() == std::io::ErrorKind::NotFound => {
            input_error!("{}: no such file", path.display())
        }
        csv::ErrorKind::Io(_) => Error::csv(path, e),
        csv::ErrorKind::Utf8 { pos, err } => input_error!(
            "{}: {}not a table pidsph wrote (invalid UTF-8 in field {}): repair or remove the file",
            path.display(),
            line(pos),
            err.field() + 1
        ),
        csv::ErrorKind::UnequalLengths {
            pos,
            expected_len,
            len,
        } => input_error!(
            "{}: {}a damaged row of {len} cells where the header has {expected_len}: repair or remove it",
            path.display(),
            line(pos)
        ),
        _ => input_error!("{}: not a table pidsph can read: {e}", path.display()),
    }
}
