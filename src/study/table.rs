//! A study's results table (`runs.csv`, a shard's `runs-<shard>.csv`): its header and rows, a
//! row appended whole as each run finishes (so a killed study loses no completed run), the rows
//! of an earlier or interrupted sitting read back for a resume, and the folder's lock. Shared by
//! the sweep (`orchestrate.rs`), the optimiser (`optimise.rs`) and the merge of shards
//! (`merge.rs`).

use std::collections::BTreeMap;
use std::fs::{self, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use super::expand::{varied_values, RunSpec};
use crate::error::{Error, Result};
use crate::input_error;
use crate::output::write_text_atomic;
use crate::run::{summary_header, summary_row};
use crate::scores::columns::{self, Group};
use crate::scores::Scores;

/// Holds a lock file (`.lock`, or `.lock-<shard>`) in the study folder while alive.
#[derive(Debug)]
pub(crate) struct Lock(PathBuf);

impl Lock {
    /// Takes the lock `name` in `dir`, in one atomic step: the process id is written to a
    /// file of its own, which is then hard-linked to the lock's name (a link fails if the lock
    /// exists), so no reader ever sees a lock without its owner's pid and takes it for stale.
    pub(crate) fn take(dir: &Path, name: &str) -> Result<Lock> {
        let path = dir.join(name);
        let pid = std::process::id();
        let own = dir.join(format!("{name}.{pid}.tmp"));
        fs::write(&own, format!("{pid}\n")).map_err(|e| Error::io(&own, e))?;
        let outcome = Self::link(dir, &own, &path);
        let _ = fs::remove_file(&own);
        outcome
    }

    fn link(dir: &Path, own: &Path, path: &Path) -> Result<Lock> {
        for _ in 0..2 {
            match fs::hard_link(own, path) {
                Ok(()) => return Ok(Lock(path.to_path_buf())),
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let pid = fs::read_to_string(path).unwrap_or_default();
                    let pid = pid.trim();
                    let alive = !pid.is_empty() && Path::new("/proc").join(pid).exists();
                    if alive {
                        return Err(input_error!(
                            "{}: another pidsph (process {pid}) is writing this study folder; wait for it or choose another --out",
                            dir.display()
                        ));
                    }
                    // A stale lock of a killed process.
                    fs::remove_file(path).map_err(|e| Error::io(path, e))?;
                }
                Err(e) => return Err(Error::io(path, e)),
            }
        }
        Err(input_error!(
            "{}: cannot take the folder lock",
            path.display()
        ))
    }
}

impl Drop for Lock {
    fn drop(&mut self) {
        let _ = fs::remove_file(&self.0);
    }
}

/// How the columns of a table written by an earlier version map onto this version's `header`:
/// for each column of `header`, its index in `old` (`None`: a score column added since, left
/// empty). Only when the tables differ in score columns alone (the same run id and parameter
/// columns in the same order, no column of `old` unknown now); `None` otherwise.
fn added_score_columns(old: &[String], header: &[String]) -> Option<Vec<Option<usize>>> {
    let is_score = |c: &String| columns::column(c).is_some();
    let parameters = |h: &[String]| {
        h.iter()
            .filter(|c| !is_score(c))
            .cloned()
            .collect::<Vec<_>>()
    };
    if parameters(old) != parameters(header) || !old.iter().all(|c| header.contains(c)) {
        return None;
    }
    Some(
        header
            .iter()
            .map(|c| old.iter().position(|o| o == c))
            .collect(),
    )
}

/// Reads the rows of an existing `runs.csv`, dropping a torn last line (a killed process) by
/// truncating the file to its last complete row. A table an earlier version wrote, which lacks
/// score columns added since, is rewritten with this header (the new cells empty), so an
/// upgrade never strands a study's completed runs; a table with any other header is refused.
pub(crate) fn read_existing(
    path: &Path,
    header: &[String],
) -> Result<BTreeMap<String, Vec<String>>> {
    let Ok(bytes) = fs::read(path) else {
        return Ok(BTreeMap::new());
    };
    let scan = scan_rows(path, &bytes, header)?;
    refuse_damage_in_the_middle(path, &bytes, scan.good_end)?;
    if scan.upgraded {
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record(header).map_err(|e| Error::csv(path, e))?;
        for id in &scan.in_order {
            w.write_record(&scan.rows[id])
                .map_err(|e| Error::csv(path, e))?;
        }
        let bytes = w
            .into_inner()
            .map_err(|e| Error::io(path, e.into_error()))?;
        write_text_atomic(path, &String::from_utf8_lossy(&bytes))?;
        return Ok(scan.rows);
    }
    if scan.good_end < bytes.len() {
        let f = OpenOptions::new()
            .write(true)
            .open(path)
            .map_err(|e| Error::io(path, e))?;
        f.set_len(scan.good_end as u64)
            .map_err(|e| Error::io(path, e))?;
    }
    Ok(scan.rows)
}

/// The rows of a table as read: by run id and in order, the byte where the last whole row
/// ends, and whether the table was an earlier version's (its rows carried into the new header).
struct Scan {
    rows: BTreeMap<String, Vec<String>>,
    in_order: Vec<String>,
    good_end: usize,
    upgraded: bool,
}

/// Reads the whole rows of `bytes` up to the first torn or ragged one; a header of another
/// study is refused, an earlier version's (fewer score columns) is mapped onto `header`.
fn scan_rows(path: &Path, bytes: &[u8], header: &[String]) -> Result<Scan> {
    let mut rows = BTreeMap::new();
    // Set when the table is an earlier version's: the new header's columns in the old rows.
    let mut remap: Option<Vec<Option<usize>>> = None;
    let mut width = header.len();
    let mut in_order: Vec<String> = Vec::new();
    let mut good_end = 0usize;
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .from_reader(bytes);
    let mut first = true;
    for record in reader.records() {
        let Ok(record) = record else { break };
        let end = record.position().map_or(0, |p| p.byte() as usize);
        // The end of this record: the start of the next line.
        let line_end = bytes[end..]
            .iter()
            .position(|&b| b == b'\n')
            .map(|k| end + k + 1);
        let Some(line_end) = line_end else { break };
        let cells: Vec<String> = record.iter().map(str::to_string).collect();
        if first {
            if cells != header {
                remap = added_score_columns(&cells, header);
                if remap.is_none() {
                    return Err(input_error!(
                        "{}: the table has other columns than this study writes; it belongs to another study definition",
                        path.display()
                    ));
                }
                width = cells.len();
            }
            first = false;
        } else if cells.len() == width {
            let cells = match &remap {
                Some(map) => map
                    .iter()
                    .map(|k| k.map(|k| cells[k].clone()).unwrap_or_default())
                    .collect(),
                None => cells,
            };
            in_order.push(cells[0].clone());
            rows.insert(cells[0].clone(), cells);
        } else {
            break;
        }
        good_end = line_end;
    }
    Ok(Scan {
        rows,
        in_order,
        good_end,
        upgraded: remap.is_some(),
    })
}

/// What follows the last good row is a torn last line (a kill mid-write), cut away; a bad line
/// with complete lines after it is damage in the middle, which resuming must not discard.
fn refuse_damage_in_the_middle(path: &Path, bytes: &[u8], good_end: usize) -> Result<()> {
    let complete_after = bytes[good_end..]
        .split(|&b| b == b'\n')
        .skip(1)
        .filter(|l| !l.iter().all(u8::is_ascii_whitespace))
        .count();
    if complete_after == 0 {
        return Ok(());
    }
    let line = bytes[..good_end].iter().filter(|&&b| b == b'\n').count() + 1;
    Err(input_error!(
        "{}:{line}: a damaged row in the middle of the table ({complete_after} more lines after it); repair or remove that line, then resume",
        path.display()
    ))
}

/// Appends one CSV row to an open table and flushes it to disk.
pub(crate) fn append_row(file: &Mutex<fs::File>, path: &Path, cells: &[String]) -> Result<()> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(cells).map_err(|e| Error::csv(path, e))?;
    let bytes = w
        .into_inner()
        .map_err(|e| Error::io(path, e.into_error()))?;
    let mut f = file.lock().unwrap_or_else(|p| p.into_inner());
    f.write_all(&bytes)
        .and_then(|_| f.sync_data())
        .map_err(|e| Error::io(path, e))
}

/// Opens `runs.csv` (or another table) for appending, writing the header into a new file.
pub(crate) fn open_table(path: &Path, header: &[String]) -> Result<Mutex<fs::File>> {
    let file = OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .map_err(|e| Error::io(path, e))?;
    let empty = file.metadata().map(|m| m.len() == 0).unwrap_or(true);
    let file = Mutex::new(file);
    if empty {
        append_row(&file, path, header)?;
    }
    Ok(file)
}

/// The header of a study's table: `run_id`, the varied parameters, the scores, and the
/// reference's columns when the study has a reference run.
pub(crate) fn table_header(columns: &[String], reference: bool) -> Vec<String> {
    let mut header = summary_header(columns);
    if reference {
        header.extend(
            columns::names(Group::Reference)
                .into_iter()
                .map(String::from),
        );
    }
    header
}

/// A run's row of a study's table ([`table_header`]).
pub(crate) fn cells_of(spec: &RunSpec, scores: &Scores, reference: bool) -> Vec<String> {
    let mut cells = summary_row(&spec.run_id, &varied_values(spec), scores);
    if reference {
        cells.extend(columns::cells(scores, Group::Reference));
    }
    cells
}

/// Scores read back from a row (for ranking resumed runs).
pub(crate) fn scores_from_cells(header: &[String], cells: &[String]) -> Scores {
    columns::from_row(header, cells)
}

#[cfg(test)]
mod tests {
    use super::Lock;

    /// The lock appears with its owner's pid already in it (a hard link of a complete file), a
    /// second taker is refused while the owner lives, no temporary file stays, and dropping the
    /// lock frees the folder.
    #[test]
    fn the_lock_is_whole_when_it_appears_and_keeps_a_second_taker_out() {
        let dir = std::env::temp_dir().join(format!("pidsph-lock-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let lock = Lock::take(&dir, ".lock").expect("a free folder");
        let pid = std::fs::read_to_string(dir.join(".lock")).unwrap();
        assert_eq!(pid.trim(), std::process::id().to_string());
        let second = Lock::take(&dir, ".lock").expect_err("the owner is alive");
        assert!(second.to_string().contains("another pidsph"), "{second}");
        let names: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names, vec![".lock".to_string()]);
        drop(lock);
        assert!(!dir.join(".lock").exists());
        // A stale lock of a process that is gone is taken over.
        std::fs::write(dir.join(".lock"), "999999999\n").unwrap();
        let _taken = Lock::take(&dir, ".lock").expect("a stale lock");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
