//! `coarse-to-fine`: `thesis-grid`'s passes on a strided subset of the
//! frame's beams, then a 1-in descent on the full frame.

use super::strict_pass;
use super::thesis_grid::listing_loop;
use crate::core::{Criterion, Estimate, Estimator, EstimatorError, EstimatorParams, ParamError, SearchInput, Status};
use crate::search::{in_range, positive, Search};
use serde::{Deserialize, Serialize};

/// Parameters of [`CoarseToFine`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CoarseToFineParams {
    /// The coarse stage uses every `stride`-th beam of every `stride`-th row
    /// of the scan pattern (default 4: 1/16 of an ERIM frame, 1,024 of its
    /// 16,384 beams). 1 uses the full frame.
    pub stride: usize,
    /// As `thesis-grid`'s: the coarse stage's integer `s` is
    /// `(int)(sigma_in * sigma_scale)` (default 1).
    pub sigma_scale: f64,
    /// The fine stage's neighbour step, inches (default 1, `thesis-grid`'s
    /// last step at sigma 12).
    pub refine_step_in: f64,
    /// At most this many fine passes (default 64).
    pub max_refine_passes: u64,
}

impl Default for CoarseToFineParams {
    fn default() -> Self {
        CoarseToFineParams { stride: 4, sigma_scale: 1.0, refine_step_in: 1.0, max_refine_passes: 64 }
    }
}

impl EstimatorParams for CoarseToFineParams {
    const NAME: &'static str = "coarse-to-fine";
    const DESCRIPTION: &'static str = "thesis-grid's passes on every `stride`-th beam of every `stride`-th scan row (1/16 of the frame by default), then a 1-in neighbour descent on the full frame; a variant of thesis-grid, not in `all`";
    // thesis-grid's lattice from an integer offset, then 1-in steps.
    const BOWL_TOLERANCE_IN: Option<f64> = Some(1.0);
    const IN_ALL: bool = false;
    type Estimator = CoarseToFine;

    fn check(&self) -> Result<CoarseToFine, ParamError> {
        in_range(Self::NAME, "stride", self.stride, 1, 64)?;
        positive(Self::NAME, "sigma_scale", self.sigma_scale)?;
        positive(Self::NAME, "refine_step_in", self.refine_step_in)?;
        in_range(Self::NAME, "max_refine_passes", self.max_refine_passes, 1, 10_000)?;
        Ok(CoarseToFine { params: self.clone() })
    }
}

/// `thesis-grid` made cheaper on large frames by searching most of the way
/// on a subset of the beams: its coarse steps need the shape of Phi, not
/// every beam of it.
///
/// 1. **Coarse**: the listing's loop of [`ThesisGrid`](super::ThesisGrid)
///    (its steps, ties and `safe` counter) from the INS position on the same
///    criterion restricted to every `stride`-th beam of every `stride`-th
///    row ([`Criterion::on_beams`]; with `stride = 1`, or a criterion that
///    cannot be restricted, on the full frame).
/// 2. **Fine**: from where the coarse stage ends, passes over the 8
///    neighbours at `refine_step_in` on the full frame, moving to the
///    first strictly smaller, until the centre stays or `max_refine_passes`.
///
/// This changes results (the coarse stage sees fewer beams, so it can stop
/// elsewhere), which is why it is its own variant. `evaluations` counts
/// both stages' evaluations alike, although a coarse one costs about
/// `1 / stride^2` of a full one; `iterations` is the number of passes of
/// both.
#[derive(Debug, Clone, PartialEq)]
pub struct CoarseToFine {
    params: CoarseToFineParams,
}

impl CoarseToFine {
    /// The validated parameters.
    pub fn params(&self) -> &CoarseToFineParams {
        &self.params
    }
}

impl Estimator for CoarseToFine {
    fn name(&self) -> &'static str {
        CoarseToFineParams::NAME
    }

    fn estimate(&self, input: &SearchInput) -> Result<Estimate, EstimatorError> {
        let p = &self.params;
        let s = (input.sigma_in * p.sigma_scale) as i64;
        let (mut search, phi0) = Search::start(input, s as f64)?;
        let full = input.criterion;
        let subset = (p.stride > 1).then(|| full.frame()).flatten().map(|v| {
            let (scan, kept) = v.scan.strided(p.stride);
            let measured: Vec<Option<f64>> = kept.iter().map(|&i| v.measured[i]).collect();
            (scan, measured)
        });
        let restricted = subset.as_ref().and_then(|(scan, measured)| full.on_beams(scan, measured));
        // A subset with no usable beam at the start cannot steer: use the full frame.
        let coarse: &dyn Criterion = match &restricted {
            Some(c) if c.value(input.start).phi.is_finite() => c.as_ref(),
            _ => full,
        };
        let separate = !std::ptr::addr_eq(coarse, full);
        let before = coarse.evaluations();
        let coarse_phi0 = if separate { coarse.value(input.start).phi } else { phi0 };
        let mut steps = Vec::new();
        let (mut centre, coarse_gmin, coarse_passes) = listing_loop(
            s,
            input.start,
            coarse_phi0,
            |xy, bound| coarse.value_at_most(xy, bound).map_or(f64::INFINITY, |e| e.phi),
            |c, _, step| steps.push((c, step)),
        );
        // The trajectory gives Phi on the full frame: one more evaluation,
        // at the coarse end, where the coarse stage ran on a subset.
        let mut phi = if separate {
            search.add_evaluations(coarse.evaluations() - before);
            search.phi(centre)
        } else {
            coarse_gmin
        };
        if let Some(&(c, step)) = steps.last() {
            search.record(c, phi, step);
        }
        let (mut passes, mut status) = (0, Status::IterationLimit);
        while passes < p.max_refine_passes {
            passes += 1;
            let (c, g) = strict_pass(|xy, bound| search.phi_at_most(xy, bound), centre, phi, p.refine_step_in);
            if c == centre {
                status = Status::Converged;
                break;
            }
            (centre, phi) = (c, g);
            search.record(centre, phi, p.refine_step_in);
        }
        Ok(search.finish(centre, phi, coarse_passes + passes, status, None))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::criteria::{CriterionKind, DropoutPolicy};
    use crate::grid::ThesisGridParams;
    use terrain_sim::{Pose, Ranging, ScanPattern, Scanner, TerrainSpec};

    fn run(
        estimator: &dyn Estimator,
        kind: CriterionKind,
        pattern: ScanPattern,
        ranging: Ranging,
        start: [f64; 2],
    ) -> (Estimate, u64) {
        let map = TerrainSpec::default().build().unwrap();
        let pose = Pose::reference();
        let scan = Scanner::new(pattern, ranging).prepare(&pose);
        let measured = scan.ranges(&map, pose.position());
        let c = kind.build(&map, &scan, &measured, pose.z_in, DropoutPolicy::MeanScaled);
        let e = estimator.estimate(&SearchInput { criterion: &*c, start, sigma_in: 12.0, seed: 1 }).unwrap();
        (e, c.evaluations())
    }

    /// With stride 1 the coarse stage is thesis-grid itself, evaluation for
    /// evaluation; the fine stage then only adds 8 evaluations a pass and
    /// never ends above thesis-grid's Phi.
    #[test]
    fn with_stride_one_the_coarse_stage_is_thesis_grid() {
        let tg = ThesisGridParams::default().check().unwrap();
        let c2f = CoarseToFineParams { stride: 1, ..Default::default() }.check().unwrap();
        let pose = Pose::reference();
        for (dx, dy) in [(10.0, -8.0), (-7.0, 5.0), (18.0, 17.0), (3.0, -20.0)] {
            let start = [pose.x_in + dx, pose.y_in + dy];
            let (a, _) = run(&tg, CriterionKind::Range, ScanPattern::thesis(), Ranging::March, start);
            let (b, _) = run(&c2f, CriterionKind::Range, ScanPattern::thesis(), Ranging::March, start);
            assert!(b.phi <= a.phi, "({dx}, {dy}): {} above thesis-grid's {}", b.phi, a.phi);
            let fine_passes = b.iterations - a.iterations;
            assert!(fine_passes >= 1);
            assert_eq!(b.evaluations, a.evaluations + 8 * fine_passes, "({dx}, {dy})");
            if b.position != a.position {
                assert!(b.phi < a.phi);
            }
        }
    }

    /// On a full ERIM frame the default (1/16 of the beams for the coarse
    /// stage) ends at the truth, as thesis-grid does, with fewer than half
    /// thesis-grid's evaluations of the full frame.
    #[test]
    fn on_an_erim_frame_it_locks_in_with_few_full_frame_evaluations() {
        let tg = ThesisGridParams::default().check().unwrap();
        let c2f = CoarseToFineParams::default().check().unwrap();
        let pose = Pose::reference();
        let start = [pose.x_in + 10.0, pose.y_in - 8.0];
        let (a, full_a) = run(&tg, CriterionKind::Height, ScanPattern::erim(), Ranging::ExactBilinear, start);
        let (b, full_b) = run(&c2f, CriterionKind::Height, ScanPattern::erim(), Ranging::ExactBilinear, start);
        let error = |e: &Estimate| (e.position[0] - pose.x_in).hypot(e.position[1] - pose.y_in);
        assert!(error(&a) < 1.0 && error(&b) < 1.0, "errors {} and {}", error(&a), error(&b));
        assert!(2 * full_b < full_a, "full-frame evaluations: {full_b} against thesis-grid's {full_a}");
        assert!(b.evaluations > full_b, "the coarse evaluations are counted too");
    }
}
