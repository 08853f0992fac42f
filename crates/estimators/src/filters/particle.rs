//! `particle`: a particle filter over the horizontal position.

use super::likelihood::{checks, likelihood_params, FrameLikelihood, Likelihood};
use super::point_mass::check_common;
use super::{effective_size, gaussian_log_density, normalise, standard_normal, Moments};
use crate::core::{
    Estimate, Estimator, EstimatorError, EstimatorParams, FrameInput, HeadingEstimate, ParamError, SearchInput, Status,
    Tracker,
};
use crate::heading::{at_heading, heading_frame};
use crate::search::{in_range, positive, Search};
use crate::uncertainty::assess;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

#[path = "particle_params.rs"]
mod params;
pub use params::ParticleParams;

/// A particle filter with progressive correction.
///
/// The particles start from the prior `N(start, sigma^2 I)`, drawn with a
/// `ChaCha8Rng` seeded from the first frame's seed (for `estimate()`, the
/// search seed). Each frame (one [`Tracker::update`]), with a `ChaCha8Rng`
/// seeded from the frame's seed:
///
/// 1. *Predict* (between frames): every particle moves by `motion_in` plus
///    `N(0, process_noise_in^2 I)`.
/// 2. *Correct* in stages (progressive correction, Oudjane and Musso): the
///    likelihood `L` (the point-mass filter's mixture) is applied as
///    `L^beta_1 L^beta_2 ...`, `sum beta = 1`, each `beta` the largest that
///    keeps the effective sample size `1 / sum w^2` at `ess_threshold`
///    times the particles (bisection; all that remains at stage
///    `max_stages`, [`Status::IterationLimit`]). Between stages the
///    particles are resampled (systematic) and each makes one Metropolis
///    move that leaves `prior * L^(beta_1 + ... + beta_k)` invariant: a
///    Gaussian step of covariance `(2.38 move_scale)^2 / 2` times the
///    particles' covariance, accepted with the ratio of that density (the
///    prior is the first frame's Gaussian, later a Gaussian fit of the
///    predicted particles). A peaked likelihood is thus approached gradually
///    instead of collapsing the weights onto one particle, and the moves
///    keep the particles diverse without biasing them. Cost: one
///    evaluation per particle for the first stage and per move.
/// 3. The estimate is taken from the weighted particles; then, if the
///    effective size is below `ess_threshold`, they are resampled
///    (systematic) and roughened for the next frame: each moves by `N(0,
///    (K E_j / sqrt(N))^2)` along x and y, `K = roughening`, `E_j` the
///    extent of the particles along the axis (Gordon et al. 1993).
///
/// The estimate: `position` the weighted mean, `covariance` the weighted
/// covariance, `map_position` the weighted mean of the densest bin of a
/// histogram with bins of two kernel bandwidths (Silverman) along each
/// axis, `multimodality` the weight outside the bins connected to it
/// through bins of at least 1e-3 of its weight, `suspect` when that exceeds
/// `multimodal_mass` or the residuals at the mean fail the consistency
/// test, `degeneracy` from the Fisher information at the mean.
/// `iterations` counts the stages.
///
/// With a heading search (the criterion's frame carries a
/// [`HeadingFrame`](crate::HeadingFrame) with `sigma_deg > 0`) the state is
/// `(x, y, heading)`: each particle also carries a heading offset from the
/// INS heading, drawn from `N(0, sigma_deg^2)` at the first such frame and
/// drifting by `heading_process_noise_deg` per frame; its likelihood is the
/// frame's on the scan rotated by it (the criterion rebuilt per particle,
/// about twice an evaluation's cost), the moves step in heading too (scaled
/// to the particles' heading spread), and the estimate's `heading` is the
/// weighted mean offset with its variance; Phi and the checks are at the
/// mean heading.
#[derive(Debug, Clone, PartialEq)]
pub struct Particle {
    params: ParticleParams,
    pub(super) likelihood: Likelihood,
}

impl Particle {
    /// The validated parameters.
    pub fn params(&self) -> &ParticleParams {
        &self.params
    }
}

#[path = "particle_math.rs"]
mod math;
use math::*;

/// The particle filter's state across frames.
pub struct ParticleTracker<'e> {
    filter: &'e Particle,
    start: [f64; 2],
    sigma_in: f64,
    /// The particles, once the first frame has drawn them.
    cloud: Option<Cloud>,
    position: [f64; 2],
}

/// Particles: positions, heading offsets (with a heading search) and
/// normalised weights.
#[derive(Debug, Clone)]
struct Cloud {
    points: Vec<[f64; 2]>,
    headings: Option<Vec<f64>>,
    w: Vec<f64>,
}

impl ParticleTracker<'_> {
    fn step(&mut self, frame: &FrameInput<'_>) -> Result<Estimate, EstimatorError> {
        let p = &self.filter.params;
        let n = p.particles;
        let mut rng = ChaCha8Rng::seed_from_u64(frame.seed);
        let criterion = frame.criterion;
        let heading = heading_frame(criterion);
        let first = self.cloud.is_none();
        let Cloud { mut points, headings, mut w } = match self.cloud.clone() {
            None => {
                let start = [self.start[0] + frame.motion_in[0], self.start[1] + frame.motion_in[1]];
                let s = self.sigma_in;
                let points = (0..n)
                    .map(|_| [start[0] + s * standard_normal(&mut rng), start[1] + s * standard_normal(&mut rng)])
                    .collect();
                Cloud { points, headings: None, w: vec![1.0 / n as f64; n] }
            }
            Some(mut cloud) => {
                let q = p.process_noise_in;
                for x in cloud.points.iter_mut() {
                    x[0] += frame.motion_in[0];
                    x[1] += frame.motion_in[1];
                    if q > 0.0 {
                        x[0] += q * standard_normal(&mut rng);
                        x[1] += q * standard_normal(&mut rng);
                    }
                }
                cloud
            }
        };
        // With a heading search each particle carries a heading offset: drawn
        // from N(0, sigma_deg^2) the first time, then carried (with drift).
        let mut headings = match (heading, headings) {
            (None, _) => None,
            (Some(h), None) => Some((0..n).map(|_| h.sigma_deg * standard_normal(&mut rng)).collect::<Vec<f64>>()),
            (Some(_), Some(mut v)) => {
                if p.heading_process_noise_deg > 0.0 {
                    v.iter_mut().for_each(|d| *d += p.heading_process_noise_deg * standard_normal(&mut rng));
                }
                Some(v)
            }
        };
        // The search starts at the prior mean: the start itself for the first frame.
        let prior = if first {
            Moments {
                mean: [self.start[0] + frame.motion_in[0], self.start[1] + frame.motion_in[1]],
                cov: [[self.sigma_in.powi(2), 0.0], [0.0, self.sigma_in.powi(2)]],
            }
        } else {
            Moments::of(points.iter().copied(), &w)
        };
        let heading_prior = match (&headings, heading) {
            (Some(v), Some(h)) => {
                if first {
                    (0.0, h.sigma_deg.powi(2))
                } else {
                    mean_var(v, &w)
                }
            }
            _ => (0.0, 0.0),
        };
        let input = SearchInput { criterion, start: prior.mean, sigma_in: self.sigma_in, seed: frame.seed };
        let (mut search, _) = Search::start(&input, 0.0)?;
        let mut likelihood = FrameLikelihood::new(&self.filter.likelihood, criterion, prior.mean);
        let mut elsewhere = 0;
        let mut log_lik_at = |x: [f64; 2], d: f64| match heading {
            Some(h) => {
                let (l, k) = likelihood.log_likelihood_at(x, &h, d);
                elsewhere += k;
                l
            }
            None => likelihood.log_likelihood(x),
        };
        let target = p.ess_threshold * n as f64;
        // The prior density the moves keep: the prior itself for the first
        // frame, a Gaussian fit of the predicted particles afterwards.
        let prior_cov = [[prior.cov[0][0] + 1e-12, prior.cov[0][1]], [prior.cov[1][0], prior.cov[1][1] + 1e-12]];
        // With a heading: the prior as a Gaussian in (x, y, heading), which keeps
        // the correlation of position and heading across frames.
        let prior3 = match (&headings, heading) {
            (Some(v), Some(_)) => {
                let (m, c) = if first {
                    let (s, t) = (self.sigma_in.powi(2), heading_prior.1);
                    ([prior.mean[0], prior.mean[1], 0.0], [[s, 0.0, 0.0], [0.0, s, 0.0], [0.0, 0.0, t]])
                } else {
                    moments3(&points, v, &w)
                };
                let c = [0, 1, 2].map(|i| [0, 1, 2].map(|j| c[i][j] + if i == j { 1e-12 } else { 0.0 }));
                cholesky3(c).map(|l| (m, l))
            }
            _ => None,
        };
        let log_prior = |x: [f64; 2], d: f64| match &prior3 {
            Some((m, l)) => log_gauss3([x[0], x[1], d], *m, l),
            None => gaussian_log_density(x, prior.mean, prior_cov),
        };
        let heading_of = |headings: &Option<Vec<f64>>, k: usize| headings.as_ref().map_or(0.0, |v| v[k]);
        let (mut done, mut stages, mut status) = (0.0f64, 0u32, Status::Converged);
        let mut log_w: Vec<f64> = w.iter().map(|w| w.ln()).collect();
        let mut log_lik: Vec<f64> =
            points.iter().enumerate().map(|(k, x)| log_lik_at(*x, heading_of(&headings, k))).collect();
        let mut trial = Vec::with_capacity(n);
        loop {
            stages += 1;
            let reweigh = |beta: f64, out: &mut Vec<f64>| {
                let l: Vec<f64> = log_w.iter().zip(&log_lik).map(|(a, b)| a + beta * b).collect();
                normalise(&l, out)
            };
            let remaining = 1.0 - done;
            let mut beta = remaining;
            if reweigh(beta, &mut trial) == f64::NEG_INFINITY {
                return Err(EstimatorError::NoData { x: prior.mean[0], y: prior.mean[1] });
            }
            if effective_size(&trial) < target {
                if stages == p.max_stages {
                    status = Status::IterationLimit;
                } else {
                    let (mut lo, mut hi) = (0.0, remaining);
                    for _ in 0..50 {
                        let mid = 0.5 * (lo + hi);
                        reweigh(mid, &mut trial);
                        if effective_size(&trial) >= target {
                            lo = mid;
                        } else {
                            hi = mid;
                        }
                    }
                    beta = lo.max(remaining * 1e-12);
                    reweigh(beta, &mut trial);
                }
            }
            std::mem::swap(&mut w, &mut trial);
            done = if beta == remaining { 1.0 } else { done + beta };
            if done >= 1.0 || status == Status::IterationLimit {
                break;
            }
            // Resample, then one Metropolis move per particle that keeps
            // prior * L^done: a Gaussian random walk scaled to the cloud.
            let picked = systematic_resample(&w, &mut rng);
            points = picked.iter().map(|&k| points[k]).collect();
            log_lik = picked.iter().map(|&k| log_lik[k]).collect();
            headings = headings.map(|v| picked.iter().map(|&k| v[k]).collect());
            let uniform = vec![1.0 / n as f64; n];
            let m = Moments::of(points.iter().copied(), &uniform);
            let step = p.move_scale * 2.38 / if heading.is_some() { 3f64.sqrt() } else { 2f64.sqrt() };
            if let Some(v) = headings.as_mut() {
                // Correlated steps in (x, y, heading).
                let (_, c) = moments3(&points, v, &uniform);
                if let Some(l) = cholesky3(c) {
                    for k in 0..n {
                        let x = [points[k][0], points[k][1], v[k]];
                        let z = [standard_normal(&mut rng), standard_normal(&mut rng), standard_normal(&mut rng)];
                        let y: [f64; 3] = [0, 1, 2].map(|i| x[i] + step * (0..=i).map(|j| l[i][j] * z[j]).sum::<f64>());
                        let ly = log_lik_at([y[0], y[1]], y[2]);
                        let log_ratio = log_prior([y[0], y[1]], y[2]) + done * ly
                            - log_prior([x[0], x[1]], x[2])
                            - done * log_lik[k];
                        let u: f64 = rng.random::<f64>();
                        if u.ln() < log_ratio {
                            points[k] = [y[0], y[1]];
                            v[k] = y[2];
                            log_lik[k] = ly;
                        }
                    }
                }
            } else if let Some(l) = cholesky(m.cov).map(|l| l.map(|r| r.map(|v| v * step))) {
                for k in 0..n {
                    let x = points[k];
                    let (z0, z1) = (standard_normal(&mut rng), standard_normal(&mut rng));
                    let y = [x[0] + l[0][0] * z0, x[1] + l[1][0] * z0 + l[1][1] * z1];
                    let ly = log_lik_at(y, 0.0);
                    let log_ratio = log_prior(y, 0.0) + done * ly - log_prior(x, 0.0) - done * log_lik[k];
                    let u: f64 = rng.random::<f64>();
                    if u.ln() < log_ratio {
                        points[k] = y;
                        log_lik[k] = ly;
                    }
                }
            }
            w = uniform;
            log_w = w.iter().map(|w| w.ln()).collect();
            let m = Moments::of(points.iter().copied(), &w);
            search.record(m.mean, search.phi(m.mean), m.cov[0][0].max(m.cov[1][1]).sqrt());
        }
        let m = Moments::of(points.iter().copied(), &w);
        let (mode, multimodality) = mode_and_multimodality(&points, &w, &m);
        let estimated_heading = headings.as_ref().map(|v| mean_var(v, &w));
        // Phi at the mean (and the mean heading).
        let phi = match (heading, estimated_heading) {
            (Some(h), Some((d, _))) => {
                let (phi, k) = at_heading(criterion, &h, d, |c| c.value(m.mean).phi).unwrap_or((f64::INFINITY, 0));
                elsewhere += k;
                phi
            }
            _ => search.phi(m.mean),
        };
        search.record(m.mean, phi, m.cov[0][0].max(m.cov[1][1]).sqrt());
        search.add_evaluations(elsewhere);
        let mut e = search.finish_unchecked(m.mean, phi, u64::from(stages), status);
        e.covariance = Some(m.cov);
        e.map_position = Some(mode);
        e.multimodality = Some(multimodality);
        e.suspect = multimodality > p.multimodal_mass;
        let checks = checks(&self.filter.likelihood, p.suspect_probability, p.degenerate_std_in);
        match (heading, estimated_heading) {
            (Some(h), Some((d, var))) => {
                at_heading(criterion, &h, d, |c| assess(c, &mut e, &checks, false));
                e.heading = Some(HeadingEstimate { offset_deg: d, variance_deg2: Some(var) });
            }
            _ => assess(criterion, &mut e, &checks, false),
        }
        if effective_size(&w) < target {
            let picked = systematic_resample(&w, &mut rng);
            points = picked.iter().map(|&k| points[k]).collect();
            headings = headings.map(|v| picked.iter().map(|&k| v[k]).collect());
            roughen(&mut points, p.roughening, &mut rng);
            if let Some(v) = headings.as_mut() {
                let (lo, hi) = v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), d| (a.min(*d), b.max(*d)));
                let sd = p.roughening * (hi - lo) / (n as f64).sqrt();
                v.iter_mut().for_each(|d| *d += sd * standard_normal(&mut rng));
            }
            w = vec![1.0 / n as f64; n];
        }
        self.cloud = Some(Cloud { points, headings, w });
        self.position = m.mean;
        Ok(e)
    }
}

impl Tracker for ParticleTracker<'_> {
    fn update(&mut self, frame: &FrameInput<'_>) -> Result<Estimate, EstimatorError> {
        self.step(frame)
    }

    fn position(&self) -> [f64; 2] {
        self.position
    }
}

impl Estimator for Particle {
    fn name(&self) -> &'static str {
        ParticleParams::NAME
    }

    fn estimate(&self, input: &SearchInput) -> Result<Estimate, EstimatorError> {
        let mut tracker = self.tracker_at(input.start, input.sigma_in);
        tracker.step(&FrameInput { criterion: input.criterion, motion_in: [0.0, 0.0], seed: input.seed })
    }

    fn tracker<'a>(&'a self, start: [f64; 2], sigma_in: f64) -> Box<dyn Tracker + 'a> {
        Box::new(self.tracker_at(start, sigma_in))
    }
}

impl Particle {
    fn tracker_at(&self, start: [f64; 2], sigma_in: f64) -> ParticleTracker<'_> {
        ParticleTracker { filter: self, start, sigma_in, cloud: None, position: start }
    }
}
