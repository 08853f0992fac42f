//! `driftlock terrain`: make or read a terrain; print statistics or the grid; draw it.

use super::world_args::build_terrain;
use crate::sinks::figures;
use anyhow::{bail, Result};
use clap::Args;
use std::io::Write;
use std::path::PathBuf;
use terrain_sim::Terrain;

/// Arguments of `driftlock terrain`.
#[derive(Debug, Clone, Args)]
#[command(after_help = "Example:\n  driftlock terrain --terrain ripples:count=8 --seed 3 --plot ripples.png")]
pub struct TerrainArgs {
    /// Terrain: thesis, flat, plane, ridges, ripples, fbm or dem:PATH, with
    /// generator options as NAME:key=value,... (see `driftlock list terrains`).
    #[arg(long, default_value = "thesis")]
    pub terrain: String,
    /// Seed for the random generators (ripples, fbm).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Output: text (generator, parameters and statistics) or csv (the grid, one row per line).
    #[arg(long, default_value = "text", value_parser = clap::builder::PossibleValuesParser::new(["text", "csv"]))]
    pub format: String,
    /// Also draw the terrain as a colour map (FILE.png or FILE.svg); an
    /// elevation-oblique line drawing (the thesis's Figure 3) goes beside it
    /// as FILE-oblique.png/.svg.
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

/// Runs the command.
pub fn run(args: TerrainArgs) -> Result<()> {
    if args.format != "text" && args.format != "csv" {
        bail!("--format `{}`: valid formats are text, csv", args.format);
    }
    if let Some(p) = &args.plot {
        figures::check_plot_path(p)?;
    }
    let terrain = build_terrain(&args.terrain, args.seed)?;
    let text = if args.format == "text" { describe(&terrain) } else { grid_csv(&terrain) };
    if let Some(p) = &args.plot {
        // Every check is made: what fails from here is a failure while running.
        crate::phase::start();
        figures::terrain_map(&terrain, p)?;
        figures::terrain_oblique(&terrain, &figures::sibling(p, "-oblique"))?;
    }
    std::io::stdout().lock().write_all(text.as_bytes())?;
    Ok(())
}

/// The text report: generator, parameters, size and statistics.
pub fn describe(t: &Terrain) -> String {
    let s = t.stats();
    let mut out = format!("terrain: {}\n", t.name());
    for p in t.params() {
        out += &format!("  {} = {}\n", p.name, p.value);
    }
    out += &format!("rows: {}\ncols: {}\ncell_in: {}\n", t.rows(), t.cols(), t.cell_in());
    let (x0, x1, y0, y1) = t.extent_in();
    out += &format!("extent_in: x {x0}..{x1}, y {y0}..{y1}\n");
    if s.holes > 0 {
        out += &format!("holes: {}\n", s.holes);
    }
    out += &format!(
        "min_in: {:.6}\nmax_in: {:.6}\nmean_in: {:.6}\nsum: {:.6}\nsum_sq: {:.6}\n",
        s.min_in, s.max_in, s.mean_in, s.sum, s.sum_sq
    );
    out
}

/// The grid as CSV: one terrain row per line (row 0 first, the map's +y
/// edge), altitudes in inches with a decimal point, empty fields for holes;
/// no header.
pub fn grid_csv(t: &Terrain) -> String {
    let mut out = String::with_capacity(t.rows() * t.cols() * 10);
    for k in 0..t.rows() {
        for l in 0..t.cols() {
            if l > 0 {
                out.push(',');
            }
            if let Some(a) = t.cell_altitude(k, l).and_then(terrain_sim::csv_float::text) {
                out += &a;
            }
        }
        out.push('\n');
    }
    out
}
