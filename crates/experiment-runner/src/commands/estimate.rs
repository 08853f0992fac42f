//! `driftlock estimate`: one trial of one estimator, printed as JSON or text.

use crate::common::{parse_pair, WorldArgs};
use crate::trial::{search, TrialFrames, TrialOutcome, TrialSetup};
use anyhow::{bail, Context, Result};
use clap::Args;
use estimators::{CriterionKind, DropoutPolicy, EstimatorConfig};
use std::io::Write;
use std::path::PathBuf;

/// Arguments of `driftlock estimate`.
#[derive(Debug, Clone, Args)]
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
    #[arg(long, default_value = "range")]
    pub criterion: String,
    /// Dropout policy of the range criterion: mean-scaled or plain-sum (the thesis's).
    #[arg(long, default_value = "mean-scaled")]
    pub dropouts: String,
    /// Successive frames; each search starts from the last estimate.
    #[arg(long, default_value_t = 1)]
    pub scans: u32,
    /// Lock-in tolerance on each axis, inches.
    #[arg(long, default_value_t = 3.0, allow_hyphen_values = true)]
    pub tolerance: f64,
    /// Output: json or text.
    #[arg(long, default_value = "json")]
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
    if args.scans == 0 || args.scans > 10_000 {
        bail!("--scans {}: must be in 1..=10000", args.scans);
    }
    if !(args.tolerance.is_finite() && args.tolerance >= 0.0) {
        bail!("--tolerance {}: must be a non-negative number of inches", args.tolerance);
    }
    if let Some(p) = &args.plot {
        crate::figures::check_plot_path(p)?;
    }
    let offset = parse_pair(&args.offset, "--offset")?;
    let config = EstimatorConfig::parse(&args.estimator)?;
    let estimator = config.build()?;
    let criterion = CriterionKind::parse(&args.criterion).map_err(anyhow::Error::msg)?;
    let dropouts = parse_dropouts(&args.dropouts)?;
    let world = args.world.build()?;
    let setup = TrialSetup {
        truth: &world.terrain,
        map: &world.terrain,
        scanner: &world.scanner,
        noise: world.noise,
        criterion,
        dropouts,
        true_pose: world.pose,
        offset_in: offset,
        sigma_in: args.sigma,
        scans: args.scans,
        seed: world.seed,
        tolerance_in: args.tolerance,
    };
    let frames = TrialFrames::measure(&setup);
    let outcome = search(&setup, &frames, estimator.as_ref()).context("the search failed")?;
    if let Some(p) = &args.plot {
        crate::figures::phi_landscape(&setup, &frames, &outcome, config.name(), p)?;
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
        "error_per_scan_in": o.error_per_scan_in,
        "locked_in": o.locked_in,
        "tolerance_in": args.tolerance,
        "evaluations": o.evaluations,
        "iterations": o.iterations,
        "status": o.status,
        "trajectory": o.trajectory,
    });
    Ok(serde_json::to_string_pretty(&doc)? + "\n")
}

fn to_text(config: &EstimatorConfig, args: &EstimateArgs, o: &TrialOutcome) -> String {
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
    )
}
