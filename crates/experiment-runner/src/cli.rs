//! The `driftlock` command line: parsing, dispatch to [`crate::commands`],
//! and the one-line error contract. The binary (`crates/driftlock`) calls
//! [`main`] with the extensions it registers.

use crate::commands;
use crate::kinds::checks::Checks;
use clap::{Parser, Subcommand};

/// driftlock: simulate an optical radar on a walking vehicle, estimate INS
/// drift by matching its ranges to a terrain map, and sweep estimators.
/// With no command, runs the default suite (a quick lock-in sweep and a
/// stationary walker) into results/default/.
#[derive(Parser)]
#[command(
    name = "driftlock",
    version,
    about = "The driftlock command line: terrain, scan, estimate, map, run, list, plot, merge",
    long_about = None
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Generate or read a terrain and print its statistics, grid or picture.
    Terrain(commands::terrain::TerrainArgs),
    /// Simulate one scan from a pose and print every beam.
    Scan(commands::scan::ScanArgs),
    /// Run one estimator on one trial (measure, then search, on N frames).
    Estimate(commands::estimate::EstimateArgs),
    /// Fuse N scans of a walker into a Kalman altitude map.
    Map(commands::map::MapArgs),
    /// Run experiment files (or the default suite): sweeps, CSVs, plots, report.
    Run(commands::run::RunArgs),
    /// List estimators, terrains, patterns or experiments.
    List(commands::list::ListArgs),
    /// Redraw the plots and the report of a results directory from its CSVs.
    Plot(commands::plot::PlotArgs),
    /// Merge shard outputs of one experiment.
    Merge(commands::merge::MergeArgs),
}

/// Runs `driftlock` with the process's arguments and exits: 0 on success, 2
/// with one `driftlock: error: ...` line on stderr otherwise.
pub fn main(extensions: &[&dyn Checks]) -> ! {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e)
            if matches!(
                e.kind(),
                clap::error::ErrorKind::DisplayHelp
                    | clap::error::ErrorKind::DisplayVersion
                    | clap::error::ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            ) =>
        {
            e.exit()
        }
        Err(e) => {
            // One line, like every other bad input: clap's first line and its tip.
            let text = e.to_string();
            let mut lines = text.lines().map(str::trim).filter(|l| !l.is_empty());
            let first = lines.next().unwrap_or("bad arguments").trim_start_matches("error: ").to_string();
            let tip = lines.find(|l| l.starts_with("tip:")).map(|t| format!(" ({t})")).unwrap_or_default();
            eprintln!("driftlock: error: {first}{tip}; see driftlock --help");
            std::process::exit(2);
        }
    };
    let result = match cli.command {
        None => commands::run::run(commands::run::RunArgs::default(), extensions).map(|_| ()),
        Some(Command::Terrain(a)) => commands::terrain::run(a),
        Some(Command::Scan(a)) => commands::scan::run(a),
        Some(Command::Estimate(a)) => commands::estimate::run(a),
        Some(Command::Map(a)) => commands::map::run(a),
        Some(Command::Run(a)) => commands::run::run(a, extensions).map(|_| ()),
        Some(Command::List(a)) => commands::list::run(a, extensions),
        Some(Command::Plot(a)) => commands::plot::run(a, extensions),
        Some(Command::Merge(a)) => commands::merge::run(a, extensions),
    };
    if let Err(e) = result {
        // One line: the error and its causes.
        let msg = e.chain().map(|c| c.to_string()).collect::<Vec<_>>().join(": ");
        eprintln!("driftlock: error: {msg}");
        std::process::exit(2);
    }
    std::process::exit(0)
}
