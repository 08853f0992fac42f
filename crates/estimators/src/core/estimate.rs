//! What an estimator returns.

use serde::{Deserialize, Serialize};

/// How a search ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum Status {
    /// The method's own stopping rule was met.
    Converged,
    /// The iteration or evaluation limit was reached first.
    IterationLimit,
    /// A fitted model could not be solved (e.g. a singular Hessian).
    SingularFit,
    /// The search reached a position where the criterion has no data.
    LeftMap,
    /// The method stopped on a numerical failure (NaN, solver error).
    Failed,
}

impl Status {
    /// The kebab-case name used in CSV and JSON.
    pub fn name(&self) -> &'static str {
        match self {
            Status::Converged => "converged",
            Status::IterationLimit => "iteration-limit",
            Status::SingularFit => "singular-fit",
            Status::LeftMap => "left-map",
            Status::Failed => "failed",
        }
    }
}

/// One accepted point of a search: where it stood, Phi there, and the step
/// size (or mask spacing) in use.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryPoint {
    /// Position `[x, y]`, inches.
    pub position: [f64; 2],
    /// Criterion value there.
    pub phi: f64,
    /// Step size or mask spacing, inches.
    pub step_in: f64,
}

/// The result of one search.
///
/// The first seven fields are what every search reports; the rest say how
/// sure it is ([`Estimate::new`] builds one with them unset).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    /// Estimated position `[x, y]`, inches.
    pub position: [f64; 2],
    /// Criterion value at the estimate.
    pub phi: f64,
    /// Criterion evaluations this search made (gradient evaluations count
    /// as the criterion evaluations they cost). Evaluations spent on the
    /// uncertainty afterwards are in [`check_evaluations`](Estimate::check_evaluations), not here.
    pub evaluations: u64,
    /// Iterations (passes, moves, solver iterations) of the method.
    pub iterations: u64,
    /// How the search ended.
    pub status: Status,
    /// Accepted points from the start to the estimate.
    pub trajectory: Vec<TrajectoryPoint>,
    /// The 2 x 2 covariance of the estimate, square inches: a filter's
    /// posterior covariance, an optimizer's Laplace approximation (see
    /// `uncertainty`), or the method's own (the `newton` fit's); `None`
    /// where none exists (e.g. a piecewise-constant Phi with no frame).
    pub covariance: Option<[[f64; 2]; 2]>,
    /// Criterion evaluations spent after the search on the covariance and
    /// the checks (0 when none were needed).
    #[serde(default)]
    pub check_evaluations: u64,
    /// The consistency test of the fix: the normalised residual against its
    /// chi-square distribution; `None` where the criterion gives no beam
    /// residuals or too few.
    #[serde(default)]
    pub consistency: Option<Consistency>,
    /// Filters: the posterior mass outside the main mode (0 for a
    /// unimodal posterior); `None` for the optimizers.
    #[serde(default)]
    pub multimodality: Option<f64>,
    /// Whether the estimate looks like a false fix: the consistency test
    /// failed, or the posterior is multimodal beyond the filter's threshold.
    #[serde(default)]
    pub suspect: bool,
    /// The Fisher information of the frame at the estimate and what it
    /// says about degeneracy; `None` where the criterion exposes no frame.
    #[serde(default)]
    pub degeneracy: Option<Degeneracy>,
    /// Filters: the posterior's maximum (`position` is its mean).
    #[serde(default)]
    pub map_position: Option<[f64; 2]>,
    /// Heading-capable estimators with a heading search: the estimated
    /// correction to the INS heading.
    #[serde(default)]
    pub heading: Option<HeadingEstimate>,
}

impl Estimate {
    /// An estimate with no covariance and none of the checks.
    pub fn new(
        position: [f64; 2],
        phi: f64,
        evaluations: u64,
        iterations: u64,
        status: Status,
        trajectory: Vec<TrajectoryPoint>,
    ) -> Self {
        Estimate {
            position,
            phi,
            evaluations,
            iterations,
            status,
            trajectory,
            covariance: None,
            check_evaluations: 0,
            consistency: None,
            multimodality: None,
            suspect: false,
            degeneracy: None,
            map_position: None,
            heading: None,
        }
    }

    /// Whether the estimate is flagged degenerate (the Fisher information's
    /// smaller eigenvalue below the threshold); `false` where unknown.
    pub fn is_degenerate(&self) -> bool {
        self.degeneracy.is_some_and(|d| d.degenerate)
    }
}

/// The consistency test of a fix: `statistic = sum_i r_i^2 / var_i` over the
/// usable beams at the estimate, with `var_i` from the range noise model
/// (and the model terms `uncertainty` documents), against the chi-square
/// distribution with `dof = beams - 2` degrees of freedom.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Consistency {
    /// The normalised residual sum of squares.
    pub statistic: f64,
    /// Its degrees of freedom (usable beams minus the two position axes).
    pub dof: f64,
    /// The chi-square quantile above which the fix is suspect.
    pub threshold: f64,
}

impl Consistency {
    /// Whether the statistic exceeds the threshold.
    pub fn failed(&self) -> bool {
        self.statistic > self.threshold
    }
}

/// The Fisher information `J = sum_i g_i g_i^T / var_i` of a frame at a
/// position (per square inch) and its eigen-decomposition.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Degeneracy {
    /// `J`, 1 / square inches.
    pub information: [[f64; 2]; 2],
    /// Its smaller eigenvalue.
    pub min_eigenvalue: f64,
    /// Its larger eigenvalue.
    pub max_eigenvalue: f64,
    /// Unit eigenvector of the smaller eigenvalue: the weak axis (for ridges,
    /// the direction along them), with a non-negative x (or, along y, y > 0).
    pub weak_axis: [f64; 2],
    /// Whether the smaller eigenvalue is below the threshold.
    pub degenerate: bool,
}

impl Degeneracy {
    /// The weak axis as an angle from +x toward +y, degrees in `(-90, 90]`.
    pub fn weak_axis_deg(&self) -> f64 {
        self.weak_axis[1].atan2(self.weak_axis[0]).to_degrees()
    }
}

/// An estimated heading correction.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HeadingEstimate {
    /// The estimated heading minus the INS heading, degrees.
    pub offset_deg: f64,
    /// Its variance, square degrees, where the method has one.
    pub variance_deg2: Option<f64>,
}
