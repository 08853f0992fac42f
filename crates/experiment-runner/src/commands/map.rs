//! `driftlock map`: a stationary (or drifting) walker fusing N scans into
//! the Kalman altitude map, with its files, pictures and a short report.

use super::world_args::{parse_pair, WorldArgs};
use crate::exec::dir;
use crate::exec::lock::DirLock;
use crate::exec::manifest::{experiment_hash, Manifest, Status};
use crate::exec::output::write_atomic;
use crate::exec::provenance::Provenance;
use crate::exec::RunHead;
use crate::kinds::mapping::{mapping_report, write_walker_files, MappingSetup};
use crate::spec::Syntax;
use anyhow::{Context, Result};
use clap::Args;
use elevation_map::{TrackedCell, UnmodelledVariance, VarianceModel};
use std::path::PathBuf;

/// Arguments of `driftlock map`.
#[derive(Debug, Clone, Args)]
#[command(after_help = "Example:\n  driftlock map --scans 8 --pose 150,-303.125,-120 --out results/map8")]
pub struct MapArgs {
    #[command(flatten)]
    /// The simulated world.
    pub world: WorldArgs,
    /// Number of scans fused.
    #[arg(long)]
    pub scans: usize,
    /// Variance model: listing, text or propagated.
    #[arg(long, default_value = "listing", value_parser = clap::builder::PossibleValuesParser::new(elevation_map::variance::VARIANCE_MODEL_NAMES))]
    pub variance: String,
    /// Variance added for what the model leaves out: none (the default),
    /// walls (the tip landing across a cell wall), cells (a frame's
    /// measurements of one cell count as one), floor (P held at or above the
    /// systematic tip variance), or terms joined by + (walls+cells+floor).
    #[arg(long, default_value = "none", value_parser = clap::builder::PossibleValuesParser::new(elevation_map::variance::UNMODELLED_NAMES))]
    pub unmodelled: String,
    /// Mahalanobis gate in sigmas (0 = off; default: the model's preset,
    /// off for listing and text, 2.5 for propagated).
    #[arg(long, allow_hyphen_values = true)]
    pub gate: Option<f64>,
    /// Tracked cells: beam:N (the cell beam N hits) or ROW:COL, comma-separated.
    #[arg(long, default_value = "beam:61,beam:204,beam:336")]
    pub cells: String,
    /// INS error DX,DY in inches: the map believes the true pose plus this.
    #[arg(long, default_value = "0,0", allow_hyphen_values = true)]
    pub ins_offset: String,
    /// Output directory: cells.csv, summary.json, scans.csv, map.csv,
    /// cells.png/svg, map_error.png/svg, map_std.png/svg, report.md (and
    /// manifest.json). It may be new, empty or hold an earlier `driftlock
    /// map` output, which is replaced once the new one is complete.
    #[arg(long)]
    pub out: PathBuf,
    /// Replace `--out` even if it holds an experiment's results or files
    /// that are not driftlock's.
    #[arg(long)]
    pub force: bool,
}

/// What `--out` may hold for `driftlock map` to write there: nothing, an
/// earlier `driftlock map` output, or (with `--force`) anything.
fn check_out(out: &std::path::Path, force: bool) -> Result<()> {
    use crate::exec::dir::{refuse_file_in_path, State};
    refuse_file_in_path(out)?;
    match State::of(out) {
        State::Empty => Ok(()),
        State::Ours(m) if m.kind == MAP_KIND => Ok(()),
        _ if force => Ok(()),
        State::Ours(m) => anyhow::bail!(
            "--out {} holds the results of experiment `{}` ({}); `driftlock map` would replace them: give another --out (or --force)",
            out.display(),
            m.experiment,
            m.kind
        ),
        State::Foreign(why) => anyhow::bail!(
            "--out {} exists and is not a driftlock results directory ({why}); use another --out or --force",
            out.display()
        ),
    }
}

/// The kind its manifest names.
const MAP_KIND: &str = "map";

/// Runs the command.
pub fn run(args: MapArgs) -> Result<()> {
    if args.scans == 0 {
        anyhow::bail!("--scans 0: must be at least 1");
    }
    if args.scans as u64 > crate::exec::limits::MAX_SCANS {
        anyhow::bail!("--scans {}: must be at most {}", args.scans, crate::exec::limits::MAX_SCANS);
    }
    let cells = args
        .cells
        .split(',')
        .filter(|s| !s.trim().is_empty())
        .map(|c| TrackedCell::parse_text(c).map_err(anyhow::Error::msg))
        .collect::<Result<Vec<_>>>()
        .context("--cells")?;
    if cells.is_empty() {
        anyhow::bail!("--cells {:?}: give at least one cell, beam:N or ROW:COL (comma-separated)", args.cells);
    }
    let ins_offset = parse_pair(&args.ins_offset, "--ins-offset")?;
    for v in ins_offset {
        crate::exec::limits::check_length("--ins-offset", v)?;
    }
    if let Some(g) = args.gate {
        if !(g.is_finite() && g >= 0.0) {
            anyhow::bail!("--gate {g}: must be a non-negative number of sigmas (0 = off)");
        }
    }
    let variance = VarianceModel::parse(&args.variance).map_err(anyhow::Error::msg)?;
    let unmodelled = UnmodelledVariance::parse(&args.unmodelled).map_err(anyhow::Error::msg)?;
    let world = args.world.build()?;
    let mut setup = MappingSetup::new(
        world.terrain,
        &world.scanner,
        world.noise,
        world.pose,
        args.scans,
        variance,
        args.gate,
        unmodelled,
        &cells,
        world.seed,
    )?;
    setup.walker.ins_offset_in = ins_offset;
    setup.check_first_scan()?;
    crate::exec::lock::refuse_if_busy(&args.out)?;
    check_out(&args.out, args.force)?;
    crate::phase::start();
    std::fs::create_dir_all(&args.out).with_context(|| format!("cannot create {}", args.out.display()))?;
    let lock = DirLock::acquire(&args.out)?;
    dir::recover(&args.out)?;
    check_out(&args.out, args.force)?;
    let old = match dir::State::of(&args.out) {
        dir::State::Ours(m) => m.outputs,
        _ => Vec::new(),
    };
    let work = dir::fresh_staging(&args.out)?;
    let result = setup.run()?;
    write_walker_files(&work, &setup, &result)?;
    let title = format!("Stationary walker, {} scans", args.scans);
    let report = mapping_report(&work, &setup.truth, &title, "Written by `driftlock map`.", None, None)?;
    write_atomic(&work.join("report.md"), report.as_bytes())?;
    let text: Vec<String> = std::env::args_os().skip(1).map(|a| a.to_string_lossy().into_owned()).collect();
    let text = text.join(" ");
    let head = RunHead { name: "map", kind: MAP_KIND, source: "driftlock map", text: &text, seed: world.seed };
    let mut manifest = Manifest::begin(&head, experiment_hash(&text, false), false, None, 1, 1);
    let mut provenance = Provenance::begin(1);
    provenance.finished = crate::exec::provenance::now_rfc3339();
    provenance.write(&work)?;
    manifest.status = Status::Finished;
    manifest.outputs = dir::files_under(&work);
    lock.check_held()?;
    manifest.write(&work)?;
    dir::swap_in(&args.out, &old)?;
    drop(lock);
    for t in &result.tracked {
        println!(
            "{:>8}  row {:>3} col {:>3}  true {:>9.3}  filtered {:>9}  error {:>7}  sd {:>6}",
            t.cell,
            t.row,
            t.col,
            t.true_altitude_in,
            t.final_altitude_in.map_or("-".into(), |v| format!("{v:.3}")),
            t.final_error_in.map_or("-".into(), |v| format!("{v:.3}")),
            t.final_variance_in2.map_or("-".into(), |v| format!("{:.3}", v.sqrt()))
        );
    }
    let (raw, m) = (&result.raw_scatter, &result.map_error);
    // A statistic of too few values is missing ("-"), never NaN.
    let f = |v: f64| if v.is_finite() { format!("{v:.3}") } else { "-".to_string() };
    println!("raw altitude error: sd {} in, mean {} in over {} measurements", f(raw.std_in), f(raw.mean_in), raw.count);
    println!(
        "filtered map: {} cells, bias {} in, rms {} in, max {} in",
        m.count,
        f(m.mean_in),
        f(m.rms_in),
        f(m.max_abs_in)
    );
    println!("{}", args.out.join("report.md").display());
    Ok(())
}
