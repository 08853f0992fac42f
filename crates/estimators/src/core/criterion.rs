//! The [`Criterion`] trait: what an estimator minimises over `[x, y]`.
//!
//! The implementations, `RangeCriterion` (Eq. 3.10) and `HeightCriterion`,
//! and `CriterionKind`, which builds them, live in the `criteria` module,
//! which depends on this one (not the other way round).

/// One evaluation of a criterion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Evaluation {
    /// The criterion value; `f64::INFINITY` when no beam is usable there.
    pub phi: f64,
    /// Beams that contributed.
    pub beams: usize,
}

/// A criterion over horizontal positions. Every call of
/// [`value`](Criterion::value) and [`residuals`](Criterion::residuals), and
/// of [`gradient`](Criterion::gradient) where the criterion has an analytic
/// one, is counted in [`evaluations`](Criterion::evaluations); a criterion
/// without one answers `None` at no cost, uncounted.
pub trait Criterion {
    /// `range` or `height`.
    fn name(&self) -> &'static str;

    /// Phi at `xy`.
    fn value(&self, xy: [f64; 2]) -> Evaluation;

    /// The analytic gradient of Phi at `xy`, if the criterion has one.
    fn gradient(&self, xy: [f64; 2]) -> Option<[f64; 2]>;

    /// The residual vector at `xy` (Phi is the sum of their squares under the
    /// criterion's dropout policy), with a fixed length for a given frame so
    /// that Gauss-Newton can use it; unusable beams give 0.
    fn residuals(&self, xy: [f64; 2]) -> Vec<f64>;

    /// Evaluations so far.
    fn evaluations(&self) -> u64;

    /// Whether Phi is piecewise constant in `xy` (blocky map or quantized
    /// march): finite differences then see only jumps.
    fn is_piecewise_constant(&self) -> bool;
}
