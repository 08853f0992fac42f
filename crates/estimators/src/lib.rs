//! # estimators
//!
//! Position estimators for INS drift correction after Rickenbach (1987)
//! (SPEC sections 8-10): a [`Criterion`] built from one measured frame and
//! the stored map is minimised over the horizontal position `[x, y]`,
//! starting from the INS position. Units are inches; world x forward, y
//! right, z down.
//!
//! | module | what |
//! |---|---|
//! | [`criteria`] | [`RangeCriterion`] (Eq. 3.10, re-ranging) and [`HeightCriterion`] (points vs. bilinear map, analytic gradient); [`CriterionKind`] builds one, [`DropoutPolicy`] |
//! | [`grid`] | `thesis-grid` [`ThesisGrid`], `listing-grid` [`ListingGrid`], `grid` [`Grid`], `expanding-grid` [`ExpandingGrid`] |
//! | [`gradient`] | `thesis-newton` [`ThesisNewton`] (Eqs. 3.19-3.20 as printed), `newton` [`Newton`] (corrected); [`gradient::fit_matrix`] |
//! | [`exhaustive`] | `exhaustive` [`Exhaustive`]: every point of a window, the global-minimum bound |
//! | [`filters`] | `point-mass` [`PointMass`] and `particle` [`Particle`]: Bayes filters across frames (their own [`Tracker`]s) |
//! | [`branch_and_bound`] | `branch-and-bound` [`BranchAndBound`]: `exhaustive`'s optimum by best-first branch and bound (height criterion) |
//! | [`argmin_based`] | `nelder-mead`, `lbfgs`, `gauss-newton`, `particle-swarm`, `simulated-annealing`, `gradient-descent` on argmin |
//! | [`uncertainty`] | the Fisher information and Cramér-Rao bound of a frame, NEES, chi-square; the covariance and checks every estimate gets |
//! | [`registry`](mod@registry) | [`EstimatorConfig`]: the one list, one line per estimator, TOML/CLI name -> params ([`EstimatorParams`]) -> boxed [`Estimator`]; [`registry()`], [`RegistryEntry`], [`all_defaults`], [`describe`], [`names`] |
//!
//! Core types: [`Criterion`], [`CriterionKind`], [`DropoutPolicy`],
//! [`Evaluation`], [`SearchInput`], [`Estimator`], [`EstimatorParams`] (an
//! estimator's parameters, name and properties), [`Estimate`], [`Status`],
//! [`TrajectoryPoint`], [`EstimatorError`], [`ParamError`]; across frames,
//! [`Tracker`], [`FrameInput`] and [`Chained`] (any estimator as a tracker:
//! [`Estimator::tracker`]); beyond Phi, [`FrameView`] (a criterion's frame),
//! [`BeamResidual`], [`ResidualKind`] and [`HeadingFrame`] (what a heading
//! search needs, given through [`CriterionKind::build_with_heading`]); and
//! how sure an estimate is, [`Consistency`], [`Degeneracy`] and
//! [`HeadingEstimate`] (with the [`uncertainty`] module).
//!
//! ```
//! use estimators::{CriterionKind, DropoutPolicy, EstimatorConfig, SearchInput};
//! use terrain_sim::{Pose, Ranging, ScanPattern, Scanner, TerrainSpec};
//!
//! let map = TerrainSpec::default().build().unwrap();
//! let pose = Pose::reference();
//! let scan = Scanner::new(ScanPattern::thesis(), Ranging::March).prepare(&pose);
//! let measured = scan.ranges(&map, pose.position());
//! let criterion = CriterionKind::Range.build(&map, &scan, &measured, pose.z_in, DropoutPolicy::MeanScaled);
//! let estimator = EstimatorConfig::parse("thesis-grid").unwrap().build().unwrap();
//! let start = [pose.x_in + 5.0, pose.y_in - 4.0];
//! let input = SearchInput { criterion: &*criterion, start, sigma_in: 12.0, seed: 1 };
//! let estimate = estimator.estimate(&input).unwrap();
//! assert_eq!(estimate.position, [pose.x_in, pose.y_in]);
//! ```
//!
//! # References
//!
//! M. D. Rickenbach, *Correction of Inertial Navigation System Drift Errors
//! for an Autonomous Land Vehicle Using Optical Radar Terrain Data*, M.S.
//! thesis, Naval Postgraduate School, 1987: Eqs. (3.10)-(3.25), listing
//! lines 1365-1575.
#![warn(missing_docs)]

pub mod argmin_based;
mod beams;
pub mod branch_and_bound;
mod core;
pub mod criteria;
pub mod exhaustive;
pub mod filters;
pub mod gradient;
pub mod grid;
mod heading;
pub mod registry;
mod search;
pub mod uncertainty;

pub use crate::core::{
    BeamResidual, Chained, Consistency, Criterion, Degeneracy, Estimate, Estimator, EstimatorError, EstimatorParams,
    Evaluation, FrameInput, FrameView, HeadingEstimate, HeadingFrame, ParamError, ResidualKind, SearchInput, Status,
    Tracker, TrajectoryPoint,
};
pub use argmin_based::{
    GaussNewtonEstimator, GaussNewtonParams, GradientDescentEstimator, GradientDescentParams, LbfgsEstimator,
    LbfgsParams, LineSearchKind, NelderMeadEstimator, NelderMeadParams, ParticleSwarmEstimator, ParticleSwarmParams,
    SimulatedAnnealingEstimator, SimulatedAnnealingParams, OFF_MAP_COST,
};
pub use branch_and_bound::{BranchAndBound, BranchAndBoundParams};
pub use criteria::{CriterionKind, DropoutPolicy, Framed, HeightCriterion, RangeCriterion};
pub use exhaustive::{Exhaustive, ExhaustiveParams};
pub use filters::{Particle, ParticleParams, PointMass, PointMassParams};
pub use gradient::{Newton, NewtonParams, QuadraticFit, ThesisNewton, ThesisNewtonParams};
pub use grid::{
    CoarseToFine, CoarseToFineParams, ExpandingGrid, ExpandingGridParams, Grid, GridParams, ListingGrid,
    ListingGridParams, ThesisGrid, ThesisGridParams,
};
pub use registry::{all_defaults, describe, names, registry, EstimatorConfig, RegistryEntry};
