//! `driftlock estimate`: one trial of one estimator, printed as JSON or text.

use super::world_args::{parse_pair, WorldArgs};
use crate::kinds::lockin::{track, TrialFrames, TrialOutcome, TrialSetup};
use anyhow::{bail, Result};
use clap::Args;
use driftlock_plots::{palette, ColorMap, HeatMap, LabelledPoint, Marker, Overlay};
use estimators::{CriterionKind, DropoutPolicy, EstimatorConfig};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Arguments of `driftlock estimate`.
#[derive(Debug, Clone, Args)]
#[command(
    after_help = "Example:\n  driftlock estimate --estimator thesis-grid --offset 18,-17 --sigma 12 --noise none --format json"
)]
pub struct EstimateArgs {
    /// Estimator and parameters: NAME[:key=value,...] (see `driftlock list estimators`).
    #[arg(long)]
    pub estimator: String,
    /// INS error DX,DY in inches: the INS reports the true position plus this.
    #[arg(long, allow_hyphen_values = true)]
    pub offset: String,
    /// Assumed INS standard deviation, inches.
    #[arg(long, allow_hyphen_values = true)]
    pub sigma: f64,
    #[command(flatten)]
    /// The simulated world.
    pub world: WorldArgs,
    /// Criterion: range (Eq. 3.10) or height.
    #[arg(long, default_value = "range", value_parser = clap::builder::PossibleValuesParser::new(["range", "height"]))]
    pub criterion: String,
    /// Dropout policy of the range criterion: mean-scaled or plain-sum (the thesis's).
    #[arg(long, default_value = "mean-scaled", value_parser = clap::builder::PossibleValuesParser::new(["mean-scaled", "plain-sum"]))]
    pub dropouts: String,
    /// Successive frames; each search starts from the last estimate.
    #[arg(long, default_value_t = 1)]
    pub scans: u32,
    /// INS heading error, degrees: the INS heading is the true heading plus this.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub heading_error: f64,
    /// INS heading sigma for the estimators that search heading, degrees (0: heading held).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub heading_sigma: f64,
    /// Lock-in tolerance on each axis, inches.
    #[arg(long, default_value_t = 3.0, allow_hyphen_values = true)]
    pub tolerance: f64,
    /// Output: json or text.
    #[arg(long, default_value = "json", value_parser = clap::builder::PossibleValuesParser::new(["json", "text"]))]
    pub format: String,
    /// Draw Phi around the truth with the trajectory on top (FILE.png or FILE.svg).
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

/// Parses the dropout policy name.
pub fn parse_dropouts(text: &str) -> Result<DropoutPolicy> {
    match text {
        "mean-scaled" => Ok(DropoutPolicy::MeanScaled),
        "plain-sum" => Ok(DropoutPolicy::PlainSum),
        _ => bail!("unknown dropout policy `{text}`; valid: mean-scaled, plain-sum"),
    }
}

/// Runs the command.
pub fn run(args: EstimateArgs) -> Result<()> {
    if args.format != "json" && args.format != "text" {
        bail!("--format `{}`: valid formats are json, text", args.format);
    }
    if !(args.sigma.is_finite() && args.sigma > 0.0) {
        bail!("--sigma {}: must be a positive number of inches", args.sigma);
    }
    crate::exec::limits::check_length("--sigma", args.sigma)?;
    if args.scans == 0 || args.scans > 10_000 {
        bail!("--scans {}: must be in 1..=10000", args.scans);
    }
    if !(args.tolerance.is_finite() && args.tolerance >= 0.0) {
        bail!("--tolerance {}: must be a non-negative number of inches", args.tolerance);
    }
    if let Some(p) = &args.plot {
        crate::sinks::figures::check_plot_path(p)?;
    }
    let offset = parse_pair(&args.offset, "--offset")?;
    if !(args.heading_error.is_finite() && args.heading_error.abs() <= 180.0) {
        bail!("--heading-error {}: must be a number of degrees in [-180, 180]", args.heading_error);
    }
    if !(args.heading_sigma.is_finite() && (0.0..=90.0).contains(&args.heading_sigma)) {
        bail!("--heading-sigma {}: must be a number of degrees in [0, 90]", args.heading_sigma);
    }
    for v in offset {
        crate::exec::limits::check_length("--offset", v)?;
    }
    let config = EstimatorConfig::parse(&args.estimator)?;
    let estimator = config.build()?;
    crate::exec::limits::check_estimator_at("--estimator", &config, args.sigma)?;
    let criterion = CriterionKind::parse(&args.criterion).map_err(anyhow::Error::msg)?;
    let dropouts = parse_dropouts(&args.dropouts)?;
    let world = args.world.build()?;
    let setup = TrialSetup {
        truth: &world.terrain,
        map: &world.terrain,
        fusing: None,
        scanner: &world.scanner,
        noise: world.noise,
        criterion,
        dropouts,
        true_pose: world.pose,
        offset_in: offset,
        heading_error_deg: args.heading_error,
        heading_sigma_deg: args.heading_sigma,
        sigma_in: args.sigma,
        scans: args.scans,
        seed: world.seed,
        tolerance_in: args.tolerance,
    };
    let working = crate::exec::progress::Working::start(&format!("{} on {} scan(s)", config.name(), args.scans));
    let frames = TrialFrames::measure(&setup);
    let tracked = track(&setup, &frames, estimator.as_ref());
    drop(working);
    let outcome = match tracked {
        Ok(o) => o,
        // A start with no usable beam is an input the search cannot take (exit 2).
        Err(e @ estimators::EstimatorError::NoData { .. }) => {
            return Err(anyhow::Error::new(e).context("the search failed"))
        }
        Err(e) => return Err(anyhow::Error::new(e).context(crate::RuntimeFailure).context("the search failed")),
    };
    if let Some(p) = &args.plot {
        crate::phase::start();
        phi_landscape(&setup, &frames, &outcome, config.name(), p)?;
    }
    let text =
        if args.format == "json" { to_json(&config, &args, &outcome)? } else { to_text(&config, &args, &outcome) };
    std::io::stdout().lock().write_all(text.as_bytes())?;
    Ok(())
}

fn to_json(config: &EstimatorConfig, args: &EstimateArgs, o: &TrialOutcome) -> Result<String> {
    let doc = serde_json::json!({
        "estimator": config.name(),
        "params": config,
        "criterion": args.criterion,
        "sigma_in": args.sigma,
        "scans": args.scans,
        "true_position": o.true_position,
        "ins_position": o.ins_position,
        "estimate": o.estimate,
        "error_in": o.error_in,
        "error_norm_in": o.error_norm_in,
        "error_per_scan_in": o.per_scan.iter().map(|s| s.error_in[0].hypot(s.error_in[1])).collect::<Vec<_>>(),
        "locked_in": o.locked_in,
        "ins_heading_error_deg": args.heading_error,
        "heading_error_deg": o.heading_error_deg,
        "tolerance_in": args.tolerance,
        "evaluations": o.evaluations,
        "iterations": o.iterations,
        "status": o.status,
        "search_ms": o.wall_s * 1e3,
        "covariance_in2": o.uncertainty.covariance_in2,
        "crlb_in": o.uncertainty.crlb_in,
        "nees": o.uncertainty.nees,
        "suspect": o.uncertainty.suspect,
        "degenerate": o.uncertainty.degenerate,
        "weak_axis_deg": o.uncertainty.weak_axis_deg,
        "trajectory": o.trajectory,
    });
    Ok(serde_json::to_string_pretty(&doc)? + "\n")
}

fn to_text(config: &EstimatorConfig, args: &EstimateArgs, o: &TrialOutcome) -> String {
    let u = &o.uncertainty;
    let std = |c: [[f64; 2]; 2]| {
        format!(
            "({:.3}, {:.3}) in, correlation {:.3}",
            c[0][0].sqrt(),
            c[1][1].sqrt(),
            c[0][1] / (c[0][0] * c[1][1]).sqrt()
        )
    };
    let sure = format!(
        "std: {}\ncrlb_in: {}\nnees: {}\nsuspect: {}\ndegenerate: {}{}\n",
        u.covariance_in2.map_or("none (the estimator gives no covariance)".into(), std),
        u.crlb_in.map_or("none (no range noise, or no information)".into(), |c| format!("({:.3}, {:.3})", c[0], c[1])),
        u.nees.map_or("none".into(), |v| format!("{v:.3}")),
        u.suspect,
        u.degenerate.map_or("unknown".into(), |d| d.to_string()),
        u.weak_axis_deg.map_or(String::new(), |a| format!(" (weak axis {a:.1} deg from +x)")),
    );
    format!(
        "estimator: {}\ncriterion: {}\nsigma_in: {}\nscans: {}\ntrue_position: ({:.3}, {:.3})\nins_position: ({:.3}, {:.3})\nestimate: ({:.3}, {:.3})\nerror_in: ({:.3}, {:.3})\nerror_norm_in: {:.3}\nlocked_in: {} (tolerance {} in per axis)\nevaluations: {}\niterations: {}\nstatus: {}\n",
        config.name(),
        args.criterion,
        args.sigma,
        args.scans,
        o.true_position[0],
        o.true_position[1],
        o.ins_position[0],
        o.ins_position[1],
        o.estimate[0],
        o.estimate[1],
        o.error_in[0],
        o.error_in[1],
        o.error_norm_in,
        o.locked_in,
        args.tolerance,
        o.evaluations,
        o.iterations,
        o.status.name()
    ) + &sure
}

/// log10(1 + Phi) of the first frame on a window around the truth as a colour map,
/// with the search's trajectory, the truth, the INS start and the estimate.
pub fn phi_landscape(
    setup: &TrialSetup,
    frames: &TrialFrames,
    outcome: &TrialOutcome,
    estimator: &str,
    path: &Path,
) -> Result<()> {
    let truth = outcome.true_position;
    let reach = outcome
        .trajectory
        .iter()
        .map(|p| (p.position[0] - truth[0]).abs().max((p.position[1] - truth[1]).abs()))
        .fold(setup.offset_in[0].abs().max(setup.offset_in[1].abs()), f64::max);
    let half = (reach + setup.sigma_in).max(3.0 * setup.sigma_in).min(200.0).ceil();
    let n = ((2.0 * half).min(120.0) as usize) + 1;
    let step = 2.0 * half / (n - 1) as f64;
    let prepared = setup.scanner.prepare(&setup.true_pose);
    let criterion =
        setup.criterion.build(setup.map, &prepared, &frames.frames()[0], setup.true_pose.z_in, setup.dropouts);
    let mut values = Vec::with_capacity(n * n);
    for i in 0..n {
        let y = truth[1] - half + i as f64 * step;
        for j in 0..n {
            let x = truth[0] - half + j as f64 * step;
            let phi = criterion.value([x, y]).phi;
            // log10(1 + Phi): Phi spans orders of magnitude, and its valleys are the story.
            values.push(if phi.is_finite() { phi.max(0.0).ln_1p() / std::f64::consts::LN_10 } else { f64::NAN });
        }
    }
    let path_points: Vec<(f64, f64)> = outcome.trajectory.iter().map(|p| (p.position[0], p.position[1])).collect();
    HeatMap::new(n, n, values)
        .title(format!(
            "Phi ({} criterion) around the truth: {} from offset ({}, {}), sigma {} in",
            setup.criterion.name(),
            estimator,
            setup.offset_in[0],
            setup.offset_in[1],
            setup.sigma_in
        ))
        .extent_from_centers(truth[0] - half, truth[0] + half, truth[1] - half, truth[1] + half)
        .equal_aspect(true)
        .x_label("x (in)")
        .y_label("y (in)")
        .colorbar_label("log10(1 + Phi), Phi in in²")
        .colormap(ColorMap::Viridis)
        .overlay(Overlay::new(path_points).color(palette::VERMILLION).marker(Marker::Circle).width(3).label(estimator))
        .point(LabelledPoint::new(truth[0], truth[1], "truth").color(palette::SKY_BLUE).marker(Marker::Cross))
        .point(
            LabelledPoint::new(outcome.ins_position[0], outcome.ins_position[1], "INS")
                .color(palette::ORANGE)
                .marker(Marker::Square),
        )
        .point(
            LabelledPoint::new(outcome.estimate[0], outcome.estimate[1], "estimate")
                .color(palette::VERMILLION)
                .marker(Marker::Triangle),
        )
        .size(1200, 1000)
        .save(path)?;
    Ok(())
}
