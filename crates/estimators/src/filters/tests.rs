use super::*;
use crate::core::{BeamResidual, Criterion, Estimator, EstimatorParams, Evaluation, FrameInput, SearchInput, Tracker};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::cell::Cell;

/// A linear-Gaussian frame: beam `i` measures `y_i = a_i . p + g_i n_i`,
/// residual `y_i - a_i . p` with gain `g_i` (variance `g_i^2 sigma0^2`).
struct Linear {
    rows: Vec<([f64; 2], f64, f64)>,
    evaluations: Cell<u64>,
}

impl Linear {
    fn residual(&self, row: &([f64; 2], f64, f64), p: [f64; 2]) -> f64 {
        row.1 - (row.0[0] * p[0] + row.0[1] * p[1])
    }
}

impl Criterion for Linear {
    fn name(&self) -> &'static str {
        "linear"
    }
    fn value(&self, p: [f64; 2]) -> Evaluation {
        self.evaluations.set(self.evaluations.get() + 1);
        Evaluation { phi: self.rows.iter().map(|r| self.residual(r, p).powi(2)).sum(), beams: self.rows.len() }
    }
    fn gradient(&self, _: [f64; 2]) -> Option<[f64; 2]> {
        None
    }
    fn residuals(&self, p: [f64; 2]) -> Vec<f64> {
        self.evaluations.set(self.evaluations.get() + 1);
        self.rows.iter().map(|r| self.residual(r, p)).collect()
    }
    fn evaluations(&self) -> u64 {
        self.evaluations.get()
    }
    fn is_piecewise_constant(&self) -> bool {
        false
    }
    fn beam_residuals(&self, p: [f64; 2], out: &mut Vec<BeamResidual>) -> bool {
        self.evaluations.set(self.evaluations.get() + 1);
        out.clear();
        out.extend(self.rows.iter().map(|r| BeamResidual {
            residual: Some(self.residual(r, p)),
            range_in: 0.0,
            gain: r.2,
            slope: None,
        }));
        true
    }
}

/// The Kalman filter of the same model, in information form.
struct Kalman {
    mean: [f64; 2],
    cov: [[f64; 2]; 2],
}

fn inverse(m: [[f64; 2]; 2]) -> [[f64; 2]; 2] {
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    [[m[1][1] / det, -m[0][1] / det], [-m[1][0] / det, m[0][0] / det]]
}

impl Kalman {
    fn predict(&mut self, motion: [f64; 2], q: f64) {
        self.mean = [self.mean[0] + motion[0], self.mean[1] + motion[1]];
        self.cov[0][0] += q * q;
        self.cov[1][1] += q * q;
    }

    fn update(&mut self, frame: &Linear, variance: f64) {
        let mut info = inverse(self.cov);
        let p0 = self.mean;
        let mut vec = [info[0][0] * p0[0] + info[0][1] * p0[1], info[1][0] * p0[0] + info[1][1] * p0[1]];
        for (a, y, g) in &frame.rows {
            let v = g * g * variance;
            for i in 0..2 {
                for j in 0..2 {
                    info[i][j] += a[i] * a[j] / v;
                }
                vec[i] += a[i] * y / v;
            }
        }
        self.cov = inverse(info);
        let c = self.cov;
        self.mean = [c[0][0] * vec[0] + c[0][1] * vec[1], c[1][0] * vec[0] + c[1][1] * vec[1]];
    }
}

/// Frames of the linear model along a path with the given motions.
fn linear_frames(rng: &mut ChaCha8Rng, truth: [f64; 2], motions: &[[f64; 2]]) -> Vec<Linear> {
    let mut p = truth;
    motions
        .iter()
        .map(|m| {
            p = [p[0] + m[0], p[1] + m[1]];
            let rows = (0..5)
                .map(|_| {
                    let angle: f64 = rng.random_range(0.0..std::f64::consts::PI);
                    let a = [angle.cos(), angle.sin()];
                    let g: f64 = rng.random_range(0.5..2.0);
                    let y = a[0] * p[0] + a[1] * p[1] + g * standard_normal(rng);
                    (a, y, g)
                })
                .collect();
            Linear { rows, evaluations: Cell::new(0) }
        })
        .collect()
}

fn run_filter(
    estimator: &dyn Estimator,
    frames: &[Linear],
    motions: &[[f64; 2]],
    start: [f64; 2],
    sigma: f64,
) -> Vec<crate::Estimate> {
    let mut tracker = estimator.tracker(start, sigma);
    frames
        .iter()
        .zip(motions)
        .enumerate()
        .map(|(k, (f, m))| tracker.update(&FrameInput { criterion: f, motion_in: *m, seed: 40 + k as u64 }).unwrap())
        .collect()
}

fn gaussian_point_mass(q: f64) -> PointMass {
    PointMassParams { sigma0_sq: 1.0, sigma1_sq: 0.0, outlier_fraction: 0.0, process_noise_in: q, ..Default::default() }
        .check()
        .unwrap()
}

#[test]
fn the_point_mass_posterior_over_a_gaussian_likelihood_is_the_kalman_solution() {
    for (case, q) in [0.0, 0.04, 0.6].into_iter().enumerate() {
        let mut rng = ChaCha8Rng::seed_from_u64(case as u64);
        let motions = [[0.0, 0.0], [1.5, -0.5], [0.8, 0.9], [-0.3, 1.2]];
        let truth = [100.0, -50.0];
        let frames = linear_frames(&mut rng, truth, &motions);
        let (start, sigma) = ([103.0, -52.0], 4.0);
        let estimates = run_filter(&gaussian_point_mass(q), &frames, &motions, start, sigma);
        let mut kalman = Kalman { mean: start, cov: [[sigma * sigma, 0.0], [0.0, sigma * sigma]] };
        for (k, (frame, e)) in frames.iter().zip(&estimates).enumerate() {
            kalman.predict(motions[k], if k == 0 { 0.0 } else { q });
            kalman.update(frame, 1.0);
            let cov = e.covariance.unwrap();
            for i in 0..2 {
                let sd = kalman.cov[i][i].sqrt();
                assert!(
                    (e.position[i] - kalman.mean[i]).abs() < 0.02 * sd,
                    "q {q} frame {k} axis {i}: mean {} vs {} (sd {sd})",
                    e.position[i],
                    kalman.mean[i]
                );
                assert!(
                    (cov[i][i] / kalman.cov[i][i] - 1.0).abs() < 0.03,
                    "q {q} frame {k}: cov {cov:?} vs {:?}",
                    kalman.cov
                );
            }
            let r = |c: [[f64; 2]; 2]| c[0][1] / (c[0][0] * c[1][1]).sqrt();
            assert!((r(cov) - r(kalman.cov)).abs() < 0.02, "q {q} frame {k}: {cov:?} vs {:?}", kalman.cov);
            assert!(!e.suspect && e.multimodality.unwrap() < 0.01, "{e:?}");
        }
    }
}

#[test]
fn the_particle_posterior_over_a_gaussian_likelihood_is_near_the_kalman_solution() {
    let q = 0.3;
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let motions = [[0.0, 0.0], [1.5, -0.5], [0.8, 0.9], [-0.3, 1.2]];
    let frames = linear_frames(&mut rng, [100.0, -50.0], &motions);
    let (start, sigma) = ([103.0, -52.0], 4.0);
    let particle = ParticleParams {
        particles: 2000,
        sigma0_sq: 1.0,
        sigma1_sq: 0.0,
        outlier_fraction: 0.0,
        process_noise_in: q,
        ..Default::default()
    }
    .check()
    .unwrap();
    let estimates = run_filter(&particle, &frames, &motions, start, sigma);
    let mut kalman = Kalman { mean: start, cov: [[sigma * sigma, 0.0], [0.0, sigma * sigma]] };
    for (k, (frame, e)) in frames.iter().zip(&estimates).enumerate() {
        kalman.predict(motions[k], if k == 0 { 0.0 } else { q });
        kalman.update(frame, 1.0);
        let cov = e.covariance.unwrap();
        for i in 0..2 {
            let sd = kalman.cov[i][i].sqrt();
            assert!(
                (e.position[i] - kalman.mean[i]).abs() < 0.15 * sd,
                "frame {k} axis {i}: {:?} vs {:?}",
                e.position,
                kalman.mean
            );
            assert!((cov[i][i] / kalman.cov[i][i] - 1.0).abs() < 0.2, "frame {k}: cov {cov:?} vs {:?}", kalman.cov);
        }
    }
}

/// Two equal wells 12 in apart: `r = distance to the nearer`.
struct TwoWells {
    evaluations: Cell<u64>,
}

impl TwoWells {
    fn r(&self, p: [f64; 2]) -> f64 {
        let d = |c: [f64; 2]| (p[0] - c[0]).hypot(p[1] - c[1]);
        d([-6.0, 0.0]).min(d([6.0, 0.0]))
    }
}

impl Criterion for TwoWells {
    fn name(&self) -> &'static str {
        "two-wells"
    }
    fn value(&self, p: [f64; 2]) -> Evaluation {
        self.evaluations.set(self.evaluations.get() + 1);
        Evaluation { phi: self.r(p).powi(2), beams: 1 }
    }
    fn gradient(&self, _: [f64; 2]) -> Option<[f64; 2]> {
        None
    }
    fn residuals(&self, p: [f64; 2]) -> Vec<f64> {
        vec![self.r(p)]
    }
    fn evaluations(&self) -> u64 {
        self.evaluations.get()
    }
    fn is_piecewise_constant(&self) -> bool {
        false
    }
    fn beam_residuals(&self, p: [f64; 2], out: &mut Vec<BeamResidual>) -> bool {
        self.evaluations.set(self.evaluations.get() + 1);
        out.clear();
        out.push(BeamResidual { residual: Some(self.r(p)), range_in: 0.0, gain: 1.0, slope: None });
        true
    }
}

#[test]
fn a_bimodal_posterior_is_suspect_and_a_unimodal_one_is_not() {
    let c = TwoWells { evaluations: Cell::new(0) };
    let pm = PointMassParams { sigma0_sq: 1.0, outlier_fraction: 0.0, ..Default::default() }.check().unwrap();
    let pf = ParticleParams { sigma0_sq: 1.0, outlier_fraction: 0.0, particles: 1000, ..Default::default() }
        .check()
        .unwrap();
    for estimator in [&pm as &dyn Estimator, &pf] {
        let e = estimator.estimate(&SearchInput { criterion: &c, start: [0.0, 0.5], sigma_in: 10.0, seed: 3 }).unwrap();
        let m = e.multimodality.unwrap();
        assert!(m > 0.3 && e.suspect, "{}: multimodality {m}", estimator.name());
        // The mean lies between the wells, the maximum in one of them.
        assert!(e.position[0].abs() < 2.0, "{:?}", e.position);
        assert!((e.map_position.unwrap()[0].abs() - 6.0).abs() < 1.0, "{:?}", e.map_position);
        // Near one well, the prior picks it.
        let e = estimator.estimate(&SearchInput { criterion: &c, start: [5.0, 0.5], sigma_in: 2.0, seed: 3 }).unwrap();
        assert!(e.multimodality.unwrap() < 0.05 && !e.suspect, "{}: {e:?}", estimator.name());
        assert!((e.position[0] - 6.0).abs() < 0.5);
    }
}

#[test]
fn params_are_checked_by_name() {
    let bad = |p: PointMassParams| p.check().unwrap_err().param;
    assert_eq!(bad(PointMassParams { cells: 3, ..Default::default() }), "cells");
    assert_eq!(bad(PointMassParams { outlier_fraction: 1.0, ..Default::default() }), "outlier_fraction");
    assert_eq!(bad(PointMassParams { sigma0_sq: 0.0, ..Default::default() }), "sigma0_sq");
    assert_eq!(bad(PointMassParams { process_noise_in: -1.0, ..Default::default() }), "process_noise_in");
    let bad = |p: ParticleParams| p.check().unwrap_err().param;
    assert_eq!(bad(ParticleParams { ess_threshold: 1.0, ..Default::default() }), "ess_threshold");
    assert_eq!(bad(ParticleParams { particles: 2, ..Default::default() }), "particles");
    assert_eq!(bad(ParticleParams { multimodal_mass: 0.0, ..Default::default() }), "multimodal_mass");
}

#[path = "terrain_tests.rs"]
mod terrain;

/// The height likelihood's variance: one noisy exact-bilinear frame on
/// fBm terrain, the prior centred 12 in off the truth (sigma 12 in), the
/// point-mass posterior's NEES averaged over seeded frames, poses and
/// directions lies in its 99% chi-square band (1.95 here). With the height
/// residual's gain `|d_z + grad h . d_xy|` taken only at the prior mean,
/// 12 in off, a beam whose tip sat on a shallow slope there was scaled by
/// the wrong gain (up to 1 / 0.001) and the posterior was far too narrow
/// (mean NEES 41.7 here; 116 in the global-bayesian suite, growing with the
/// offset); with the gain at the grid's centre but the linear variance
/// `D^2 sigma_R^2` it was 3.4 (3.2 with `D` of the noise-free hit): the tip
/// of a long beam moves inches along it with the noise, over the bilinear
/// surface's changing slope.
#[test]
fn the_height_posterior_is_consistent_from_an_offset_prior() {
    use crate::criteria::{CriterionKind, DropoutPolicy};
    use crate::uncertainty::{nees, nees_mean_band};
    use terrain_sim::{Pose, RangeNoise, Ranging, ScanPattern, Scanner, TerrainSpec};
    let map = TerrainSpec::parse("fbm").unwrap().build().unwrap();
    let pm = PointMassParams::default().check().unwrap();
    let scanner = Scanner::new(ScanPattern::thesis(), Ranging::ExactBilinear);
    let mut total = 0.0;
    let trials = 48;
    for k in 0..trials {
        let pose = Pose {
            x_in: 150.0 + 24.0 * (k % 4) as f64,
            y_in: -303.125 + 20.0 * (k / 4 % 3) as f64,
            ..Pose::reference()
        };
        let scan = scanner.prepare(&pose);
        let mut m = scan.ranges(&map, pose.position());
        RangeNoise::default().apply(&mut m, 29, k as u64);
        let c = CriterionKind::Height.build(&map, &scan, &m, pose.z_in, DropoutPolicy::MeanScaled);
        let angle = k as f64 * 2.399_963;
        let start = [pose.x_in + 12.0 * angle.cos(), pose.y_in + 12.0 * angle.sin()];
        let e = pm.estimate(&SearchInput { criterion: &*c, start, sigma_in: 12.0, seed: k as u64 }).unwrap();
        let error = [e.position[0] - pose.x_in, e.position[1] - pose.y_in];
        assert!(error[0].hypot(error[1]) < 3.0, "trial {k}: error {error:?}");
        total += nees(error, e.covariance.unwrap()).unwrap();
    }
    let mean = total / trials as f64;
    let (lo, hi) = nees_mean_band(trials, 2, 0.99);
    assert!((lo..=hi).contains(&mean), "mean NEES {mean} outside [{lo}, {hi}]");
}

/// The grid [`PointMassTracker::posterior`] hands out is the posterior the
/// estimate summarises: its masses sum to 1, their mean and covariance over
/// the node positions are the estimate's, and [`PosteriorGrid::node_at`]
/// finds every node from its own position (and none far outside the grid).
#[test]
fn the_posterior_grid_is_the_estimates_posterior() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let motions = [[0.0, 0.0], [1.0, 0.5], [0.0, 0.0]];
    let frames = linear_frames(&mut rng, [100.0, -50.0], &motions);
    let pm = gaussian_point_mass(0.1);
    let mut tracker = pm.point_mass_tracker([102.0, -51.0], 3.0);
    assert!(tracker.posterior().is_none(), "no frame yet");
    for (k, (f, m)) in frames.iter().zip(motions).enumerate() {
        let e = tracker.update(&FrameInput { criterion: f, motion_in: m, seed: k as u64 }).unwrap();
        let g = tracker.posterior().unwrap();
        assert_eq!((g.centres_in.len(), g.masses.len()), (g.n * g.n, g.n * g.n));
        let total: f64 = g.masses.iter().sum();
        assert!((total - 1.0).abs() < 1e-12, "frame {k}: masses sum to {total}");
        let mean = g.centres_in.iter().zip(&g.masses).fold([0.0; 2], |a, (c, w)| [a[0] + w * c[0], a[1] + w * c[1]]);
        let cov = g.centres_in.iter().zip(&g.masses).fold([[0.0; 2]; 2], |mut a, (c, w)| {
            let d = [c[0] - mean[0], c[1] - mean[1]];
            for i in 0..2 {
                for j in 0..2 {
                    a[i][j] += w * d[i] * d[j];
                }
            }
            a
        });
        let ec = e.covariance.unwrap();
        for i in 0..2 {
            assert!((mean[i] - e.position[i]).abs() < 1e-9 * (1.0 + mean[i].abs()), "frame {k}: {mean:?} vs {e:?}");
            for j in 0..2 {
                assert!((cov[i][j] - ec[i][j]).abs() < 1e-9 * ec[0][0].max(ec[1][1]), "frame {k}: {cov:?} vs {ec:?}");
            }
        }
        for (node, c) in g.centres_in.iter().enumerate() {
            assert_eq!(g.node_at(*c), Some(node), "frame {k}");
            let area = g.spacing_in[0] * g.spacing_in[1];
            assert!((g.density(node) * area - g.masses[node]).abs() <= 1e-15);
        }
        let far = [g.centre_in[0] + 10.0 * g.n as f64 * g.spacing_in[0].max(g.spacing_in[1]), g.centre_in[1]];
        assert_eq!(g.node_at(far), None);
    }
}

/// The node spacing floor on the thesis terrain (range criterion, eight
/// noisy exact-bilinear frames). At two of the global-bayesian filters
/// sweep's poses, (257.06, -336.06) and (114.55, -101.30), the rings' steps
/// make the posterior under 0.01 in across one principal axis (sd 0.007 in
/// there). With the old floor of 0.01 in the grids could not shrink to it:
/// the refinement ran to `max_levels` (`Status::IterationLimit`) and the
/// last, too coarse grid's posterior was overconfident. In that sweep, rerun
/// on the thesis terrain alone with `trials = 8` (48 trials, point-mass
/// only), 10 trials ended at the iteration limit with the 0.01 in floor and
/// their NEES after eight frames, 3.4 to 11.4, became 1.9 to 5.5 with
/// 0.001 in; the mean NEES went from 2.85 (above the 95% band of 48 trials,
/// [1.43, 2.64]) to 2.16. Here, at those two poses from two priors each:
/// with 0.01 in some frame stops at the iteration limit, with the default
/// none does, every estimate locks in, and the summed NEES drops.
#[test]
fn on_the_thesis_terrain_the_grid_floor_lets_every_frame_resolve() {
    use crate::core::Status;
    use crate::criteria::{CriterionKind, DropoutPolicy};
    use crate::uncertainty::nees;
    use terrain_sim::{Pose, RangeNoise, Ranging, ScanPattern, Scanner, TerrainSpec};
    let map = TerrainSpec::default().build().unwrap();
    let scanner = Scanner::new(ScanPattern::thesis(), Ranging::ExactBilinear);
    let cases = [([257.060957, -336.057304], [0.0, 0.0]), ([114.553078, -101.297214], [-7.3, 9.5])];
    let run = |min_spacing_in: f64| {
        let pm = PointMassParams { min_spacing_in, ..Default::default() }.check().unwrap();
        let (mut limited, mut total) = (0, 0.0);
        for (k, (xy, offset)) in cases.iter().enumerate() {
            let pose = Pose { x_in: xy[0], y_in: xy[1], ..Pose::reference() };
            let scan = scanner.prepare(&pose);
            let mut tracker = pm.tracker([pose.x_in + offset[0], pose.y_in + offset[1]], 6.0);
            let mut last = None;
            for f in 0..8 {
                let mut m = scan.ranges(&map, pose.position());
                RangeNoise::default().apply(&mut m, 31 + k as u64, f);
                let c = CriterionKind::Range.build(&map, &scan, &m, pose.z_in, DropoutPolicy::MeanScaled);
                let e = tracker.update(&FrameInput { criterion: &*c, motion_in: [0.0, 0.0], seed: f }).unwrap();
                limited += usize::from(e.status == Status::IterationLimit);
                last = Some(e);
            }
            let e = last.unwrap();
            let error = [e.position[0] - pose.x_in, e.position[1] - pose.y_in];
            assert!(error[0].hypot(error[1]) < 1.0, "floor {min_spacing_in}, case {k}: error {error:?}");
            total += nees(error, e.covariance.unwrap()).unwrap();
        }
        (limited, total)
    };
    let fine = run(PointMassParams::default().min_spacing_in);
    let coarse = run(0.01);
    assert_eq!(fine.0, 0, "frames at the iteration limit with the default floor: {fine:?}");
    assert!(coarse.0 > 0, "the 0.01 in floor never bound: {coarse:?}");
    assert!(fine.1 < coarse.1, "summed NEES {fine:?} with the default floor, {coarse:?} with 0.01 in");
}
