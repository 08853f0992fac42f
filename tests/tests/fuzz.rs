//! The fuzz harness (proptest, stable Rust): the experiment-file parser,
//! the DEM reader and the command-line parser driven in-process with
//! mutated and generated inputs, and whole-process cases of the binary.
//!
//! In-process, every case must return (no panic, no hang); an error must
//! have a message. A successful DEM must hold only finite altitudes within
//! the limit (or holes). Whole-process, every case must exit 0 or 2 within
//! a minute (no panic, no abort, no hang, no exit 1 from a valid command);
//! exit 2 with exactly one `driftlock: error: ` line and nothing written,
//! exit 0 with no NaN or infinity in any result file.
//!
//! The default case counts keep `cargo test` quick; CI runs the ignored
//! full harness (`.ci/run`):
//!
//! ```sh
//! DRIFTLOCK_FUZZ_CASES=100000 cargo test --release -p driftlock-e2e --test fuzz -- --ignored --nocapture
//! ```
//!
//! `DRIFTLOCK_FUZZ_CASES` (in-process cases per parser),
//! `DRIFTLOCK_FUZZ_PROCESS_CASES` (whole-process cases) and
//! `DRIFTLOCK_FUZZ_SEED` (the seed, printed by every run) override them.

use driftlock_e2e::command;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed, TestCaseError, TestRunner};
use std::collections::BTreeMap;
use std::path::Path;
use std::process::Stdio;
use std::time::{Duration, Instant};

const TINY: &str = "kind = \"lock-in\"\nname = \"tiny\"\nsigmas_in = [12]\noffsets_in = [6]\ndirections = 1\ntrials = 1\nestimators = [\"thesis-grid\"]\n";
const WALK: &str = "kind = \"mapping\"\nname = \"walk\"\nscans = 1\n";
/// A walk of the third kind, small enough to plan in milliseconds.
const TINY_WALK: &str = "kind = \"walk\"\nname = \"tw\"\nterrain = \"fbm:rows=64,cols=64\"\ntrajectory = { kind = \"line\", start_in = [100.0, -200.0], heading_deg = 10.0, length_in = 60.0 }\nframes = 3\nestimators = [\"none\", \"thesis-grid\"]\nruns = 1\n[ins]\ninitial_offset_in = [2.0, -1.0]\n";
const RICH: &str = r#"kind = "lock-in"
name = "rich"
suite = "s"
description = "every key"
seed = 3
terrains = ["thesis", "ripples:count=8"]
poses = { sample = 2, seed = 2 }
map = "truth"
criterion = "range"
dropouts = "mean-scaled"
sigmas_in = [6, 12]
offsets_in = [0, 12]
directions = 2
reference_trials = 1
estimators = ["thesis-grid", { kind = "grid", levels = 3, label = "g3" }]
scans = 2
trials = 1
tolerance_in = 3

[world]
pattern = "thesis"
ranging = "march"
noise = "gaussian"
noise_constants = "listing"
quantize = false

[[claims]]
id = "c1"
text = "t"
thesis = "t"
metric = "lock-rate"
expect_min = 0.5
"#;
const RICH_WALK: &str = r#"kind = "mapping"
name = "rich-walk"
terrain = "thesis"
pose = [150, -303.125, -120]
scans = 2
variance = "propagated"
gate = 2.5
cells = ["beam:61", "30:40"]
step_in = [1, 0]
ins_offset_in = [2, -1]
correction = { estimator = "thesis-grid", sigma_in = 12, criterion = "height" }
poses = [[150, -303.125, -120]]
repeats = 1

[expected]
source = "thesis"
final_error_in = { "beam:61" = 0.25 }
raw_sd_in = 2.95
"#;

/// Experiment files to mutate: small ones, every key, and the repository's own.
fn seeds() -> Vec<&'static str> {
    vec![
        TINY,
        WALK,
        RICH,
        RICH_WALK,
        TINY_WALK,
        include_str!("../../experiments/walk/walk-fbm.toml"),
        include_str!("../../experiments/walk/walk-dem-built.toml"),
        include_str!("../../experiments/default/lockin.toml"),
        include_str!("../../experiments/default/stationary.toml"),
        include_str!("../../experiments/thesis/thesis-3-grid.toml"),
        include_str!("../../experiments/thesis/thesis-5-moving-above.toml"),
        include_str!("../../experiments/thesis/thesis-1-stationary.toml"),
    ]
}

/// Keys to write (the real ones, typos, and nested paths).
const KEYS: &[&str] = &[
    "kind",
    "name",
    "suite",
    "description",
    "seed",
    "terrains",
    "terrain",
    "poses",
    "pose",
    "map",
    "trajectory",
    "trajectory.kind",
    "trajectory.path",
    "trajectory.start_in",
    "trajectory.length_in",
    "frames",
    "runs",
    "mode",
    "speed_in_s",
    "scan_rate_hz",
    "frame_time_s",
    "attitude",
    "sigma_in",
    "divergence_in",
    "map_window_cells",
    "min_observations",
    "built_weighting",
    "ins.initial_offset_in",
    "ins.random_walk_in_per_sqrt_s",
    "criterion",
    "dropouts",
    "sigmas_in",
    "offsets_in",
    "directions",
    "offset_grid",
    "offsets_xy_in",
    "reference_trials",
    "estimators",
    "scans",
    "trials",
    "tolerance_in",
    "world",
    "variance",
    "gate",
    "cells",
    "step_in",
    "ins_offset_in",
    "correction",
    "repeats",
    "expected",
    "claims",
    "trails",
    "world.pattern",
    "world.ranging",
    "world.noise",
    "world.quantize",
    "world.max_range",
    "poses.sample",
    "correction.sigma_in",
    "offset_grid.step_in",
];

/// Values that break things: extremes, non-finite numbers, wrong types,
/// control bytes, huge counts.
const VALUES: &[&str] = &[
    "0",
    "-0",
    "1",
    "-1",
    "2",
    "3",
    "7",
    "12",
    "0.5",
    "1e7",
    "1e6",
    "1e19",
    "1e300",
    "1.7e308",
    "-1.7e308",
    "1e-320",
    "nan",
    "inf",
    "-inf",
    "+inf",
    "9223372036854775807",
    "-9223372036854775808",
    "100000000",
    "1000000000000",
    "4097",
    "10001",
    "128",
    "385",
    "386",
    "\"\"",
    "\"x\"",
    "\"all\"",
    "\"random\"",
    "\"reference\"",
    "\"thesis\"",
    "\"flat\"",
    "\"ripples:count=1000\"",
    "\"plane:slope_y=8.9e307\"",
    "\"fbm:base_period_in=1e-320\"",
    "\"dem:missing.asc\"",
    "\"built:3\"",
    "\"built:100000\"",
    "\"truth\"",
    "\"range\"",
    "\"height\"",
    "\"beam:61\"",
    "\"beam:9999\"",
    "\"999:5\"",
    "\"exhaustive\"",
    "\"exhaustive:refine_in=0.0001\"",
    "\"grid:levels=abc\"",
    "\"lbfgs:line_search=foo\"",
    "\"\\u0000\\u0007\"",
    "\"\\u001b[31m\"",
    "\"a/b\"",
    "\"../up\"",
    "\"erim\"",
    "\"rect:2x2,-20,-60,30,-30\"",
    "\"rect:0x0,1,1,1,1\"",
    "\"spiral\"",
    "\"listing\"",
    "\"text\"",
    "\"propagated\"",
    "[]",
    "[1e308]",
    "[12]",
    "[0, 6]",
    "[nan]",
    "[-1]",
    "[[1, 2]]",
    "[[1e300, 0]]",
    "[[5000, 5000, -120]]",
    "[150, -303.125, -120]",
    "[150, -303.125, 1e307]",
    "[1000, 0]",
    "[1, 2, 3]",
    "[\"thesis-grid\"]",
    "[\"all\"]",
    "[{ kind = \"grid\", label = 5 }]",
    "[{ kind = \"grid\", levels = -1 }]",
    "[[]]",
    "[\"beam:61\", \"beam:61\"]",
    "{}",
    "{ sample = 2, seed = 3 }",
    "{ sample = 0 }",
    "{ sample = 100000 }",
    "{ min_in = -1e308, max_in = 1e308, step_in = 1e-300 }",
    "{ min_in = -6, max_in = 6, step_in = 3 }",
    "{ estimator = \"thesis-grid\", sigma_in = 1.7e308 }",
    "{ estimator = \"exhaustive\", sigma_in = 1e6 }",
    "{ pattern = \"spiral\" }",
    "{ source = \"\" }",
    "true",
    "false",
    "1979-05-27T07:32:00Z",
];

/// Values a whole-process run may take without running for minutes
/// (no large counts, sigmas either small or refused).
const SMALL_VALUES: &[&str] = &[
    "0",
    "-1",
    "1",
    "2",
    "6",
    "12",
    "0.5",
    "1e7",
    "1e19",
    "1.7e308",
    "-1.7e308",
    "1e-320",
    "nan",
    "inf",
    "\"\"",
    "\"x\"",
    "\"thesis\"",
    "\"flat\"",
    "\"plane:slope_y=8.9e307\"",
    "\"fbm:base_period_in=1e-320\"",
    "\"dem:missing.asc\"",
    "\"truth\"",
    "\"height\"",
    "\"beam:9999\"",
    "\"999:5\"",
    "\"grid:levels=abc\"",
    "\"\\u001b[31m\"",
    "\"a/b\"",
    "\"random\"",
    "[]",
    "[1e308]",
    "[12]",
    "[nan]",
    "[[1e300, 0]]",
    "[[5000, 5000, -120]]",
    "[150, -303.125, 1e307]",
    "[1000, 0]",
    "[\"thesis-grid\"]",
    "[\"newton\"]",
    "[{ kind = \"grid\", label = 5 }]",
    "{}",
    "{ sample = 1, seed = 3 }",
    "{ sample = 0 }",
    "{ min_in = -1e308, max_in = 1e308, step_in = 1e-300 }",
    "{ estimator = \"thesis-grid\", sigma_in = 1.7e308 }",
    "true",
];

/// One edit of experiment text.
#[derive(Debug, Clone)]
enum Edit {
    /// Set the value of the `line`-th `key = value` line.
    Value(usize, usize),
    /// Insert `key = value` at line `at`.
    Insert(usize, usize, usize),
    /// Remove a line.
    Remove(usize),
    /// Repeat a line (a key twice).
    Repeat(usize),
    /// Cut the text at a fraction of its length.
    Cut(u16),
    /// Insert raw characters at a fraction of the length.
    Bytes(u16, String),
}

fn edit_strategy(values: usize) -> impl Strategy<Value = Edit> {
    prop_oneof![
        4 => (any::<usize>(), 0..values).prop_map(|(l, v)| Edit::Value(l, v)),
        3 => (any::<usize>(), 0..KEYS.len(), 0..values).prop_map(|(a, k, v)| Edit::Insert(a, k, v)),
        1 => any::<usize>().prop_map(Edit::Remove),
        1 => any::<usize>().prop_map(Edit::Repeat),
        1 => any::<u16>().prop_map(Edit::Cut),
        1 => (any::<u16>(), "[\\[\\]{}=\"'#,.\\n\\t\\\\a-z0-9\\x00-\\x1f\u{7f}\u{feff}é]{1,6}").prop_map(|(a, s)| Edit::Bytes(a, s)),
    ]
}

/// Applies `edits` to `base`, values from `pool`.
fn mutate(base: &str, edits: &[Edit], pool: &[&str]) -> String {
    let mut lines: Vec<String> = base.lines().map(String::from).collect();
    for e in edits {
        let n = lines.len().max(1);
        match e {
            Edit::Value(l, v) => {
                let assigns: Vec<usize> = (0..lines.len()).filter(|&i| lines[i].contains(" = ")).collect();
                if let Some(&i) = assigns.get(l % assigns.len().max(1)) {
                    let key = lines[i].split(" = ").next().unwrap_or("").to_string();
                    lines[i] = format!("{key} = {}", pool[*v % pool.len()]);
                }
            }
            Edit::Insert(a, k, v) => {
                lines.insert(a % (lines.len() + 1), format!("{} = {}", KEYS[*k], pool[*v % pool.len()]));
            }
            Edit::Remove(l) if !lines.is_empty() => {
                lines.remove(l % n);
            }
            Edit::Repeat(l) if !lines.is_empty() => {
                let line = lines[l % n].clone();
                lines.insert(l % n, line);
            }
            Edit::Cut(f) => {
                let text = lines.join("\n");
                let mut at = text.len() * usize::from(*f) / 65_536;
                while !text.is_char_boundary(at) {
                    at -= 1;
                }
                lines = text[..at].lines().map(String::from).collect();
            }
            Edit::Bytes(f, s) => {
                let mut text = lines.join("\n");
                let mut at = text.len() * usize::from(*f) / 65_536;
                while !text.is_char_boundary(at) {
                    at -= 1;
                }
                text.insert_str(at, s);
                lines = text.lines().map(String::from).collect();
            }
            _ => {}
        }
    }
    lines.join("\n") + "\n"
}

/// Mutated experiment files: of every seed (`all`), or of the small ones
/// only (that run in well under a second).
fn experiment_strategy(pool: &'static [&'static str], all: bool) -> impl Strategy<Value = String> {
    let bases = if all { seeds() } else { vec![TINY, WALK, RICH, RICH_WALK, TINY_WALK] };
    (0..bases.len(), prop::collection::vec(edit_strategy(pool.len()), 0..5))
        .prop_map(move |(b, edits)| mutate(bases[b], &edits, pool))
}

/// A DEM: a header (keys in any order, values from extremes) and rows of tokens.
fn dem_strategy() -> impl Strategy<Value = (String, f64, f64, bool)> {
    let size = prop_oneof![8 => 1usize..6, 1 => Just(0usize), 1 => Just(1_000_000usize), 1 => 8000usize..9000];
    let number = prop_oneof![
        6 => (-1000.0f64..1000.0).prop_map(|v| format!("{v}")),
        1 => Just("1e308".to_string()),
        1 => Just("-1.7e308".to_string()),
        1 => Just("nan".to_string()),
        1 => Just("inf".to_string()),
        1 => Just("-9999".to_string()),
        1 => Just("x".to_string()),
        1 => Just("1e-320".to_string()),
    ];
    let head_value = prop_oneof![
        4 => (-100.0f64..100.0).prop_map(|v| format!("{v}")),
        1 => Just("0".to_string()),
        1 => Just("-1".to_string()),
        1 => Just("1e308".to_string()),
        1 => Just("nan".to_string()),
        1 => Just("2.5".to_string()),
        1 => Just("18446744073709551616".to_string()),
    ];
    let keys = prop::collection::vec(
        (
            prop::sample::select(vec![
                "xllcorner",
                "yllcorner",
                "cellsize",
                "NODATA_value",
                "xllcenter",
                "zllcorner",
                "ncols",
                "",
            ]),
            head_value,
        ),
        0..4,
    );
    let rows = prop::collection::vec(prop::collection::vec(number, 0..8), 0..8);
    let scale = prop_oneof![4 => Just(0.1f64), 1 => Just(1e300), 1 => Just(-1.0), 1 => Just(f64::NAN), 1 => Just(0.0)];
    let cell = prop_oneof![4 => Just(6.0f64), 1 => Just(0.0), 1 => Just(1e308), 1 => Just(f64::INFINITY)];
    (size.clone(), size, keys, rows, scale, cell, any::<bool>(), any::<bool>()).prop_map(
        |(ncols, nrows, keys, rows, scale, cell, standard, subtract)| {
            let mut text = String::new();
            if standard {
                text += &format!("ncols {ncols}\nnrows {nrows}\nxllcorner 0\nyllcorner 0\ncellsize 1\n");
            } else {
                text += &format!("nrows {nrows}\nncols {ncols}\n");
            }
            for (k, v) in keys {
                text += &format!("{k} {v}\n");
            }
            for r in rows {
                text += &(r.join(" ") + "\n");
            }
            (text, cell, scale, subtract)
        },
    )
}

/// A waypoints CSV: a header (the right one, a wrong one, none) and rows
/// of numbers from extremes, garbage and ragged rows.
fn waypoints_strategy() -> impl Strategy<Value = String> {
    let header = prop_oneof![6 => Just("x_in,y_in"), 1 => Just("y_in,x_in"), 1 => Just("x_in"), 1 => Just(""), 1 => Just("x_in,y_in,z_in")];
    let number = prop_oneof![
        6 => (-5000.0f64..5000.0).prop_map(|v| format!("{v}")),
        1 => Just("1e308".to_string()),
        1 => Just("nan".to_string()),
        1 => Just("inf".to_string()),
        1 => Just("".to_string()),
        1 => Just("x".to_string()),
        1 => Just("\"1,2\"".to_string()),
    ];
    let rows = prop_oneof![
        400 => prop::collection::vec(prop::collection::vec(number, 0..4), 0..12),
        // One more point than the limit of 100000 (rare: it is long).
        1 => Just(vec![vec!["1".to_string(), "1".to_string()]; 100_001]),
    ];
    (header, rows).prop_map(|(h, rows)| {
        let mut text = format!("{h}\n");
        for r in rows {
            text += &(r.join(",") + "\n");
        }
        text
    })
}

/// Command lines: a command, then flags from its options with values from extremes.
fn cli_strategy(values: &'static [&'static str]) -> impl Strategy<Value = Vec<String>> {
    let commands = vec![
        ("terrain", vec!["--terrain", "--seed", "--format"]),
        (
            "scan",
            vec![
                "--terrain",
                "--pose",
                "--pattern",
                "--ranging",
                "--noise",
                "--max-range",
                "--seed",
                "--frame",
                "--format",
                "--quantize",
            ],
        ),
        (
            "estimate",
            vec![
                "--estimator",
                "--offset",
                "--sigma",
                "--criterion",
                "--dropouts",
                "--scans",
                "--tolerance",
                "--format",
                "--pose",
                "--terrain",
                "--max-range",
                "--noise",
            ],
        ),
        ("map", vec!["--scans", "--variance", "--gate", "--cells", "--ins-offset", "--out", "--pose", "--terrain"]),
        ("run", vec!["--threads", "--shard", "--out", "--resume", "--force", "--quick"]),
        ("list", vec![]),
        ("plot", vec![]),
        ("merge", vec!["--out", "--force"]),
        ("slurm", vec!["--tasks", "--partition", "--time", "--cpus-per-task", "--out"]),
        ("frobnicate", vec!["--x"]),
    ];
    let n = commands.len();
    (
        0..n,
        prop::collection::vec((any::<usize>(), 0..values.len(), any::<bool>()), 0..7),
        prop::collection::vec(0..values.len(), 0..2),
    )
        .prop_map(move |(c, flags, positional)| {
            let (name, opts) = &commands[c];
            let mut args = vec![name.to_string()];
            for p in positional {
                args.push(values[p].to_string());
            }
            for (o, v, eq) in flags {
                if opts.is_empty() {
                    continue;
                }
                let flag = opts[o % opts.len()];
                if eq {
                    args.push(format!("{flag}={}", values[v]));
                } else {
                    args.push(flag.to_string());
                    args.push(values[v].to_string());
                }
            }
            args
        })
}

/// Values for command-line flags.
const CLI_VALUES: &[&str] = &[
    "0",
    "1",
    "2",
    "-1",
    "12",
    "1e7",
    "1e19",
    "1e300",
    "1.7e308",
    "nan",
    "inf",
    "-inf",
    "",
    " ",
    "x",
    "3,3",
    "1e300,0",
    "a,b",
    "1,2,3",
    "150,-303.125,-120",
    "150,-303.125,1e307",
    "1,2,3,4,5,6",
    "5000,5000,-120",
    "18446744073709551615",
    "18446744073709551616",
    "100000",
    "4097",
    "1/2",
    "0/0",
    "3/2",
    "slurm",
    "1/2/3",
    "thesis",
    "flat",
    "plane:slope_y=8.9e307",
    "fbm:base_period_in=1e-320",
    "dem:missing.asc",
    "thesis:size=0",
    "ripples:count=1000",
    "grid:levels=abc",
    "exhaustive",
    "exhaustive:refine_in=0.0001",
    "branch-and-bound",
    "thesis-grid",
    "nelder-mead",
    "lbfgs:line_search=foo",
    "beam:61",
    "beam:9999",
    "999:5",
    "beam:61,garbage",
    "rect:2x2,-20,-60,30,-30",
    "rect:100000x100000,1,1,1,1",
    "erim",
    "spiral",
    "march",
    "exact",
    "none",
    "gaussian",
    "listing",
    "propagated",
    "range",
    "height",
    "json",
    "text",
    "csv",
    "estimators",
    "terrains",
    "--help",
    "-x",
    "\u{1b}[31m",
    "\u{0}",
    "a\nb",
    "out",
    "../out",
    "10:00",
    "$(reboot)",
];

/// Values for whole-process command lines (nothing that runs for minutes).
const CLI_SMALL_VALUES: &[&str] = &[
    "0",
    "1",
    "2",
    "-1",
    "12",
    "1e7",
    "1e19",
    "1.7e308",
    "nan",
    "inf",
    "",
    "x",
    "3,3",
    "1e300,0",
    "a,b",
    "150,-303.125,-120",
    "150,-303.125,1e307",
    "5000,5000,-120",
    "18446744073709551616",
    "100000",
    "1/2",
    "3/2",
    "slurm",
    "flat",
    "plane:slope_y=8.9e307",
    "fbm:base_period_in=1e-320",
    "dem:missing.asc",
    "thesis:size=0",
    "grid:levels=abc",
    "thesis-grid",
    "newton",
    "exhaustive:refine_in=0.0001",
    "beam:61",
    "beam:9999",
    "999:5",
    "erim",
    "spiral",
    "exact",
    "none",
    "height",
    "text",
    "estimators",
    "\u{1b}[31m",
    "a\nb",
    "out",
    "10:00",
];

fn count(var: &str, default: u32) -> u32 {
    std::env::var(var).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

fn seed() -> u64 {
    std::env::var("DRIFTLOCK_FUZZ_SEED").ok().and_then(|v| v.parse().ok()).unwrap_or_else(|| {
        std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_nanos() as u64).unwrap_or(1)
    })
}

/// Runs `test` on `cases` values of `strategy`, with the seed printed.
fn fuzz<S: Strategy>(what: &str, cases: u32, strategy: S, test: impl Fn(S::Value) -> Result<(), TestCaseError>)
where
    S::Value: std::fmt::Debug,
{
    let seed = seed();
    let config = Config {
        cases,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(seed),
        max_shrink_iters: 2000,
        ..Config::default()
    };
    let started = Instant::now();
    let mut runner = TestRunner::new(config);
    let result = runner.run(&strategy, test);
    println!(
        "fuzz {what}: {cases} cases in {:.1} s (seed {seed}; DRIFTLOCK_FUZZ_SEED={seed} reruns them)",
        started.elapsed().as_secs_f64()
    );
    if let Err(e) = result {
        panic!("fuzz {what} (DRIFTLOCK_FUZZ_SEED={seed}): {e}");
    }
}

fn error_has_text(e: anyhow::Error) -> Result<(), TestCaseError> {
    let msg = e.chain().map(|c| c.to_string()).collect::<Vec<_>>().join(": ");
    prop_assert!(!msg.trim().is_empty(), "an error without a message");
    Ok(())
}

fn experiment_parser(cases: u32) {
    fuzz("experiment files", cases, (experiment_strategy(VALUES, true), any::<bool>()), |(text, quick)| {
        match experiment_runner::fuzzing::experiment(&text, quick, &[&thesis::Claims]) {
            Ok(()) => Ok(()),
            Err(e) => error_has_text(e),
        }
    });
}

fn experiment_planner(cases: u32) {
    fuzz("experiment plans", cases, experiment_strategy(SMALL_VALUES, true), |text| {
        match experiment_runner::fuzzing::experiment_plan(&text, &[&thesis::Claims]) {
            Ok(()) => Ok(()),
            Err(e) => error_has_text(e),
        }
    });
}

fn dem_reader(cases: u32) {
    fuzz("DEM files", cases, dem_strategy(), |(text, cell_in, vertical_scale, subtract_mean)| {
        let options = terrain_sim::DemOptions { cell_in, vertical_scale, subtract_mean };
        match experiment_runner::fuzzing::dem(&text, &options) {
            Ok(()) => {
                let t = terrain_sim::dem::parse_dem(&text, Path::new("fuzz.asc"), &options).unwrap();
                for &a in t.altitudes() {
                    prop_assert!(a.is_nan() || a.abs() <= terrain_sim::MAX_LENGTH_IN, "altitude {a}");
                }
                Ok(())
            }
            Err(e) => error_has_text(e),
        }
    });
}

fn waypoints_reader(cases: u32) {
    fuzz("waypoint CSVs", cases, waypoints_strategy(), |text| {
        if let Err(e) = experiment_runner::fuzzing::waypoints(&text) {
            error_has_text(e)?;
        }
        Ok(())
    });
}

fn cli_parser(cases: u32) {
    fuzz("command lines", cases, cli_strategy(CLI_VALUES), |args| {
        match experiment_runner::fuzzing::command_line(&args) {
            Ok(()) => Ok(()),
            Err(e) => error_has_text(e),
        }
    });
}

/// Every file under `root` with its bytes (`None` for a directory).
fn snapshot(root: &Path) -> BTreeMap<String, Option<Vec<u8>>> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<String, Option<Vec<u8>>>) {
        for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
            let p = e.path();
            let rel = p.strip_prefix(root).unwrap().display().to_string();
            if p.is_dir() {
                out.insert(rel, None);
                walk(root, &p, out);
            } else {
                out.insert(rel, Some(std::fs::read(&p).unwrap_or_default()));
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(root, root, &mut out);
    out
}

/// Whether a result file's text spells a NaN or an infinity.
fn non_finite_in(name: &str, bytes: &[u8]) -> Option<String> {
    if !(name.ends_with(".csv") || name.ends_with(".md") || name.ends_with(".json")) {
        return None;
    }
    let text = String::from_utf8_lossy(bytes);
    text.split(|c: char| !(c.is_ascii_alphanumeric() || c == '+' || c == '-' || c == '.'))
        .find(|w| ["NaN", "inf", "Infinity"].contains(&w.trim_start_matches(['+', '-'])))
        .map(String::from)
}

/// One whole-process case: `args` run in a fresh directory holding `files`.
fn process_case(args: &[String], files: &[(&str, String)]) -> Result<(), TestCaseError> {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    for (name, text) in files {
        std::fs::write(d.join(name), text).unwrap();
    }
    let before = snapshot(d);
    let argv: Vec<&str> = args.iter().map(String::as_str).collect();
    let mut child = command(d, &argv)
        .env_remove("SLURM_ARRAY_TASK_ID")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let (mut so, mut se) = (child.stdout.take().unwrap(), child.stderr.take().unwrap());
    let out = std::thread::spawn(move || {
        let mut b = Vec::new();
        std::io::Read::read_to_end(&mut so, &mut b).ok();
        b
    });
    let err = std::thread::spawn(move || {
        let mut b = Vec::new();
        std::io::Read::read_to_end(&mut se, &mut b).ok();
        b
    });
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break Some(s);
        }
        if start.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(2));
    };
    let (stdout, stderr) = (out.join().unwrap(), String::from_utf8_lossy(&err.join().unwrap()).into_owned());
    let files_text = files.iter().map(|(n, t)| format!("{n}:\n{t}")).collect::<Vec<_>>().join("\n");
    let context = format!("driftlock {args:?}\n{files_text}\nstderr: {stderr}");
    let Some(status) = status else {
        return Err(TestCaseError::fail(format!("still running after 60 s (a hang): {context}")));
    };
    match status.code() {
        Some(2) => {
            let lines: Vec<&str> = stderr.lines().collect();
            prop_assert!(
                lines.len() == 1 && lines[0].starts_with("driftlock: error: "),
                "not one error line: {context}"
            );
            prop_assert!(stdout.is_empty(), "stdout on error: {context}");
            let after = snapshot(d);
            prop_assert!(after == before, "a failed command wrote files: {context}");
        }
        Some(0) => {
            for (name, bytes) in snapshot(d) {
                if let Some(bytes) = bytes {
                    if let Some(w) = non_finite_in(&name, &bytes) {
                        return Err(TestCaseError::fail(format!("{name} holds `{w}`: {context}")));
                    }
                }
            }
        }
        other => return Err(TestCaseError::fail(format!("exit {other:?} (want 0 or 2): {context}"))),
    }
    Ok(())
}

fn whole_process(cases: u32) {
    let strategy = prop_oneof![
        2 => experiment_strategy(SMALL_VALUES, false).prop_map(|t| (vec!["run".to_string(), "e.toml".into(), "--out".into(), "out".into()], t)),
        1 => cli_strategy(CLI_SMALL_VALUES).prop_map(|a| (a, TINY.to_string())),
    ];
    fuzz("whole-process cases", cases, strategy, |(args, text)| {
        // Commands that read an experiment get the generated file.
        let mut args = args;
        if matches!(args[0].as_str(), "run" | "slurm") && args.get(1).is_none_or(|a| a != "e.toml") {
            args.insert(1, "e.toml".into());
        }
        process_case(&args, &[("e.toml", text)])
    });
}

#[test]
fn fuzz_the_parsers_briefly() {
    let n = count("DRIFTLOCK_FUZZ_CASES", 3000).min(3000);
    experiment_parser(n);
    dem_reader(n);
    waypoints_reader(n);
    cli_parser(n);
    experiment_planner(n / 30);
}

#[test]
fn fuzz_whole_processes_briefly() {
    whole_process(count("DRIFTLOCK_FUZZ_PROCESS_CASES", 30).min(30));
}

/// The full harness CI runs: `DRIFTLOCK_FUZZ_CASES` (default 100000) per
/// parser, a thousandth... a hundredth of them planned, and
/// `DRIFTLOCK_FUZZ_PROCESS_CASES` (default 200) whole-process cases.
#[test]
#[ignore = "the full fuzz run (minutes); CI runs it with -- --ignored"]
fn fuzz_full() {
    let n = count("DRIFTLOCK_FUZZ_CASES", 100_000);
    experiment_parser(n);
    dem_reader(n);
    waypoints_reader(n);
    cli_parser(n);
    experiment_planner((n / 100).max(1));
    whole_process(count("DRIFTLOCK_FUZZ_PROCESS_CASES", 200));
}
