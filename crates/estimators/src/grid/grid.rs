//! `grid`: the text's grid search, Eq. 3.25.

use super::strict_pass;
use crate::core::{Estimate, Estimator, EstimatorError, EstimatorParams, ParamError, SearchInput, Status};
use crate::search::{in_range, positive, Search};
use serde::{Deserialize, Serialize};

/// Parameters of [`Grid`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GridParams {
    /// First step as a multiple of the input sigma (default 1).
    pub sigma_scale: f64,
    /// Number of step sizes `sigma / 2^n`, `n = 0..levels` (default 4: the
    /// text's sigma, sigma/2, sigma/4, sigma/8).
    pub levels: u32,
    /// Most moves of the centre at one step size before halving anyway
    /// (default 20); hitting it gives [`Status::IterationLimit`].
    pub max_moves: u32,
}

impl Default for GridParams {
    fn default() -> Self {
        GridParams { sigma_scale: 1.0, levels: 4, max_moves: 20 }
    }
}

impl EstimatorParams for GridParams {
    const NAME: &'static str = "grid";
    const DESCRIPTION: &'static str =
        "the text's grid search (Eq. 3.25): real steps sigma/2^n, move to a strictly smaller neighbour, halve when the centre stays";
    // Real steps down to sigma/8 = 1.5 in.
    const BOWL_TOLERANCE_IN: Option<f64> = Some(1.1);
    type Estimator = Grid;

    fn check(&self) -> Result<Grid, ParamError> {
        positive(Self::NAME, "sigma_scale", self.sigma_scale)?;
        in_range(Self::NAME, "levels", self.levels, 1, 40)?;
        in_range(Self::NAME, "max_moves", self.max_moves, 1, 1_000_000)?;
        Ok(Grid { params: self.clone() })
    }
}

/// The grid search as the text describes it (Eq. 3.25, lines 648-665 and
/// 766-783), not as the listing codes it: steps `sigma_scale * sigma / 2^n`
/// in real numbers; at each step the centre moves to the smallest of its 8
/// neighbours until it stays smallest (the centre keeps ties), then the step
/// halves; the search ends when the centre stays at the last step. The text
/// asks for the centre to stay "for two successive searches"; a second pass
/// at the same centre and step sees the same values, so one is used.
///
/// Evaluations: `1 + 8 * passes`.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    params: GridParams,
}

impl Grid {
    /// The validated parameters.
    pub fn params(&self) -> &GridParams {
        &self.params
    }
}

impl Estimator for Grid {
    fn name(&self) -> &'static str {
        GridParams::NAME
    }

    fn estimate(&self, input: &SearchInput) -> Result<Estimate, EstimatorError> {
        let p = &self.params;
        let first = input.sigma_in * p.sigma_scale;
        let (mut search, mut phi) = Search::start(input, first)?;
        let mut centre = input.start;
        let (mut passes, mut status) = (0, Status::Converged);
        for level in 0..p.levels {
            let step = first / 2f64.powi(level as i32);
            let mut moves = 0;
            loop {
                let (next, next_phi) = strict_pass(|xy, bound| search.phi_at_most(xy, bound), centre, phi, step);
                passes += 1;
                if next == centre {
                    break;
                }
                (centre, phi) = (next, next_phi);
                search.record(centre, phi, step);
                moves += 1;
                if moves == p.max_moves {
                    status = Status::IterationLimit;
                    break;
                }
            }
        }
        Ok(search.finish(centre, phi, passes, status, None))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_texts_four_steps() {
        assert_eq!(GridParams::default().levels, 4);
        assert_eq!(GridParams { levels: 0, ..Default::default() }.check().unwrap_err().param, "levels");
        assert_eq!(GridParams { max_moves: 0, ..Default::default() }.check().unwrap_err().param, "max_moves");
        assert_eq!(GridParams { sigma_scale: 0.0, ..Default::default() }.check().unwrap_err().param, "sigma_scale");
    }
}
