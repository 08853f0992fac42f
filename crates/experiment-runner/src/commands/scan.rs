//! `driftlock scan`: one simulated frame from a pose, every beam.

use super::world_args::{World, WorldArgs};
use anyhow::{bail, Result};
use clap::Args;
use serde::{Deserialize, Serialize};
use std::io::Write;
use terrain_sim::csv_float as fmt;

/// Arguments of `driftlock scan`.
#[derive(Debug, Clone, Args)]
#[command(after_help = "Example:\n  driftlock scan --pose 150,-303.125,-120 --noise none")]
pub struct ScanArgs {
    #[command(flatten)]
    /// The simulated world.
    pub world: WorldArgs,
    /// Frame index: selects the frame's noise stream (0 = the first frame).
    #[arg(long, default_value_t = 0)]
    pub frame: u64,
    /// Output: csv or json.
    #[arg(long, default_value = "csv", value_parser = clap::builder::PossibleValuesParser::new(["csv", "json"]))]
    pub format: String,
}

/// One beam of the frame.
#[derive(Debug, Clone, Serialize)]
pub struct BeamRow {
    /// Beam number, from 1 in pattern order.
    pub beam: usize,
    /// Scanner elevation theta7, degrees.
    pub elevation_deg: f64,
    /// Scanner azimuth theta8, degrees.
    pub azimuth_deg: f64,
    /// Measured range, inches; `None` for a dropout.
    pub range_in: Option<f64>,
    /// Tip position, inches (z down); `None` for a dropout.
    pub tip_in: Option<[f64; 3]>,
    /// Cell under the tip `(row, col)`.
    pub cell: Option<(usize, usize)>,
    /// Whether the beam returned a range.
    pub hit: bool,
}

/// One beam as `driftlock scan --format csv` writes it (the header is the field names).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct BeamCsvRow {
    /// Beam number, from 1 in pattern order.
    pub beam: usize,
    /// Scanner elevation theta7, degrees.
    #[serde(with = "fmt::float")]
    pub elevation_deg: f64,
    /// Scanner azimuth theta8, degrees.
    #[serde(with = "fmt::float")]
    pub azimuth_deg: f64,
    /// Measured range, inches; empty for a dropout.
    #[serde(with = "fmt::float::opt")]
    pub range_in: Option<f64>,
    /// Tip x, inches.
    #[serde(with = "fmt::float::opt")]
    pub x_in: Option<f64>,
    /// Tip y, inches.
    #[serde(with = "fmt::float::opt")]
    pub y_in: Option<f64>,
    /// Tip z (down), inches.
    #[serde(with = "fmt::float::opt")]
    pub z_in: Option<f64>,
    /// Cell row under the tip.
    pub row: Option<usize>,
    /// Cell column under the tip.
    pub col: Option<usize>,
    /// Whether the beam returned a range.
    pub hit: bool,
}

impl From<&BeamRow> for BeamCsvRow {
    fn from(r: &BeamRow) -> Self {
        BeamCsvRow {
            beam: r.beam,
            elevation_deg: r.elevation_deg,
            azimuth_deg: r.azimuth_deg,
            range_in: r.range_in,
            x_in: r.tip_in.map(|t| t[0]),
            y_in: r.tip_in.map(|t| t[1]),
            z_in: r.tip_in.map(|t| t[2]),
            row: r.cell.map(|c| c.0),
            col: r.cell.map(|c| c.1),
            hit: r.hit,
        }
    }
}

/// Ranges one frame and describes each beam.
pub fn beams(world: &World, frame: u64) -> Vec<BeamRow> {
    let ranges = world.scanner.measure(&world.terrain, &world.pose, &world.noise, world.seed, frame);
    let prepared = world.scanner.prepare(&world.pose);
    world
        .scanner
        .pattern
        .beams()
        .iter()
        .zip(&ranges)
        .enumerate()
        .map(|(i, (b, r))| {
            let tip = r.map(|r| prepared.tip(i, world.pose.position(), r));
            BeamRow {
                beam: i + 1,
                elevation_deg: b.elevation_deg,
                azimuth_deg: b.azimuth_deg,
                range_in: *r,
                tip_in: tip.map(|t| [t.x, t.y, t.z]),
                cell: tip.and_then(|t| world.terrain.cell_at(t.x, t.y)),
                hit: r.is_some(),
            }
        })
        .collect()
}

/// Runs the command.
pub fn run(args: ScanArgs) -> Result<()> {
    if args.format != "csv" && args.format != "json" {
        bail!("--format `{}`: valid formats are csv, json", args.format);
    }
    let world = args.world.build()?;
    let rows = beams(&world, args.frame);
    let mut out = std::io::stdout().lock();
    if args.format == "json" {
        let doc = serde_json::json!({
            "terrain": world.terrain.name(),
            "pose": world.pose,
            "pattern": world.scanner.pattern.name(),
            "ranging": world.scanner.ranging.name(),
            "noise": world.noise.kind.name(),
            "seed": world.seed,
            "frame": args.frame,
            "beams": rows.len(),
            "hits": rows.iter().filter(|r| r.hit).count(),
            "rows": rows,
        });
        writeln!(out, "{}", serde_json::to_string_pretty(&doc)?)?;
    } else {
        let mut w = csv::Writer::from_writer(out);
        for r in &rows {
            w.serialize(BeamCsvRow::from(r))?;
        }
        w.flush()?;
    }
    Ok(())
}
