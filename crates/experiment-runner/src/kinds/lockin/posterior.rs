//! `[posterior]`: the point-mass filter's posterior after chosen frames at
//! the reference pose of the experiment's first terrain (noise as the
//! world's), written as `posterior.csv` (one [`PosteriorRow`] per frame and
//! grid node, from [`estimators::filters::PointMassTracker::posterior`]) and
//! drawn from that file as `plots/posterior.png`/`.svg`, one colour-map
//! panel per frame, so that `driftlock plot DIR` redraws it.

use super::trial::{TrialFrames, TrialSetup};
use super::LockInSpec;
use crate::exec::output::write_atomic;
use crate::exec::table;
use crate::seeds::mix_seed;
use anyhow::{bail, Context, Result};
use driftlock_plots::{palette, ColorMap, HeatMap, LabelledPoint, Marker, PanelGrid};
use estimators::criteria::{CriterionKind, DropoutPolicy};
use estimators::{EstimatorConfig, EstimatorParams, FrameInput, Tracker};
use serde::{Deserialize, Serialize};
use std::path::Path;
use terrain_sim::csv_float as fmt;
use terrain_sim::{Pose, RangeNoise, Scanner, Terrain};

/// `[posterior]` as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PosteriorFile {
    /// After which frames to record the posterior (ascending, 1-based).
    pub frames: Vec<u32>,
    /// INS error `[dx, dy]` of the run, inches.
    pub offset_in: [f64; 2],
    /// Assumed INS sigma, inches.
    pub sigma_in: f64,
    /// The filter: `point-mass` with parameters as the estimators take them
    /// (default `"point-mass"`).
    #[serde(default = "point_mass")]
    pub estimator: String,
}

fn point_mass() -> String {
    "point-mass".into()
}

/// `[posterior]`, checked.
#[derive(Debug, Clone, PartialEq)]
pub struct PosteriorSpec {
    /// Frames after which the posterior is recorded (ascending).
    pub frames: Vec<u32>,
    /// INS error, inches.
    pub offset_in: [f64; 2],
    /// INS sigma, inches.
    pub sigma_in: f64,
    /// The point-mass configuration.
    pub estimator: EstimatorConfig,
}

impl PosteriorFile {
    /// Checks every value.
    pub fn check(self) -> Result<PosteriorSpec> {
        if self.frames.is_empty() {
            bail!(
                "`posterior.frames` is empty: give the frames after which to record the posterior, e.g. [1, 2, 4, 8]"
            );
        }
        if self.frames.len() > 12 || !self.frames.windows(2).all(|w| w[0] < w[1]) || self.frames[0] == 0 {
            bail!("`posterior.frames` = {:?}: must be at most 12 ascending frame numbers from 1", self.frames);
        }
        if *self.frames.last().unwrap() > 100 {
            bail!("`posterior.frames` = {:?}: at most frame 100", self.frames);
        }
        for v in self.offset_in {
            if !v.is_finite() {
                bail!("`posterior.offset_in` = {:?}: must be two finite numbers of inches", self.offset_in);
            }
            crate::exec::limits::check_length("posterior.offset_in", v)?;
        }
        crate::spec::sigma("posterior.sigma_in", self.sigma_in)?;
        crate::exec::limits::check_length("posterior.sigma_in", self.sigma_in)?;
        let estimator = EstimatorConfig::parse(&self.estimator).context("`posterior.estimator`")?;
        if !matches!(estimator, EstimatorConfig::PointMass(_)) {
            bail!("`posterior.estimator` = {:?}: must be point-mass (with parameters)", self.estimator);
        }
        estimator.build().context("`posterior.estimator`")?;
        Ok(PosteriorSpec { frames: self.frames, offset_in: self.offset_in, sigma_in: self.sigma_in, estimator })
    }
}

/// One row of `posterior.csv`: a node of the point-mass grid after a frame.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PosteriorRow {
    /// Frames folded in (1-based).
    pub frame: u32,
    /// Node index `j n + i` in the grid.
    pub node: usize,
    /// Node x minus the true x, inches.
    #[serde(with = "fmt::float")]
    pub dx_in: f64,
    /// Node y minus the true y, inches.
    #[serde(with = "fmt::float")]
    pub dy_in: f64,
    /// The larger node spacing of the grid, inches.
    #[serde(with = "fmt::float")]
    pub spacing_in: f64,
    /// The node's posterior mass (the frame's masses sum to 1).
    #[serde(with = "fmt::float")]
    pub mass: f64,
    /// Mass over cell area, per square inch.
    #[serde(with = "fmt::float")]
    pub density_in2: f64,
}

/// Runs the filter over the frames and writes `posterior.csv`.
pub(crate) fn write(
    dir: &Path,
    spec: &LockInSpec,
    p: &PosteriorSpec,
    terrain: &Terrain,
    scanner: &Scanner,
    noise: RangeNoise,
) -> Result<()> {
    let seed = mix_seed(spec.header.seed, 0x9057_E410);
    let rows = rows(p, terrain, scanner, noise, spec.criterion, spec.dropouts, seed)?;
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in &rows {
        w.serialize(r)?;
    }
    write_atomic(&dir.join("posterior.csv"), &w.into_inner().map_err(|e| anyhow::anyhow!("{e}"))?)
}

/// The point-mass filter from the INS position (the reference pose plus
/// `p.offset_in`) over noisy frames measured at the reference pose on
/// `terrain` (also the map): its grid after each of `p.frames`.
fn rows(
    p: &PosteriorSpec,
    terrain: &Terrain,
    scanner: &Scanner,
    noise: RangeNoise,
    criterion: CriterionKind,
    dropouts: DropoutPolicy,
    seed: u64,
) -> Result<Vec<PosteriorRow>> {
    let EstimatorConfig::PointMass(params) = &p.estimator else { unreachable!("checked") };
    let filter = params.check().map_err(anyhow::Error::new)?;
    let pose = Pose::reference();
    let setup = TrialSetup {
        truth: terrain,
        map: terrain,
        fusing: None,
        scanner,
        noise,
        criterion,
        dropouts,
        true_pose: pose,
        offset_in: p.offset_in,
        heading_error_deg: 0.0,
        heading_sigma_deg: 0.0,
        sigma_in: p.sigma_in,
        scans: *p.frames.last().unwrap(),
        seed,
        tolerance_in: 3.0, // unused: only the frames are measured
    };
    let frames = TrialFrames::measure(&setup);
    let ins = [pose.x_in + p.offset_in[0], pose.y_in + p.offset_in[1]];
    let mut tracker = filter.point_mass_tracker(ins, p.sigma_in);
    let mut rows = Vec::new();
    for (k, measured) in frames.frames().iter().enumerate() {
        let criterion = criterion.build(terrain, frames.scan(), measured, pose.z_in, dropouts);
        let input = FrameInput { criterion: &*criterion, motion_in: [0.0, 0.0], seed: mix_seed(seed, 1 + k as u64) };
        tracker.update(&input).context("posterior: the point-mass filter failed").context(crate::RuntimeFailure)?;
        let frame = k as u32 + 1;
        if !p.frames.contains(&frame) {
            continue;
        }
        let grid = tracker.posterior().expect("a frame has been folded in");
        let spacing = grid.spacing_in[0].max(grid.spacing_in[1]);
        for (node, (c, &mass)) in grid.centres_in.iter().zip(&grid.masses).enumerate() {
            rows.push(PosteriorRow {
                frame,
                node,
                dx_in: c[0] - pose.x_in,
                dy_in: c[1] - pose.y_in,
                spacing_in: spacing,
                mass,
                density_in2: grid.density(node),
            });
        }
    }
    Ok(rows)
}

/// Draws `plots/posterior.png` and `.svg` from `dir/posterior.csv` (nothing
/// without the file): per frame, the density resampled onto an 81 x 81
/// raster over the posterior mean +- 4 standard deviations per axis (and the
/// truth), each raster cell taking its nearest node's density (empty beyond
/// one node spacing from every node).
pub(crate) fn draw(dir: &Path, spec: &LockInSpec) -> Result<()> {
    let path = dir.join("posterior.csv");
    let Some(p) = spec.posterior.as_ref().filter(|_| path.is_file()) else { return Ok(()) };
    let subtitle = format!(
        "{} terrain, reference pose, INS offset {:?} in, sigma {} in, {} criterion, {} ranging, {} noise",
        spec.terrains[0].text,
        p.offset_in,
        p.sigma_in,
        spec.criterion.name(),
        spec.world.ranging.name(),
        spec.world.noise.name()
    );
    let rows: Vec<PosteriorRow> = table::read_rows(&path, &table::struct_header::<PosteriorRow>(), 1 << 24)?;
    let mut frames: Vec<u32> = rows.iter().map(|r| r.frame).collect();
    frames.dedup();
    let list: Vec<String> = frames.iter().map(u32::to_string).collect();
    let title = format!("Point-mass posterior after {} frames\n{subtitle}", list.join(", "));
    let mut grid = PanelGrid::new(title, frames.len()).size(520 * frames.len().max(2) as u32, 600);
    for &f in &frames {
        let nodes: Vec<&PosteriorRow> = rows.iter().filter(|r| r.frame == f).collect();
        let mean = nodes.iter().fold([0.0, 0.0], |m, r| [m[0] + r.mass * r.dx_in, m[1] + r.mass * r.dy_in]);
        let var = nodes.iter().fold([0.0, 0.0], |v, r| {
            [v[0] + r.mass * (r.dx_in - mean[0]).powi(2), v[1] + r.mass * (r.dy_in - mean[1]).powi(2)]
        });
        let spacing = nodes.iter().map(|r| r.spacing_in).fold(0.0, f64::max);
        let half = [0, 1].map(|i| (4.0 * var[i].sqrt()).max(2.0 * spacing));
        let lo = [(mean[0] - half[0]).min(0.0), (mean[1] - half[1]).min(0.0)];
        let hi = [(mean[0] + half[0]).max(0.0), (mean[1] + half[1]).max(0.0)];
        let n = 81;
        let at = |i: usize, a: usize| lo[a] + (hi[a] - lo[a]) * (i as f64 + 0.5) / n as f64;
        let values: Vec<f64> = (0..n * n)
            .map(|k| {
                let (x, y) = (at(k % n, 0), at(k / n, 1));
                let (d, r) = nodes.iter().fold((f64::INFINITY, None), |best, r| {
                    let d = (r.dx_in - x).hypot(r.dy_in - y);
                    if d < best.0 {
                        (d, Some(r))
                    } else {
                        best
                    }
                });
                match r {
                    Some(r) if d <= spacing => r.density_in2,
                    _ => f64::NAN,
                }
            })
            .collect();
        let hi_value = values.iter().copied().filter(|v| v.is_finite()).fold(0.0, f64::max).max(f64::MIN_POSITIVE);
        grid = grid.heat_map(
            HeatMap::new(n, n, values)
                .title(format!("after {f} frame{}", if f == 1 { "" } else { "s" }))
                .extent(lo[0], hi[0], lo[1], hi[1])
                .x_label("x - true x (in)")
                .y_label("y - true y (in)")
                .colorbar_label("density (1/in^2)")
                .colormap(ColorMap::Viridis)
                .value_range(0.0, hi_value)
                .point(LabelledPoint::new(0.0, 0.0, "truth").color(palette::WHITE).marker(Marker::Star)),
        );
    }
    let plots = dir.join("plots");
    std::fs::create_dir_all(&plots).context(crate::RuntimeFailure)?;
    for ext in ["png", "svg"] {
        grid.save(plots.join(format!("posterior.{ext}"))).context(crate::RuntimeFailure)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use terrain_sim::{NoiseKind, Ranging, ScanPattern, TerrainSpec};

    fn spec(frames: Vec<u32>) -> Result<PosteriorSpec> {
        PosteriorFile { frames, offset_in: [12.0, 6.0], sigma_in: 12.0, estimator: point_mass() }.check()
    }

    /// On the thesis terrain with Gaussian noise, from 13.4 in off: each
    /// recorded frame's masses sum to 1, the posterior holds the truth
    /// (Mahalanobis distance under 3.5) and narrows from frame 1 to 8
    /// (determinant of its covariance).
    #[test]
    fn the_posterior_narrows_over_the_frames_and_holds_the_truth() {
        let map = TerrainSpec::default().build().unwrap();
        let scanner = Scanner::new(ScanPattern::thesis(), Ranging::ExactBilinear);
        let noise = RangeNoise::of_kind(NoiseKind::Gaussian);
        let p = spec(vec![1, 2, 4, 8]).unwrap();
        let rows = rows(&p, &map, &scanner, noise, CriterionKind::Range, DropoutPolicy::MeanScaled, 11).unwrap();
        let mut dets = Vec::new();
        for f in [1, 2, 4, 8] {
            let nodes: Vec<&PosteriorRow> = rows.iter().filter(|r| r.frame == f).collect();
            assert_eq!(nodes.len(), 625, "frame {f}: a 25 x 25 grid");
            let total: f64 = nodes.iter().map(|r| r.mass).sum();
            assert!((total - 1.0).abs() < 1e-9, "frame {f}: {total}");
            let m = nodes.iter().fold([0.0; 2], |m, r| [m[0] + r.mass * r.dx_in, m[1] + r.mass * r.dy_in]);
            let c = nodes.iter().fold([0.0; 3], |c, r| {
                let d = [r.dx_in - m[0], r.dy_in - m[1]];
                [c[0] + r.mass * d[0] * d[0], c[1] + r.mass * d[0] * d[1], c[2] + r.mass * d[1] * d[1]]
            });
            let det = c[0] * c[2] - c[1] * c[1];
            // The truth is at (0, 0): its squared Mahalanobis distance.
            let d2 = (c[2] * m[0] * m[0] - 2.0 * c[1] * m[0] * m[1] + c[0] * m[1] * m[1]) / det;
            assert!(d2 < 3.5 * 3.5, "frame {f}: mean {m:?}, cov {c:?}");
            dets.push(det);
        }
        assert!(dets[3] < 0.5 * dets[0], "{dets:?}");
    }

    #[test]
    fn bad_frame_lists_and_estimators_are_refused() {
        assert!(spec(vec![1, 2, 4, 8]).is_ok());
        for bad in [vec![], vec![0, 1], vec![2, 1], vec![1, 1], vec![1, 101]] {
            assert!(spec(bad.clone()).is_err(), "{bad:?}");
        }
        let other = PosteriorFile { frames: vec![1], offset_in: [0.0; 2], sigma_in: 6.0, estimator: "particle".into() };
        assert!(other.check().unwrap_err().to_string().contains("must be point-mass"));
        let bad_sigma = PosteriorFile { frames: vec![1], offset_in: [0.0; 2], sigma_in: 0.0, estimator: point_mass() };
        assert!(bad_sigma.check().is_err());
    }
}
