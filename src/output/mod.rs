//! Files a run writes: CSV tables, written so that a killed run never leaves a table that looks
//! complete (`summary.csv` appears last, by an atomic rename).

mod csv_table;
pub mod fields;
pub mod vtk;

pub use csv_table::{read_error, Csv};

use std::fs;
use std::io::Write;
use std::path::Path;

use crate::error::{Error, Result};
use crate::input_error;

/// The file that marks a folder as pidsph's output ([`claim_folder`]).
pub const MARKER: &str = ".pidsph";

/// Makes `dir` an output folder of ours, or refuses it: a folder that does not exist is created,
/// an empty one or one with our [`MARKER`] (or a study's `.study-fingerprint`, from before the
/// marker) is taken; a folder of other files is refused unless `force`, so pidsph never
/// overwrites files it did not write. A file where the folder should be is refused.
pub fn claim_folder(dir: &Path, force: bool) -> Result<()> {
    if dir.exists() && !dir.is_dir() {
        return Err(input_error!(
            "--out {}: is a file, not a folder",
            dir.display()
        ));
    }
    if let Some(file) = dir.ancestors().skip(1).find(|a| a.is_file()) {
        return Err(input_error!(
            "--out {}: {} is a file, so no folder can be made under it",
            dir.display(),
            file.display()
        ));
    }
    if let Ok(entries) = fs::read_dir(dir) {
        let names: Vec<String> = entries
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        let ours = names.is_empty()
            || names
                .iter()
                .any(|n| n == MARKER || n == ".study-fingerprint");
        if !ours && !force {
            return Err(input_error!(
                "--out {}: the folder holds {} entries that pidsph did not write (no {MARKER} marker); choose a new or empty folder, or pass --force to write into it",
                dir.display(),
                names.len()
            ));
        }
    }
    fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let marker = dir.join(MARKER);
    if !marker.exists() {
        fs::write(&marker, "This folder was written by pidsph.\n")
            .map_err(|e| Error::io(&marker, e))?;
    }
    Ok(())
}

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
    let written = (|| {
        let mut w = csv::Writer::from_path(&tmp).map_err(|e| Error::csv(&tmp, e))?;
        w.write_record(header).map_err(|e| Error::csv(&tmp, e))?;
        for row in rows {
            w.write_record(row).map_err(|e| Error::csv(&tmp, e))?;
        }
        let file = w
            .into_inner()
            .map_err(|e| Error::io(&tmp, e.into_error()))?;
        file.sync_all().map_err(|e| Error::io(&tmp, e))
    })();
    replace_with(&tmp, path, written)
}

/// Writes a text file atomically.
pub fn write_text_atomic(path: &Path, text: &str) -> Result<()> {
    write_bytes_atomic(path, text.as_bytes())
}

/// Writes a file atomically.
pub fn write_bytes_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = path.with_extension(format!("{}.partial", std::process::id()));
    let written = (|| {
        // A new file of its own: a link planted at `tmp` is removed, not written through.
        let _ = fs::remove_file(&tmp);
        let mut f = fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
            .map_err(|e| Error::io(&tmp, e))?;
        f.write_all(bytes).map_err(|e| Error::io(&tmp, e))?;
        f.sync_all().map_err(|e| Error::io(&tmp, e))
    })();
    replace_with(&tmp, path, written)
}

/// The end of an atomic write: `tmp` takes `path`'s place once it was `written` whole; a failed
/// write (a full disk) leaves `path` as it was and no `tmp` behind.
fn replace_with(tmp: &Path, path: &Path, written: Result<()>) -> Result<()> {
    let renamed = written.and_then(|()| fs::rename(tmp, path).map_err(|e| Error::io(path, e)));
    if renamed.is_err() {
        let _ = fs::remove_file(tmp);
    }
    renamed
}

/// Formats a number for a CSV cell (shortest round-trip form).
pub fn num(v: f64) -> String {
    format!("{v}")
}
