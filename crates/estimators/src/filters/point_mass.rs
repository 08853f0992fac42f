//! `point-mass`: a grid Bayes filter over the horizontal position whose
//! grid follows the posterior mass and refines around it.
//!
//! Over 500 lines on purpose: the grid, its posterior, the tracker and the
//! update share private state (the grid's cells and the posterior's
//! weights); a split would open those fields to sibling modules. Its
//! parameters are in `point_mass_params.rs`.

use super::likelihood::{checks, likelihood_params, log_add, FrameLikelihood, Likelihood};
use super::{gaussian_log_density, normalise, Moments};
use crate::core::{
    Criterion, Estimate, Estimator, EstimatorError, EstimatorParams, FrameInput, HeadingEstimate, ParamError,
    SearchInput, Status, Tracker,
};
use crate::heading::{heading_frame, heading_lattice};
use crate::search::{in_range, non_negative, positive, Search};
use crate::uncertainty::assess;
use serde::{Deserialize, Serialize};

#[path = "point_mass_params.rs"]
mod params;
pub(crate) use params::check_common;
pub use params::PointMassParams;

/// Bergman's point-mass filter on an adaptive grid.
///
/// The belief is a probability mass on a grid of `cells x cells` nodes,
/// `centre + (i - c) h_0 a_0 + (j - c) h_1 a_1` (`c = (cells - 1) / 2`)
/// along orthonormal axes `a_0, a_1` with spacings `h_0, h_1`.
///
/// Each frame (one [`Tracker::update`]):
///
/// 1. *Predict*: the belief moves by the frame's `motion_in` and is convolved
///    with `N(0, q^2 I)`, `q = process_noise_in` (a three-tap kernel of
///    variance `q^2` along each axis while `q` is under half a spacing,
///    otherwise a Gaussian kernel onto a grid widened to `grid_std_scale
///    sqrt(var + q^2)`).
/// 2. *Correct, on grids that follow the mass*: the first grid is the
///    prior's (for the first frame, the prior mean +- `window_scale`
///    sigmas). On a grid, the log prior and the frame's log-likelihood are
///    evaluated at every node (one criterion evaluation per node), with
///    the height residuals' gains taken at the grid's centre (the prior
///    mean for the first grid). The
///    posterior is resolved on the grid when its standard deviation along
///    each principal axis is at least one node spacing and its effective
///    number of nodes `1 / sum w^2` at least 10. If it is, it is the
///    frame's posterior. Otherwise the likelihood is tempered, `prior *
///    L^beta` with the largest `beta` in (0, 1) whose posterior is resolved
///    (bisection): that broader posterior says where the mass is, and the
///    next grid is centred on its mean, along its principal axes, spanning
///    +- `grid_std_scale` of its standard deviations (at least
///    `min_spacing_in` per spacing). The log-likelihood near a mode is
///    smooth at the scale of the terrain, so a coarse grid sees where the
///    mode is, and tempering widens the posterior (by `1 / sqrt(beta)`)
///    until the grid resolves it. Each grid costs `cells^2` evaluations, and
///    the grids shrink by about `(cells - 1) / (2 grid_std_scale)` per
///    level, so the cost grows with the log of the window, not its square.
///    After `max_levels` grids the last one's untempered posterior stands
///    ([`Status::IterationLimit`]). When the final posterior's mean lies
///    more than one of its standard deviations (Mahalanobis) from where the
///    gains were taken, they are taken again at the mean and the last grid
///    is evaluated once more.
/// 3. Between grids the prior is evaluated at the new nodes: the
///    previous frame's posterior interpolated bilinearly in log mass inside
///    its grid, mixed with a weight 1e-3 Gaussian of four times its
///    covariance so that no position is impossible a priori.
///
/// The likelihood is the Gaussian-uniform mixture of the module docs
/// (robust to outliers; a measured beam without prediction is an outlier).
///
/// The estimate: `position` the posterior mean, `map_position` the node of
/// largest mass, `covariance` the posterior covariance,
/// `multimodality` the mass outside the connected region around the
/// maximum where the mass exceeds 1e-3 of it, `suspect` when that exceeds
/// `multimodal_mass` or the residuals at the mean fail the consistency
/// test, `degeneracy` from the Fisher information at the mean (see
/// `uncertainty`). `iterations` is the number of grids; the trajectory runs
/// from the prior mean through each refined grid's centre to the mean.
///
/// With a heading search (the criterion's frame carries a
/// [`HeadingFrame`](crate::HeadingFrame) with `sigma_deg > 0`) the state is
/// `(x, y, heading)` on a bank: one such grid belief over `(x, y)` per
/// heading offset `0, -d, +d, ...` out to `heading_window_scale` sigmas
/// (`d = heading_resolution_deg`), created at the first such frame from the
/// belief so far with weights from `N(0, sigma_deg^2)`. Each frame every
/// heading's belief is predicted and corrected with the criterion on the
/// scan rotated to that heading, and its weight multiplied by its evidence
/// `integral prior(x) L(x) dx` (summed on the final grid); headings whose
/// weight falls below 1e-9 are dropped. The estimate's `position` and
/// `covariance` are the mixture's, `heading` the weighted mean and variance
/// of the offsets, `evaluations` every heading's; Phi, status, the checks,
/// `map_position` and the trajectory are the most probable heading's, whose
/// grid [`PointMassTracker::posterior`] hands out. A frame without a heading
/// search continues from that heading's belief.
#[derive(Debug, Clone, PartialEq)]
pub struct PointMass {
    params: PointMassParams,
    pub(super) likelihood: Likelihood,
}

impl PointMass {
    /// The validated parameters.
    pub fn params(&self) -> &PointMassParams {
        &self.params
    }

    /// The tracker [`Estimator::tracker`] boxes, as its own type: its
    /// [`posterior`](PointMassTracker::posterior) is the grid.
    pub fn point_mass_tracker(&self, start: [f64; 2], sigma_in: f64) -> PointMassTracker<'_> {
        PointMassTracker {
            filter: self,
            prior: Prior::Gaussian { mean: start, sigma: sigma_in },
            sigma_in,
            position: start,
            started: false,
            bank: None,
        }
    }
}

/// A grid of `n x n` nodes.
#[derive(Debug, Clone, PartialEq)]
struct Grid {
    centre: [f64; 2],
    axes: [[f64; 2]; 2],
    spacing: [f64; 2],
    n: usize,
}

impl Grid {
    /// The grid around `m` spanning `scale` standard deviations along its
    /// principal axes, each spacing at least `min_spacing`.
    fn around(m: &Moments, scale: f64, n: usize, min_spacing: f64) -> Grid {
        let (std, axes) = m.principal();
        let half = (n - 1) as f64 / 2.0;
        let spacing = std.map(|s| (scale * s / half).max(min_spacing));
        Grid { centre: m.mean, axes, spacing, n }
    }

    #[inline]
    fn half(&self) -> f64 {
        (self.n - 1) as f64 / 2.0
    }

    /// The node `(i, j)`; node index `k = j n + i`.
    #[inline]
    fn node(&self, k: usize) -> [f64; 2] {
        let (i, j) = ((k % self.n) as f64 - self.half(), (k / self.n) as f64 - self.half());
        let (u, v) = (i * self.spacing[0], j * self.spacing[1]);
        [
            self.centre[0] + u * self.axes[0][0] + v * self.axes[1][0],
            self.centre[1] + u * self.axes[0][1] + v * self.axes[1][1],
        ]
    }

    fn nodes(&self) -> impl Iterator<Item = [f64; 2]> + Clone + '_ {
        (0..self.n * self.n).map(|k| self.node(k))
    }

    /// Continuous node coordinates `(i, j)` of `p`.
    #[inline]
    fn coords(&self, p: [f64; 2]) -> (f64, f64) {
        let d = [p[0] - self.centre[0], p[1] - self.centre[1]];
        (
            (d[0] * self.axes[0][0] + d[1] * self.axes[0][1]) / self.spacing[0] + self.half(),
            (d[0] * self.axes[1][0] + d[1] * self.axes[1][1]) / self.spacing[1] + self.half(),
        )
    }

    fn cell_area(&self) -> f64 {
        self.spacing[0] * self.spacing[1]
    }
}

/// The posterior of a frame on its grid.
#[derive(Debug, Clone, PartialEq)]
struct Posterior {
    grid: Grid,
    /// `ln` of each node's mass (normalised), floored at 60 below the largest.
    log_mass: Vec<f64>,
    moments: Moments,
}

/// Weight of the Gaussian that keeps every position possible a priori.
const DEFENSIVE: f64 = 1e-3;
/// How far below the largest a node's log mass is floored.
const LOG_FLOOR: f64 = 60.0;

impl Posterior {
    /// From unnormalised log posterior values at the grid's nodes.
    fn new(grid: Grid, log_post: &[f64], w: &mut Vec<f64>) -> Posterior {
        let log_total = normalise(log_post, w);
        let moments = Moments::of(grid.nodes(), w);
        let floor = log_post.iter().copied().fold(f64::NEG_INFINITY, f64::max) - LOG_FLOOR - log_total;
        let log_mass = log_post.iter().map(|&l| (l - log_total).max(floor)).collect();
        Posterior { grid, log_mass, moments }
    }

    /// The prior density `ln p(x)` this posterior gives the next frame.
    fn log_density(&self, p: [f64; 2]) -> f64 {
        let g = &self.grid;
        let (a, b) = g.coords(p);
        let last = (g.n - 1) as f64;
        let inside = if (0.0..=last).contains(&a) && (0.0..=last).contains(&b) {
            let (i, j) = ((a.floor() as usize).min(g.n - 2), (b.floor() as usize).min(g.n - 2));
            let (u, v) = (a - i as f64, b - j as f64);
            let at = |i: usize, j: usize| self.log_mass[j * g.n + i];
            let l = at(i, j) * (1.0 - u) * (1.0 - v)
                + at(i + 1, j) * u * (1.0 - v)
                + at(i, j + 1) * (1.0 - u) * v
                + at(i + 1, j + 1) * u * v;
            (1.0 - DEFENSIVE).ln() + l - g.cell_area().ln()
        } else {
            f64::NEG_INFINITY
        };
        let c = self.moments.cov;
        let wide = [
            [4.0 * c[0][0] + g.spacing[0].powi(2), 4.0 * c[0][1]],
            [4.0 * c[1][0], 4.0 * c[1][1] + g.spacing[1].powi(2)],
        ];
        log_add(inside, DEFENSIVE.ln() + gaussian_log_density(p, self.moments.mean, wide))
    }

    /// The mass outside the connected (8-neighbour) region of nodes around
    /// the largest whose mass exceeds 1e-3 of it.
    fn multimodality(&self) -> f64 {
        let n = self.grid.n;
        let mass: Vec<f64> = self.log_mass.iter().map(|l| l.exp()).collect();
        let (top, &max) = mass.iter().enumerate().fold((0, &0.0), |b, (k, m)| if *m > *b.1 { (k, m) } else { b });
        let mut seen = vec![false; mass.len()];
        let mut stack = vec![top];
        seen[top] = true;
        let mut inside = 0.0;
        while let Some(k) = stack.pop() {
            inside += mass[k];
            let (i, j) = ((k % n) as i64, (k / n) as i64);
            for dj in -1..=1 {
                for di in -1..=1 {
                    let (a, b) = (i + di, j + dj);
                    if a < 0 || b < 0 || a >= n as i64 || b >= n as i64 {
                        continue;
                    }
                    let q = b as usize * n + a as usize;
                    if !seen[q] && mass[q] >= 1e-3 * max {
                        seen[q] = true;
                        stack.push(q);
                    }
                }
            }
        }
        (1.0 - inside / mass.iter().sum::<f64>()).max(0.0)
    }

    /// The node of largest mass.
    fn map_node(&self) -> [f64; 2] {
        let top = self.log_mass.iter().enumerate().fold(0, |b, (k, l)| if *l > self.log_mass[b] { k } else { b });
        self.grid.node(top)
    }

    /// Moves the posterior by `motion` and convolves it with `N(0, q^2 I)`.
    fn predict(&mut self, motion: [f64; 2], q: f64, scale: f64, min_spacing: f64) {
        let g = &mut self.grid;
        g.centre = [g.centre[0] + motion[0], g.centre[1] + motion[1]];
        self.moments.mean = [self.moments.mean[0] + motion[0], self.moments.mean[1] + motion[1]];
        if q <= 0.0 {
            return;
        }
        let n = g.n;
        let max = self.log_mass.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let mass: Vec<f64> = self.log_mass.iter().map(|l| (l - max).exp()).collect();
        let (grid, mass) = if q < 0.5 * g.spacing[0].min(g.spacing[1]) {
            // Three taps [a, 1 - 2a, a] of variance q^2 along each axis.
            let mut m = mass;
            for axis in 0..2 {
                let a = q * q / (2.0 * g.spacing[axis].powi(2));
                let mut out = vec![0.0; n * n];
                for k in 0..n * n {
                    let (i, j) = (k % n, k / n);
                    let idx = if axis == 0 { i } else { j };
                    let step = if axis == 0 { 1 } else { n };
                    out[k] += (1.0 - 2.0 * a) * m[k];
                    if idx > 0 {
                        out[k - step] += a * m[k];
                    }
                    if idx + 1 < n {
                        out[k + step] += a * m[k];
                    }
                }
                m = out;
            }
            (g.clone(), m)
        } else {
            // A Gaussian kernel onto a grid widened to the predicted spread.
            let half = g.half();
            let mut wider = g.clone();
            let c = self.moments.cov;
            for axis in 0..2 {
                let a = g.axes[axis];
                let var = a[0] * a[0] * c[0][0] + 2.0 * a[0] * a[1] * c[0][1] + a[1] * a[1] * c[1][1];
                let hw = scale * (var + q * q).sqrt();
                wider.spacing[axis] = (hw / half).max(g.spacing[axis]).max(min_spacing);
            }
            let kernel = |axis: usize| -> Vec<f64> {
                let mut k = vec![0.0; n * n];
                for i in 0..n {
                    let u_new = (i as f64 - half) * wider.spacing[axis];
                    for j in 0..n {
                        let u_old = (j as f64 - half) * g.spacing[axis];
                        k[i * n + j] = (-(u_new - u_old).powi(2) / (2.0 * q * q)).exp();
                    }
                }
                k
            };
            let (k0, k1) = (kernel(0), kernel(1));
            // new[jn][in] = sum_j sum_i k1[jn][j] k0[in][i] old[j][i]
            let mut tmp = vec![0.0; n * n];
            for j in 0..n {
                for inew in 0..n {
                    tmp[j * n + inew] = (0..n).map(|i| k0[inew * n + i] * mass[j * n + i]).sum();
                }
            }
            let mut out = vec![0.0; n * n];
            for jnew in 0..n {
                for i in 0..n {
                    out[jnew * n + i] = (0..n).map(|j| k1[jnew * n + j] * tmp[j * n + i]).sum();
                }
            }
            (wider, out)
        };
        let log_post: Vec<f64> = mass.iter().map(|m| m.ln()).collect();
        *self = Posterior::new(grid, &log_post, &mut Vec::new());
    }
}

/// What the filter believes before a frame.
#[derive(Debug, Clone, PartialEq)]
enum Prior {
    /// `N(mean, sigma^2 I)`: before the first frame.
    Gaussian { mean: [f64; 2], sigma: f64 },
    /// The last frame's posterior.
    Grid(Posterior),
}

impl Prior {
    fn log_density(&self, p: [f64; 2]) -> f64 {
        match self {
            Prior::Gaussian { mean, sigma } => {
                gaussian_log_density(p, *mean, [[sigma * sigma, 0.0], [0.0, sigma * sigma]])
            }
            Prior::Grid(post) => post.log_density(p),
        }
    }

    fn mean(&self) -> [f64; 2] {
        match self {
            Prior::Gaussian { mean, .. } => *mean,
            Prior::Grid(post) => post.moments.mean,
        }
    }
}

/// Whether normalised weights `w` on `grid` resolve the posterior: its
/// standard deviation along each principal axis, in node spacings, at least
/// 1, and its effective number of nodes at least 10.
fn resolved(grid: &Grid, w: &[f64]) -> bool {
    if super::effective_size(w) < 10.0 {
        return false;
    }
    let n = grid.n;
    let idx = (0..n * n).map(|k| [(k % n) as f64, (k / n) as f64]);
    let (std, _) = Moments::of(idx, w).principal();
    std[1] >= 1.0
}

/// The point-mass filter's belief on its grid after a frame
/// ([`PointMassTracker::posterior`]).
#[derive(Debug, Clone, PartialEq)]
pub struct PosteriorGrid {
    /// Nodes per axis; node `k = j n + i` is at `centre + (i - c) h_0 a_0 +
    /// (j - c) h_1 a_1`, `c = (n - 1) / 2`.
    pub n: usize,
    /// The grid's centre, inches.
    pub centre_in: [f64; 2],
    /// The grid's axes `a_0, a_1` (orthonormal: the principal axes of the
    /// posterior it was built around).
    pub axes: [[f64; 2]; 2],
    /// The node spacings `h_0, h_1` along the axes, inches.
    pub spacing_in: [f64; 2],
    /// Each node's position `[x, y]`, inches (the cell centres), in node order.
    pub centres_in: Vec<[f64; 2]>,
    /// Each node's posterior mass (summing to 1), in node order.
    pub masses: Vec<f64>,
}

impl PosteriorGrid {
    fn of(post: &Posterior) -> PosteriorGrid {
        let g = &post.grid;
        let max = post.log_mass.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let raw: Vec<f64> = post.log_mass.iter().map(|l| (l - max).exp()).collect();
        let total: f64 = raw.iter().sum();
        PosteriorGrid {
            n: g.n,
            centre_in: g.centre,
            axes: g.axes,
            spacing_in: g.spacing,
            centres_in: g.nodes().collect(),
            masses: raw.iter().map(|m| m / total).collect(),
        }
    }

    /// The node index `k = j n + i` nearest to `p` (inches), `None` outside
    /// the grid's cells.
    pub fn node_at(&self, p: [f64; 2]) -> Option<usize> {
        let d = [p[0] - self.centre_in[0], p[1] - self.centre_in[1]];
        let half = (self.n - 1) as f64 / 2.0;
        let a = (d[0] * self.axes[0][0] + d[1] * self.axes[0][1]) / self.spacing_in[0] + half;
        let b = (d[0] * self.axes[1][0] + d[1] * self.axes[1][1]) / self.spacing_in[1] + half;
        let (i, j) = (a.round(), b.round());
        let last = (self.n - 1) as f64;
        ((0.0..=last).contains(&i) && (0.0..=last).contains(&j)).then(|| j as usize * self.n + i as usize)
    }

    /// The density of node `k`, per square inch (its mass over the cell area).
    pub fn density(&self, k: usize) -> f64 {
        self.masses[k] / (self.spacing_in[0] * self.spacing_in[1])
    }
}

/// The point-mass filter's state across frames.
pub struct PointMassTracker<'e> {
    filter: &'e PointMass,
    prior: Prior,
    sigma_in: f64,
    position: [f64; 2],
    /// Whether a frame has been folded in (the drift applies between frames).
    started: bool,
    /// With a heading search: one belief per heading of the lattice, from
    /// the first frame that asks for one.
    bank: Option<Vec<Hypothesis>>,
}

/// One heading of the bank: the offset from the INS heading, the belief
/// over (x, y) given it, and its log weight (normalised).
#[derive(Debug, Clone)]
struct Hypothesis {
    offset_deg: f64,
    prior: Prior,
    log_weight: f64,
}

/// Hypotheses whose normalised weight falls below this are dropped.
const BANK_FLOOR: f64 = 1e-9;

impl PointMassTracker<'_> {
    /// The belief after the last frame on its grid: cell centres and masses
    /// (`None` before the first frame; with a heading search, the most
    /// probable heading's).
    pub fn posterior(&self) -> Option<PosteriorGrid> {
        match &self.prior {
            Prior::Grid(post) => Some(PosteriorGrid::of(post)),
            Prior::Gaussian { .. } => None,
        }
    }

    fn correct(&mut self, frame: &FrameInput<'_>) -> Result<Estimate, EstimatorError> {
        let (e, posterior, _) = correct_on(self.filter, &self.prior, self.sigma_in, frame)?;
        self.prior = Prior::Grid(posterior);
        self.position = e.position;
        Ok(e)
    }

    /// One frame over the heading bank (created at the first such frame from
    /// the belief so far, each heading weighted by the INS heading prior):
    /// each heading's belief is predicted and corrected with the frame's
    /// criterion on the scan rotated to it, and reweighted by its evidence.
    fn correct_bank(
        &mut self,
        frame: &FrameInput<'_>,
        heading: &crate::core::HeadingFrame<'_>,
        q: f64,
    ) -> Result<Estimate, EstimatorError> {
        let p = &self.filter.params;
        let mut bank = match self.bank.take() {
            Some(bank) => bank,
            None => {
                let sd = heading.sigma_deg;
                heading_lattice(p.heading_window_scale * sd, p.heading_resolution_deg)
                    .into_iter()
                    .map(|d| Hypothesis {
                        offset_deg: d,
                        prior: self.prior.clone(),
                        log_weight: -0.5 * (d / sd).powi(2),
                    })
                    .collect()
            }
        };
        let mut results = Vec::with_capacity(bank.len());
        let mut first_error = None;
        for h in &mut bank {
            predict(&mut h.prior, frame.motion_in, q, p);
            let scan;
            let rotated: Box<dyn Criterion + '_>;
            let criterion: &dyn Criterion = if h.offset_deg == 0.0 {
                frame.criterion
            } else {
                scan = heading.scan_at(h.offset_deg);
                match frame.criterion.on_scan(&scan) {
                    Some(c) => {
                        rotated = c;
                        &*rotated
                    }
                    None => return Err(EstimatorError::NoData { x: self.position[0], y: self.position[1] }),
                }
            };
            let input = FrameInput { criterion, motion_in: frame.motion_in, seed: frame.seed };
            match correct_on(self.filter, &h.prior, self.sigma_in, &input) {
                Ok(r) => results.push(Some(r)),
                Err(err) => {
                    first_error.get_or_insert(err);
                    results.push(None);
                }
            }
        }
        if results.iter().all(Option::is_none) {
            return Err(first_error.expect("every heading failed"));
        }
        // Reweight by the evidence, normalise, drop the negligible headings.
        let log_w: Vec<f64> = bank
            .iter()
            .zip(&results)
            .map(|(h, r)| r.as_ref().map_or(f64::NEG_INFINITY, |r| h.log_weight + r.2))
            .collect();
        let mut w = Vec::new();
        let log_total = normalise(&log_w, &mut w);
        let evaluations: u64 = results.iter().flatten().map(|r| r.0.evaluations).sum();
        let best = (0..w.len()).fold(0, |b, k| if w[k] > w[b] { k } else { b });
        let mut kept = Vec::new();
        let (mut mean, mut second) = ([0.0; 2], [[0.0; 2]; 2]);
        let (mut heading_mean, mut heading_second) = (0.0, 0.0);
        let mut estimate = None;
        for (k, (h, r)) in bank.into_iter().zip(results).enumerate() {
            let Some((e, posterior, _)) = r else { continue };
            let m = posterior.moments;
            for (i, row) in second.iter_mut().enumerate() {
                mean[i] += w[k] * m.mean[i];
                for (j, v) in row.iter_mut().enumerate() {
                    *v += w[k] * (m.cov[i][j] + m.mean[i] * m.mean[j]);
                }
            }
            heading_mean += w[k] * h.offset_deg;
            heading_second += w[k] * h.offset_deg * h.offset_deg;
            if k == best {
                self.prior = Prior::Grid(posterior.clone());
                estimate = Some(e);
            }
            if w[k] >= BANK_FLOOR || k == best {
                kept.push(Hypothesis {
                    offset_deg: h.offset_deg,
                    prior: Prior::Grid(posterior),
                    log_weight: log_w[k] - log_total,
                });
            }
        }
        let mut e = estimate.expect("the best heading has a result");
        let cov = [0, 1].map(|i| [0, 1].map(|j| second[i][j] - mean[i] * mean[j]));
        e.position = mean;
        e.covariance = Some(cov);
        e.evaluations = evaluations;
        e.heading = Some(HeadingEstimate {
            offset_deg: heading_mean,
            variance_deg2: Some((heading_second - heading_mean * heading_mean).max(0.0)),
        });
        self.bank = Some(kept);
        self.position = mean;
        Ok(e)
    }
}

/// The prior of the next frame: moved by `motion` and widened by `q`.
fn predict(prior: &mut Prior, motion: [f64; 2], q: f64, p: &PointMassParams) {
    match prior {
        Prior::Gaussian { mean, sigma } => {
            *mean = [mean[0] + motion[0], mean[1] + motion[1]];
            *sigma = sigma.hypot(q);
        }
        Prior::Grid(post) => post.predict(motion, q, p.grid_std_scale, p.min_spacing_in),
    }
}

/// One frame's correction of `prior`: the estimate, the posterior and the
/// log evidence `ln integral prior(x) L(x) dx` (on the final grid).
fn correct_on(
    filter: &PointMass,
    prior: &Prior,
    sigma_in: f64,
    frame: &FrameInput<'_>,
) -> Result<(Estimate, Posterior, f64), EstimatorError> {
    let p = &filter.params;
    let criterion = frame.criterion;
    let start = prior.mean();
    let input = SearchInput { criterion, start, sigma_in, seed: frame.seed };
    let (mut search, _) = Search::start(&input, 0.0)?;
    let mut likelihood = FrameLikelihood::new(&filter.likelihood, criterion, start);
    let mut grid = match prior {
        Prior::Gaussian { mean, sigma } => {
            let m = Moments { mean: *mean, cov: [[sigma * sigma, 0.0], [0.0, sigma * sigma]] };
            Grid::around(&m, p.window_scale, p.cells, p.min_spacing_in)
        }
        Prior::Grid(post) => post.grid.clone(),
    };
    let (mut w, mut levels, mut status) = (Vec::new(), 0, Status::Converged);
    // Where the likelihood's gains were taken (module docs of `likelihood`).
    let mut gain_point = start;
    let (log_prior, mut log_lik) = loop {
        levels += 1;
        if levels > 1 {
            gain_point = grid.centre;
            likelihood.recentre(gain_point);
        }
        let log_prior: Vec<f64> = grid.nodes().map(|x| prior.log_density(x)).collect();
        let log_lik: Vec<f64> = grid.nodes().map(|x| likelihood.log_likelihood(x)).collect();
        let tempered = |beta: f64, w: &mut Vec<f64>| {
            let l: Vec<f64> = log_prior.iter().zip(&log_lik).map(|(a, b)| a + beta * b).collect();
            normalise(&l, w)
        };
        if tempered(1.0, &mut w) == f64::NEG_INFINITY {
            return Err(EstimatorError::NoData { x: start[0], y: start[1] });
        }
        if resolved(&grid, &w) {
            break (log_prior, log_lik);
        }
        if levels == p.max_levels {
            status = Status::IterationLimit;
            break (log_prior, log_lik);
        }
        // The largest beta (on a log scale) whose posterior is resolved.
        let (mut lo, mut hi) = (-30.0f64, 0.0f64);
        tempered(lo.exp(), &mut w);
        if resolved(&grid, &w) {
            for _ in 0..40 {
                let mid = 0.5 * (lo + hi);
                tempered(mid.exp(), &mut w);
                if resolved(&grid, &w) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            tempered(lo.exp(), &mut w);
        }
        let m = Moments::of(grid.nodes(), &w);
        grid = Grid::around(&m, p.grid_std_scale, p.cells, p.min_spacing_in);
        search.record(m.mean, search.phi(m.mean), grid.spacing[0].max(grid.spacing[1]));
    };
    let mut log_post: Vec<f64> = log_prior.iter().zip(&log_lik).map(|(a, b)| a + b).collect();
    normalise(&log_post, &mut w);
    let m = Moments::of(grid.nodes(), &w);
    let away = [m.mean[0] - gain_point[0], m.mean[1] - gain_point[1]];
    if gaussian_log_density(away, [0.0, 0.0], m.cov) < gaussian_log_density([0.0, 0.0], [0.0, 0.0], m.cov) - 0.5 {
        // The gains were taken more than one posterior sigma from the mean:
        // once more at the mean, on the same grid.
        likelihood.recentre(m.mean);
        log_lik = grid.nodes().map(|x| likelihood.log_likelihood(x)).collect();
        log_post = log_prior.iter().zip(&log_lik).map(|(a, b)| a + b).collect();
    }
    let log_evidence = normalise(&log_post, &mut w);
    let posterior = Posterior::new(grid, &log_post, &mut w);
    let mean = posterior.moments.mean;
    let phi = search.phi(mean);
    let step = posterior.grid.spacing[0].max(posterior.grid.spacing[1]);
    search.record(mean, phi, step);
    let mut e = search.finish_unchecked(mean, phi, u64::from(levels), status);
    e.covariance = Some(posterior.moments.cov);
    e.map_position = Some(posterior.map_node());
    let multimodality = posterior.multimodality();
    e.multimodality = Some(multimodality);
    e.suspect = multimodality > p.multimodal_mass;
    let checks = checks(&filter.likelihood, p.suspect_probability, p.degenerate_std_in);
    assess(criterion, &mut e, &checks, false);
    let area = posterior.grid.cell_area().ln();
    Ok((e, posterior, log_evidence + area))
}

impl Tracker for PointMassTracker<'_> {
    fn update(&mut self, frame: &FrameInput<'_>) -> Result<Estimate, EstimatorError> {
        let p = &self.filter.params;
        let q = if self.started { p.process_noise_in } else { 0.0 };
        if let Some(heading) = heading_frame(frame.criterion) {
            let saved = (self.prior.clone(), self.bank.clone());
            let result = self.correct_bank(frame, &heading, q);
            match result {
                Ok(_) => self.started = true,
                Err(_) => (self.prior, self.bank) = saved,
            }
            return result;
        }
        // Without a heading search the most probable heading's belief goes on.
        self.bank = None;
        let saved = self.prior.clone();
        match &mut self.prior {
            Prior::Gaussian { mean, sigma } => {
                *mean = [mean[0] + frame.motion_in[0], mean[1] + frame.motion_in[1]];
                *sigma = sigma.hypot(q);
            }
            Prior::Grid(post) => post.predict(frame.motion_in, q, p.grid_std_scale, p.min_spacing_in),
        }
        let result = self.correct(frame);
        match result {
            Ok(_) => self.started = true,
            Err(_) => self.prior = saved,
        }
        result
    }

    fn position(&self) -> [f64; 2] {
        self.position
    }
}

impl Estimator for PointMass {
    fn name(&self) -> &'static str {
        PointMassParams::NAME
    }

    fn estimate(&self, input: &SearchInput) -> Result<Estimate, EstimatorError> {
        let mut tracker = self.point_mass_tracker(input.start, input.sigma_in);
        let frame = FrameInput { criterion: input.criterion, motion_in: [0.0, 0.0], seed: input.seed };
        if heading_frame(input.criterion).is_some() {
            return tracker.update(&frame);
        }
        tracker.correct(&frame)
    }

    fn tracker<'a>(&'a self, start: [f64; 2], sigma_in: f64) -> Box<dyn Tracker + 'a> {
        Box::new(self.point_mass_tracker(start, sigma_in))
    }
}
