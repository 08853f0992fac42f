//! The bad-input contract over a broad table of bad inputs: every command
//! and every experiment-file key. `docs/commands.md`: "Every command prints
//! `driftlock: error: ...` on one line and exits with code 2 on bad input,
//! and writes nothing in that case."
//!
//! Each case runs in its own fresh directory that holds only its input files
//! (and, for `run`, `merge` and `plot`, copies of small result directories
//! made once per test by running tiny experiments). Paths on the command
//! line are relative, so messages do not depend on where the directory is.
//! Every case must:
//!
//! - exit with code 2 within [`TIMEOUT`] (no panic, no hang);
//! - print exactly one line on stderr, starting `driftlock: error: `, that
//!   contains every needle, compared without regard to case (`NaN` and
//!   `nan` both match): the bad value or key and, where the message gives
//!   them, the allowed values (clap's own errors too: they are folded into
//!   one line);
//! - print nothing on stdout;
//! - leave its directory exactly as it was: no file or directory created (no
//!   `--out` directory, no `--plot` file, no `manifest.json`), none changed
//!   or removed.
//!
//! The cases of a group all run, and every one that breaks the contract is
//! listed in the failure, so one run shows every regression. Only inputs
//! that keep the contract with the pre-refactor binary are in the tables;
//! those that break it are known bugs, kept apart in [`known_violations`]
//! (ignored by default):
//!
//! ```sh
//! cargo test --release -p driftlock-e2e --test bad_inputs -- --ignored known
//! ```
//!
//! To record each case's command, inputs and stderr (to compare two builds):
//!
//! ```sh
//! DRIFTLOCK_DUMP=/tmp/bad_inputs.txt cargo test --release -p driftlock-e2e --test bad_inputs -- --ignored dump
//! ```

use driftlock_e2e::{command, ok, write};
use std::collections::{BTreeMap, BTreeSet};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::{Duration, Instant};

/// Longest a case may take before it counts as a hang (each takes well
/// under a second; the margin is for loaded CI machines).
const TIMEOUT: Duration = Duration::from_secs(30);

/// What every error line starts with.
const PREFIX: &str = "driftlock: error: ";

/// The smallest lock-in experiment: one sigma, one offset, one direction,
/// one trial, one estimator at the reference pose (a few milliseconds).
const TINY: &str = r#"kind = "lock-in"
name = "tiny"
sigmas_in = [12]
offsets_in = [6]
directions = 1
trials = 1
estimators = ["thesis-grid"]
"#;

/// The smallest mapping experiment: one scan at the reference pose.
const WALK: &str = r#"kind = "mapping"
name = "walk"
scans = 1
"#;

/// A valid 3 x 2 DEM header.
const DEM_HEAD: &str = "ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n";

/// Result directories that `run`, `merge` and `plot` cases copy in.
#[derive(Debug, Clone, Copy)]
enum Fixture {
    /// Shard 1/2 of a two-trial `tiny`.
    Shard1,
    /// Shard 2/2 of the same.
    Shard2,
    /// Shard 2/2 of another experiment (`other`).
    OtherShard2,
    /// The whole two-trial `tiny`, unsharded.
    Whole,
    /// The mapping experiment `walk`.
    Walk,
    /// Shard 2/3 of `tiny` (a split of another N).
    Shard2of3,
}

/// The fixture result directories, made by running the binary once.
struct Fixtures {
    dir: tempfile::TempDir,
}

impl Fixtures {
    fn build() -> Fixtures {
        let dir = tempfile::tempdir().expect("temp dir");
        let d = dir.path();
        let two = TINY.replace("trials = 1", "trials = 2");
        write(d, "tiny.toml", &two);
        write(d, "other.toml", &two.replace("name = \"tiny\"", "name = \"other\""));
        write(d, "walk.toml", WALK);
        ok(d, &["run", "tiny.toml", "--shard", "1/2", "--out", "s1"]);
        ok(d, &["run", "tiny.toml", "--shard", "2/2", "--out", "s2"]);
        ok(d, &["run", "other.toml", "--shard", "2/2", "--out", "o2"]);
        ok(d, &["run", "tiny.toml", "--out", "whole"]);
        ok(d, &["run", "walk.toml", "--out", "m"]);
        ok(d, &["run", "tiny.toml", "--shard", "2/3", "--out", "s23"]);
        Fixtures { dir }
    }

    fn path(&self, f: Fixture) -> PathBuf {
        let d = self.dir.path();
        match f {
            Fixture::Shard1 => d.join("s1/tiny"),
            Fixture::Shard2 => d.join("s2/tiny"),
            Fixture::OtherShard2 => d.join("o2/other"),
            Fixture::Whole => d.join("whole/tiny"),
            Fixture::Walk => d.join("m/walk"),
            Fixture::Shard2of3 => d.join("s23/tiny"),
        }
    }
}

/// Changes a case directory after its inputs are in place.
type Prepare = fn(&Path);

/// One bad input.
struct Case {
    /// Unique id, `group/what`.
    name: String,
    /// Arguments after `driftlock`.
    args: Vec<String>,
    /// What the error line must contain (case-insensitive).
    needles: Vec<String>,
    /// Input files written first: path relative to the case directory, bytes.
    files: Vec<(String, Vec<u8>)>,
    /// Fixture result directories copied in: (fixture, destination).
    copies: Vec<(Fixture, String)>,
    /// Run after the files are in place (to damage a copied result), with
    /// what it does in words.
    prepare: Option<(&'static str, Prepare)>,
}

fn case(name: &str, args: &[&str], needles: &[&str]) -> Case {
    Case {
        name: name.to_string(),
        args: args.iter().map(|s| s.to_string()).collect(),
        needles: needles.iter().map(|s| s.to_string()).collect(),
        files: Vec::new(),
        copies: Vec::new(),
        prepare: None,
    }
}

impl Case {
    fn file(mut self, path: &str, bytes: impl AsRef<[u8]>) -> Case {
        self.files.push((path.to_string(), bytes.as_ref().to_vec()));
        self
    }

    fn copy(mut self, fixture: Fixture, dest: &str) -> Case {
        self.copies.push((fixture, dest.to_string()));
        self
    }

    /// Edits the text of the first input file.
    fn tap_file(mut self, f: impl FnOnce(&mut String)) -> Case {
        let mut text = String::from_utf8(self.files[0].1.clone()).expect("text input");
        f(&mut text);
        self.files[0].1 = text.into_bytes();
        self
    }

    fn prepare(mut self, what: &'static str, f: Prepare) -> Case {
        self.prepare = Some((what, f));
        self
    }
}

/// `base` with the first `from` replaced by `to`; `from` must be there.
fn edit(base: &str, from: &str, to: &str) -> String {
    assert!(base.contains(from), "`{from}` not in {base}");
    base.replacen(from, to, 1)
}

/// `base` with `tail` appended on new lines.
fn plus(base: &str, tail: &str) -> String {
    format!("{base}{tail}\n")
}

/// A `[[claims]]` table with id `c1` and `body`.
fn claim(body: &str) -> String {
    format!("\n[[claims]]\nid = \"c1\"\ntext = \"t\"\nthesis = \"t\"\n{body}")
}

/// `driftlock run bad.toml --out out` on `toml`; the line must also name `bad.toml`.
fn exp(group: &str, name: &str, toml: String, needles: &[&str]) -> Case {
    let mut n = vec!["bad.toml"];
    n.extend_from_slice(needles);
    case(&format!("{group}/{name}"), &["run", "bad.toml", "--out", "out"], &n).file("bad.toml", toml)
}

/// `driftlock terrain --terrain dem:bad.asc` on `text`; the line must also name `bad.asc`.
fn dem(name: &str, text: impl AsRef<[u8]>, needles: &[&str]) -> Case {
    let mut n = vec!["bad.asc"];
    n.extend_from_slice(needles);
    case(&format!("terrain/dem-{name}"), &["terrain", "--terrain", "dem:bad.asc"], &n).file("bad.asc", text)
}

/// `driftlock estimate --estimator SPEC --offset 1,1 --sigma 12`.
fn est_param(name: &str, spec: &str, needles: &[&str]) -> Case {
    case(&format!("estimate/{name}"), &["estimate", "--estimator", spec, "--offset", "1,1", "--sigma", "12"], needles)
}

/// `driftlock estimate --estimator thesis-grid --offset 1,1 --sigma 12 EXTRA...`
/// (a later `--offset` or `--sigma` in `extra` would be a clap error, so
/// those cases are written out).
fn est(name: &str, extra: &[&str], needles: &[&str]) -> Case {
    let mut args = vec!["estimate", "--estimator", "thesis-grid", "--offset", "1,1", "--sigma", "12"];
    args.extend_from_slice(extra);
    case(&format!("estimate/{name}"), &args, needles)
}

/// `driftlock map ARGS... --out out`.
fn map(name: &str, args: &[&str], needles: &[&str]) -> Case {
    let mut a = vec!["map"];
    a.extend_from_slice(args);
    a.extend_from_slice(&["--out", "out"]);
    case(&format!("map/{name}"), &a, needles)
}

fn terrain_cases() -> Vec<Case> {
    let t = |name: &str, spec: &str, needles: &[&str]| {
        case(&format!("terrain/{name}"), &["terrain", "--terrain", spec], needles)
    };
    let bad_row = |row: &str| format!("{DEM_HEAD}1 2 3\n{row}\n");
    vec![
        t("unknown-name", "mountains", &["mountains", "thesis", "flat", "ripples", "fbm", "dem:PATH"]),
        t("unknown-name-case", "Thesis", &["Thesis", "thesis", "fbm"]),
        t("empty-name", "", &["terrain", "thesis", "fbm"]),
        t("thesis-size-0", "thesis:size=0", &["thesis", "size", "1..=8192"]),
        t("thesis-unknown-key", "thesis:sise=3", &["sise", "size", "cell_in", "single_precision"]),
        t("thesis-size-text", "thesis:size=abc", &["thesis", "abc"]),
        t("thesis-size-fraction", "thesis:size=0.5", &["thesis", "0.5"]),
        t("thesis-precision-int", "thesis:single_precision=3", &["thesis", "3", "boolean"]),
        t("ripples-count-0", "ripples:count=0", &["ripples", "count", "1..=1000"]),
        t("ripples-count-1001", "ripples:count=1001", &["ripples", "count", "1..=1000"]),
        t("ripples-count-negative", "ripples:count=-1", &["ripples", "-1"]),
        t(
            "ripples-periods-swapped",
            "ripples:period_min_in=10,period_max_in=5",
            &["ripples", "period_max_in", "period_min_in"],
        ),
        t("ripples-period-inf", "ripples:period_max_in=inf", &["ripples", "period_max_in"]),
        t("ripples-amplitude-nan", "ripples:amplitude_in=nan", &["ripples", "amplitude_in", "finite"]),
        t("ripples-seed-negative", "ripples:seed=-1", &["ripples", "-1"]),
        t("fbm-octaves-0", "fbm:octaves=0", &["fbm", "octaves", "1..=16"]),
        t("fbm-octaves-17", "fbm:octaves=17", &["fbm", "octaves", "1..=16"]),
        t("fbm-gain-0", "fbm:gain=0", &["fbm", "gain", "(0, 1]"]),
        t("fbm-gain-1.5", "fbm:gain=1.5", &["fbm", "gain", "(0, 1]"]),
        t("fbm-gain-nan", "fbm:gain=nan", &["fbm", "gain", "(0, 1]"]),
        t("fbm-period-negative", "fbm:base_period_in=-1", &["fbm", "base_period_in", "positive"]),
        t("flat-rows-0", "flat:rows=0", &["flat", "rows", "1..=8192"]),
        t("flat-cols-9000", "flat:cols=9000", &["flat", "cols", "1..=8192"]),
        t("flat-rows-float", "flat:rows=1e3", &["flat", "1000"]),
        t("flat-cell-0", "flat:cell_in=0", &["flat", "cell_in", "positive"]),
        t("flat-altitude-nan", "flat:altitude_in=nan", &["flat", "altitude_in", "finite"]),
        t("flat-option-no-value", "flat:rows", &["flat", "rows", "key=value"]),
        t("flat-option-no-key", "flat:=3", &["flat", "rows", "cols", "altitude_in"]),
        t("plane-slope-inf", "plane:slope_x=inf", &["plane", "slope_x", "finite"]),
        t("ridges-period-0", "ridges:period_in=0", &["ridges", "period_in", "positive"]),
        t("ridges-period-nan", "ridges:period_in=nan", &["ridges", "period_in", "positive"]),
        t("ridges-amplitude-text", "ridges:amplitude_in=x", &["ridges", "\"x\""]),
        t("ridges-azimuth-inf", "ridges:azimuth_deg=inf", &["ridges", "azimuth_deg", "finite"]),
        t("dem-no-path", "dem", &["dem", "dem:PATH"]),
        t("dem-missing-file", "dem:missing.asc", &["missing.asc"]),
        t("dem-directory", "dem:d.asc", &["d.asc"]).file("d.asc/keep", ""),
        dem(
            "cellsize-text",
            "ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize x\n1 2 3\n4 5 6\n",
            &["line 5", "cellsize", "`x`"],
        ),
        dem("truncated", format!("{DEM_HEAD}1 2 3\n"), &["truncated", "2 rows"]),
        dem("header-only", DEM_HEAD, &["truncated", "2 rows"]),
        dem("row-short", bad_row("4 5"), &["line 7", "2 values", "ncols = 3"]),
        dem("row-long", bad_row("4 5 6 7"), &["line 7", "4 values", "ncols = 3"]),
        dem("extra-row", format!("{DEM_HEAD}1 2 3\n4 5 6\n7 8 9\n"), &["line 8", "2 rows"]),
        dem("value-text", bad_row("4 x 6"), &["line 7", "`x`", "not a number"]),
        dem("value-inf", bad_row("4 inf 6"), &["line 7", "inf", "finite"]),
        dem("value-nan", bad_row("4 NaN 6"), &["line 7", "nan", "finite"]),
        dem("all-nodata", format!("{DEM_HEAD}NODATA_value -9\n-9 -9 -9\n-9 -9 -9\n"), &["NODATA"]),
        dem("missing-yll", "ncols 3\nnrows 2\nxllcorner 0\ncellsize 1\n1 2 3\n4 5 6\n", &["line 5", "yllcorner"]),
        dem(
            "unknown-header-key",
            "ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\nzllcorner 0\ncellsize 1\n1 2 3\n4 5 6\n",
            &["line 5", "zllcorner", "ncols", "cellsize", "NODATA_value"],
        ),
        dem(
            "key-twice",
            "ncols 3\nncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 3\n4 5 6\n",
            &["line 2", "ncols", "twice"],
        ),
        dem(
            "ncols-0",
            "ncols 0\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 3\n4 5 6\n",
            &["line 1", "ncols", "positive whole number"],
        ),
        dem(
            "ncols-fraction",
            "ncols 2.5\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 3\n4 5 6\n",
            &["line 1", "ncols", "2.5"],
        ),
        dem(
            "cellsize-negative",
            "ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize -1\n1 2 3\n4 5 6\n",
            &["line 5", "cellsize", "-1", "positive"],
        ),
        dem(
            "key-no-value",
            "ncols 3\nnrows 2\nxllcorner\nyllcorner 0\ncellsize 1\n1 2 3\n4 5 6\n",
            &["line 3", "xllcorner", "no value"],
        ),
        dem(
            "key-two-values",
            "ncols 3 4\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 3\n4 5 6\n",
            &["line 1", "ncols", "one value"],
        ),
        dem(
            "corner-inf",
            "ncols 3\nnrows 2\nxllcorner inf\nyllcorner 0\ncellsize 1\n1 2 3\n4 5 6\n",
            &["line 3", "xllcorner", "inf"],
        ),
        dem("empty-file", "", &["ncols", "nrows", "cellsize"]),
        dem("text-garbage", "hello world\n", &["line 1", "hello", "ncols"]),
        dem("binary-garbage", b"\x00\xff\xfe garbage".as_slice(), &["UTF-8"]),
        case(
            "terrain/dem-cell-0",
            &["terrain", "--terrain", "dem:bad.asc,cell_in=0"],
            &["bad.asc", "cell_in", "positive"],
        )
        .file("bad.asc", format!("{DEM_HEAD}1 2 3\n4 5 6\n")),
        case(
            "terrain/dem-cell-negative",
            &["terrain", "--terrain", "dem:bad.asc,cell_in=-3"],
            &["bad.asc", "cell_in", "positive"],
        )
        .file("bad.asc", format!("{DEM_HEAD}1 2 3\n4 5 6\n")),
        case(
            "terrain/dem-scale-nan",
            &["terrain", "--terrain", "dem:bad.asc,vertical_scale=nan"],
            &["bad.asc", "vertical_scale", "finite"],
        )
        .file("bad.asc", format!("{DEM_HEAD}1 2 3\n4 5 6\n")),
        case(
            "terrain/dem-mean-text",
            &["terrain", "--terrain", "dem:bad.asc,subtract_mean=maybe"],
            &["maybe", "boolean"],
        )
        .file("bad.asc", format!("{DEM_HEAD}1 2 3\n4 5 6\n")),
        case("terrain/plot-jpg", &["terrain", "--plot", "t.jpg"], &["t.jpg", ".png", ".svg"]),
        case("terrain/plot-no-extension", &["terrain", "--plot", "t"], &["extension", ".png", ".svg"]),
        case("terrain/plot-bad-terrain", &["terrain", "--terrain", "mountains", "--plot", "t.png"], &["mountains"]),
        case("terrain/plot-bad-format", &["terrain", "--plot", "t.png", "--format", "xml"], &["xml", "text", "csv"]),
        case("terrain/format-json", &["terrain", "--format", "json"], &["json", "text", "csv"]),
        case("terrain/seed-text", &["terrain", "--seed", "x"], &["--seed", "x"]),
        case("terrain/seed-fraction", &["terrain", "--seed", "1.5"], &["--seed", "1.5"]),
        case("terrain/seed-negative", &["terrain", "--seed=-1"], &["--seed", "-1"]),
        case(
            "terrain/seed-overflow",
            &["terrain", "--seed", "18446744073709551616"],
            &["--seed", "18446744073709551616"],
        ),
    ]
}

fn scan_cases() -> Vec<Case> {
    let s = |name: &str, args: &[&str], needles: &[&str]| {
        let mut a = vec!["scan"];
        a.extend_from_slice(args);
        case(&format!("scan/{name}"), &a, needles)
    };
    let pose = |name: &str, p: &str, needles: &[&str]| s(name, &["--pose", p], needles);
    let pattern = |name: &str, p: &str, needles: &[&str]| s(name, &["--pattern", p], needles);
    vec![
        pose("pose-two-numbers", "150,-303", &["--pose", "150,-303", "X,Y,Z", "X,Y,Z,AZ,EL,ROLL"]),
        pose("pose-four-numbers", "150,-303,-120,0", &["--pose", "150,-303,-120,0", "X,Y,Z,AZ,EL,ROLL"]),
        pose("pose-seven-numbers", "150,-303,-120,0,0,0,0", &["--pose", "150,-303,-120,0,0,0,0", "X,Y,Z,AZ,EL,ROLL"]),
        pose("pose-empty", "", &["--pose", "X,Y,Z"]),
        pose("pose-semicolons", "150;-303;-120", &["--pose", "150;-303;-120", "X,Y,Z"]),
        pose("pose-nan", "150,nan,-120", &["--pose", "nan", "finite"]),
        pose("pose-inf", "150,inf,-120", &["--pose", "inf", "finite"]),
        pose("pose-minus-inf", "150,-303,-inf", &["--pose", "-inf", "finite"]),
        pose("pose-text", "a,b,c", &["--pose", "a,b,c", "not a number"]),
        pose("pose-angle-text", "150,-303,-120,0,x,0", &["--pose", "EL", "x"]),
        pose("pose-off-map", "5000,5000,-120", &["5000", "no beam", "map"]),
        pose("pose-off-map-positive-y", "150,303,-120", &["303", "no beam", "map"]),
        pose("pose-looking-up", "150,-303.125,-120,0,90,0", &["no beam", "thesis"]),
        s("pose-no-value", &["--pose"], &["--pose"]),
        pattern("pattern-unknown", "spiral", &["spiral", "thesis", "erim", "rect:"]),
        pattern("pattern-case", "THESIS", &["THESIS", "erim", "rect:"]),
        pattern("rect-empty", "rect:", &["rect:", "ROWSxCOLS,EL0,EL1,AZ0,AZ1"]),
        pattern("rect-size-only", "rect:32x64", &["rect:32x64", "ROWSxCOLS,EL0,EL1,AZ0,AZ1"]),
        pattern("rect-no-x", "rect:32,64,-20,-60,30,-30", &["rect:32,64,-20,-60,30,-30", "ROWSxCOLS"]),
        pattern("rect-six-angles", "rect:32x64,-20,-60,30,-30,5", &["rect:32x64,-20,-60,30,-30,5", "ROWSxCOLS"]),
        pattern("rect-angle-text", "rect:32x64,a,-60,30,-30", &["rect:32x64,a,-60,30,-30", "ROWSxCOLS"]),
        pattern("rect-rows-negative", "rect:-1x64,-20,-60,30,-30", &["rect:-1x64", "ROWSxCOLS"]),
        pattern("rect-rows-0", "rect:0x64,-20,-60,30,-30", &["0 x 64", "at least 1 x 1"]),
        pattern("rect-cols-0", "rect:32x0,-20,-60,30,-30", &["32 x 0", "at least 1 x 1"]),
        pattern("rect-too-many-beams", "rect:2000x2000,-20,-60,30,-30", &["2000 x 2000", "2^20"]),
        pattern("rect-angle-200", "rect:32x64,-200,-60,30,-30", &["angles", "-180..180"]),
        pattern("rect-angle-nan", "rect:32x64,nan,-60,30,-30", &["angles", "finite"]),
        pattern("rect-looking-up", "rect:32x64,20,60,30,-30", &["no beam", "rect:32x64,20,60,30,-30"]),
        s("ranging-unknown", &["--ranging", "laser"], &["laser", "march", "exact", "exact-bilinear"]),
        s("noise-unknown", &["--noise", "loud"], &["loud", "none", "gaussian", "listing"]),
        s("noise-constants-unknown", &["--noise-constants", "textbook"], &["textbook", "listing", "text"]),
        s("max-range-0", &["--max-range", "0"], &["--max-range", "0", "positive"]),
        s("max-range-negative", &["--max-range", "-5"], &["--max-range", "-5", "positive"]),
        s("max-range-nan", &["--max-range", "nan"], &["--max-range", "nan", "positive"]),
        s("max-range-inf", &["--max-range", "inf"], &["--max-range", "inf", "positive"]),
        s("max-range-text", &["--max-range", "x"], &["--max-range", "x"]),
        s("max-range-too-short", &["--max-range", "1"], &["no beam", "map"]),
        s("format-unknown", &["--format", "xml"], &["xml", "csv", "json"]),
        s("frame-negative", &["--frame=-1"], &["--frame", "-1"]),
        s("frame-text", &["--frame", "x"], &["--frame", "x"]),
        s("seed-text", &["--seed", "x"], &["--seed", "x"]),
        s("terrain-unknown", &["--terrain", "mountains"], &["mountains", "thesis"]),
        s("terrain-too-small", &["--terrain", "flat:rows=2,cols=2"], &["no beam", "150"]),
        s("terrain-missing-dem", &["--terrain", "dem:missing.asc"], &["missing.asc"]),
        s("terrain-dem-off-map", &["--terrain", "dem:small.asc"], &["no beam", "150"])
            .file("small.asc", format!("{DEM_HEAD}1 2 3\n4 5 6\n")),
    ]
}

fn estimate_cases() -> Vec<Case> {
    let all = ["thesis-grid", "nelder-mead", "simulated-annealing"];
    let unknown = |name: &str, spec: &str, hint: &str| {
        let mut needles = vec![spec, hint];
        needles.extend_from_slice(&all);
        est_param(name, spec, &needles)
    };
    vec![
        unknown("unknown-thesis-grd", "thesis-grd", "did you mean `thesis-grid`"),
        unknown("unknown-nelder-mad", "nelder-mad", "did you mean `nelder-mead`"),
        unknown("unknown-newtn", "newtn", "did you mean `newton`"),
        unknown("unknown-gird", "gird", "did you mean `grid`"),
        est_param("unknown-no-hint", "zzzzzzzzzzzz", &["zzzzzzzzzzzz", "thesis-grid", "lbfgs", "exhaustive"]),
        est_param("unknown-empty", "", &["estimator", "thesis-grid", "lbfgs"]),
        est_param("param-unknown", "grid:speed=3", &["grid", "speed", "levels", "max_moves", "sigma_scale"]),
        est_param("param-no-key", "grid:=3", &["grid", "levels", "max_moves"]),
        est_param("param-no-value", "grid:levels", &["grid", "levels", "key=value"]),
        est_param("param-twice", "grid:levels=2,levels=3", &["grid", "levels", "twice"]),
        est_param("grid-levels-0", "grid:levels=0", &["grid", "levels", "1..=40"]),
        est_param("grid-max-moves-0", "grid:max_moves=0", &["grid", "max_moves", "1..=1000000"]),
        est_param("grid-sigma-scale-0", "grid:sigma_scale=0", &["grid", "sigma_scale", "positive"]),
        est_param("grid-sigma-scale-negative", "grid:sigma_scale=-1", &["grid", "sigma_scale", "-1", "positive"]),
        est_param("grid-sigma-scale-nan", "grid:sigma_scale=nan", &["grid", "sigma_scale", "nan", "positive"]),
        est_param("thesis-grid-sigma-scale-inf", "thesis-grid:sigma_scale=inf", &["thesis-grid", "sigma_scale", "inf"]),
        est_param("listing-grid-s-0", "listing-grid:s=0", &["listing-grid", "1..=1048576"]),
        est_param(
            "expanding-grid-grow-after-0",
            "expanding-grid:grow_after=0",
            &["expanding-grid", "grow_after", "1..=1000000"],
        ),
        est_param(
            "expanding-grid-max-step-below-sigma",
            "expanding-grid:max_step_scale=0.5",
            &["expanding-grid", "max_step_scale", "sigma_scale", "0.5"],
        ),
        est_param(
            "thesis-newton-iterations-0",
            "thesis-newton:iterations=0",
            &["thesis-newton", "iterations", "1..=10000"],
        ),
        est_param(
            "thesis-newton-spacing-0",
            "thesis-newton:spacing_in=0",
            &["thesis-newton", "spacing_in", "positive"],
        ),
        est_param("newton-shrink-0", "newton:shrink=0", &["newton", "shrink", "(0, 1]"]),
        est_param(
            "exhaustive-resolution-0",
            "exhaustive:resolution_in=0",
            &["exhaustive", "resolution_in", "positive"],
        ),
        est_param("exhaustive-max-points-0", "exhaustive:max_points=0", &["exhaustive", "max_points", "9..=100000000"]),
        est_param(
            "exhaustive-refine-above-resolution",
            "exhaustive:resolution_in=0.01",
            &["exhaustive", "refine_in", "resolution_in", "0.01"],
        ),
        est_param("nelder-mead-max-iters-0", "nelder-mead:max_iters=0", &["nelder-mead", "max_iters", "1..=1000000"]),
        est_param(
            "nelder-mead-tolerance-negative",
            "nelder-mead:sd_tolerance=-1",
            &["nelder-mead", "sd_tolerance", "positive"],
        ),
        est_param("lbfgs-memory-0", "lbfgs:memory=0", &["lbfgs", "memory", "1..=100"]),
        est_param("lbfgs-h-0", "lbfgs:h_in=0", &["lbfgs", "h_in", "positive"]),
        est_param(
            "gauss-newton-window-0",
            "gauss-newton:window_scale=0",
            &["gauss-newton", "window_scale", "positive"],
        ),
        est_param(
            "particle-swarm-particles-0",
            "particle-swarm:particles=0",
            &["particle-swarm", "particles", "2..=100000"],
        ),
        est_param(
            "particle-swarm-bound-0",
            "particle-swarm:bound_scale=0",
            &["particle-swarm", "bound_scale", "positive"],
        ),
        est_param(
            "annealing-cooling-1.5",
            "simulated-annealing:cooling=1.5",
            &["simulated-annealing", "cooling", "(0, 1)"],
        ),
        est_param(
            "annealing-temperature-0",
            "simulated-annealing:initial_temperature=0",
            &["simulated-annealing", "initial_temperature", "positive"],
        ),
        case(
            "estimate/offset-one-number",
            &["estimate", "--estimator", "thesis-grid", "--offset", "1", "--sigma", "12"],
            &["--offset", "two numbers"],
        ),
        case(
            "estimate/offset-three-numbers",
            &["estimate", "--estimator", "thesis-grid", "--offset", "1,2,3", "--sigma", "12"],
            &["--offset", "1,2,3", "two numbers"],
        ),
        case(
            "estimate/offset-empty",
            &["estimate", "--estimator", "thesis-grid", "--offset", "", "--sigma", "12"],
            &["--offset", "two numbers"],
        ),
        case(
            "estimate/offset-text",
            &["estimate", "--estimator", "thesis-grid", "--offset", "x,1", "--sigma", "12"],
            &["--offset", "x,1", "finite"],
        ),
        case(
            "estimate/offset-nan",
            &["estimate", "--estimator", "thesis-grid", "--offset", "1,nan", "--sigma", "12"],
            &["--offset", "nan", "finite"],
        ),
        case(
            "estimate/offset-inf",
            &["estimate", "--estimator", "thesis-grid", "--offset", "inf,1", "--sigma", "12"],
            &["--offset", "inf", "finite"],
        ),
        case(
            "estimate/offset-overflow",
            &["estimate", "--estimator", "thesis-grid", "--offset", "1e400,1", "--sigma", "12"],
            &["--offset", "1e400", "finite"],
        ),
        case(
            "estimate/offset-off-map",
            &["estimate", "--estimator", "thesis-grid", "--offset", "1e6,1e6", "--sigma", "12", "--plot", "p.png"],
            &["beam"],
        ),
        case(
            "estimate/sigma-0",
            &["estimate", "--estimator", "thesis-grid", "--offset", "1,1", "--sigma", "0"],
            &["--sigma", "0", "positive"],
        ),
        case(
            "estimate/sigma-negative",
            &["estimate", "--estimator", "thesis-grid", "--offset", "1,1", "--sigma", "-12"],
            &["--sigma", "-12", "positive"],
        ),
        case(
            "estimate/sigma-nan",
            &["estimate", "--estimator", "thesis-grid", "--offset", "1,1", "--sigma", "nan"],
            &["--sigma", "nan", "positive"],
        ),
        case(
            "estimate/sigma-inf",
            &["estimate", "--estimator", "thesis-grid", "--offset", "1,1", "--sigma", "inf"],
            &["--sigma", "inf", "positive"],
        ),
        case(
            "estimate/sigma-text",
            &["estimate", "--estimator", "thesis-grid", "--offset", "1,1", "--sigma", "x"],
            &["--sigma", "x"],
        ),
        case("estimate/no-estimator", &["estimate", "--offset", "1,1", "--sigma", "12"], &["required"]),
        case("estimate/no-offset", &["estimate", "--estimator", "thesis-grid", "--sigma", "12"], &["required"]),
        case("estimate/no-sigma", &["estimate", "--estimator", "thesis-grid", "--offset", "1,1"], &["required"]),
        est("scans-0", &["--scans", "0"], &["--scans", "0", "1..=10000"]),
        est("scans-10001", &["--scans", "10001"], &["--scans", "10001", "1..=10000"]),
        est("scans-negative", &["--scans=-1"], &["--scans", "-1"]),
        est("scans-text", &["--scans", "x"], &["--scans", "x"]),
        est("tolerance-negative", &["--tolerance", "-1"], &["--tolerance", "-1", "non-negative"]),
        est("tolerance-nan", &["--tolerance", "nan"], &["--tolerance", "nan", "non-negative"]),
        est("tolerance-inf", &["--tolerance", "inf"], &["--tolerance", "inf", "non-negative"]),
        est("tolerance-text", &["--tolerance", "abc"], &["--tolerance", "abc"]),
        est("format-csv", &["--format", "csv"], &["csv", "json", "text"]),
        est("criterion-unknown", &["--criterion", "depth"], &["depth", "range", "height"]),
        est("dropouts-unknown", &["--dropouts", "ignore"], &["ignore", "mean-scaled", "plain-sum"]),
        est("plot-jpg", &["--plot", "phi.jpg"], &["phi.jpg", ".png", ".svg"]),
        est("plot-no-extension", &["--plot", "phi"], &["extension", ".png", ".svg"]),
        est("plot-with-bad-format", &["--plot", "p.svg", "--format", "yaml"], &["yaml", "json", "text"]),
        est("plot-pose-off-map", &["--pose", "5000,5000,-120", "--plot", "p.png"], &["5000", "no beam"]),
        est("plot-pattern-unknown", &["--pattern", "spiral", "--plot", "p.png"], &["spiral", "thesis", "erim"]),
        est("plot-terrain-bad", &["--terrain", "fbm:octaves=0", "--plot", "p.png"], &["fbm", "octaves", "1..=16"]),
        est("pose-nan", &["--pose", "150,nan,-120"], &["--pose", "nan"]),
        est("noise-unknown", &["--noise", "loud"], &["loud", "gaussian"]),
        est("unknown-flag", &["--unknown"], &["--unknown"]),
    ]
}

fn map_cases() -> Vec<Case> {
    let cells = |name: &str, c: &str, needles: &[&str]| map(name, &["--scans", "2", "--cells", c], needles);
    vec![
        map("scans-0", &["--scans", "0"], &["--scans", "0", "at least 1"]),
        map("scans-negative", &["--scans=-1"], &["--scans", "-1"]),
        map("scans-text", &["--scans", "x"], &["--scans", "x"]),
        map("no-scans", &[], &["required"]),
        case("map/no-out", &["map", "--scans", "2"], &["required"]),
        case("map/out-no-value", &["map", "--scans", "2", "--out"], &["--out"]),
        map(
            "variance-unknown",
            &["--scans", "2", "--variance", "kalman"],
            &["kalman", "listing", "text", "propagated"],
        ),
        map("variance-empty", &["--scans", "2", "--variance", ""], &["variance", "listing", "text", "propagated"]),
        map("gate-negative", &["--scans", "2", "--gate", "-1"], &["--gate", "-1", "non-negative"]),
        map("gate-nan", &["--scans", "2", "--gate", "nan"], &["--gate", "nan", "non-negative"]),
        map("gate-inf", &["--scans", "2", "--gate", "inf"], &["--gate", "inf", "non-negative"]),
        map("gate-text", &["--scans", "2", "--gate", "x"], &["--gate", "x"]),
        map("unmodelled-unknown", &["--scans", "2", "--unmodelled", "corners"], &["corners", "none", "walls"]),
        map("unmodelled-empty", &["--scans", "2", "--unmodelled", ""], &["unmodelled", "none", "walls"]),
        map(
            "unmodelled-bad-term",
            &["--scans", "2", "--unmodelled", "walls+corners"],
            &["walls+corners", "walls+cells+floor"],
        ),
        cells("cells-beam-0", "beam:0", &["--cells", "beam", "from 1"]),
        cells("cells-number-0", "0", &["--cells", "from 1"]),
        cells("cells-beam-9999", "beam:9999", &["9999", "1..=385"]),
        cells("cells-beam-386", "beam:386", &["386", "1..=385"]),
        cells("cells-garbage", "garbage", &["--cells", "garbage", "ROW:COL"]),
        cells("cells-beam-text", "beam:x", &["--cells", "ROW:COL"]),
        cells("cells-three-parts", "1:2:3", &["--cells", "1:2:3", "ROW:COL"]),
        cells("cells-second-bad", "beam:61,garbage", &["--cells", "garbage", "ROW:COL"]),
        cells("cells-row-out-of-range", "999:5", &["999:5", "128 x 128"]),
        cells("cells-col-out-of-range", "5:999", &["5:999", "128 x 128"]),
        cells("cells-row-128", "128:0", &["128:0", "128 x 128"]),
        map("cells-row-negative", &["--scans", "2", "--cells=-1:5"], &["--cells", "-1:5", "ROW:COL"]),
        map("ins-offset-one-number", &["--scans", "2", "--ins-offset", "1"], &["--ins-offset", "two numbers"]),
        map(
            "ins-offset-three-numbers",
            &["--scans", "2", "--ins-offset", "1,2,3"],
            &["--ins-offset", "1,2,3", "two numbers"],
        ),
        map("ins-offset-nan", &["--scans", "2", "--ins-offset", "1,nan"], &["--ins-offset", "nan", "finite"]),
        map("ins-offset-text", &["--scans", "2", "--ins-offset", "a,b"], &["--ins-offset", "a,b", "finite"]),
        map("pose-off-map", &["--scans", "2", "--pose", "5000,5000,-120"], &["5000", "no beam"]),
        map("pose-too-few", &["--scans", "2", "--pose", "150,-303"], &["--pose", "150,-303", "X,Y,Z"]),
        map("pattern-unknown", &["--scans", "2", "--pattern", "spiral"], &["spiral", "thesis", "erim"]),
        map("noise-unknown", &["--scans", "2", "--noise", "loud"], &["loud", "none", "gaussian", "listing"]),
        map("max-range-0", &["--scans", "2", "--max-range", "0"], &["--max-range", "0", "positive"]),
        map("terrain-missing-dem", &["--scans", "2", "--terrain", "dem:none.asc"], &["none.asc"]),
        map("unknown-flag", &["--scans", "2", "--cels", "beam:61"], &["--cels", "--cells"]),
    ]
}

fn run_lockin_cases() -> Vec<Case> {
    let e = |name: &str, toml: String, needles: &[&str]| exp("run", name, toml, needles);
    let sigmas = |to: &str| edit(TINY, "sigmas_in = [12]", to);
    let offsets = |to: &str| edit(TINY, "offsets_in = [6]", to);
    let directions = |to: &str| edit(TINY, "directions = 1", to);
    let trials = |to: &str| edit(TINY, "trials = 1", to);
    let estimators = |to: &str| edit(TINY, "estimators = [\"thesis-grid\"]", to);
    let grid = |table: &str| offsets(&format!("offset_grid = {table}"));
    let xy = |v: &str| offsets(&format!("offsets_xy_in = {v}"));
    let with = |tail: &str| plus(TINY, tail);
    let claims = |body: &str| plus(TINY, &claim(body));
    let every_metric = ["lock-rate", "stay-rate", "median-error", "radius50", "cell-error", "map-rms"];
    vec![
        // TOML itself.
        e("syntax-double-equals", edit(TINY, "name = \"tiny\"", "name = = \"tiny\""), &["line 2"]),
        e("syntax-unterminated-string", edit(TINY, "\"lock-in\"", "\"lock-in"), &["line 1"]),
        e("syntax-brackets", format!("[[[\n{TINY}"), &["line 1"]),
        e("syntax-not-toml", "hello\n".into(), &["line 1"]),
        case("run/binary-file", &["run", "bad.toml", "--out", "out"], &["bad.toml", "UTF-8"])
            .file("bad.toml", b"\xff\xfe\x00"),
        // kind, name, suite, seed.
        e("empty-file", String::new(), &["kind", "lock-in", "mapping"]),
        e("kind-missing", edit(TINY, "kind = \"lock-in\"\n", ""), &["kind", "lock-in", "mapping"]),
        e("kind-unknown", edit(TINY, "\"lock-in\"", "\"sweep\""), &["kind", "sweep", "lock-in", "mapping"]),
        e("kind-number", edit(TINY, "\"lock-in\"", "3"), &["kind", "lock-in", "mapping"]),
        e("name-missing", edit(TINY, "name = \"tiny\"\n", ""), &["name"]),
        e("name-empty", edit(TINY, "\"tiny\"", "\"\""), &["name", "letters"]),
        e("name-slash", edit(TINY, "\"tiny\"", "\"a/b\""), &["name", "a/b"]),
        e("name-parent", edit(TINY, "\"tiny\"", "\"../up\""), &["name", "../up"]),
        e("name-number", edit(TINY, "\"tiny\"", "5"), &["name", "string"]),
        e("suite-space", with("suite = \"a b\""), &["suite", "a b"]),
        e("suite-empty", with("suite = \"\""), &["suite", "letters"]),
        e("seed-negative", with("seed = -1"), &["seed", "-1"]),
        e("seed-text", with("seed = \"x\""), &["seed", "\"x\""]),
        // Unknown keys, at the top level and inside tables.
        e("unknown-key-trails", with("trails = 3"), &["trails", "trials", "sigmas_in", "estimators", "name", "kind"]),
        e("unknown-key-descripton", with("descripton = \"x\""), &["descripton", "description"]),
        e("unknown-key-mapping-only", with("variance = \"text\""), &["variance", "trials", "sigmas_in"]),
        e(
            "world-unknown-key",
            with("[world]\npatern = \"erim\""),
            &["world.patern", "pattern", "ranging", "noise", "quantize"],
        ),
        e(
            "world-inline-unknown-key",
            with("world = { pattern = \"thesis\", extra = 1 }"),
            &["world.extra", "pattern", "ranging"],
        ),
        e("world-not-a-table", with("world = 3"), &["world"]),
        e(
            "world-pattern-unknown",
            with("[world]\npattern = \"spiral\""),
            &["world.pattern", "spiral", "thesis", "erim", "rect:"],
        ),
        e("world-pattern-rect-0", with("[world]\npattern = \"rect:0x4,-20,-60,30,-30\""), &["world.pattern", "0 x 4"]),
        e(
            "world-pattern-rect-short",
            with("[world]\npattern = \"rect:4x4\""),
            &["world.pattern", "rect:4x4", "ROWSxCOLS"],
        ),
        e(
            "world-ranging-unknown",
            with("[world]\nranging = \"laser\""),
            &["world.ranging", "laser", "march", "exact-bilinear"],
        ),
        e(
            "world-noise-unknown",
            with("[world]\nnoise = \"loud\""),
            &["world.noise", "loud", "none", "gaussian", "listing"],
        ),
        e(
            "world-noise-constants-unknown",
            with("[world]\nnoise_constants = \"textbook\""),
            &["world.noise_constants", "textbook", "listing", "text"],
        ),
        e("world-quantize-text", with("[world]\nquantize = \"yes\""), &["world.quantize", "yes", "boolean"]),
        // Sigmas.
        e("sigmas-empty", sigmas("sigmas_in = []"), &["sigmas_in", "empty"]),
        e("sigmas-missing", sigmas(""), &["sigmas_in"]),
        e("sigmas-negative", sigmas("sigmas_in = [-6]"), &["sigmas_in", "-6", "positive"]),
        e("sigmas-zero", sigmas("sigmas_in = [0]"), &["sigmas_in", "0", "positive"]),
        e("sigmas-nan", sigmas("sigmas_in = [nan]"), &["sigmas_in", "nan", "positive"]),
        e("sigmas-inf", sigmas("sigmas_in = [inf]"), &["sigmas_in", "inf", "positive"]),
        e("sigmas-second-bad", sigmas("sigmas_in = [6, -1]"), &["sigmas_in", "-1", "positive"]),
        e("sigmas-text", sigmas("sigmas_in = [\"12\"]"), &["sigmas_in", "\"12\""]),
        e("sigmas-not-a-list", sigmas("sigmas_in = 12"), &["sigmas_in", "sequence"]),
        // Offsets: magnitudes, directions, a grid, explicit points.
        e("offsets-empty", offsets("offsets_in = []"), &["offsets_in", "empty", "offset_grid", "offsets_xy_in"]),
        e("offsets-missing", offsets(""), &["offsets_in", "offset_grid", "offsets_xy_in"]),
        e("offsets-negative", offsets("offsets_in = [-1]"), &["offsets_in", "-1", "non-negative"]),
        e("offsets-nan", offsets("offsets_in = [nan]"), &["offsets_in", "nan", "non-negative"]),
        e("offsets-inf", offsets("offsets_in = [inf]"), &["offsets_in", "inf", "non-negative"]),
        e("offsets-text", offsets("offsets_in = [\"a\"]"), &["offsets_in", "\"a\""]),
        e("directions-0", directions("directions = 0"), &["directions", "0", "random"]),
        e("directions-negative", directions("directions = -1"), &["directions"]),
        e("directions-fraction", directions("directions = 1.5"), &["directions"]),
        e("directions-list", directions("directions = [1]"), &["directions"]),
        e("directions-misspelt", directions("directions = \"randm\""), &["directions", "randm", "random"]),
        e(
            "offsets-and-grid",
            with("offset_grid = { min_in = -6, max_in = 6, step_in = 6 }"),
            &["offsets_in", "offset_grid", "offsets_xy_in"],
        ),
        e("offsets-and-xy", with("offsets_xy_in = [[1, 2]]"), &["offsets_in", "offset_grid", "offsets_xy_in"]),
        e(
            "grid-and-xy",
            grid("{ min_in = -6, max_in = 6, step_in = 6 }\noffsets_xy_in = [[1, 2]]"),
            &["offsets_in", "offset_grid", "offsets_xy_in"],
        ),
        e("grid-step-0", grid("{ min_in = -6, max_in = 6, step_in = 0 }"), &["offset_grid.step_in", "0", "positive"]),
        e(
            "grid-step-negative",
            grid("{ min_in = -6, max_in = 6, step_in = -1 }"),
            &["offset_grid.step_in", "-1", "positive"],
        ),
        e(
            "grid-min-above-max",
            grid("{ min_in = 6, max_in = -6, step_in = 1 }"),
            &["offset_grid", "min_in", "max_in", "6"],
        ),
        e("grid-min-nan", grid("{ min_in = nan, max_in = 6, step_in = 1 }"), &["offset_grid", "min_in", "nan"]),
        e("grid-too-many-points", grid("{ min_in = -1000, max_in = 1000, step_in = 1 }"), &["offset_grid", "401"]),
        e("grid-step-missing", grid("{ min_in = -6, max_in = 6 }"), &["offset_grid", "step_in"]),
        e(
            "grid-unknown-key",
            grid("{ min_in = -6, max_in = 6, step_in = 6, stp = 1 }"),
            &["offset_grid.stp", "min_in", "max_in", "step_in"],
        ),
        e(
            "uniform-count-0",
            offsets("offset_uniform = { max_in = 48, count = 0 }"),
            &["offset_uniform.count", "0", "160801"],
        ),
        e(
            "uniform-too-many",
            offsets("offset_uniform = { max_in = 48, count = 10000000 }"),
            &["offset_uniform.count", "10000000"],
        ),
        e(
            "uniform-max-0",
            offsets("offset_uniform = { max_in = 0, count = 5 }"),
            &["offset_uniform.max_in", "0", "positive"],
        ),
        e(
            "uniform-max-nan",
            offsets("offset_uniform = { max_in = nan, count = 5 }"),
            &["offset_uniform.max_in", "nan"],
        ),
        e(
            "uniform-unknown-key",
            offsets("offset_uniform = { max_in = 48, count = 5, seed = 1 }"),
            &["offset_uniform.seed", "max_in", "count"],
        ),
        e(
            "uniform-and-offsets",
            with("offset_uniform = { max_in = 48, count = 5 }"),
            &["offsets_in", "offset_grid", "offsets_xy_in", "offset_uniform"],
        ),
        e(
            "sensitivity-tolerance-negative",
            with("[sensitivity]\ntolerances_in = [0, -1]"),
            &["sensitivity.tolerances_in", "-1", "non-negative"],
        ),
        e(
            "sensitivity-band-nan",
            with("[sensitivity]\ndistance_band_in = nan"),
            &["sensitivity.distance_band_in", "nan", "non-negative"],
        ),
        e(
            "sensitivity-unknown-key",
            with("[sensitivity]\nresidue = true"),
            &["sensitivity.residue", "tolerances_in", "residues", "distance_band_in"],
        ),
        e("xy-nan", xy("[[1, nan]]"), &["offsets_xy_in", "nan", "finite"]),
        e("xy-inf", xy("[[inf, 1]]"), &["offsets_xy_in", "inf", "finite"]),
        e("xy-three-numbers", xy("[[1, 2, 3]]"), &["offsets_xy_in", "3"]),
        e("xy-one-number", xy("[[1]]"), &["offsets_xy_in", "length 2"]),
        // Trials, scans, tolerance, reference trials, criterion, dropouts.
        e("trials-0", trials("trials = 0"), &["trials", "0", "at least 1"]),
        e("trials-negative", trials("trials = -1"), &["trials", "-1"]),
        e("trials-fraction", trials("trials = 1.5"), &["trials", "1.5"]),
        e("trials-missing", trials(""), &["trials"]),
        e("scans-0", with("scans = 0"), &["scans", "0", "1..=1000"]),
        e("scans-1001", with("scans = 1001"), &["scans", "1001", "1..=1000"]),
        e("scans-negative", with("scans = -1"), &["scans", "-1"]),
        e("tolerance-negative", with("tolerance_in = -1"), &["tolerance_in", "-1", "non-negative"]),
        e("tolerance-nan", with("tolerance_in = nan"), &["tolerance_in", "nan", "non-negative"]),
        e("tolerance-inf", with("tolerance_in = inf"), &["tolerance_in", "inf", "non-negative"]),
        e("tolerance-text", with("tolerance_in = \"3\""), &["tolerance_in", "\"3\""]),
        e("reference-trials-negative", with("reference_trials = -1"), &["reference_trials", "-1"]),
        e(
            "reference-trials-with-reference-poses",
            with("reference_trials = 2"),
            &["reference_trials", "reference", "trials"],
        ),
        e("criterion-unknown", with("criterion = \"depth\""), &["criterion", "depth", "range", "height"]),
        e("criterion-number", with("criterion = 3"), &["criterion"]),
        e("dropouts-unknown", with("dropouts = \"ignore\""), &["dropouts", "ignore", "mean-scaled", "plain-sum"]),
        // Terrains.
        e("terrains-empty", with("terrains = []"), &["terrains", "empty"]),
        e("terrains-not-a-list", with("terrains = \"thesis\""), &["terrains", "sequence"]),
        e("terrains-unknown", with("terrains = [\"mountains\"]"), &["terrains", "mountains", "thesis", "fbm"]),
        e(
            "terrains-unknown-option",
            with("terrains = [\"thesis:sise=3\"]"),
            &["terrains", "sise", "size", "single_precision"],
        ),
        e("terrains-bad-option", with("terrains = [\"fbm:octaves=0\"]"), &["fbm", "octaves", "1..=16"]),
        e("terrains-missing-dem", with("terrains = [\"dem:none.asc\"]"), &["none.asc"]),
        e("terrains-too-small", with("terrains = [\"flat:rows=2,cols=2\"]"), &["poses", "flat", "map"]),
        e(
            "terrains-too-small-sampled",
            with("terrains = [\"flat:rows=2,cols=2\"]\nposes = { sample = 2 }"),
            &["margin_in", "flat"],
        ),
        // Poses.
        e("poses-empty", with("poses = []"), &["poses", "empty"]),
        e("poses-unknown-name", with("poses = \"ref\""), &["poses", "ref", "reference", "sample"]),
        e("poses-number", with("poses = 5"), &["poses"]),
        e("poses-mixed-list", with("poses = [[150, -303.125, -120], \"x\"]"), &["poses"]),
        e("poses-two-numbers", with("poses = [[150, -303.125]]"), &["poses", "X,Y,Z"]),
        e("poses-four-numbers", with("poses = [[150, -303.125, -120, 0]]"), &["poses", "X,Y,Z,AZ,EL,ROLL"]),
        e("poses-seven-numbers", with("poses = [[150, -303.125, -120, 0, 0, 0, 0]]"), &["poses", "X,Y,Z,AZ,EL,ROLL"]),
        e("poses-nan", with("poses = [[150, nan, -120]]"), &["poses", "nan", "finite"]),
        e("poses-off-map", with("poses = [[5000, 5000, -120]]"), &["poses", "5000", "map"]),
        e("poses-second-off-map", with("poses = [[150, -303.125, -120], [-900, 10, -120]]"), &["poses", "-900", "map"]),
        e("poses-sample-0", with("poses = { sample = 0 }"), &["poses.sample", "0", "1..=100000"]),
        e("poses-sample-too-many", with("poses = { sample = 100001 }"), &["poses.sample", "100001", "1..=100000"]),
        e("poses-sample-negative", with("poses = { sample = -1 }"), &["poses"]),
        e("poses-sample-unknown-key", with("poses = { sample = 2, sed = 1 }"), &["poses"]),
        e("poses-margin-negative", with("poses = { sample = 2, margin_in = -1 }"), &["poses", "margin_in"]),
        e("poses-z-nan", with("poses = { sample = 2, z_in = nan }"), &["poses", "z_in"]),
        e("poses-margin-too-wide", with("poses = { sample = 2, margin_in = 1000 }"), &["poses.margin_in", "1000"]),
        // The stored map.
        e("map-built-0", with("map = \"built:0\""), &["map", "built:0", "truth", "1..=1000"]),
        e("map-built-1001", with("map = \"built:1001\""), &["map", "built:1001", "truth", "1..=1000"]),
        e("map-built-text", with("map = \"built:x\""), &["map", "built:x", "truth"]),
        e("map-built-empty", with("map = \"built:\""), &["map", "built:", "truth"]),
        e("map-unknown", with("map = \"prestored\""), &["map", "prestored", "truth", "built:N"]),
        e("map-number", with("map = 3"), &["map", "string"]),
        e("map-built-poses-off-map", with("map = \"built:1\"\nposes = [[5000, 5000, -120]]"), &["poses", "5000"]),
        // Estimators.
        e("estimators-empty", estimators("estimators = []"), &["estimators", "empty", "all"]),
        e("estimators-missing", estimators(""), &["estimators"]),
        e("estimators-number", estimators("estimators = 3"), &["estimators"]),
        e(
            "estimators-unknown-word",
            estimators("estimators = \"everything\""),
            &["estimators", "everything", "thesis-grid", "lbfgs"],
        ),
        e(
            "estimators-unknown-single",
            estimators("estimators = \"thesis-grd\""),
            &["estimators", "thesis-grd", "did you mean `thesis-grid`"],
        ),
        e(
            "estimators-unknown-in-list",
            estimators("estimators = [\"nelder-mad\"]"),
            &["estimators", "nelder-mad", "did you mean `nelder-mead`", "thesis-grid"],
        ),
        e(
            "estimators-unknown-kind",
            estimators("estimators = [{ kind = \"gird\" }]"),
            &["estimators", "gird", "did you mean `grid`"],
        ),
        e(
            "estimators-kind-missing",
            estimators("estimators = [{ levels = 3 }]"),
            &["estimators", "kind", "thesis-grid", "lbfgs"],
        ),
        e("estimators-kind-number", estimators("estimators = [{ kind = 3 }]"), &["estimators", "kind"]),
        e("estimators-entry-number", estimators("estimators = [3]"), &["estimators", "3"]),
        e(
            "estimators-param-out-of-range",
            estimators("estimators = [\"grid:levels=0\"]"),
            &["estimators", "grid", "levels", "1..=40"],
        ),
        e(
            "estimators-param-unknown",
            estimators("estimators = [\"grid:speed=3\"]"),
            &["estimators", "speed", "levels", "max_moves", "sigma_scale"],
        ),
        e(
            "estimators-param-no-value",
            estimators("estimators = [\"grid:levels\"]"),
            &["estimators", "levels", "key=value"],
        ),
        e(
            "estimators-param-twice",
            estimators("estimators = [\"grid:levels=2,levels=3\"]"),
            &["estimators", "levels", "twice"],
        ),
        e(
            "estimators-table-out-of-range",
            estimators("estimators = [{ kind = \"grid\", levels = 0 }]"),
            &["estimators", "levels", "1..=40"],
        ),
        e(
            "estimators-table-unknown-param",
            estimators("estimators = [{ kind = \"grid\", speed = 3 }]"),
            &["estimators", "speed", "levels", "max_moves"],
        ),
        e(
            "estimators-table-annealing",
            estimators("estimators = [{ kind = \"simulated-annealing\", cooling = 1 }]"),
            &["estimators", "cooling", "(0, 1)"],
        ),
        e(
            "estimators-duplicate-name",
            estimators("estimators = [\"grid\", \"grid\"]"),
            &["estimators", "grid", "twice", "label"],
        ),
        e(
            "estimators-duplicate-default-label",
            estimators("estimators = [\"grid\", { kind = \"grid\", levels = 6 }]"),
            &["estimators", "grid", "twice", "label"],
        ),
        e(
            "estimators-duplicate-label",
            estimators(
                "estimators = [{ kind = \"grid\", label = \"dup\" }, { kind = \"thesis-grid\", label = \"dup\" }]",
            ),
            &["estimators", "dup", "twice"],
        ),
        // Claims.
        e("claims-not-a-list", with("claims = 3"), &["claims"]),
        e(
            "claims-metric-unknown",
            claims("metric = \"lock-rte\"\nexpect_min = 0.5"),
            &["claims", "lock-rte"].iter().copied().chain(every_metric).collect::<Vec<_>>(),
        ),
        e("claims-metric-missing", claims("expect_min = 0.5"), &["claims", "metric"]),
        e(
            "claims-rate-ratio-without-versus",
            claims("metric = \"rate-ratio\"\nsigma_in = 12\nexpect_min = 0.5"),
            &["claims", "c1", "rate-ratio", "versus_sigma_in"],
        ),
        e(
            "claims-versus-on-a-rate",
            claims("metric = \"lock-rate\"\nversus_sigma_in = 6\nexpect_min = 0.5"),
            &["claims", "c1", "versus_sigma_in", "rate-ratio"],
        ),
        e(
            "claims-metric-mapping-map-rms",
            claims("metric = \"map-rms\"\nexpect_min = 0.5"),
            &["claims", "c1", "map-rms", "mapping", "lock-in"],
        ),
        e(
            "claims-metric-mapping-cell-error",
            claims("metric = \"cell-error\"\nexpect_min = 0.5"),
            &["claims", "c1", "cell-error", "mapping", "lock-in"],
        ),
        e("claims-expect-missing", claims("metric = \"lock-rate\""), &["claims", "c1", "expect_min", "expect_max"]),
        e(
            "claims-expect-swapped",
            claims("metric = \"lock-rate\"\nexpect_min = 0.9\nexpect_max = 0.1"),
            &["claims", "c1", "expect_min", "0.9", "expect_max", "0.1"],
        ),
        e(
            "claims-expect-text",
            claims("metric = \"lock-rate\"\nexpect_min = \"half\""),
            &["claims", "expect_min", "half"],
        ),
        e(
            "claims-scan-above-scans",
            claims("metric = \"lock-rate\"\nexpect_min = 0.5\nscan = 2"),
            &["claims", "c1", "scan 2", "1..=1"],
        ),
        e(
            "claims-scan-0",
            claims("metric = \"lock-rate\"\nexpect_min = 0.5\nscan = 0"),
            &["claims", "c1", "scan 0", "1..=1"],
        ),
        e(
            "claims-estimator-absent",
            claims("metric = \"lock-rate\"\nexpect_min = 0.5\nestimator = \"newton\""),
            &["claims", "c1", "newton", "thesis-grid"],
        ),
        e(
            "claims-cell-in-lockin",
            claims("metric = \"lock-rate\"\nexpect_min = 0.5\ncell = \"beam:61\""),
            &["claims", "c1", "cell", "mapping"],
        ),
        e(
            "claims-radius50-with-xy",
            claims("metric = \"radius50\"\nexpect_min = 0.5\noffset_xy_in = [1, 2]"),
            &["claims", "c1", "radius50", "offset_xy_in"],
        ),
        e(
            "claims-unknown-key",
            claims("metric = \"lock-rate\"\nexpect_min = 0.5\nexpct = 1"),
            &["claims", "expct", "expect_min", "expect_max", "metric"],
        ),
        e(
            "claims-explanation-unknown-field",
            claims("metric = \"lock-rate\"\nexpect_min = 0.5\nexplanation = \"{c1.speed} of it\""),
            &["claims", "c1", "explanation", "speed", "value", "hits"],
        ),
        e(
            "claims-explanation-unclosed",
            claims("metric = \"lock-rate\"\nexpect_min = 0.5\nexplanation = \"{c1.value of it\""),
            &["claims", "c1", "explanation", "closing"],
        ),
        e(
            "claims-explanation-explained",
            claims("metric = \"lock-rate\"\nexpect_min = 0.5\nrole = \"explanation\"\nexplained_by = [\"c2\"]"),
            &["claims", "c1", "explanation claim", "explained_by"],
        ),
        e(
            "claims-explained-by-itself",
            claims("metric = \"lock-rate\"\nexpect_min = 0.5\nexplained_by = [\"c1\"]"),
            &["claims", "c1", "explained_by", "itself"],
        ),
        e(
            "claims-band-unknown",
            claims("metric = \"lock-rate\"\nexpect_min = 0.5\nband = \"diagonal\""),
            &["claims", "diagonal", "norm", "per-axis"],
        ),
        e(
            "claims-poses-unknown",
            claims("metric = \"lock-rate\"\nexpect_min = 0.5\nposes = \"some\""),
            &["claims", "some", "all", "sampled", "reference"],
        ),
        e(
            "claims-role-unknown",
            claims("metric = \"lock-rate\"\nexpect_min = 0.5\nrole = \"hunch\""),
            &["claims", "hunch", "thesis", "explanation"],
        ),
        e(
            "claims-duplicate-ids",
            plus(
                &claims("metric = \"lock-rate\"\nexpect_min = 0.5"),
                &claim("metric = \"stay-rate\"\nexpect_max = 0.5"),
            ),
            &["claims", "c1", "twice"],
        ),
        e(
            "claims-id-space",
            plus(
                TINY,
                "\n[[claims]]\nid = \"a b\"\ntext = \"t\"\nthesis = \"t\"\nmetric = \"lock-rate\"\nexpect_min = 0.5",
            ),
            &["claims", "a b"],
        ),
        e(
            "claims-id-empty",
            plus(
                TINY,
                "\n[[claims]]\nid = \"\"\ntext = \"t\"\nthesis = \"t\"\nmetric = \"lock-rate\"\nexpect_min = 0.5",
            ),
            &["claims", "id"],
        ),
        e(
            "claims-id-missing",
            plus(TINY, "\n[[claims]]\ntext = \"t\"\nthesis = \"t\"\nmetric = \"lock-rate\"\nexpect_min = 0.5"),
            &["claims", "id"],
        ),
    ]
}

fn run_mapping_cases() -> Vec<Case> {
    let e = |name: &str, toml: String, needles: &[&str]| exp("run-mapping", name, toml, needles);
    let scans = |to: &str| edit(WALK, "scans = 1", to);
    let with = |tail: &str| plus(WALK, tail);
    let claims = |body: &str| plus(WALK, &claim(body));
    vec![
        e("scans-0", scans("scans = 0"), &["scans", "0", "1..=10000"]),
        e("scans-10001", scans("scans = 10001"), &["scans", "10001", "1..=10000"]),
        e("scans-negative", scans("scans = -1"), &["scans", "-1"]),
        e("scans-missing", scans(""), &["scans"]),
        e(
            "unknown-key-lockin-only",
            with("sigmas_in = [12]"),
            &["sigmas_in", "terrain", "pose", "cells", "correction"],
        ),
        e("unknown-key-terrains", with("terrains = [\"thesis\"]"), &["terrains", "terrain", "pose"]),
        e("world-unknown-key", with("[world]\npatern = \"erim\""), &["world.patern", "pattern", "ranging"]),
        e("world-pattern-unknown", with("[world]\npattern = \"spiral\""), &["world.pattern", "spiral", "thesis"]),
        e("terrain-unknown", with("terrain = \"mountains\""), &["terrain", "mountains", "thesis"]),
        e("terrain-bad-option", with("terrain = \"ripples:count=0\""), &["ripples", "count", "1..=1000"]),
        e("variance-unknown", with("variance = \"kalman\""), &["variance", "kalman", "listing", "text", "propagated"]),
        e("gate-negative", with("gate = -1"), &["gate", "-1", "non-negative"]),
        e("gate-nan", with("gate = nan"), &["gate", "nan", "non-negative"]),
        e("gate-inf", with("gate = inf"), &["gate", "inf", "non-negative"]),
        e("gate-text", with("gate = \"x\""), &["gate", "\"x\""]),
        e("unmodelled-unknown", with("unmodelled = \"corners\""), &["unmodelled", "corners", "none, walls"]),
        e(
            "unmodelled-unknown-in-list",
            with("unmodelled = [\"none\", \"wall\"]"),
            &["unmodelled", "wall", "none, walls"],
        ),
        e("unmodelled-empty-list", with("unmodelled = []"), &["unmodelled", "[]", "at least one", "none, walls"]),
        e("unmodelled-twice", with("unmodelled = [\"walls\", \"walls\"]"), &["unmodelled", "walls", "twice"]),
        e(
            "unmodelled-number",
            with("unmodelled = 1"),
            &["unmodelled", "a name (none, walls, cells, floor,", "or a list"],
        ),
        e(
            "unmodelled-table",
            with("unmodelled = { walls = true }"),
            &["unmodelled", "a name (none, walls, cells, floor,", "or a list"],
        ),
        e("unmodelled-term-twice", with("unmodelled = \"walls+walls\""), &["unmodelled", "walls+walls", "twice"]),
        e(
            "unmodelled-none-combined",
            with("unmodelled = \"none+floor\""),
            &["unmodelled", "none+floor", "walls+cells+floor"],
        ),
        e("unmodelled-empty-term", with("unmodelled = \"walls+\""), &["unmodelled", "walls+", "valid"]),
        e(
            "unmodelled-unknown-term",
            with("unmodelled = [\"cells+corners\"]"),
            &["unmodelled", "cells+corners", "floor"],
        ),
        e(
            "unmodelled-combination-twice",
            with("unmodelled = [\"floor+walls\", \"walls+floor\"]"),
            &["unmodelled", "twice"],
        ),
        e("unmodelled-list-of-numbers", with("unmodelled = [1]"), &["unmodelled", "string"]),
        e("cells-garbage", with("cells = [\"garbage\"]"), &["cells", "garbage", "ROW:COL"]),
        e("cells-beam-0", with("cells = [\"beam:0\"]"), &["cells", "from 1"]),
        e("cells-not-a-list", with("cells = \"beam:61\""), &["cells", "sequence"]),
        e("step-nan", with("step_in = [nan, 0]"), &["step_in", "finite"]),
        e("step-one-number", with("step_in = [1]"), &["step_in", "length 2"]),
        e("ins-offset-inf", with("ins_offset_in = [inf, 0]"), &["ins_offset_in", "finite"]),
        e("ins-offset-three-numbers", with("ins_offset_in = [1, 2, 3]"), &["ins_offset_in", "3"]),
        e("repeats-0", with("repeats = 0"), &["repeats", "0", "1..=10000"]),
        e("repeats-10001", with("repeats = 10001"), &["repeats", "10001", "1..=10000"]),
        e("pose-two-numbers", with("pose = [150, -303.125]"), &["pose", "X,Y,Z"]),
        e("pose-nan", with("pose = [150, nan, -120]"), &["pose", "nan", "finite"]),
        e("poses-empty", with("poses = []"), &["poses", "empty"]),
        e("poses-sample-0", with("poses = { sample = 0 }"), &["poses.sample", "1..=100000"]),
        e("poses-unknown-name", with("poses = \"everywhere\""), &["poses", "everywhere", "reference"]),
        e(
            "correction-unknown-estimator",
            with("correction = { estimator = \"thesis-grd\", sigma_in = 12 }"),
            &["correction.estimator", "thesis-grd", "did you mean `thesis-grid`"],
        ),
        e(
            "correction-bad-param",
            with("correction = { estimator = \"grid:levels=0\", sigma_in = 12 }"),
            &["correction.estimator", "levels", "1..=40"],
        ),
        e(
            "correction-unknown-param",
            with("correction = { estimator = \"grid:speed=1\", sigma_in = 12 }"),
            &["correction.estimator", "speed", "levels"],
        ),
        e(
            "correction-sigma-0",
            with("correction = { estimator = \"thesis-grid\", sigma_in = 0 }"),
            &["correction.sigma_in", "0", "positive"],
        ),
        e(
            "correction-sigma-nan",
            with("correction = { estimator = \"thesis-grid\", sigma_in = nan }"),
            &["correction.sigma_in", "nan", "positive"],
        ),
        e(
            "correction-sigma-missing",
            with("correction = { estimator = \"thesis-grid\" }"),
            &["correction", "sigma_in"],
        ),
        e(
            "correction-criterion-unknown",
            with("correction = { estimator = \"thesis-grid\", sigma_in = 12, criterion = \"depth\" }"),
            &["correction.criterion", "depth", "range", "height"],
        ),
        e(
            "correction-unknown-key",
            with("correction = { estimator = \"thesis-grid\", sigma_in = 12, sigma = 3 }"),
            &["correction.sigma", "estimator", "sigma_in", "criterion"],
        ),
        e("correction-not-a-table", with("correction = \"thesis-grid\""), &["correction"]),
        e(
            "claims-metric-lockin",
            claims("metric = \"lock-rate\"\nexpect_max = 3"),
            &["claims", "c1", "lock-rate", "lock-in", "mapping"],
        ),
        e(
            "claims-metric-radius50",
            claims("metric = \"radius50\"\nexpect_max = 3"),
            &["claims", "c1", "radius50", "lock-in", "mapping"],
        ),
        e(
            "claims-cell-missing",
            claims("metric = \"cell-error\"\nexpect_max = 3"),
            &["claims", "c1", "cell-error", "cell"],
        ),
        e(
            "claims-cell-not-tracked",
            claims("metric = \"cell-error\"\ncell = \"beam:62\"\nexpect_max = 3"),
            &["claims", "c1", "beam:62", "beam:61", "beam:204", "beam:336"],
        ),
        e(
            "claims-cell-garbage",
            claims("metric = \"cell-abs-error\"\ncell = \"garbage\"\nexpect_max = 3"),
            &["claims", "c1", "garbage", "ROW:COL"],
        ),
        e(
            "claims-cell-on-map-metric",
            claims("metric = \"map-rms\"\ncell = \"beam:61\"\nexpect_max = 3"),
            &["claims", "c1", "cell", "cell-error", "cell-abs-error"],
        ),
        e(
            "claims-estimator-selector",
            claims("metric = \"map-rms\"\nestimator = \"thesis-grid\"\nexpect_max = 3"),
            &["claims", "c1", "estimator", "mapping"],
        ),
        e(
            "claims-sigma-selector",
            claims("metric = \"map-rms\"\nsigma_in = 12\nexpect_max = 3"),
            &["claims", "c1", "sigma_in", "mapping"],
        ),
        e(
            "claims-offset-selector",
            claims("metric = \"map-bias\"\noffset_xy_in = [1, 2]\nexpect_max = 3"),
            &["claims", "c1", "offset_xy_in", "mapping"],
        ),
        e(
            "claims-scan-above-scans",
            claims("metric = \"map-rms\"\nexpect_max = 3\nscan = 2"),
            &["claims", "c1", "scan 2", "1..=1"],
        ),
        e("claims-expect-missing", claims("metric = \"map-rms\""), &["claims", "c1", "expect_min", "expect_max"]),
        e(
            "claims-expect-swapped",
            claims("metric = \"map-rms\"\nexpect_min = 3\nexpect_max = 1"),
            &["claims", "c1", "expect_min", "3", "expect_max", "1"],
        ),
        e(
            "claims-duplicate-ids",
            plus(&claims("metric = \"map-rms\"\nexpect_max = 3"), &claim("metric = \"raw-sd\"\nexpect_max = 3")),
            &["claims", "c1", "twice"],
        ),
    ]
}

fn run_command_line_cases() -> Vec<Case> {
    let r = |name: &str, args: &[&str], needles: &[&str]| {
        let mut a = vec!["run"];
        a.extend_from_slice(args);
        case(&format!("run-cli/{name}"), &a, needles)
    };
    let alpha = "kind = \"lock-in\"\nname = \"alpha\"\nsuite = \"s\"\nsigmas_in = [12]\noffsets_in = [6]\ntrials = 1\nestimators = [\"grid\"]\n";
    let beta = TINY.replace("tiny", "beta");
    vec![
        r("same-name-twice", &["a.toml", "b.toml", "--out", "out"], &["b.toml", "tiny", "name"])
            .file("a.toml", TINY)
            .file("b.toml", TINY.replace("trials = 1", "trials = 2")),
        r("same-suite-and-name", &["a.toml", "b.toml", "--out", "out"], &["b.toml", "alpha", "name"])
            .file("a.toml", alpha)
            .file("b.toml", alpha.replace("\"grid\"", "\"newton\"")),
        r("same-file-twice", &["a.toml", "a.toml", "--out", "out"], &["a.toml", "tiny", "name"]).file("a.toml", TINY),
        r("missing-file", &["nope.toml", "--out", "out"], &["nope.toml"]),
        r("missing-second-file", &["a.toml", "nope.toml", "--out", "out"], &["nope.toml"]).file("a.toml", TINY),
        r("directory-as-file", &["d.toml", "--out", "out"], &["d.toml"]).file("d.toml/keep", ""),
        r("second-file-invalid", &["a.toml", "b.toml", "--out", "out"], &["b.toml", "trials", "at least 1"])
            .file("a.toml", TINY)
            .file("b.toml", beta.replace("trials = 1", "trials = 0")),
        r("second-file-pose-off-map", &["a.toml", "b.toml", "--out", "out"], &["b.toml", "poses", "5000"])
            .file("a.toml", TINY)
            .file("b.toml", plus(&beta, "poses = [[5000, 5000, -120]]")),
        r("threads-0", &["a.toml", "--threads", "0", "--out", "out"], &["--threads", "0", "at least 1"])
            .file("a.toml", TINY),
        r("threads-0-default-suite", &["--threads", "0", "--out", "out"], &["--threads", "0", "at least 1"]),
        r("threads-0-quick", &["--quick", "--threads", "0", "--out", "out"], &["--threads", "0", "at least 1"]),
        r("threads-negative", &["a.toml", "--threads=-1", "--out", "out"], &["--threads", "-1"]).file("a.toml", TINY),
        r("threads-text", &["a.toml", "--threads", "x", "--out", "out"], &["--threads", "x"]).file("a.toml", TINY),
        r("shard-0-of-2", &["a.toml", "--shard", "0/2", "--out", "out"], &["--shard", "0/2", "K/N"])
            .file("a.toml", TINY),
        r("shard-3-of-2", &["a.toml", "--shard", "3/2", "--out", "out"], &["--shard", "3/2", "K/N"])
            .file("a.toml", TINY),
        r("shard-1-of-0", &["a.toml", "--shard", "1/0", "--out", "out"], &["--shard", "1/0", "K/N"])
            .file("a.toml", TINY),
        r("shard-text", &["a.toml", "--shard", "x/y", "--out", "out"], &["--shard", "x/y", "K/N"]).file("a.toml", TINY),
        r("shard-no-slash", &["a.toml", "--shard", "1", "--out", "out"], &["--shard", "K/N"]).file("a.toml", TINY),
        r("shard-three-parts", &["a.toml", "--shard", "1/2/3", "--out", "out"], &["--shard", "1/2/3", "K/N"])
            .file("a.toml", TINY),
        r("shard-empty", &["a.toml", "--shard", "", "--out", "out"], &["--shard", "K/N"]).file("a.toml", TINY),
        r("shard-negative", &["a.toml", "--shard=-1/2", "--out", "out"], &["--shard", "-1/2", "K/N"])
            .file("a.toml", TINY),
        r(
            "out-not-a-results-dir",
            &["a.toml", "--out", "out"],
            &["tiny", "not a driftlock results directory", "--force"],
        )
        .file("a.toml", TINY)
        .file("out/tiny/notes.txt", "mine"),
        r(
            "out-not-a-results-dir-resume",
            &["a.toml", "--out", "out", "--resume"],
            &["tiny", "not a driftlock results directory", "--force"],
        )
        .file("a.toml", TINY)
        .file("out/tiny/notes.txt", "mine"),
        r("out-is-a-file", &["a.toml", "--out", "out"], &["out", "tiny"]).file("a.toml", TINY).file("out", "a file"),
        r("out-holds-another-experiment", &["a.toml", "--out", "out"], &["tiny", "different experiment", "--force"])
            .file("a.toml", TINY)
            .copy(Fixture::Whole, "out/tiny"),
        r("out-no-value", &["a.toml", "--out"], &["--out"]).file("a.toml", TINY),
        r("unknown-flag", &["a.toml", "--out", "out", "--bogus"], &["--bogus"]).file("a.toml", TINY),
    ]
}

/// `dir/s2/trials.csv` cut to its header (a shard cut short).
fn cut_s2_trials(dir: &Path) {
    let p = dir.join("s2/trials.csv");
    let text = std::fs::read_to_string(&p).unwrap();
    let kept: Vec<&str> = text.lines().take(1).collect();
    std::fs::write(&p, kept.join("\n") + "\n").unwrap();
}

fn remove_whole_manifest(dir: &Path) {
    std::fs::remove_file(dir.join("out/tiny/manifest.json")).unwrap();
}

/// Inputs that broke the contract before the reliability work, kept here
/// so that they stay fixed: the old known violations, and the reproducers
/// that fuzzing and kill testing found (resource limits, non-finite
/// inputs, incomplete merges, resume edges, the `slurm` command).
fn fixed_cases() -> Vec<Case> {
    let good_dem = format!("{DEM_HEAD}1 2 3\n4 5 6\n");
    let sub = |base: &str, from: &str, to: &str| edit(base, from, to);
    let two = TINY.replace("trials = 1", "trials = 2");
    let shards = |c: Case| c.copy(Fixture::Shard1, "s1").copy(Fixture::Shard2, "s2");
    let offsets_million = format!("offsets_in = [{}]", vec!["1"; 1_000_000].join(","));
    vec![
        // Once panics and aborts.
        case("fixed/thesis-cell-0", &["terrain", "--terrain", "thesis:cell_in=0"], &["thesis", "cell_in"]),
        case("fixed/thesis-cell-nan", &["scan", "--terrain", "thesis:cell_in=nan"], &["thesis", "cell_in"]),
        exp("fixed", "thesis-cell-negative", plus(TINY, "terrains = [\"thesis:cell_in=-1\"]"), &["cell_in"]),
        case("fixed/thesis-size-huge", &["terrain", "--terrain", "thesis:size=100000"], &["thesis", "size"]),
        // A DEM header demanding terabytes (item 2).
        dem(
            "huge-header",
            "ncols 1000000\nnrows 1000000\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 3\n",
            &["ncols", "1000000", "limit", "67108864"],
        ),
        // Estimator parameters of the wrong type.
        est_param("param-type-text", "grid:levels=abc", &["grid", "levels", "abc"]),
        est_param("param-type-negative", "grid:levels=-1", &["grid", "levels", "-1"]),
        est_param(
            "param-type-variant",
            "lbfgs:line_search=foo",
            &["line_search", "foo", "more-thuente", "hager-zhang"],
        ),
        exp(
            "fixed",
            "estimators-param-type",
            sub(TINY, "[\"thesis-grid\"]", "[{ kind = \"grid\", levels = -1 }]"),
            &["levels", "-1"],
        ),
        exp(
            "fixed",
            "correction-param-type",
            plus(WALK, "correction = { estimator = \"grid:levels=abc\", sigma_in = 12 }"),
            &["levels", "abc"],
        ),
        // Once accepted.
        case(
            "fixed/dem-unknown-option",
            &["terrain", "--terrain", "dem:good.asc,scale=2"],
            &["scale", "cell_in", "vertical_scale"],
        )
        .file("good.asc", &good_dem),
        case("fixed/terrain-kind-option", &["terrain", "--terrain", "plane:kind=flat"], &["kind"]),
        case("fixed/terrain-option-twice", &["terrain", "--terrain", "flat:rows=2,rows=3"], &["rows"]),
        exp(
            "fixed",
            "estimators-label-number",
            sub(TINY, "[\"thesis-grid\"]", "[{ kind = \"grid\", label = 5 }]"),
            &["label", "5", "string"],
        ),
        // Mapping experiments checked before any output (item 7).
        exp("fixed", "mapping-cell-beam-9999", plus(WALK, "cells = [\"beam:9999\"]"), &["9999", "1..=385"]),
        exp("fixed", "mapping-cell-off-terrain", plus(WALK, "cells = [\"999:5\"]"), &["999:5", "128 x 128"]),
        exp("fixed", "mapping-pose-off-map", plus(WALK, "pose = [5000, 5000, -120]"), &["pose", "5000"]),
        exp("fixed", "mapping-poses-off-map", plus(WALK, "poses = [[5000, 5000, -120]]"), &["poses", "5000"]),
        // Non-finite results from finite inputs: refused before running (item 10).
        case("fixed/plane-slope-overflow", &["terrain", "--terrain", "plane:slope_y=8.9e307"], &["plane", "limit"]),
        case(
            "fixed/fbm-period-subnormal",
            &["terrain", "--terrain", "fbm:base_period_in=1e-320"],
            &["fbm", "base_period_in"],
        ),
        dem("cells-1e308", format!("{DEM_HEAD}1e308 1e308 1e308\n1 2 3\n"), &["limit"]),
        case(
            "fixed/dem-vertical-scale-1e300",
            &["terrain", "--terrain", "dem:good.asc,vertical_scale=1e300"],
            &["good.asc", "limit"],
        )
        .file("good.asc", &good_dem),
        exp(
            "fixed",
            "lockin-plane-overflow",
            plus(TINY, "terrains = [\"plane:slope_y=8.9e307\"]"),
            &["plane", "limit"],
        ),
        exp(
            "fixed",
            "mapping-ins-offset-off-map",
            plus(WALK, "ins_offset_in = [1000, 0]"),
            &["no measurement", "INS offset (1000, 0)"],
        ),
        exp("fixed", "mapping-pose-z-1e307", plus(WALK, "pose = [150, -303.125, 1e307]"), &["pose", "Z", "10000000"]),
        exp("fixed", "mapping-pose-z-1.7e308", plus(WALK, "pose = [150, -303.125, 1.7e308]"), &["pose", "Z"]),
        map("ins-offset-off-map", &["--scans", "2", "--ins-offset", "1e6,-1"], &["no measurement", "map"]),
        map("ins-offset-1000", &["--scans", "2", "--ins-offset", "1000,0"], &["no measurement", "INS offset"]),
        map("ins-offset-huge", &["--scans", "2", "--ins-offset", "1e300,0"], &["--ins-offset", "1e300", "1e7"]),
        // Huge lengths: the line chart's axis hang (item 3), the grid's integer step (item 4).
        exp(
            "fixed",
            "offsets-1.7e308",
            sub(TINY, "offsets_in = [6]", "offsets_in = [1.7e308]"),
            &["offsets_in", "1.7e308", "1e7"],
        ),
        exp(
            "fixed",
            "offsets-xy-huge",
            sub(TINY, "offsets_in = [6]", "offsets_xy_in = [[1e300, 0]]"),
            &["offsets_xy_in", "1e300"],
        ),
        exp("fixed", "sigmas-1e19", sub(TINY, "sigmas_in = [12]", "sigmas_in = [1e19]"), &["sigmas_in", "1e19", "1e7"]),
        exp(
            "fixed",
            "correction-sigma-1.7e308",
            plus(WALK, "correction = { estimator = \"thesis-grid\", sigma_in = 1.7e308 }"),
            &["correction.sigma_in", "1e7"],
        ),
        case(
            "fixed/estimate-sigma-1e19",
            &["estimate", "--estimator", "thesis-grid", "--sigma", "1e19", "--offset", "3,3"],
            &["--sigma", "1e19", "1e7"],
        ),
        case(
            "fixed/estimate-offset-huge",
            &["estimate", "--estimator", "thesis-grid", "--sigma", "12", "--offset", "1e300,0"],
            &["--offset", "1e300"],
        ),
        // The exhaustive window's refine grid at a large sigma (item 5).
        case(
            "fixed/exhaustive-sigma-1e6",
            &[
                "estimate",
                "--estimator",
                "exhaustive",
                "--sigma",
                "1e6",
                "--terrain",
                "flat",
                "--noise",
                "none",
                "--offset",
                "3,3",
            ],
            &["exhaustive", "refine_in", "max_points", "250000"],
        ),
        case(
            "fixed/branch-and-bound-sigma-1e6",
            &["estimate", "--estimator", "branch-and-bound", "--sigma", "1e6", "--offset", "3,3"],
            &["branch-and-bound", "refine_in", "max_points"],
        ),
        est_param("exhaustive-refine-tiny", "exhaustive:refine_in=0.0001", &["exhaustive", "refine_in", "max_points"]),
        exp(
            "fixed",
            "lockin-exhaustive-sigma-1e6",
            sub(&sub(TINY, "sigmas_in = [12]", "sigmas_in = [1e6]"), "\"thesis-grid\"", "\"exhaustive\""),
            &["exhaustive", "max_points"],
        ),
        // Counts without an upper bound (item 6).
        map("scans-1e9", &["--scans", "1000000000"], &["--scans", "1000000000", "10000"]),
        exp(
            "fixed",
            "trials-1e12",
            sub(TINY, "trials = 1", "trials = 1000000000000"),
            &["1000000000000", "trials", "limit of 1000000"],
        ),
        exp("fixed", "trials-1e8", sub(TINY, "trials = 1", "trials = 100000000"), &["100000000", "limit of 1000000"]),
        exp(
            "fixed",
            "offsets-in-million-values",
            sub(TINY, "offsets_in = [6]", &offsets_million),
            &["offsets_in", "1000000", "limit of 10000"],
        ),
        exp("fixed", "estimators-rows", sub(TINY, "trials = 1", "trials = 1000000"), &["rows", "limit of 10000000"])
            .tap_file(|t| {
                *t = t.replace(
                    "[\"thesis-grid\"]",
                    &format!(
                        "[{}]",
                        (0..11)
                            .map(|i| format!("{{ kind = \"grid\", label = \"g{i}\" }}"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                )
            }),
        exp(
            "fixed",
            "mapping-runs-1e9",
            plus(WALK, "poses = { sample = 100000 }\nrepeats = 10000"),
            &["limit of 1000000"],
        ),
        case(
            "fixed/run-threads-100000",
            &["run", "a.toml", "--threads", "100000", "--out", "out"],
            &["--threads", "100000", "4096"],
        )
        .file("a.toml", TINY),
        case(
            "fixed/run-shard-slurm-outside-slurm",
            &["run", "a.toml", "--shard", "slurm", "--out", "out"],
            &["--shard slurm", "SLURM_ARRAY_TASK_ID"],
        )
        .file("a.toml", TINY),
        // --max-range overflowing the march (item 11).
        case(
            "fixed/scan-max-range-1e19",
            &["scan", "--max-range", "1e19", "--ranging", "march"],
            &["--max-range", "1e19"],
        ),
        // Merges of incomplete or mismatched shard sets (item 8).
        shards(case(
            "fixed/merge-missing-trials",
            &["merge", "s1", "s2", "--out", "merged"],
            &["s2", "trials.csv", "missing"],
        ))
        .prepare("s2/trials.csv removed", |d| std::fs::remove_file(d.join("s2/trials.csv")).unwrap()),
        shards(case(
            "fixed/merge-cut-short",
            &["merge", "s1", "s2", "--out", "merged"],
            &["s2/trials.csv", "1 of its 1", "--resume"],
        ))
        .prepare("s2/trials.csv cut to its header", cut_s2_trials),
        case("fixed/merge-one-shard-of-two", &["merge", "s1", "--out", "merged"], &["s1", "shard 2/2", "missing"])
            .copy(Fixture::Shard1, "s1"),
        case(
            "fixed/merge-mismatched-splits",
            &["merge", "s1", "s23", "--out", "merged"],
            &["s23", "2/3", "s1", "--shard K/N"],
        )
        .copy(Fixture::Shard1, "s1")
        .copy(Fixture::Shard2of3, "s23"),
        shards(case("fixed/merge-into-foreign-dir", &["merge", "s1", "s2", "--out", "merged"], &["merged", "--force"]))
            .file("merged/notes.txt", "mine"),
        // Resume edges (item 9).
        case(
            "fixed/resume-another-shard",
            &["run", "tiny.toml", "--shard", "2/2", "--resume", "--out", "out"],
            &["shard 1/2", "2/2", "--shard"],
        )
        .file("tiny.toml", &two)
        .copy(Fixture::Shard1, "out/tiny"),
        case(
            "fixed/resume-without-manifest",
            &["run", "tiny.toml", "--resume", "--out", "out"],
            &["manifest.json", "--resume --force"],
        )
        .file("tiny.toml", &two)
        .copy(Fixture::Whole, "out/tiny")
        .prepare("out/tiny/manifest.json removed", remove_whole_manifest),
        // `driftlock slurm`: checked before any script is written.
        case("fixed/slurm-tasks-0", &["slurm", "a.toml", "--tasks", "0"], &["--tasks", "1..=10000"])
            .file("a.toml", TINY),
        case("fixed/slurm-tasks-huge", &["slurm", "a.toml", "--tasks", "10001"], &["--tasks", "10001"])
            .file("a.toml", TINY),
        case(
            "fixed/slurm-partition-newline",
            &["slurm", "a.toml", "--tasks", "2", "--partition", "a\n#SBATCH --x"],
            &["--partition"],
        )
        .file("a.toml", TINY),
        case(
            "fixed/slurm-time-shell",
            &["slurm", "a.toml", "--tasks", "2", "--time", "$(reboot)"],
            &["--time", "$(reboot)"],
        )
        .file("a.toml", TINY),
        case(
            "fixed/slurm-cpus-0",
            &["slurm", "a.toml", "--tasks", "2", "--cpus-per-task", "0"],
            &["--cpus-per-task", "0"],
        )
        .file("a.toml", TINY),
        case(
            "fixed/slurm-bad-experiment",
            &["slurm", "bad.toml", "--tasks", "2"],
            &["bad.toml", "trials", "at least 1"],
        )
        .file("bad.toml", TINY.replace("trials = 1", "trials = 0")),
        case("fixed/slurm-pose-off-map", &["slurm", "bad.toml", "--tasks", "2"], &["bad.toml", "poses", "5000"])
            .file("bad.toml", plus(TINY, "poses = [[5000, 5000, -120]]")),
        case("fixed/slurm-no-experiment", &["slurm", "--tasks", "2"], &["required"]),
        case("fixed/slurm-no-tasks", &["slurm", "a.toml"], &["--tasks"]).file("a.toml", TINY),
    ]
}

fn unfinish_s2(dir: &Path) {
    let p = dir.join("s2/manifest.json");
    let mut m: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
    assert_eq!(m["status"], "finished", "the fixture manifest is not finished: {m}");
    m["status"] = serde_json::Value::String("running".into());
    std::fs::write(&p, serde_json::to_string_pretty(&m).unwrap()).unwrap();
}

fn remove_s1_trials(dir: &Path) {
    std::fs::remove_file(dir.join("s1/trials.csv")).unwrap();
}

fn remove_m_summary(dir: &Path) {
    std::fs::remove_file(dir.join("m/summary.json")).unwrap();
}

fn remove_m_cells(dir: &Path) {
    std::fs::remove_file(dir.join("m/cells.csv")).unwrap();
}

fn results_cases() -> Vec<Case> {
    let shards = |c: Case| c.copy(Fixture::Shard1, "s1").copy(Fixture::Shard2, "s2");
    vec![
        shards(case("merge/missing-dir", &["merge", "s1", "nodir", "--out", "merged"], &["nodir", "manifest.json"])),
        case("merge/only-missing-dir", &["merge", "nodir", "--out", "merged"], &["nodir", "manifest.json"]),
        shards(case(
            "merge/dir-without-manifest",
            &["merge", "s1", "emptydir", "--out", "merged"],
            &["emptydir", "manifest.json"],
        ))
        .file("emptydir/notes.txt", "mine"),
        shards(case(
            "merge/different-experiments",
            &["merge", "s1", "o2", "--out", "merged"],
            &["s1", "o2", "tiny", "other"],
        ))
        .copy(Fixture::OtherShard2, "o2"),
        shards(case(
            "merge/same-shard-twice",
            &["merge", "s1", "s1", "--out", "merged"],
            &["s1", "more than one shard"],
        )),
        shards(case(
            "merge/shard-and-whole",
            &["merge", "s1", "whole", "--out", "merged"],
            &["whole", "more than one shard"],
        ))
        .copy(Fixture::Whole, "whole"),
        shards(case("merge/unfinished-shard", &["merge", "s1", "s2", "--out", "merged"], &["s2", "not finished"]))
            .prepare("s2/manifest.json: `status` set back to running", unfinish_s2),
        shards(case("merge/corrupt-manifest", &["merge", "s1", "s2", "--out", "merged"], &["s2", "manifest.json"]))
            .file("s2/manifest.json", "{"),
        shards(case("merge/foreign-trials-csv", &["merge", "s1", "s2", "--out", "merged"], &["s2", "trials.csv"]))
            .file("s2/trials.csv", "garbage,,\n"),
        shards(case(
            "merge/out-holds-another-result",
            &["merge", "s1", "s2", "--out", "merged"],
            &["merged", "--force"],
        ))
        .copy(Fixture::OtherShard2, "merged"),
        shards(case("merge/no-out", &["merge", "s1", "s2"], &["required"])),
        shards(case("merge/no-dirs", &["merge", "--out", "merged"], &["required"])),
        shards(case("merge/unknown-flag", &["merge", "s1", "s2", "--out", "merged", "--foo"], &["--foo"])),
        case("plot/missing-dir", &["plot", "nodir"], &["nodir"]),
        case("plot/file", &["plot", "f.txt"], &["f.txt"]).file("f.txt", "mine"),
        case("plot/not-a-results-dir", &["plot", "notres"], &["notres", "manifest.json"])
            .file("notres/notes.txt", "mine"),
        case("plot/no-dir", &["plot"], &["required"]),
        case("plot/lockin-without-trials", &["plot", "s1"], &["s1", "trials.csv"])
            .copy(Fixture::Shard1, "s1")
            .prepare("s1/trials.csv removed", remove_s1_trials),
        case("plot/corrupt-manifest", &["plot", "s1"], &["s1", "manifest.json"])
            .copy(Fixture::Shard1, "s1")
            .file("s1/manifest.json", "{"),
        case("plot/foreign-trials-csv", &["plot", "s1"], &["s1", "trials.csv"])
            .copy(Fixture::Shard1, "s1")
            .file("s1/trials.csv", "garbage\n"),
        case("plot/mapping-without-summary", &["plot", "m"], &["summary.json"])
            .copy(Fixture::Walk, "m")
            .prepare("m/summary.json removed", remove_m_summary),
        case("plot/mapping-without-cells", &["plot", "m"], &["cells.csv"])
            .copy(Fixture::Walk, "m")
            .prepare("m/cells.csv removed", remove_m_cells),
        case("plot/suite-with-corrupt-manifest", &["plot", "suite"], &["manifest.json"])
            .file("suite/x/manifest.json", "{"),
        case("list/unknown", &["list", "colours"], &["colours", "estimators", "terrains", "patterns", "experiments"]),
        case("list/nothing", &["list"], &["required"]),
        case("list/two-things", &["list", "estimators", "extra"], &["extra"]),
    ]
}

fn clap_cases() -> Vec<Case> {
    vec![
        case("cli/unknown-subcommand", &["frobnicate"], &["frobnicate"]),
        case("cli/help-unknown-subcommand", &["help", "frobnicate"], &["frobnicate"]),
        case("cli/unknown-long-flag", &["--bogus"], &["--bogus"]),
        case("cli/unknown-short-flag", &["-x"], &["-x"]),
        case("cli/terrain-unknown-flag", &["terrain", "--bogus"], &["--bogus"]),
        case("cli/terrain-flag-twice", &["terrain", "--terrain", "thesis", "--terrain", "flat"], &["--terrain"]),
        case("cli/scan-unknown-flag", &["scan", "--posse", "1,2,3"], &["--posse"]),
        case("cli/scan-stray-argument", &["scan", "extra"], &["extra"]),
    ]
}

/// Every case, in table order.
fn all_cases() -> Vec<Case> {
    [
        terrain_cases(),
        scan_cases(),
        estimate_cases(),
        map_cases(),
        run_lockin_cases(),
        run_mapping_cases(),
        run_command_line_cases(),
        results_cases(),
        clap_cases(),
        fixed_cases(),
    ]
    .into_iter()
    .flatten()
    .collect()
}

/// What a run of the binary did.
struct Outcome {
    code: Option<i32>,
    timed_out: bool,
    stdout: Vec<u8>,
    stderr: String,
}

/// Runs `driftlock args` in `cwd`, killing it after [`TIMEOUT`].
fn execute(cwd: &Path, args: &[String]) -> Outcome {
    let argv: Vec<&str> = args.iter().map(String::as_str).collect();
    let mut child = command(cwd, &argv)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("driftlock starts");
    let drain = |mut r: Box<dyn Read + Send>| {
        std::thread::spawn(move || {
            let mut buf = Vec::new();
            let _ = r.read_to_end(&mut buf);
            buf
        })
    };
    let out = drain(Box::new(child.stdout.take().expect("stdout")));
    let err = drain(Box::new(child.stderr.take().expect("stderr")));
    let started = Instant::now();
    let (code, timed_out) = loop {
        if let Some(status) = child.try_wait().expect("wait for driftlock") {
            break (status.code(), false);
        }
        if started.elapsed() > TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            break (None, true);
        }
        std::thread::sleep(Duration::from_millis(2));
    };
    Outcome {
        code,
        timed_out,
        stdout: out.join().expect("stdout reader"),
        stderr: String::from_utf8_lossy(&err.join().expect("stderr reader")).into_owned(),
    }
}

/// Every file (with its bytes) and directory (`None`) under `root`.
fn snapshot(root: &Path) -> BTreeMap<String, Option<Vec<u8>>> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<String, Option<Vec<u8>>>) {
        for entry in std::fs::read_dir(dir).expect("read dir") {
            let path = entry.expect("dir entry").path();
            let rel = path.strip_prefix(root).expect("under root").display().to_string();
            if path.is_dir() {
                out.insert(rel, None);
                walk(root, &path, out);
            } else {
                out.insert(rel, Some(std::fs::read(&path).expect("read file")));
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(root, root, &mut out);
    out
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).expect("create dir");
    for entry in std::fs::read_dir(from).expect("read fixture") {
        let entry = entry.expect("dir entry");
        let (src, dst) = (entry.path(), to.join(entry.file_name()));
        if src.is_dir() {
            copy_dir(&src, &dst);
        } else {
            std::fs::copy(&src, &dst).expect("copy fixture file");
        }
    }
}

/// Lays out the case's inputs in a fresh directory.
fn set_up(case: &Case, fixtures: Option<&Fixtures>) -> tempfile::TempDir {
    let tmp = tempfile::tempdir().expect("temp dir");
    for (fixture, dest) in &case.copies {
        copy_dir(&fixtures.expect("fixtures built").path(*fixture), &tmp.path().join(dest));
    }
    for (path, bytes) in &case.files {
        let p = tmp.path().join(path);
        std::fs::create_dir_all(p.parent().expect("parent")).expect("create dir");
        std::fs::write(&p, bytes).expect("write input");
    }
    if let Some((_, f)) = case.prepare {
        f(tmp.path());
    }
    tmp
}

/// Runs one case; returns what happened and every way it breaks the contract.
fn run_case(case: &Case, fixtures: Option<&Fixtures>) -> (Outcome, Vec<String>) {
    let tmp = set_up(case, fixtures);
    let before = snapshot(tmp.path());
    let o = execute(tmp.path(), &case.args);
    let after = snapshot(tmp.path());
    let mut problems = Vec::new();
    if o.timed_out {
        problems.push(format!("still running after {TIMEOUT:?} (killed)"));
    } else if o.code != Some(2) {
        let code = o.code.map_or("none (killed by a signal)".to_string(), |c| c.to_string());
        problems.push(format!("exit code {code}, want 2"));
    }
    let lines: Vec<&str> = o.stderr.lines().collect();
    if lines.len() != 1 {
        problems.push(format!("{} stderr lines, want 1", lines.len()));
    }
    let first = lines.first().copied().unwrap_or("");
    if !first.starts_with(PREFIX) {
        problems.push(format!("the first stderr line does not start with `{PREFIX}`"));
    }
    let lower = first.to_lowercase();
    for n in &case.needles {
        if !lower.contains(&n.to_lowercase()) {
            problems.push(format!("`{n}` not in the error line"));
        }
    }
    if !o.stdout.is_empty() {
        problems.push(format!("{} bytes on stdout, want none", o.stdout.len()));
    }
    for (path, v) in &after {
        match before.get(path) {
            None => problems.push(format!("created {path}")),
            Some(b) if b != v => problems.push(format!("changed {path}")),
            _ => {}
        }
    }
    for path in before.keys().filter(|p| !after.contains_key(*p)) {
        problems.push(format!("removed {path}"));
    }
    (o, problems)
}

/// The command as a shell line.
fn shell(args: &[String]) -> String {
    let quote = |a: &String| {
        if !a.is_empty() && a.chars().all(|c| c.is_ascii_alphanumeric() || "-_./:=,+@%^".contains(c)) {
            a.clone()
        } else {
            format!("'{}'", a.replace('\'', r"'\''"))
        }
    };
    std::iter::once("driftlock".to_string()).chain(args.iter().map(quote)).collect::<Vec<_>>().join(" ")
}

/// The first lines of `stderr`, indented (a panic's backtrace is long).
fn excerpt(stderr: &str) -> String {
    let lines: Vec<&str> = stderr.trim_end().lines().collect();
    let mut out = lines.iter().take(6).copied().collect::<Vec<_>>().join("\n              ");
    if lines.len() > 6 {
        out += &format!("\n              ... ({} more lines)", lines.len() - 6);
    }
    out
}

/// Runs every case of a group and fails listing each one that breaks the contract.
fn check_all(cases: Vec<Case>) {
    let fixtures = cases.iter().any(|c| !c.copies.is_empty()).then(Fixtures::build);
    let mut failures = Vec::new();
    for c in &cases {
        let (o, problems) = run_case(c, fixtures.as_ref());
        if !problems.is_empty() {
            failures.push(format!(
                "{}: {}\n      {}\n      stderr: {}",
                c.name,
                shell(&c.args),
                problems.join("\n      "),
                excerpt(&o.stderr)
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} bad inputs break the contract:\n\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n\n")
    );
}

#[test]
fn terrain_rejects_bad_input() {
    check_all(terrain_cases());
}

#[test]
fn scan_rejects_bad_input() {
    check_all(scan_cases());
}

#[test]
fn estimate_rejects_bad_input() {
    check_all(estimate_cases());
}

#[test]
fn map_rejects_bad_input() {
    check_all(map_cases());
}

#[test]
fn run_rejects_bad_lockin_experiments() {
    check_all(run_lockin_cases());
}

#[test]
fn run_rejects_bad_mapping_experiments() {
    check_all(run_mapping_cases());
}

#[test]
fn run_rejects_bad_command_lines() {
    check_all(run_command_line_cases());
}

#[test]
fn merge_plot_and_list_reject_bad_input() {
    check_all(results_cases());
}

#[test]
fn clap_errors_are_one_line_too() {
    check_all(clap_cases());
}

#[test]
fn once_broken_inputs_stay_fixed() {
    check_all(fixed_cases());
}

/// The table is broad, its names unique and no two cases the same input.
#[test]
fn the_table_is_broad_and_distinct() {
    let cases = all_cases();
    assert!(cases.len() >= 120, "only {} cases", cases.len());
    let mut names = BTreeSet::new();
    let mut inputs = BTreeSet::new();
    for c in &cases {
        assert!(names.insert(c.name.clone()), "case name {} used twice", c.name);
        let copies: Vec<String> = c.copies.iter().map(|(f, d)| format!("{f:?}>{d}")).collect();
        let key = (c.args.clone(), c.files.clone(), copies, c.prepare.map(|(what, _)| what));
        assert!(inputs.insert(key), "case {} repeats another case's input", c.name);
        assert!(!c.needles.is_empty(), "case {} has no needle", c.name);
    }
}

/// The inputs the cases spoil are good as given, so each case fails
/// because of its one change.
#[test]
fn the_unspoilt_inputs_are_accepted() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    write(d, "tiny.toml", TINY);
    write(d, "walk.toml", WALK);
    write(d, "good.asc", &format!("{DEM_HEAD}1 2 3\n4 5 6\n"));
    ok(d, &["run", "tiny.toml", "walk.toml", "--out", "out"]);
    ok(d, &["terrain", "--terrain", "dem:good.asc,cell_in=6"]);
    ok(d, &["scan", "--pose", "150,-303.125,-120,0,0,0", "--pattern", "rect:4x4,-20,-60,30,-30"]);
    ok(d, &["estimate", "--estimator", "thesis-grid", "--offset", "1,1", "--sigma", "12"]);
    ok(d, &["map", "--scans", "2", "--cells", "beam:61,30:40", "--out", "map"]);
    ok(d, &["map", "--scans", "2", "--ins-offset", "10,-5", "--out", "map-offset"]);
    ok(d, &["scan", "--max-range", "1e7", "--ranging", "march", "--noise", "none"]);
    ok(d, &["estimate", "--estimator", "thesis-grid", "--offset", "3,3", "--sigma", "1e7"]);
    ok(d, &["slurm", "tiny.toml", "--tasks", "2", "--partition", "debug", "--time", "10:00", "--out", "sl"]);
    let claimed = plus(TINY, &claim("metric = \"lock-rate\"\nexpect_min = 0.5"));
    write(d, "claimed.toml", &claimed.replace("tiny", "claimed"));
    let walk_claimed = plus(WALK, &claim("metric = \"cell-error\"\ncell = \"beam:61\"\nexpect_max = 3"));
    write(d, "walk_claimed.toml", &walk_claimed.replace("walk", "walk-claimed"));
    ok(d, &["run", "claimed.toml", "walk_claimed.toml", "--out", "out"]);
}

/// Bad inputs that still break the contract (exit 0, or a run that fails
/// late), written as they should behave once fixed. Not run by default;
/// `-- --ignored known` lists which still break. Move a case into the
/// tables above when it is fixed (the fixed ones are in [`fixed_cases`];
/// `lockin-then-mapping-sharded` was dropped: mapping experiments shard
/// now, so `run a.toml m.toml --shard 1/2` is valid).
fn known_violations() -> Vec<Case> {
    vec![
        // Accepted (exit 0), or a NaN that reaches the report (now exit 1: the
        // runner refuses to write it): checks the thesis crate does not make yet.
        exp(
            "known",
            "claims-expect-nan",
            plus(TINY, &claim("metric = \"lock-rate\"\nexpect_min = nan")),
            &["expect_min", "nan"],
        ),
        exp(
            "known",
            "claims-sigma-negative",
            plus(TINY, &claim("metric = \"lock-rate\"\nexpect_min = 0.5\nsigma_in = -1")),
            &["sigma_in", "-1"],
        ),
        exp(
            "known",
            "claims-offsets-swapped",
            plus(TINY, &claim("metric = \"lock-rate\"\nexpect_min = 0.5\noffset_min_in = 10\noffset_max_in = 1")),
            &["offset_min_in", "offset_max_in"],
        ),
    ]
    .into_iter()
    .map(|mut c| {
        c.name = format!("known/{}", c.name.split_once('/').map_or(c.name.as_str(), |(_, n)| n));
        c
    })
    .collect()
}

/// The cases that once broke the contract (the thesis claims' value checks).
#[test]
fn known_violations_are_fixed() {
    check_all(known_violations());
}

/// Writes every case's command, inputs and stderr to `$DRIFTLOCK_DUMP`.
#[test]
#[ignore = "writes a report file; run with DRIFTLOCK_DUMP=/path -- --ignored dump"]
fn dump_stderr_lines() {
    let path = std::env::var_os("DRIFTLOCK_DUMP").expect("set DRIFTLOCK_DUMP to the file to write");
    let (cases, known) = (all_cases(), known_violations());
    let fixtures = Fixtures::build();
    let mut text = format!(
        "# driftlock bad inputs against {}: {} table cases, then {} known violations\n\
         # each case: [name], the command (run in a fresh directory), its inputs, then its stderr;\n\
         # `!!` marks a case that breaks the contract\n",
        driftlock_e2e::binary().display(),
        cases.len(),
        known.len()
    );
    let started = Instant::now();
    let mut broken = [0, 0];
    for (section, list) in [cases, known].iter().enumerate() {
        if section == 1 {
            text += "\n# Known violations (not in the table)\n";
        }
        for c in list {
            let (o, problems) = run_case(c, Some(&fixtures));
            text += &format!("\n[{}]\n$ {}\n", c.name, shell(&c.args));
            for (f, d) in &c.copies {
                text += &format!("  {d}/: a copy of the {f:?} results\n");
            }
            for (name, bytes) in &c.files {
                match std::str::from_utf8(bytes) {
                    Ok("") => text += &format!("  {name}: (empty)\n"),
                    Ok(s) => {
                        text += &format!("  {name}:\n");
                        for line in s.lines() {
                            text += format!("    | {line}").trim_end();
                            text.push('\n');
                        }
                    }
                    Err(_) => text += &format!("  {name}: ({} bytes, not UTF-8)\n", bytes.len()),
                }
            }
            if let Some((what, _)) = c.prepare {
                text += &format!("  then: {what}\n");
            }
            text += &o.stderr;
            if !o.stderr.is_empty() && !o.stderr.ends_with('\n') {
                text.push('\n');
            }
            if !problems.is_empty() {
                broken[section] += 1;
                text += &format!("!! {}\n", problems.join("; "));
            }
        }
    }
    text += &format!(
        "\n# {} of {} table cases and {} of {} known violations break the contract; {:.1} s\n",
        broken[0],
        all_cases().len(),
        broken[1],
        known_violations().len(),
        started.elapsed().as_secs_f64()
    );
    std::fs::write(&path, text).expect("write the dump");
}
