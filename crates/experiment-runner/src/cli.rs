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
    about = "The driftlock command line: terrain, scan, estimate, map, run, list, plot, merge, slurm, compare",
    long_about = None
)]
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) command: Option<Command>,
}

#[derive(Subcommand)]
pub(crate) enum Command {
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
    /// Write (and with --submit, submit) a SLURM array job running a sweep's shards, and its merge job.
    Slurm(commands::slurm::SlurmArgs),
    /// Compare two estimators on the same lock-in trials: paired counts, McNemar p, rate difference with its interval.
    Compare(commands::compare::CompareArgs),
}

/// Runs `driftlock` with the process's arguments and exits: 0 on success;
/// 2 with one `driftlock: error: ...` line on stderr for bad input (a usage
/// error, a bad value, a file that cannot be read); 1 with one such line
/// when a valid command fails while running (a result that cannot be
/// written, a search that fails).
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
            eprintln!("driftlock: error: {}", one_line(&clap_message(&e)));
            std::process::exit(2);
        }
    };
    if cli.command.is_none() {
        eprintln!(
            "driftlock: no command given: running the default suite (experiments/default: a lock-in sweep and a stationary walker) into results/default/; `driftlock --help` lists the commands"
        );
    }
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
        Some(Command::Slurm(a)) => commands::slurm::run(a, extensions),
        Some(Command::Compare(a)) => commands::compare::run(a),
    };
    if let Err(e) = result {
        // A reader that closed the pipe (`driftlock scan ... | head -1`) has all it wanted.
        if is_broken_pipe(&e) {
            std::process::exit(0);
        }
        eprintln!("driftlock: error: {}", one_line(&error_message(&e)));
        std::process::exit(if is_runtime(&e) { 1 } else { 2 });
    }
    std::process::exit(0)
}

/// Whether `e` is a write to a pipe whose reader has gone.
fn is_broken_pipe(e: &anyhow::Error) -> bool {
    let pipe = |io: &std::io::Error| io.kind() == std::io::ErrorKind::BrokenPipe;
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>().is_some_and(pipe)
            // The csv writer wraps the write's error in its own.
            || c.downcast_ref::<csv::Error>().is_some_and(|ce| matches!(ce.kind(), csv::ErrorKind::Io(io) if pipe(io)))
    })
}

/// clap's error with its content on one line: the message, the arguments
/// it lists, its tip and the usage line.
fn clap_message(e: &clap::Error) -> String {
    let text = e.render().to_string();
    let mut parts: Vec<String> = Vec::new();
    for line in text.lines().map(str::trim).filter(|l| !l.is_empty()) {
        if line.starts_with("For more information") {
            continue;
        }
        let line = line.strip_prefix("error: ").unwrap_or(line);
        let own_part = line.starts_with("Usage:") || line.starts_with("tip:");
        match parts.last_mut() {
            // The items of a list ("...were not provided:") join their heading.
            Some(last) if !own_part && (last.ends_with(':') || last.ends_with(',')) => {
                last.push(' ');
                last.push_str(line);
                last.push(',');
            }
            // "[possible values: ...]" belongs to the message before it.
            Some(last) if line.starts_with('[') => {
                last.push(' ');
                last.push_str(line);
            }
            _ => parts.push(line.to_string()),
        }
    }
    let parts: Vec<String> = parts.into_iter().map(|p| p.trim_end_matches(',').to_string()).collect();
    let command = std::env::args_os().nth(1).map(|a| a.to_string_lossy().into_owned()).filter(|a| !a.starts_with('-'));
    let help = match command {
        Some(c) if Command::has(&c) => format!("see driftlock {c} --help"),
        _ => "see driftlock --help".to_string(),
    };
    format!("{}; {help}", users_words(&parts.join("; ").replace("Usage:", "usage:")))
}

impl Command {
    /// Whether `name` is a subcommand.
    fn has(name: &str) -> bool {
        use clap::CommandFactory;
        Cli::command().get_subcommands().any(|s| s.get_name() == name)
    }
}

/// The error and its causes, each cause once (a cause whose text the
/// message already ends with is not repeated).
fn error_message(e: &anyhow::Error) -> String {
    let mut msg = String::new();
    for cause in e.chain() {
        let c = users_words(&cause.to_string());
        if c.is_empty() || msg.ends_with(&c) {
            continue;
        }
        if !msg.is_empty() {
            msg += ": ";
        }
        msg += &c;
    }
    msg
}

/// Rust's type names in serde's and the parsers' messages, said as a user
/// would (`expected usize` -> `expected a whole number >= 0`).
fn users_words(msg: &str) -> String {
    let mut m = msg.to_string();
    for (rust, words) in [
        ("expected usize", "expected a whole number >= 0"),
        ("expected u64", "expected a whole number >= 0"),
        ("expected u32", "expected a whole number >= 0"),
        ("expected u16", "expected a whole number >= 0"),
        ("expected u8", "expected a whole number from 0 to 255"),
        ("expected i64", "expected a whole number"),
        ("expected i32", "expected a whole number"),
        ("expected f64", "expected a number"),
        ("expected f32", "expected a number"),
        ("invalid digit found in string", "not a whole number"),
        ("invalid float literal", "not a number"),
    ] {
        m = m.replace(rust, words);
    }
    m
}

/// A message made safe for one terminal line: line breaks become spaces,
/// control characters are shown escaped, and very long numbers (a 309-digit
/// float) are shortened to scientific notation.
fn one_line(msg: &str) -> String {
    let mut out = String::with_capacity(msg.len());
    let mut digits = String::new();
    let flush = |digits: &mut String, out: &mut String| {
        let n = digits.chars().filter(char::is_ascii_digit).count();
        match digits.parse::<f64>() {
            Ok(v) if n > 21 => out.push_str(&format!("{v:e}")),
            _ => out.push_str(digits),
        }
        digits.clear();
    };
    for ch in msg.chars() {
        if ch.is_ascii_digit() || (ch == '.' && !digits.is_empty()) {
            digits.push(ch);
            continue;
        }
        flush(&mut digits, &mut out);
        match ch {
            '\n' | '\r' | '\t' => out.push(' '),
            c if c.is_control() => out.push_str(&c.escape_unicode().to_string()),
            c => out.push(c),
        }
    }
    flush(&mut digits, &mut out);
    let mut squeezed = String::with_capacity(out.len());
    for part in out.split(' ').filter(|p| !p.is_empty()) {
        if !squeezed.is_empty() {
            squeezed.push(' ');
        }
        squeezed.push_str(part);
    }
    squeezed
}

/// Whether a failure happened while running a valid command (exit 1)
/// rather than on bad input (exit 2): by phase ([`crate::phase`]): once a
/// command has started writing or computing results, every error is a
/// failure while running.
fn is_runtime(e: &anyhow::Error) -> bool {
    crate::phase::running() || e.chain().any(|c| c.is::<crate::RuntimeFailure>())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_fit_one_line() {
        assert_eq!(one_line("a\nb\r\n c"), "a b c");
        assert_eq!(one_line("x\u{1b}[31m"), "x\\u{1b}[31m");
        let long = format!("sigma {}: too big", 1.7e308);
        assert_eq!(one_line(&long), "sigma 1.7e308: too big");
        assert_eq!(one_line("offset 12.5 in, trial 3"), "offset 12.5 in, trial 3");
    }

    #[test]
    fn a_closed_pipe_is_told_from_other_failures() {
        let pipe = anyhow::Error::new(std::io::Error::from(std::io::ErrorKind::BrokenPipe)).context("stdout");
        assert!(is_broken_pipe(&pipe));
        assert!(!is_broken_pipe(&anyhow::anyhow!("disk full")));
    }

    #[test]
    fn causes_are_not_repeated() {
        let e =
            anyhow::anyhow!("No such file (os error 2)").context("DEM a.asc: cannot read: No such file (os error 2)");
        assert_eq!(error_message(&e), "DEM a.asc: cannot read: No such file (os error 2)");
        let e = anyhow::anyhow!("inner").context("outer");
        assert_eq!(error_message(&e), "outer: inner");
    }
}
