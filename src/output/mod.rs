//! Files a run writes: CSV tables, written so that a killed run never leaves a table that looks
//! complete (`summary.csv` appears last, by an atomic rename).

pub mod fields;
pub mod vtk;

use std::fs;
use std::io::Write;
use std::path::Path;

use crate::error::{Error, Result};

/// A streaming CSV table with a fixed header, flushed row by row.
pub struct Table {
    path: std::path::PathBuf,
    writer: csv::Writer<fs::File>,
}

impl Table {
    /// Creates (truncates) `path` and writes the header.
    pub fn create(path: &Path, header: &[String]) -> Result<Self> {
        let mut writer = csv::Writer::from_path(path).map_err(|e| Error::csv(path, e))?;
        writer
            .write_record(header)
            .map_err(|e| Error::csv(path, e))?;
        Ok(Self {
            path: path.to_path_buf(),
            writer,
        })
    }

    pub fn write_row<I, S>(&mut self, row: I) -> Result<()>
    where
        I: IntoIterator<Item = S>,
        S: AsRef<[u8]>,
    {
        self.writer
            .write_record(row)
            .map_err(|e| Error::csv(&self.path, e))
    }

    pub fn flush(&mut self) -> Result<()> {
        self.writer.flush().map_err(|e| Error::io(&self.path, e))
    }
}

/// Writes a whole CSV file atomically: to a temporary name, then renamed into place. The rows
/// are written as they come, so a lazy iterator keeps only one row in memory.
pub fn write_csv_atomic<R, T>(
    path: &Path,
    header: &[String],
    rows: impl IntoIterator<Item = R>,
) -> Result<()>
where
    R: IntoIterator<Item = T>,
    T: AsRef<[u8]>,
{
    // A name of this process's own: shards of a study may write the same file at once.
    let tmp = path.with_extension(format!("csv.{}.partial", std::process::id()));
    {
        let mut w = csv::Writer::from_path(&tmp).map_err(|e| Error::csv(&tmp, e))?;
        w.write_record(header).map_err(|e| Error::csv(&tmp, e))?;
        for row in rows {
            w.write_record(row).map_err(|e| Error::csv(&tmp, e))?;
        }
        let file = w
            .into_inner()
            .map_err(|e| Error::io(&tmp, e.into_error()))?;
        file.sync_all().map_err(|e| Error::io(&tmp, e))?;
    }
    fs::rename(&tmp, path).map_err(|e| Error::io(path, e))
}

/// Writes a text file atomically.
pub fn write_text_atomic(path: &Path, text: &str) -> Result<()> {
    let tmp = path.with_extension(format!("{}.partial", std::process::id()));
    {
        let mut f = fs::File::create(&tmp).map_err(|e| Error::io(&tmp, e))?;
        f.write_all(text.as_bytes())
            .map_err(|e| Error::io(&tmp, e))?;
        f.sync_all().map_err(|e| Error::io(&tmp, e))?;
    }
    fs::rename(&tmp, path).map_err(|e| Error::io(path, e))
}

/// Formats a number for a CSV cell (shortest round-trip form).
pub fn num(v: f64) -> String {
    format!("{v}")
}
