//! [`Framed`]: a criterion together with the frame it was built from.

use crate::beams::{self, Tip};
use crate::core::{BeamResidual, Criterion, Evaluation, FrameView, HeadingFrame};
use crate::criteria::{CriterionKind, DropoutPolicy};
use std::cell::{Cell, RefCell};
use terrain_sim::PreparedScan;

/// A criterion that also exposes its frame: [`Criterion::frame`],
/// [`Criterion::beam_residuals`] (computed from the frame, the same
/// residuals the criterion squares, unscaled), [`Criterion::on_scan`] and
/// [`Criterion::on_beams`].
/// Phi, its gradient and its residuals are the wrapped criterion's, bit for
/// bit; [`evaluations`](Criterion::evaluations) is the wrapped criterion's
/// count plus one per `beam_residuals` call.
///
/// [`CriterionKind::build`] returns one.
pub struct Framed<'a, C> {
    inner: C,
    view: FrameView<'a>,
    kind: CriterionKind,
    dropouts: DropoutPolicy,
    tips: Vec<Tip>,
    predicted: RefCell<Vec<Option<f64>>>,
    extra: Cell<u64>,
}

impl<'a, C: Criterion> Framed<'a, C> {
    /// Wraps `inner`, which must have been built by `kind` with `dropouts`
    /// from `view`'s map, scan, measured ranges and z.
    pub(crate) fn new(inner: C, view: FrameView<'a>, kind: CriterionKind, dropouts: DropoutPolicy) -> Self {
        let tips = if kind == CriterionKind::Height { beams::tips(&view) } else { Vec::new() };
        let predicted =
            RefCell::new(if kind == CriterionKind::Range { vec![None; view.scan.len()] } else { Vec::new() });
        Framed { inner, view, kind, dropouts, tips, predicted, extra: Cell::new(0) }
    }

    /// The heading information this criterion was built with.
    pub fn heading(&self) -> Option<HeadingFrame<'a>> {
        self.view.heading
    }
}

impl<C: Criterion> Criterion for Framed<'_, C> {
    fn name(&self) -> &'static str {
        self.inner.name()
    }

    #[inline]
    fn value(&self, xy: [f64; 2]) -> Evaluation {
        self.inner.value(xy)
    }

    #[inline]
    fn value_at_most(&self, xy: [f64; 2], bound: f64) -> Option<Evaluation> {
        self.inner.value_at_most(xy, bound)
    }

    #[inline]
    fn gradient(&self, xy: [f64; 2]) -> Option<[f64; 2]> {
        self.inner.gradient(xy)
    }

    fn residuals(&self, xy: [f64; 2]) -> Vec<f64> {
        self.inner.residuals(xy)
    }

    fn evaluations(&self) -> u64 {
        self.inner.evaluations() + self.extra.get()
    }

    fn is_piecewise_constant(&self) -> bool {
        self.inner.is_piecewise_constant()
    }

    fn frame(&self) -> Option<FrameView<'_>> {
        Some(self.view)
    }

    fn beam_residuals(&self, xy: [f64; 2], out: &mut Vec<BeamResidual>) -> bool {
        self.extra.set(self.extra.get() + 1);
        beams::beam_residuals(&self.view, &self.tips, &mut self.predicted.borrow_mut(), xy, out);
        true
    }

    fn on_scan<'s>(&'s self, scan: &'s PreparedScan) -> Option<Box<dyn Criterion + 's>> {
        let v = &self.view;
        Some(self.kind.build_framed(v.map, scan, v.measured, v.z_in, self.dropouts, v.heading))
    }

    fn on_beams<'s>(&'s self, scan: &'s PreparedScan, measured: &'s [Option<f64>]) -> Option<Box<dyn Criterion + 's>> {
        let v = &self.view;
        Some(self.kind.build_framed(v.map, scan, measured, v.z_in, self.dropouts, None))
    }
}
