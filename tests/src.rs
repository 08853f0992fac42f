//! Helpers for the end-to-end tests in `tests/tests/`: find the `driftlock`
//! binary, run it, and compare result files with the timing column removed.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The `driftlock` binary: `$DRIFTLOCK_BIN`, or `driftlock` in the target
/// directory these tests were built into (`cargo test --workspace` builds
/// it, because `experiment-runner` has integration tests).
pub fn binary() -> PathBuf {
    if let Some(p) = std::env::var_os("DRIFTLOCK_BIN") {
        return PathBuf::from(p);
    }
    let exe = std::env::current_exe().expect("test executable path");
    // target/<profile>/deps/<test> -> target/<profile>/driftlock
    let profile_dir = exe.parent().and_then(Path::parent).expect("target/<profile>");
    let bin = profile_dir.join(format!("driftlock{}", std::env::consts::EXE_SUFFIX));
    assert!(
        bin.is_file(),
        "{} not built; run `cargo build --release -p experiment-runner` or set DRIFTLOCK_BIN",
        bin.display()
    );
    bin
}

/// A `driftlock` command with `args`, run in `cwd`.
pub fn command(cwd: &Path, args: &[&str]) -> Command {
    let mut c = Command::new(binary());
    c.current_dir(cwd).args(args).env("NO_COLOR", "1");
    c
}

/// Runs `driftlock` with `args` in `cwd`.
pub fn run(cwd: &Path, args: &[&str]) -> Output {
    command(cwd, args).output().expect("driftlock runs")
}

/// Runs and asserts success; returns stdout.
pub fn ok(cwd: &Path, args: &[&str]) -> String {
    let out = run(cwd, args);
    assert!(out.status.success(), "driftlock {args:?} failed: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).expect("utf-8 stdout")
}

/// Runs and asserts the bad-input contract: exit code 2 and exactly one
/// line on stderr, `driftlock: error: ...`, containing every `needle`.
/// Returns the line.
pub fn fails(cwd: &Path, args: &[&str], needles: &[&str]) -> String {
    let out = run(cwd, args);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "driftlock {args:?}: want exit 2, stderr: {stderr}");
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 1, "driftlock {args:?}: want one stderr line, got: {stderr}");
    assert!(lines[0].starts_with("driftlock: error: "), "{stderr}");
    for n in needles {
        assert!(lines[0].contains(n), "driftlock {args:?}: `{n}` not in: {stderr}");
    }
    lines[0].to_string()
}

/// A CSV file's text with the columns named in `drop` removed.
pub fn csv_without(path: &Path, drop: &[&str]) -> String {
    let mut r = csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let header = r.headers().expect("header").clone();
    let keep: Vec<usize> = (0..header.len()).filter(|&i| !drop.contains(&&header[i])).collect();
    let mut out = keep.iter().map(|&i| header[i].to_string()).collect::<Vec<_>>().join(",") + "\n";
    for rec in r.records() {
        let rec = rec.expect("row");
        out += &(keep.iter().map(|&i| rec[i].to_string()).collect::<Vec<_>>().join(",") + "\n");
    }
    out
}

/// `trials.csv` of `dir` without its timing column.
pub fn trials(dir: &Path) -> String {
    csv_without(&dir.join("trials.csv"), &["wall_ms"])
}

/// Writes `text` to `dir/name` and returns the path as a string.
pub fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write file");
    p.display().to_string()
}

/// A small, fast lock-in experiment: 2 sigmas x 2 offsets x 4 trials on 2
/// sampled poses, two estimators. 16 trials.
pub const SMALL: &str = r#"
kind = "lock-in"
name = "small"
description = "End-to-end test sweep."
seed = 7
poses = { sample = 2, seed = 3 }
sigmas_in = [6, 12]
offsets_in = [0, 10]
directions = 4
trials = 4
estimators = ["thesis-grid", "nelder-mead"]
"#;

/// splitmix64: a small seeded generator for the randomised tests (kills,
/// chaos), so that a printed seed reruns one sequence exactly.
pub struct Rng(pub u64);

impl Rng {
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n`.
    pub fn below(&mut self, n: u64) -> u64 {
        self.next_u64() % n.max(1)
    }
}

/// The seed of a randomised test: `$var`, or the clock.
pub fn seed_from(var: &str) -> u64 {
    std::env::var(var).ok().and_then(|s| s.parse().ok()).unwrap_or_else(|| {
        std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_nanos() as u64).unwrap_or(1)
    })
}

/// Copies the files git tracks in the repository at `root` to `to` (what a
/// fresh clone holds).
pub fn copy_tracked(root: &Path, to: &Path) {
    let out = Command::new("git").current_dir(root).args(["ls-files", "-z"]).output().expect("git runs");
    assert!(out.status.success(), "git ls-files failed");
    for f in out.stdout.split(|b| *b == 0).filter(|f| !f.is_empty()) {
        let rel = std::str::from_utf8(f).expect("UTF-8 path");
        let dst = to.join(rel);
        std::fs::create_dir_all(dst.parent().expect("a parent")).expect("create dir");
        std::fs::copy(root.join(rel), &dst).unwrap_or_else(|e| panic!("{rel}: {e}"));
    }
}

/// [`SMALL`] with the exhaustive search and 6 trials: slow enough (seconds)
/// to be caught running, killed or disturbed.
pub fn slow() -> String {
    SMALL
        .replace("[\"thesis-grid\", \"nelder-mead\"]", "[\"thesis-grid\", \"exhaustive\"]")
        .replace("trials = 4", "trials = 6")
}

/// Waits (at most two minutes: a hang, not a timing) until `cond` holds.
pub fn wait_for(what: &str, mut cond: impl FnMut() -> bool) {
    let start = std::time::Instant::now();
    while !cond() {
        assert!(start.elapsed() < std::time::Duration::from_secs(120), "gave up waiting for {what}");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
}

/// The number of lines of `p` (0 when it cannot be read).
pub fn lines(p: &Path) -> usize {
    std::fs::read_to_string(p).map(|t| t.lines().count()).unwrap_or(0)
}

/// Starts `driftlock` with `args` in `dir`, output discarded.
pub fn spawn(dir: &Path, args: &[&str]) -> std::process::Child {
    command(dir, args)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("driftlock starts")
}

/// Waits for `child` and returns its output, reading its pipes as it runs
/// (so that a full pipe cannot stall it); a child still running after
/// `cap` is killed and the test fails: a hang, not a timing.
pub fn output_within(mut child: std::process::Child, cap: std::time::Duration) -> Output {
    use std::io::Read;
    fn reader<R: Read + Send + 'static>(r: Option<R>) -> std::thread::JoinHandle<Vec<u8>> {
        std::thread::spawn(move || {
            let mut bytes = Vec::new();
            if let Some(mut r) = r {
                let _ = r.read_to_end(&mut bytes);
            }
            bytes
        })
    }
    let (out, err) = (reader(child.stdout.take()), reader(child.stderr.take()));
    let start = std::time::Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait for driftlock") {
            break status;
        }
        if start.elapsed() > cap {
            let _ = child.kill();
            panic!("a driftlock process still runs after {} s: a hang", cap.as_secs());
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    };
    Output { status, stdout: out.join().unwrap_or_default(), stderr: err.join().unwrap_or_default() }
}
