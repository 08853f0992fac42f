//! `driftlock list estimators|terrains|patterns|experiments`.

use crate::kinds::checks::Checks;
use crate::kinds::Loaded;
use anyhow::{bail, Result};
use clap::Args;

/// Arguments of `driftlock list`.
#[derive(Debug, Clone, Args)]
#[command(after_help = "Example:\n  driftlock list estimators")]
pub struct ListArgs {
    /// What to list.
    #[arg(value_parser = clap::builder::PossibleValuesParser::new(["estimators", "terrains", "patterns", "experiments"]))]
    pub what: String,
}

/// Runs the command.
pub fn run(args: ListArgs, extensions: &[&dyn Checks]) -> Result<()> {
    let items: Vec<(String, String)> = match args.what.as_str() {
        "estimators" => estimators::describe().into_iter().map(|(n, d)| (n.to_string(), d)).collect(),
        "terrains" => terrain_sim::generators::terrain_descriptions().into_iter().map(|(n, d)| (n.to_string(), d)).collect(),
        "patterns" => vec![
            ("thesis".into(), "385 beams: 35 elevation rows (-21..-32, -35..-46, -55..-65 deg) x 11 azimuths (+5..-5 deg), the listing's order".into()),
            ("erim".into(), "128 x 128 beams over azimuth +40..-40 deg and elevation -15..-75 deg (the ERIM scanner's frame)".into()),
            ("rect:ROWSxCOLS,EL0,EL1,AZ0,AZ1".into(), "user-defined rectangle, e.g. rect:32x64,-20,-60,30,-30".into()),
        ],
        "experiments" => list_experiments(extensions)?,
        other => bail!("cannot list `{other}`; valid: estimators, terrains, patterns, experiments"),
    };
    let width = items.iter().map(|(n, _)| n.len()).max().unwrap_or(0);
    for (n, d) in items {
        println!("{n:<width$}  {d}");
    }
    Ok(())
}

/// The experiment files under `experiments/` (recursively), with their descriptions.
fn list_experiments(extensions: &[&dyn Checks]) -> Result<Vec<(String, String)>> {
    let mut out: Vec<(String, String)> = crate::commands::run::DEFAULT_SUITE
        .iter()
        .map(|(n, t)| (format!("<embedded:{n}>"), describe(t, extensions)))
        .collect();
    let mut files = Vec::new();
    collect_toml(std::path::Path::new("experiments"), &mut files);
    files.sort();
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap_or_default();
        out.push((f.display().to_string(), describe(&text, extensions)));
    }
    Ok(out)
}

fn describe(text: &str, extensions: &[&dyn Checks]) -> String {
    match Loaded::parse(text, "", extensions, false) {
        Ok(l) => {
            format!("{} `{}`: {}", l.experiment.kind(), l.experiment.header().name, l.experiment.header().description)
        }
        Err(e) => format!("(invalid: {e:#})"),
    }
}

fn collect_toml(dir: &std::path::Path, out: &mut Vec<std::path::PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            collect_toml(&p, out);
        } else if p.extension().is_some_and(|x| x == "toml") {
            out.push(p);
        }
    }
}
