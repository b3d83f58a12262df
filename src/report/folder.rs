//! The folder a report reads, read as other people's: a report is a page people share and open
//! from results they did not write, so nothing in the folder may make it read a file outside the
//! folder (a symbolic link that leads out, a run id that climbs out with `..`) or put anything
//! but text and pictures into the page (the figures go in as images, which run no script:
//! `page.rs`). What cannot be read is said, in `problems`, and left out.

use std::path::{Path, PathBuf};

/// The report's folder and what was wrong in it.
#[derive(Debug)]
pub struct Folder {
    /// The folder as given (the paths the page names).
    pub root: PathBuf,
    /// Its real path (links resolved), against which every file read is checked.
    real: PathBuf,
    /// What is missing or damaged, one line each.
    pub problems: Vec<String>,
}

impl Folder {
    /// The folder `root`; `None` when it cannot be resolved (it does not exist).
    pub fn open(root: &Path) -> Option<Self> {
        Some(Self {
            root: root.to_path_buf(),
            real: std::fs::canonicalize(root).ok()?,
            problems: Vec::new(),
        })
    }

    /// A file or folder of the report's, `parts` below its root.
    pub fn path(&self, parts: &[&str]) -> PathBuf {
        parts.iter().fold(self.root.clone(), |p, part| p.join(part))
    }

    /// Whether `path` exists and may be read: its real path (links resolved) lies inside the
    /// folder. A path that leads out is a problem, said once here; a missing one is not (the
    /// caller says what its absence means).
    pub fn may_read(&mut self, path: &Path) -> bool {
        let Ok(real) = std::fs::canonicalize(path) else {
            return false;
        };
        if real.starts_with(&self.real) {
            return true;
        }
        self.problems.push(format!(
            "{}: leads out of the folder (a symbolic link to {}); not read: a report shows only what its folder holds",
            path.display(),
            real.display()
        ));
        false
    }

    /// The bytes of the file at `path` when it may be read (see [`Folder::may_read`]) and is a
    /// regular file; what went wrong is a problem.
    pub fn read(&mut self, path: &Path) -> Option<Vec<u8>> {
        if !self.may_read(path) {
            return None;
        }
        if !path.is_file() {
            self.problems
                .push(format!("{}: not a regular file; not read", path.display()));
            return None;
        }
        match std::fs::read(path) {
            Ok(bytes) => Some(bytes),
            Err(e) => {
                self.problems
                    .push(format!("{}: cannot be read: {e}", path.display()));
                None
            }
        }
    }

    /// The text of the file at `path` (see [`Folder::read`]); bytes that are not UTF-8 are a
    /// problem.
    pub fn read_text(&mut self, path: &Path) -> Option<String> {
        let bytes = self.read(path)?;
        match String::from_utf8(bytes) {
            Ok(text) => Some(text),
            Err(_) => {
                self.problems
                    .push(format!("{}: not UTF-8 text; not read", path.display()));
                None
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A link that leads out of the folder is not read, one that stays inside is, a missing
    /// file is no problem of the folder's.
    #[cfg(unix)]
    #[test]
    fn links_out_of_the_folder_are_not_followed() {
        let base = std::env::temp_dir().join(format!("pidsph-folder-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&base);
        let inside = base.join("study");
        std::fs::create_dir_all(&inside).unwrap();
        std::fs::write(base.join("secret.txt"), "outside").unwrap();
        std::fs::write(inside.join("runs-old.csv"), "inside").unwrap();
        std::os::unix::fs::symlink(base.join("secret.txt"), inside.join("runs.csv")).unwrap();
        std::os::unix::fs::symlink("runs-old.csv", inside.join("alias.csv")).unwrap();
        let mut folder = Folder::open(&inside).unwrap();
        assert_eq!(folder.read_text(&inside.join("runs.csv")), None);
        assert_eq!(folder.problems.len(), 1, "{:?}", folder.problems);
        assert!(folder.problems[0].contains("leads out of the folder"));
        assert_eq!(
            folder.read_text(&inside.join("alias.csv")).as_deref(),
            Some("inside")
        );
        assert_eq!(folder.read_text(&inside.join("missing.csv")), None);
        assert_eq!(
            folder.read_text(&folder.path(&["..", "secret.txt"])),
            None,
            "a path that climbs out"
        );
        assert_eq!(folder.problems.len(), 2, "{:?}", folder.problems);
        std::fs::remove_dir_all(&base).unwrap();
    }
}
