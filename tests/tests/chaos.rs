//! The seeded chaos test: rounds on lock-in, mapping and walk experiments,
//! each mixing a `kill -9` at a random moment, a lock file deleted under a
//! running writer, a second writer of another command (`run` of another
//! experiment, `map`, `merge`, `plot`) and resumes. Every round must end
//! either byte for byte as an uninterrupted run (wall-time columns aside)
//! or with an explicit refusal (exit 2, one line) — never with fewer rows,
//! never with a finished manifest over incomplete tables, never a panic.
//!
//! The seed is printed; `DRIFTLOCK_CHAOS_SEED=N` reruns one sequence and
//! `DRIFTLOCK_CHAOS_ROUNDS=R` sets the number of rounds (default 30).

use driftlock_e2e::{command, ok, seed_from, write, Rng, SMALL};
use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Child, Stdio};
use std::time::{Duration, Instant};

/// One experiment of the test: its name, file and a different experiment
/// of the same name and kind (another seed).
struct Exp {
    name: &'static str,
    file: String,
    other: String,
    /// Milliseconds an uninterrupted run took (to draw kill moments from).
    ms: u64,
}

const MAPPING: &str = "kind = \"mapping\"\nname = \"cm\"\nseed = 3\nscans = 20\nposes = { sample = 8, seed = 2 }\nrepeats = 2\ncells = [\"beam:61\"]\ncorrection = { estimator = \"thesis-grid\", sigma_in = 6 }\n";

const WALK: &str = "kind = \"walk\"\nname = \"cw\"\nseed = 5\nterrain = \"fbm:rows=256,cols=256\"\ntrajectory = { kind = \"line\", start_in = [300.0, -700.0], heading_deg = 20.0, length_in = 400.0 }\nframes = 24\nestimators = [\"thesis-grid\", \"particle-swarm\"]\nruns = 8\n[ins]\ninitial_offset_in = [3.0, -2.0]\nrandom_walk_in_per_sqrt_s = 0.5\n";

/// Every result file under `dir` with its bytes: bookkeeping, provenance
/// and the ledger left out, wall-time columns removed from tables, and
/// files named in `volatile` left out.
fn results(dir: &Path, volatile: &[String]) -> BTreeMap<String, Vec<u8>> {
    fn walk(root: &Path, at: &Path, volatile: &[String], out: &mut BTreeMap<String, Vec<u8>>) {
        let Ok(rd) = std::fs::read_dir(at) else { return };
        for e in rd.flatten() {
            let p = e.path();
            let name = e.file_name().to_string_lossy().into_owned();
            if name.starts_with(".driftlock") || name == "provenance.json" || name == "ledger.csv" {
                continue;
            }
            if p.is_dir() {
                walk(root, &p, volatile, out);
                continue;
            }
            let rel = p.strip_prefix(root).unwrap().to_string_lossy().into_owned();
            if volatile.contains(&rel) {
                continue;
            }
            let bytes = if name.ends_with(".csv") {
                driftlock_e2e::csv_without(&p, &["wall_ms", "wall_ms_per_frame", "median_wall_ms"]).into_bytes()
            } else {
                std::fs::read(&p).unwrap()
            };
            out.insert(rel, bytes);
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, volatile, &mut out);
    out
}

/// Field `key` of `dir`'s manifest (empty when there is none).
fn manifest_field(dir: &Path, key: &str) -> String {
    std::fs::read_to_string(dir.join("manifest.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|m| m[key].as_str().map(String::from))
        .unwrap_or_default()
}

fn status(dir: &Path) -> String {
    manifest_field(dir, "status")
}

fn hash(dir: &Path) -> String {
    manifest_field(dir, "experiment_sha256")
}

fn spawn(d: &Path, args: &[&str]) -> Child {
    command(d, args).stdout(Stdio::null()).stderr(Stdio::piped()).spawn().expect("driftlock starts")
}

/// Waits for `child` (at most five minutes: a hang) and returns its exit
/// code (`None`: killed) and stderr.
fn finish(child: Child) -> (Option<i32>, String) {
    let out = driftlock_e2e::output_within(child, Duration::from_secs(300));
    (out.status.code(), String::from_utf8_lossy(&out.stderr).into_owned())
}

/// What an exit may be: success, a refusal (2, one line), a failure while
/// running (1, as when the lock was taken away), or killed; never a panic.
fn allowed(what: &str, (code, stderr): &(Option<i32>, String), log: &[String]) {
    assert!(matches!(code, None | Some(0) | Some(1) | Some(2)), "{what} exited {code:?}: {stderr}\n{}", log.join("\n"));
    if *code == Some(2) {
        let errors: Vec<&str> = stderr.lines().filter(|l| l.starts_with("driftlock: error: ")).collect();
        assert_eq!(errors.len(), 1, "{what}: a refusal is one line: {stderr}\n{}", log.join("\n"));
    }
}

#[test]
fn chaos_rounds_end_whole_or_refused() {
    let seed = seed_from("DRIFTLOCK_CHAOS_SEED");
    let rounds: u64 = std::env::var("DRIFTLOCK_CHAOS_ROUNDS").ok().and_then(|s| s.parse().ok()).unwrap_or(30);
    println!("chaos test: seed {seed}, {rounds} rounds (rerun with DRIFTLOCK_CHAOS_SEED={seed})");
    eprintln!("chaos test: seed {seed}, {rounds} rounds (rerun with DRIFTLOCK_CHAOS_SEED={seed})");
    let mut rng = Rng(seed);
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let lockin = SMALL
        .replace("[\"thesis-grid\", \"nelder-mead\"]", "[\"thesis-grid\", \"exhaustive\"]")
        .replace("name = \"small\"", "name = \"cl\"");
    let mut exps = Vec::new();
    let mut volatile: BTreeMap<&str, Vec<String>> = BTreeMap::new();
    for (name, text, seed_line) in
        [("cl", lockin.as_str(), "seed = 7"), ("cm", MAPPING, "seed = 3"), ("cw", WALK, "seed = 5")]
    {
        let file = write(d, &format!("{name}.toml"), text);
        let other = write(d, &format!("{name}-other.toml"), &text.replace(seed_line, "seed = 99"));
        // Two uninterrupted runs: what they disagree on is volatile (and must be only the walk report's timings).
        let started = Instant::now();
        ok(d, &["run", &file, "--out", "ref"]);
        let ms = started.elapsed().as_millis() as u64;
        ok(d, &["run", &file, "--out", "ref2"]);
        let (a, b) = (results(&d.join("ref").join(name), &[]), results(&d.join("ref2").join(name), &[]));
        let differ: Vec<String> = a.keys().filter(|k| a.get(*k) != b.get(*k)).cloned().collect();
        assert!(differ.iter().all(|f| name == "cw" && f == "report.md"), "{name}: two clean runs differ in {differ:?}");
        volatile.insert(name, differ);
        for k in 1..=2 {
            ok(d, &["run", &other, "--out", &format!("other{k}"), "--shard", &format!("{k}/2")]);
        }
        exps.push(Exp { name, file, other, ms });
    }
    let mut refusals = 0;
    for round in 0..rounds {
        let e = &exps[(round % 3) as usize];
        let out = format!("r{round}");
        let dir = d.join(&out).join(e.name);
        let mut log = vec![format!("seed {seed} round {round}: {}", e.name)];
        let threads = (1 + rng.below(2)).to_string();
        let first = spawn(d, &["run", &e.file, "--out", &out, "--threads", &threads]);
        let delay = rng.below(e.ms * 12 / 10 + 20);
        std::thread::sleep(Duration::from_millis(delay));
        let action = rng.below(4);
        log.push(format!("after {delay} ms: action {action}"));
        let mut first = Some(first);
        let kill = |c: &mut Option<Child>| {
            if let Some(mut c) = c.take() {
                let _ = c.kill();
                let _ = c.wait();
            }
        };
        match action {
            0 => kill(&mut first),
            1 => {
                let _ = std::fs::remove_file(dir.join(".driftlock.lock"));
                let second = spawn(d, &["run", &e.file, "--out", &out, "--resume", "--threads", &threads]);
                let r = finish(second);
                log.push(format!("second writer after the lock was deleted: {:?}", r.0));
                allowed("a resume beside a writer whose lock was deleted", &r, &log);
            }
            2 => {
                let shards = [format!("other1/{}", e.name), format!("other2/{}", e.name)];
                let dir_s = dir.to_string_lossy().into_owned();
                let which = rng.below(4);
                let args: Vec<&str> = match which {
                    0 => vec!["run", &e.other, "--out", &out],
                    1 => vec!["map", "--scans", "2", "--out", &dir_s],
                    2 => vec!["merge", &shards[0], &shards[1], "--out", &dir_s],
                    _ => vec!["plot", &dir_s],
                };
                let r = finish(spawn(d, &args));
                log.push(format!("second writer {:?}: {:?} {}", args[0], r.0, r.1.trim()));
                allowed("a second writer", &r, &log);
            }
            _ => {
                kill(&mut first);
                let _ = std::fs::remove_file(dir.join(".driftlock.lock"));
            }
        }
        if let Some(c) = first.take() {
            let r = finish(c);
            log.push(format!("first writer: {:?} {}", r.0, r.1.trim()));
            allowed("the first writer", &r, &log);
        }
        // Resume until finished or refused.
        let mut last = (Some(0), String::new());
        for _ in 0..3 {
            last = finish(spawn(d, &["run", &e.file, "--out", &out, "--resume"]));
            log.push(format!("resume: {:?} {}", last.0, last.1.lines().last().unwrap_or("")));
            allowed("a resume", &last, &log);
            if last.0 != Some(1) {
                break;
            }
        }
        match last.0 {
            Some(0) => {
                assert_eq!(status(&dir), "finished", "{}", log.join("\n"));
                let v = &volatile[e.name];
                let (now, want) = (results(&dir, v), results(&d.join("ref").join(e.name), v));
                let differ: Vec<&String> =
                    now.keys().chain(want.keys()).filter(|k| now.get(*k) != want.get(*k)).collect();
                assert!(
                    differ.is_empty(),
                    "round {round} ended finished but not as an uninterrupted run ({differ:?} differ):\n{}",
                    log.join("\n")
                );
            }
            Some(2) => {
                // Refused: the directory holds another result (another
                // experiment's, a map). If it is this experiment's and
                // says finished, it must be whole.
                refusals += 1;
                if status(&dir) == "finished" && hash(&dir) == hash(&d.join("ref").join(e.name)) {
                    let v = &volatile[e.name];
                    assert!(
                        results(&dir, v) == results(&d.join("ref").join(e.name), v),
                        "round {round}: a finished manifest over results that are not whole:\n{}",
                        log.join("\n")
                    );
                }
            }
            other => panic!("round {round}: the last resume ended {other:?}:\n{}", log.join("\n")),
        }
    }
    println!("chaos test: {rounds} rounds, {refusals} ended in an explicit refusal, the rest as an uninterrupted run");
}
