//! `pidsph slurm <study.toml>`: a SLURM job-array script that runs the study's shards (each task
//! `pidsph run` with its shard taken from `SLURM_ARRAY_TASK_ID` / `SLURM_ARRAY_TASK_COUNT`) and a
//! merge script (`pidsph merge`), submitted with `sbatch` on request, the merge depending on the
//! array (`afterany`, so it also reports runs a failed task left out). SLURM distributes; pidsph
//! only splits the study deterministically (`orchestrate::assign_shards`).

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::error::{Error, Result};
use crate::input_error;
use crate::output::write_text_atomic;

/// What `pidsph slurm` was asked for.
#[derive(Debug, Clone)]
pub struct SlurmOptions {
    /// The study's output folder.
    pub out: PathBuf,
    /// Array tasks (shards).
    pub shards: usize,
    pub partition: Option<String>,
    /// `--time` of each task, in any of SLURM's formats (`MM`, `HH:MM:SS`, `D-HH`, ...).
    pub time: Option<String>,
    /// CPUs per task; each task runs that many simulations at once.
    pub cpus_per_task: usize,
}

/// The scripts written.
#[derive(Debug, Clone)]
pub struct Scripts {
    pub array: PathBuf,
    pub merge: PathBuf,
}

fn absolute(path: &Path) -> Result<PathBuf> {
    if path.is_absolute() {
        return Ok(path.to_path_buf());
    }
    let cwd = std::env::current_dir().map_err(|e| Error::io(Path::new("."), e))?;
    Ok(cwd.join(path))
}

/// Refuses a path that no script line can carry: a control character (a newline would end an
/// `#SBATCH` line or a command and start another). Everything else is quoted ([`quoted`]).
fn script_safe(what: &str, path: &Path) -> Result<()> {
    let text = path.display().to_string();
    if text.chars().any(char::is_control) {
        return Err(input_error!(
            "{what} {}: a path with a control character (newline, tab, ...) cannot be written into a job script",
            text.escape_debug()
        ));
    }
    Ok(())
}

/// Quotes a path for `sh`.
fn quoted(path: &Path) -> String {
    format!("'{}'", path.display().to_string().replace('\'', "'\\''"))
}

fn check_options(o: &SlurmOptions) -> Result<()> {
    if o.shards == 0 {
        return Err(input_error!("--shards must be at least 1"));
    }
    if o.cpus_per_task == 0 {
        return Err(input_error!("--cpus-per-task must be at least 1"));
    }
    if let Some(t) = &o.time {
        let ok = !t.is_empty()
            && t.chars()
                .all(|c| c.is_ascii_digit() || c == ':' || c == '-');
        if !ok {
            return Err(input_error!(
                "--time {t}: expected a SLURM time limit such as 30, 02:00:00 or 1-00"
            ));
        }
    }
    if let Some(p) = &o.partition {
        let ok = !p.is_empty()
            && p.chars()
                .all(|c| c.is_ascii_alphanumeric() || "_-.,".contains(c));
        if !ok {
            return Err(input_error!(
                "--partition {p}: expected a partition name (letters, digits, _ - . ,)"
            ));
        }
    }
    Ok(())
}

/// Writes `<out>/slurm/array.sh` and `<out>/slurm/merge.sh` for the study file `study`.
pub fn write_scripts(study: &Path, name: &str, o: &SlurmOptions) -> Result<Scripts> {
    check_options(o)?;
    let exe = std::env::current_exe().map_err(|e| Error::io(Path::new("pidsph"), e))?;
    let study = absolute(study)?;
    let out = absolute(&o.out)?;
    for (what, path) in [
        ("the pidsph binary", &exe),
        ("the study", &study),
        ("--out", &out),
    ] {
        script_safe(what, path)?;
    }
    crate::output::claim_folder(&out, false)?;
    let dir = out.join("slurm");
    fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
    let mut header = format!(
        "#!/bin/sh\n#SBATCH --job-name=pidsph-{name}\n#SBATCH --cpus-per-task={}\n",
        o.cpus_per_task
    );
    if let Some(p) = &o.partition {
        header.push_str(&format!("#SBATCH --partition={p}\n"));
    }
    if let Some(t) = &o.time {
        header.push_str(&format!("#SBATCH --time={t}\n"));
    }
    let array = format!(
        "{header}#SBATCH --array=0-{last}\n#SBATCH --output={log}\n\
         # One shard of study `{name}` per task: pidsph takes the shard from SLURM_ARRAY_TASK_ID and\n\
         # SLURM_ARRAY_TASK_COUNT, runs it into shards/runs-K-of-N.csv and resumes it when resubmitted.\n\
         exec {exe} run {study} --out {out} --threads \"${{SLURM_CPUS_PER_TASK:-{cpus}}}\" --quiet --no-plots\n",
        last = o.shards - 1,
        log = dir.join("task-%A_%a.log").display(),
        exe = quoted(&exe),
        study = quoted(&study),
        out = quoted(&out),
        cpus = o.cpus_per_task,
    );
    let merge = format!(
        "#!/bin/sh\n#SBATCH --job-name=pidsph-{name}-merge\n#SBATCH --cpus-per-task=1\n{partition}#SBATCH --output={log}\n\
         # Combines the shard tables into runs.csv, reports missing or failed runs, draws the figures.\n\
         exec {exe} merge {out}\n",
        partition = o
            .partition
            .as_ref()
            .map(|p| format!("#SBATCH --partition={p}\n"))
            .unwrap_or_default(),
        log = dir.join("merge-%j.log").display(),
        exe = quoted(&exe),
        out = quoted(&out),
    );
    let scripts = Scripts {
        array: dir.join("array.sh"),
        merge: dir.join("merge.sh"),
    };
    write_text_atomic(&scripts.array, &array)?;
    write_text_atomic(&scripts.merge, &merge)?;
    Ok(scripts)
}

/// `sbatch --parsable` of `script` with extra arguments; the job id.
fn sbatch(args: &[&str], script: &Path) -> Result<String> {
    let output = Command::new("sbatch")
        .arg("--parsable")
        .args(args)
        .arg(script)
        .output()
        .map_err(|e| input_error!("cannot run sbatch ({e}); is SLURM installed here?"))?;
    if !output.status.success() {
        return Err(input_error!(
            "sbatch {} failed: {}",
            script.display(),
            String::from_utf8_lossy(&output.stderr).trim()
        ));
    }
    let text = String::from_utf8_lossy(&output.stdout);
    let id = text.trim().split(';').next().unwrap_or("").to_string();
    if id.is_empty() {
        return Err(input_error!(
            "sbatch {} printed no job id",
            script.display()
        ));
    }
    Ok(id)
}

/// Submits the array, then the merge depending on it; `(array job id, merge job id)`.
pub fn submit(scripts: &Scripts) -> Result<(String, String)> {
    let array = sbatch(&[], &scripts.array)?;
    let dependency = format!("--dependency=afterany:{array}");
    let merge = sbatch(&[&dependency], &scripts.merge)?;
    Ok((array, merge))
}
