//! `expanding-grid`: Chapter VI's expanding mask.

use super::strict_pass;
use crate::core::{Estimate, Estimator, EstimatorError, EstimatorParams, ParamError, SearchInput, Status};
use crate::search::{in_range, positive, Search};
use serde::{Deserialize, Serialize};

/// Parameters of [`ExpandingGrid`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ExpandingGridParams {
    /// First step as a multiple of the input sigma (default 1).
    pub sigma_scale: f64,
    /// Step sizes from the first down: the search ends when the centre stays
    /// at `first / 2^(levels - 1)` (default 4: sigma/8).
    pub levels: u32,
    /// Consecutive moves at one step size after which the step doubles
    /// (default 2).
    pub grow_after: u32,
    /// Most doublings in one search (default 3).
    pub max_expansions: u32,
    /// Largest step as a multiple of the input sigma (default 4).
    pub max_step_scale: f64,
    /// Most passes before giving up with [`Status::IterationLimit`] (default 100).
    pub max_passes: u32,
}

impl Default for ExpandingGridParams {
    fn default() -> Self {
        ExpandingGridParams {
            sigma_scale: 1.0,
            levels: 4,
            grow_after: 2,
            max_expansions: 3,
            max_step_scale: 4.0,
            max_passes: 100,
        }
    }
}

impl EstimatorParams for ExpandingGridParams {
    const NAME: &'static str = "expanding-grid";
    const DESCRIPTION: &'static str =
        "Chapter VI's expanding mask: a grid search whose step doubles after grow_after moves in a row (up to max_expansions, max_step_scale sigma) and halves when the centre stays";
    // Real steps down to sigma/8 = 1.5 in.
    const BOWL_TOLERANCE_IN: Option<f64> = Some(1.1);
    type Estimator = ExpandingGrid;

    fn check(&self) -> Result<ExpandingGrid, ParamError> {
        positive(Self::NAME, "sigma_scale", self.sigma_scale)?;
        in_range(Self::NAME, "levels", self.levels, 1, 40)?;
        in_range(Self::NAME, "grow_after", self.grow_after, 1, 1_000_000)?;
        in_range(Self::NAME, "max_expansions", self.max_expansions, 0, 40)?;
        positive(Self::NAME, "max_step_scale", self.max_step_scale)?;
        if self.max_step_scale < self.sigma_scale {
            return Err(ParamError::new(
                Self::NAME,
                "max_step_scale",
                format!("must be at least sigma_scale ({}), got {}", self.sigma_scale, self.max_step_scale),
            ));
        }
        in_range(Self::NAME, "max_passes", self.max_passes, 1, 1_000_000)?;
        Ok(ExpandingGrid { params: self.clone() })
    }
}

/// A grid search with the expanding mask Chapter VI asks for "if the minimum
/// criterion function cannot be brought into the center of the grid"
/// (lines 983-1000). The thesis gives no rule; this one is:
///
/// - Start at step `sigma_scale * sigma`. Each pass evaluates the 8
///   neighbours and moves to a strictly smaller one (the centre keeps ties).
/// - A minimum that keeps running away is one the mask cannot bring to the
///   centre: after `grow_after` consecutive moves at one step size, the step
///   doubles (at most `max_expansions` times per search, never beyond
///   `max_step_scale * sigma`) and the count restarts.
/// - When the centre stays, the count restarts and the step halves; when it
///   stays at the smallest step `first / 2^(levels - 1)` the search ends
///   ([`Status::Converged`]). `max_passes` bounds the whole search.
///
/// With no expansion this is [`Grid`](super::Grid) without its per-level
/// move limit.
#[derive(Debug, Clone, PartialEq)]
pub struct ExpandingGrid {
    params: ExpandingGridParams,
}

impl ExpandingGrid {
    /// The validated parameters.
    pub fn params(&self) -> &ExpandingGridParams {
        &self.params
    }
}

impl Estimator for ExpandingGrid {
    fn name(&self) -> &'static str {
        ExpandingGridParams::NAME
    }

    fn estimate(&self, input: &SearchInput) -> Result<Estimate, EstimatorError> {
        let p = &self.params;
        let first = input.sigma_in * p.sigma_scale;
        let smallest = first / 2f64.powi(p.levels as i32 - 1);
        let largest = input.sigma_in * p.max_step_scale;
        let (mut search, mut phi) = Search::start(input, first)?;
        let (mut centre, mut step) = (input.start, first);
        let (mut in_a_row, mut expansions, mut passes) = (0, 0, 0);
        let status = loop {
            if passes == p.max_passes {
                break Status::IterationLimit;
            }
            let (next, next_phi) = strict_pass(|xy, bound| search.phi_at_most(xy, bound), centre, phi, step);
            passes += 1;
            if next == centre {
                in_a_row = 0;
                // Halvings from `first` are exact in binary, so this compares equal at the end.
                if step <= smallest {
                    break Status::Converged;
                }
                step = (step / 2.0).max(smallest);
                continue;
            }
            (centre, phi) = (next, next_phi);
            search.record(centre, phi, step);
            in_a_row += 1;
            if in_a_row >= p.grow_after && expansions < p.max_expansions && step * 2.0 <= largest {
                step *= 2.0;
                expansions += 1;
                in_a_row = 0;
            }
        };
        Ok(search.finish(centre, phi, u64::from(passes), status, None))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::{Criterion, Evaluation};
    use std::cell::Cell;

    /// A steep slope toward +x with its floor far away: only expansion gets there fast.
    struct Ramp(Cell<u64>);
    impl Criterion for Ramp {
        fn name(&self) -> &'static str {
            "ramp"
        }
        fn value(&self, xy: [f64; 2]) -> Evaluation {
            self.0.set(self.0.get() + 1);
            Evaluation { phi: (xy[0] - 100.0).abs() + xy[1].abs(), beams: 1 }
        }
        fn gradient(&self, _: [f64; 2]) -> Option<[f64; 2]> {
            None
        }
        fn residuals(&self, xy: [f64; 2]) -> Vec<f64> {
            vec![self.value(xy).phi.sqrt()]
        }
        fn evaluations(&self) -> u64 {
            self.0.get()
        }
        fn is_piecewise_constant(&self) -> bool {
            false
        }
    }

    #[test]
    fn the_step_doubles_while_the_minimum_runs_away() {
        let c = Ramp(Cell::new(0));
        let input = SearchInput { criterion: &c, start: [0.0, 0.0], sigma_in: 4.0, seed: 0 };
        let e = ExpandingGridParams::default().check().unwrap().estimate(&input).unwrap();
        assert_eq!(e.position, [100.0, 0.0]);
        assert_eq!(e.status, Status::Converged);
        let steps: Vec<f64> = e.trajectory.iter().map(|t| t.step_in).collect();
        assert!(steps.contains(&16.0), "steps {steps:?}");
        let plain =
            ExpandingGridParams { max_expansions: 0, ..Default::default() }.check().unwrap().estimate(&input).unwrap();
        assert_eq!(plain.position, [100.0, 0.0]);
        assert!(e.iterations < plain.iterations, "{} vs {}", e.iterations, plain.iterations);
    }

    #[test]
    fn bad_params_are_rejected_by_name() {
        let bad = |p: ExpandingGridParams| p.check().unwrap_err().param;
        assert_eq!(bad(ExpandingGridParams { grow_after: 0, ..Default::default() }), "grow_after");
        assert_eq!(bad(ExpandingGridParams { max_step_scale: 0.5, ..Default::default() }), "max_step_scale");
        assert_eq!(bad(ExpandingGridParams { max_passes: 0, ..Default::default() }), "max_passes");
    }
}
