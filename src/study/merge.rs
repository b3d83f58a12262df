//! `pidsph merge <study folder>`: the shard tables of a study run as a SLURM array (or with
//! `--shard`) combined into one `runs.csv`, checked against the study's runs (`.study-runs`,
//! written when the folder was prepared): every run present exactly once, missing and failed runs
//! reported. Rerunning the array afterwards runs only what is missing.

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

use super::table::{read_existing, Lock};
use crate::error::Result;
use crate::input_error;
use crate::output::write_csv_atomic;

/// What a merge found.
#[derive(Debug, Clone)]
pub struct MergeReport {
    /// Runs of the study.
    pub total: usize,
    /// Runs present in the merged table.
    pub present: usize,
    /// `(position from 1, run id)` of the runs no table holds.
    pub missing: Vec<(usize, String)>,
    /// `(run id, reason)` of the runs that failed (a panic or an error, not an unstable fluid).
    pub failed: Vec<(String, String)>,
    /// Unstable runs.
    pub unstable: usize,
    /// Run ids found in more than one shard table (kept once; results are deterministic).
    pub duplicates: Vec<String>,
    /// The tables read.
    pub tables: Vec<PathBuf>,
}

impl MergeReport {
    pub fn complete(&self) -> bool {
        self.missing.is_empty()
    }
}

/// The shard tables of a study folder, sorted by name.
pub fn shard_tables(folder: &Path) -> Vec<PathBuf> {
    let mut tables: Vec<PathBuf> = fs::read_dir(folder.join("shards"))
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with("runs-") && n.ends_with(".csv"))
        })
        .collect();
    tables.sort();
    tables
}

/// The header of the first table of `paths` that exists.
fn header_of(paths: &[PathBuf]) -> Result<Option<Vec<String>>> {
    for path in paths {
        if !path.is_file() {
            continue;
        }
        let mut reader =
            csv::Reader::from_path(path).map_err(|e| crate::output::read_error(path, e))?;
        let header = reader
            .headers()
            .map_err(|e| crate::output::read_error(path, e))?;
        return Ok(Some(header.iter().map(String::from).collect()));
    }
    Ok(None)
}

/// Merges the shard tables (and an earlier `runs.csv`) of `folder` into `runs.csv`, in study order.
pub fn merge(folder: &Path) -> Result<MergeReport> {
    let ids_path = folder.join(".study-runs");
    let ids_text = fs::read_to_string(&ids_path).map_err(|_| {
        input_error!(
            "{}: not a study folder (no .study-runs: run `pidsph run` or a SLURM array into it first)",
            folder.display()
        )
    })?;
    // A study running in the folder rewrites runs.csv itself: wait for it, never race it.
    let _lock = Lock::take(folder, ".lock")?;
    let expected: Vec<&str> = ids_text.lines().filter(|l| !l.is_empty()).collect();
    let merged_path = folder.join("runs.csv");
    let mut tables = shard_tables(folder);
    tables.push(merged_path.clone());
    let Some(header) = header_of(&tables)? else {
        return Err(input_error!(
            "{}: no runs.csv and no shards/runs-*.csv yet: nothing to merge",
            folder.display()
        ));
    };
    let mut rows: BTreeMap<String, Vec<String>> = BTreeMap::new();
    let mut duplicates = Vec::new();
    let mut read = Vec::new();
    for table in &tables {
        if !table.is_file() {
            continue;
        }
        let is_shard = table != &merged_path;
        for (id, cells) in read_existing(table, &header)? {
            match rows.entry(id) {
                std::collections::btree_map::Entry::Occupied(seen) => {
                    if is_shard {
                        duplicates.push(seen.key().clone());
                    }
                }
                std::collections::btree_map::Entry::Vacant(slot) => {
                    slot.insert(cells);
                }
            }
        }
        read.push(table.clone());
    }
    let status = header.iter().position(|h| h == "status");
    let reason = header.iter().position(|h| h == "status_reason");
    let mut ordered = Vec::new();
    let mut missing = Vec::new();
    let mut failed = Vec::new();
    let mut unstable = 0;
    for (k, id) in expected.iter().enumerate() {
        match rows.get(*id) {
            Some(cells) => {
                let state = status.and_then(|s| cells.get(s)).map(String::as_str);
                if state == Some("failed") {
                    let why = reason
                        .and_then(|r| cells.get(r))
                        .cloned()
                        .unwrap_or_default();
                    failed.push((id.to_string(), why));
                } else if state == Some("unstable") {
                    unstable += 1;
                }
                ordered.push(cells.clone());
            }
            None => missing.push((k + 1, id.to_string())),
        }
    }
    write_csv_atomic(&merged_path, &header, &ordered)?;
    duplicates.sort();
    duplicates.dedup();
    Ok(MergeReport {
        total: expected.len(),
        present: ordered.len(),
        missing,
        failed,
        unstable,
        duplicates,
        tables: read,
    })
}

#[cfg(test)]
mod tests {
    use super::super::orchestrate::assign_shards;

    /// Every run in exactly one shard, and the longest-first greedy keeps the shards' costs
    /// within the largest single run of each other.
    #[test]
    fn shards_partition_the_runs_and_balance_cost() {
        let costs: Vec<f64> = (0..23).map(|k| ((k * 37) % 11 + 1) as f64).collect();
        for count in [1, 2, 4, 7, 30] {
            let shards = assign_shards(&costs, count);
            assert_eq!(shards.len(), count);
            let mut all: Vec<usize> = shards.iter().flatten().copied().collect();
            all.sort_unstable();
            assert_eq!(all, (0..costs.len()).collect::<Vec<_>>());
            let loads: Vec<f64> = shards
                .iter()
                .map(|s| s.iter().map(|&k| costs[k]).sum())
                .collect();
            let largest = costs.iter().copied().fold(0.0, f64::max);
            let (lo, hi) = loads
                .iter()
                .fold((f64::INFINITY, 0.0_f64), |(a, b), &l| (a.min(l), b.max(l)));
            if count <= costs.len() {
                assert!(hi - lo <= largest, "{count} shards: loads {loads:?}");
            }
            assert_eq!(assign_shards(&costs, count), shards, "deterministic");
        }
    }
}
