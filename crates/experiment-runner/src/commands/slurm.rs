//! `driftlock slurm EXPERIMENT... --tasks N`: a sweep as a SLURM array job.
//!
//! Writes two batch scripts under `OUT/slurm/`: an array job
//! (`--array=1-N`) whose task K runs `driftlock run ... --shard K/N` into
//! its own directory `OUT/shards/K/` (with `--resume` when that directory
//! exists, so a failed task resubmitted alone with `sbatch --array=K`
//! continues where it stopped), and a merge job that runs `driftlock
//! merge` over the N shard directories of each experiment into
//! `OUT/[SUITE/]NAME/` (its report with it) and redraws each suite's
//! report. Without `--submit` it prints the script paths and the two
//! `sbatch` commands; with it, it submits both (the merge with
//! `--dependency=afterok:JOBID`) and prints the job ids.

use super::run::{load_all, RunArgs};
use crate::exec::limits;
use crate::exec::output::write_atomic;
use crate::kinds::checks::Checks;
use crate::kinds::Loaded;
use anyhow::{bail, Context, Result};
use clap::Args;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// The most tasks an array may have here (SLURM's own `MaxArraySize`
/// defaults to 1001; a site may allow more).
pub const MAX_TASKS: u64 = 10_000;

/// Arguments of `driftlock slurm`.
#[derive(Debug, Clone, Args)]
#[command(
    after_help = "Example:\n  driftlock slurm experiments/default/lockin.toml --tasks 4 --cpus-per-task 2 --time 30:00 --out results/cluster"
)]
pub struct SlurmArgs {
    /// Experiment files (TOML).
    #[arg(required = true)]
    pub experiments: Vec<PathBuf>,
    /// Array tasks: shards of every experiment, one per task.
    #[arg(long)]
    pub tasks: u64,
    /// SLURM partition (default: the cluster's default partition).
    #[arg(long)]
    pub partition: Option<String>,
    /// Time limit of each task, as sbatch takes it (`30`, `2:00:00`, `1-0`).
    #[arg(long)]
    pub time: Option<String>,
    /// CPUs of each task; each task runs that many threads.
    #[arg(long, default_value_t = 1)]
    pub cpus_per_task: usize,
    /// Parent of the results (default `results`): shards in OUT/shards/K/,
    /// merged results in OUT/[SUITE/]NAME/, scripts and logs in OUT/slurm/.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Submit both jobs with sbatch and print their ids.
    #[arg(long)]
    pub submit: bool,
}

/// `text` quoted for a POSIX shell.
fn sh(text: &str) -> String {
    if !text.is_empty() && text.chars().all(|c| c.is_ascii_alphanumeric() || "-_./:=,+@%".contains(c)) {
        text.to_string()
    } else {
        format!("'{}'", text.replace('\'', r"'\''"))
    }
}

/// Checks an sbatch option value: letters, digits and `allowed` only (it
/// goes into a `#SBATCH` line).
fn check_option(flag: &str, v: &str, allowed: &str) -> Result<()> {
    if v.is_empty() || v.len() > 64 || !v.chars().all(|c| c.is_ascii_alphanumeric() || allowed.contains(c)) {
        bail!("{flag} {v:?}: must be 1 to 64 letters, digits or `{allowed}`");
    }
    Ok(())
}

/// Refuses a path that cannot be written into a job script as it is: one
/// that is not UTF-8, or holds a control character (a newline would end
/// the `#SBATCH` or comment line it is on and start a command).
fn check_script_path(what: &str, path: &Path) -> Result<()> {
    let Some(text) = path.to_str() else {
        bail!("{what} {}: not UTF-8, so it cannot be written into a job script", path.display());
    };
    if let Some(c) = text.chars().find(|c| c.is_control()) {
        bail!(
            "{what} {:?}: holds the control character {:?}, which a job script cannot carry safely; rename it",
            text,
            c
        );
    }
    Ok(())
}

/// `path` made absolute (from the current directory), lexically.
fn absolute(path: &Path) -> Result<PathBuf> {
    if path.is_absolute() {
        return Ok(path.to_path_buf());
    }
    let cwd = std::env::current_dir().context("cannot read the current directory")?;
    let mut out = cwd;
    for c in path.components() {
        match c {
            std::path::Component::CurDir => {}
            std::path::Component::ParentDir => {
                out.pop();
            }
            other => out.push(other.as_os_str()),
        }
    }
    Ok(out)
}

/// The two scripts of a sweep.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Scripts {
    /// The array job.
    pub array: String,
    /// The merge job.
    pub merge: String,
}

/// What the scripts need to know.
pub struct Sweep<'a> {
    /// The `driftlock` binary (absolute).
    pub binary: &'a Path,
    /// Experiment files (absolute).
    pub files: &'a [PathBuf],
    /// The results root (absolute).
    pub out: &'a Path,
    /// Each experiment's directory under a root: `[SUITE/]NAME`.
    pub experiments: &'a [PathBuf],
    /// Suites to redraw reports of after the merge.
    pub suites: &'a [String],
    /// Job name.
    pub name: &'a str,
    /// The options.
    pub args: &'a SlurmArgs,
}

/// Writes the text of both scripts.
pub fn scripts(s: &Sweep<'_>) -> Scripts {
    let a = s.args;
    let n = a.tasks;
    let logs = s.out.join("slurm").join("logs");
    let bin = sh(&s.binary.display().to_string());
    let mut head = String::new();
    if let Some(p) = &a.partition {
        head += &format!("#SBATCH --partition={p}\n");
    }
    if let Some(t) = &a.time {
        head += &format!("#SBATCH --time={t}\n");
    }
    let files = s.files.iter().map(|f| sh(&f.display().to_string())).collect::<Vec<_>>().join(" ");
    let shards = s.out.join("shards");
    let array = format!(
        "#!/bin/bash
# Written by `driftlock slurm`: task K of {n} runs shard K/{n} of the sweep into
# {shards}/K/. A failed task can be resubmitted alone: sbatch --array=K THIS_FILE
# (it resumes its directory).
#SBATCH --job-name={name}
#SBATCH --array=1-{n}
#SBATCH --cpus-per-task={cpus}
#SBATCH --output={logs}/task-%a.out
{head}set -euo pipefail
k=\"$SLURM_ARRAY_TASK_ID\"
dir={shards_q}/\"$k\"
resume=()
if [ -d \"$dir\" ]; then resume=(--resume); fi
exec {bin} run {files} --shard \"$k/{n}\" --threads \"${{SLURM_CPUS_PER_TASK:-{cpus}}}\" --out \"$dir\" \"${{resume[@]}}\"
",
        name = s.name,
        cpus = a.cpus_per_task,
        logs = logs.display(),
        shards = shards.display(),
        shards_q = sh(&shards.display().to_string()),
    );
    let mut merge = format!(
        "#!/bin/bash
# Written by `driftlock slurm`: merges the {n} shards of each experiment (run
# after the array job, --dependency=afterok:JOBID) and redraws suite reports.
#SBATCH --job-name={name}-merge
#SBATCH --cpus-per-task=1
#SBATCH --output={logs}/merge.out
{head}set -euo pipefail
",
        name = s.name,
        logs = logs.display(),
    );
    for e in s.experiments {
        let parts: Vec<String> =
            (1..=n).map(|k| sh(&shards.join(k.to_string()).join(e).display().to_string())).collect();
        merge += &format!("{bin} merge {} --out {}\n", parts.join(" "), sh(&s.out.join(e).display().to_string()));
    }
    for suite in s.suites {
        merge += &format!("{bin} plot {}\n", sh(&s.out.join(suite).display().to_string()));
    }
    Scripts { array, merge }
}

/// Runs `sbatch --parsable ARGS`; returns the job id.
fn sbatch(args: &[String]) -> Result<String> {
    let out = std::process::Command::new("sbatch")
        .arg("--parsable")
        .args(args)
        .output()
        .context("cannot run sbatch (is SLURM installed, and SLURM_CONF set if it needs one?)")?;
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        bail!("sbatch {} failed: {}", args.join(" "), err.trim());
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let id = text.trim().split(';').next().unwrap_or("").trim().to_string();
    if id.is_empty() || !id.chars().all(|c| c.is_ascii_digit()) {
        bail!("sbatch {} printed {:?}, not a job id", args.join(" "), text.trim());
    }
    Ok(id)
}

/// Runs the command.
pub fn run(args: SlurmArgs, extensions: &[&dyn Checks]) -> Result<()> {
    if args.tasks == 0 || args.tasks > MAX_TASKS {
        bail!("--tasks {}: must be in 1..={MAX_TASKS}", args.tasks);
    }
    limits::check_threads(args.cpus_per_task).map_err(|_| {
        anyhow::anyhow!("--cpus-per-task {}: must be in 1..={}", args.cpus_per_task, limits::MAX_THREADS)
    })?;
    if let Some(p) = &args.partition {
        check_option("--partition", p, "-_.,")?;
    }
    if let Some(t) = &args.time {
        check_option("--time", t, ":-")?;
    }
    let run_args = RunArgs { experiments: args.experiments.clone(), out: args.out.clone(), ..RunArgs::default() };
    let loaded: Vec<Loaded> = load_all(&run_args, extensions)?;
    // Plan every experiment (terrains, poses, estimators): what the tasks
    // would refuse is refused here, before any script is written.
    for l in &loaded {
        l.plan()?;
    }
    let out = absolute(&args.out.clone().unwrap_or_else(|| PathBuf::from("results")))?;
    let files = args.experiments.iter().map(|f| absolute(f)).collect::<Result<Vec<_>>>()?;
    let experiments: Vec<PathBuf> = loaded.iter().map(|l| l.output_dir(Path::new(""))).collect();
    let suites: Vec<String> = loaded
        .iter()
        .filter_map(|l| l.experiment.header().suite.clone())
        .collect::<BTreeSet<_>>()
        .into_iter()
        .collect();
    let binary = std::env::current_exe().context("cannot find the driftlock binary")?;
    check_script_path("the driftlock binary", &binary)?;
    check_script_path("--out", &out)?;
    for f in &files {
        check_script_path("experiment file", f)?;
    }
    if let Some(file) = out.join("slurm").ancestors().find(|a| a.exists() && !a.is_dir()) {
        bail!("cannot create {}: {} is a file, not a directory", out.join("slurm").display(), file.display());
    }
    let name = format!("driftlock-{}", loaded[0].experiment.header().name);
    let text = scripts(&Sweep {
        binary: &binary,
        files: &files,
        out: &out,
        experiments: &experiments,
        suites: &suites,
        name: &name,
        args: &args,
    });
    let dir = out.join("slurm");
    crate::exec::lock::refuse_if_busy(&dir)?;
    crate::phase::start();
    std::fs::create_dir_all(dir.join("logs")).with_context(|| format!("cannot create {}", dir.display()))?;
    let lock = crate::exec::lock::DirLock::acquire(&dir)?;
    let array = dir.join(format!("{name}.sbatch"));
    let merge = dir.join(format!("{name}-merge.sbatch"));
    write_atomic(&array, text.array.as_bytes())?;
    write_atomic(&merge, text.merge.as_bytes())?;
    lock.check_held()?;
    drop(lock);
    println!("{}", array.display());
    println!("{}", merge.display());
    if !args.submit {
        println!("submit with:");
        println!("  jobid=$(sbatch --parsable {})", sh(&array.display().to_string()));
        println!("  sbatch --dependency=afterok:$jobid {}", sh(&merge.display().to_string()));
        return Ok(());
    }
    let job = sbatch(&[array.display().to_string()])?;
    let merge_job = sbatch(&[format!("--dependency=afterok:{job}"), merge.display().to_string()])?;
    println!("array job {job} ({} tasks)", args.tasks);
    println!("merge job {merge_job} (after {job})");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(tasks: u64) -> SlurmArgs {
        SlurmArgs {
            experiments: vec![PathBuf::from("a.toml")],
            tasks,
            partition: Some("debug".into()),
            time: Some("10:00".into()),
            cpus_per_task: 2,
            out: None,
            submit: false,
        }
    }

    #[test]
    fn the_scripts_run_each_shard_into_its_own_directory_and_merge_them() {
        let a = args(4);
        let files = vec![PathBuf::from("/x/it's.toml")];
        let exps = vec![PathBuf::from("s/alpha"), PathBuf::from("beta")];
        let s = scripts(&Sweep {
            binary: Path::new("/opt/driftlock"),
            files: &files,
            out: Path::new("/res"),
            experiments: &exps,
            suites: &["s".to_string()],
            name: "driftlock-alpha",
            args: &a,
        });
        for want in [
            "#SBATCH --array=1-4\n",
            "#SBATCH --cpus-per-task=2\n",
            "#SBATCH --partition=debug\n",
            "#SBATCH --time=10:00\n",
            "#SBATCH --output=/res/slurm/logs/task-%a.out\n",
            "dir=/res/shards/\"$k\"\n",
            "exec /opt/driftlock run '/x/it'\\''s.toml' --shard \"$k/4\" --threads \"${SLURM_CPUS_PER_TASK:-2}\" --out \"$dir\" \"${resume[@]}\"\n",
        ] {
            assert!(s.array.contains(want), "{want:?} not in:\n{}", s.array);
        }
        for want in [
            "/opt/driftlock merge /res/shards/1/s/alpha /res/shards/2/s/alpha /res/shards/3/s/alpha /res/shards/4/s/alpha --out /res/s/alpha\n",
            "/opt/driftlock merge /res/shards/1/beta /res/shards/2/beta /res/shards/3/beta /res/shards/4/beta --out /res/beta\n",
            "/opt/driftlock plot /res/s\n",
        ] {
            assert!(s.merge.contains(want), "{want:?} not in:\n{}", s.merge);
        }
    }

    #[test]
    fn paths_with_control_characters_never_reach_a_script() {
        assert!(check_script_path("--out", Path::new("/res/a b/'c'")).is_ok());
        let e = check_script_path("--out", Path::new("x\ntouch PWNED\n#")).unwrap_err().to_string();
        assert!(e.contains("control character"), "{e}");
        use std::os::unix::ffi::OsStrExt;
        let bad = Path::new(std::ffi::OsStr::from_bytes(b"o\xff"));
        assert!(check_script_path("--out", bad).unwrap_err().to_string().contains("not UTF-8"));
    }

    #[test]
    fn option_values_cannot_break_the_script() {
        assert!(check_option("--partition", "gpu_a100", "-_.,").is_ok());
        assert!(check_option("--partition", "a\n#SBATCH --x", "-_.,").is_err());
        assert!(check_option("--time", "1-12:00:00", ":-").is_ok());
        assert!(check_option("--time", "$(reboot)", ":-").is_err());
        assert_eq!(sh("a b"), "'a b'");
    }
}
