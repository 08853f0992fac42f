//! The [`Criterion`] trait: what an estimator minimises over `[x, y]`.
//!
//! The implementations, `RangeCriterion` (Eq. 3.10) and `HeightCriterion`,
//! and `CriterionKind`, which builds them, live in the `criteria` module,
//! which depends on this one (not the other way round).

use super::{BeamResidual, FrameView};
use terrain_sim::PreparedScan;

/// One evaluation of a criterion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Evaluation {
    /// The criterion value; `f64::INFINITY` when no beam is usable there.
    pub phi: f64,
    /// Beams that contributed.
    pub beams: usize,
}

/// A criterion over horizontal positions. Every call of
/// [`value`](Criterion::value) and [`residuals`](Criterion::residuals), of
/// [`gradient`](Criterion::gradient) where the criterion has an analytic
/// one, and of [`beam_residuals`](Criterion::beam_residuals) where it has
/// them, is counted in [`evaluations`](Criterion::evaluations); a criterion
/// without one answers `None` (or `false`) at no cost, uncounted.
///
/// The last three methods have defaults (no frame, no beam residuals, no
/// rebuilding), so a criterion that only gives Phi needs none of them;
/// estimators that need them (filters, branch and bound, the checks, a
/// heading search) fall back or say what they cannot do.
pub trait Criterion {
    /// `range` or `height`.
    fn name(&self) -> &'static str;

    /// Phi at `xy`.
    fn value(&self, xy: [f64; 2]) -> Evaluation;

    /// Phi at `xy` for a search that only compares it with `bound` (its
    /// best so far): `None` when the criterion can tell before summing every
    /// beam that Phi is above `bound` (a partial sum of squares already is),
    /// otherwise what [`value`](Criterion::value) gives, bit for bit. One
    /// evaluation either way. The default evaluates in full.
    fn value_at_most(&self, xy: [f64; 2], bound: f64) -> Option<Evaluation> {
        let _ = bound;
        Some(self.value(xy))
    }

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

    /// The frame this criterion was built from, if it exposes it (the
    /// criteria the `criteria` module's `CriterionKind::build` makes do).
    /// Default `None`. Asking evaluates nothing.
    fn frame(&self) -> Option<FrameView<'_>> {
        None
    }

    /// Fills `out` with one [`BeamResidual`] per *measured* beam of the
    /// frame, in pattern order (measured dropouts left out, so the length
    /// is fixed for a frame), raw: no dropout scaling. Returns `false` (and
    /// leaves `out` empty, counting nothing) where the criterion cannot;
    /// otherwise the call counts as one evaluation. Default `false`.
    fn beam_residuals(&self, _xy: [f64; 2], out: &mut Vec<BeamResidual>) -> bool {
        out.clear();
        false
    }

    /// The same criterion (map, measured ranges, z, kind, dropout policy) on
    /// other prepared beams, e.g. the scan rotated in heading; `None` where
    /// the criterion cannot be rebuilt. Default `None`.
    fn on_scan<'s>(&'s self, _scan: &'s PreparedScan) -> Option<Box<dyn Criterion + 's>> {
        None
    }

    /// The same criterion (map, z, kind, dropout policy) on other beams and
    /// their measured ranges, e.g. a strided subset of the frame
    /// ([`PreparedScan::strided`]) for a coarse search; `None` where the
    /// criterion cannot be rebuilt. Default `None`.
    fn on_beams<'s>(
        &'s self,
        _scan: &'s PreparedScan,
        _measured: &'s [Option<f64>],
    ) -> Option<Box<dyn Criterion + 's>> {
        None
    }
}
