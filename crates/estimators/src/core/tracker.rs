//! The [`Tracker`] trait: estimation across frames, and [`Chained`], any
//! single-frame [`Estimator`] as a tracker.

use super::{Criterion, Estimate, Estimator, EstimatorError, SearchInput};

/// One measured frame as a tracker sees it.
pub struct FrameInput<'a> {
    /// The criterion built from this frame (measured ranges, stored map, scanner).
    pub criterion: &'a dyn Criterion,
    /// Dead-reckoned horizontal motion since the previous frame, inches ([0, 0] when stationary or for the first frame).
    pub motion_in: [f64; 2],
    /// Seed for this frame's randomness (derived by the caller from its seeds and the frame index).
    pub seed: u64,
}

/// Position estimation across frames. A tracker starts from the INS
/// position and sigma ([`Estimator::tracker`]), takes each measured frame
/// with the motion since the last one and returns the estimate after it.
///
/// ```
/// use estimators::{EstimatorConfig, FrameInput, Tracker};
/// # use estimators::{Criterion, Evaluation};
/// # /// A bowl with its minimum at (3, -2).
/// # struct Bowl;
/// # impl Criterion for Bowl {
/// #     fn name(&self) -> &'static str { "bowl" }
/// #     fn value(&self, xy: [f64; 2]) -> Evaluation {
/// #         Evaluation { phi: (xy[0] - 3.0).powi(2) + (xy[1] + 2.0).powi(2), beams: 1 }
/// #     }
/// #     fn gradient(&self, _: [f64; 2]) -> Option<[f64; 2]> { None }
/// #     fn residuals(&self, xy: [f64; 2]) -> Vec<f64> { vec![xy[0] - 3.0, xy[1] + 2.0] }
/// #     fn evaluations(&self) -> u64 { 0 }
/// #     fn is_piecewise_constant(&self) -> bool { false }
/// # }
/// let estimator = EstimatorConfig::parse("grid").unwrap().build().unwrap();
/// let mut tracker = estimator.tracker([9.0, -8.0], 12.0);
/// assert_eq!(tracker.position(), [9.0, -8.0]);
/// for k in 0..3 {
///     // One criterion per measured frame; here the same bowl, stationary.
///     let frame = FrameInput { criterion: &Bowl, motion_in: [0.0, 0.0], seed: k };
///     let estimate = tracker.update(&frame).unwrap();
///     assert_eq!(tracker.position(), estimate.position);
/// }
/// assert_eq!(tracker.position(), [3.0, -2.0]);
/// ```
pub trait Tracker {
    /// Folds in one frame; returns the estimate after it.
    fn update(&mut self, frame: &FrameInput<'_>) -> Result<Estimate, EstimatorError>;

    /// The current position estimate [x, y], inches (the start before any frame).
    fn position(&self) -> [f64; 2];
}

/// Any single-frame Estimator as a Tracker: each search starts from the last estimate moved by the frame's motion (the first from the start position), with the same sigma every frame.
///
/// Frame `k`'s search gets `SearchInput { criterion, start: position +
/// motion_in, sigma_in, seed }`, and its estimate's position becomes the
/// tracker's. A search that fails returns its error unchanged and leaves the
/// position where it was (the motion is not applied either).
///
/// ```
/// use estimators::{Chained, EstimatorConfig, Tracker};
/// let estimator = EstimatorConfig::parse("thesis-grid").unwrap().build().unwrap();
/// // The same as `estimator.tracker([150.0, -300.0], 12.0)`, unboxed.
/// let tracker = Chained::new(&*estimator, [150.0, -300.0], 12.0);
/// assert_eq!(tracker.position(), [150.0, -300.0]);
/// ```
pub struct Chained<'e, E: Estimator + ?Sized> {
    estimator: &'e E,
    position: [f64; 2],
    sigma_in: f64,
}

impl<'e, E: Estimator + ?Sized> Chained<'e, E> {
    /// A tracker running `estimator` on every frame, starting at `start`
    /// with INS sigma `sigma_in` (inches) for every search.
    pub fn new(estimator: &'e E, start: [f64; 2], sigma_in: f64) -> Self {
        Chained { estimator, position: start, sigma_in }
    }
}

impl<E: Estimator + ?Sized> Tracker for Chained<'_, E> {
    fn update(&mut self, frame: &FrameInput<'_>) -> Result<Estimate, EstimatorError> {
        let start = [self.position[0] + frame.motion_in[0], self.position[1] + frame.motion_in[1]];
        let input = SearchInput { criterion: frame.criterion, start, sigma_in: self.sigma_in, seed: frame.seed };
        let estimate = self.estimator.estimate(&input)?;
        self.position = estimate.position;
        Ok(estimate)
    }

    fn position(&self) -> [f64; 2] {
        self.position
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::{Evaluation, Status, TrajectoryPoint};
    use std::cell::Cell;

    /// A bowl at `min` that counts evaluations and has no data beyond x = 100.
    struct Bowl {
        min: [f64; 2],
        evaluations: Cell<u64>,
    }

    impl Bowl {
        fn at(min: [f64; 2]) -> Self {
            Bowl { min, evaluations: Cell::new(0) }
        }
    }

    impl Criterion for Bowl {
        fn name(&self) -> &'static str {
            "bowl"
        }
        fn value(&self, xy: [f64; 2]) -> Evaluation {
            self.evaluations.set(self.evaluations.get() + 1);
            if xy[0] > 100.0 {
                return Evaluation { phi: f64::INFINITY, beams: 0 };
            }
            Evaluation { phi: (xy[0] - self.min[0]).powi(2) + 2.0 * (xy[1] - self.min[1]).powi(2), beams: 1 }
        }
        fn gradient(&self, _: [f64; 2]) -> Option<[f64; 2]> {
            None
        }
        fn residuals(&self, xy: [f64; 2]) -> Vec<f64> {
            vec![self.value(xy).phi.sqrt()]
        }
        fn evaluations(&self) -> u64 {
            self.evaluations.get()
        }
        fn is_piecewise_constant(&self) -> bool {
            false
        }
    }

    /// Moves half way from the start toward the bowl's floor at (0, 0) and
    /// records every input it was given; fails without data at the start.
    #[derive(Default)]
    struct HalfWay {
        inputs: std::sync::Mutex<Vec<([f64; 2], f64, u64)>>,
    }

    impl Estimator for HalfWay {
        fn name(&self) -> &'static str {
            "half-way"
        }
        fn estimate(&self, input: &SearchInput) -> Result<Estimate, EstimatorError> {
            self.inputs.lock().unwrap().push((input.start, input.sigma_in, input.seed));
            let phi = input.criterion.value(input.start).phi;
            if !phi.is_finite() {
                return Err(EstimatorError::NoData { x: input.start[0], y: input.start[1] });
            }
            let position = [input.start[0] / 2.0, input.start[1] / 2.0];
            let phi = input.criterion.value(position).phi;
            Ok(Estimate::new(
                position,
                phi,
                2,
                1,
                Status::Converged,
                vec![TrajectoryPoint { position, phi, step_in: 0.0 }],
            ))
        }
    }

    #[test]
    fn each_search_starts_from_the_last_estimate_moved_by_the_motion() {
        let estimator = HalfWay::default();
        let bowl = Bowl::at([0.0, 0.0]);
        let mut tracker = Chained::new(&estimator, [8.0, -4.0], 6.0);
        assert_eq!(tracker.position(), [8.0, -4.0]);
        let motions = [[0.0, 0.0], [2.0, 1.0], [-1.0, 0.5]];
        for (k, motion_in) in motions.into_iter().enumerate() {
            tracker.update(&FrameInput { criterion: &bowl, motion_in, seed: 10 + k as u64 }).unwrap();
        }
        // (8, -4) -> (4, -2); +(2, 1) = (6, -1) -> (3, -0.5); +(-1, 0.5) = (2, 0) -> (1, 0).
        assert_eq!(tracker.position(), [1.0, 0.0]);
        let inputs = estimator.inputs.lock().unwrap().clone();
        assert_eq!(inputs, vec![([8.0, -4.0], 6.0, 10), ([6.0, -1.0], 6.0, 11), ([2.0, 0.0], 6.0, 12)]);
    }

    #[test]
    fn an_error_is_returned_unchanged_and_the_position_stays() {
        let estimator = HalfWay::default();
        let bowl = Bowl::at([0.0, 0.0]);
        let mut tracker = estimator.tracker([90.0, 5.0], 6.0);
        tracker.update(&FrameInput { criterion: &bowl, motion_in: [0.0, 0.0], seed: 0 }).unwrap();
        assert_eq!(tracker.position(), [45.0, 2.5]);
        // Moved to x = 145: no data there.
        let error = tracker.update(&FrameInput { criterion: &bowl, motion_in: [100.0, 0.0], seed: 1 }).unwrap_err();
        assert!(matches!(error, EstimatorError::NoData { x, y } if x == 145.0 && y == 2.5), "{error}");
        assert_eq!(tracker.position(), [45.0, 2.5]);
        // The next frame starts from the unchanged position.
        tracker.update(&FrameInput { criterion: &bowl, motion_in: [1.0, 0.0], seed: 2 }).unwrap();
        assert_eq!(tracker.position(), [23.0, 1.25]);
    }

    #[test]
    fn a_chained_tracker_equals_estimates_by_hand_bit_for_bit() {
        use crate::registry::registry;
        let frames = [([3.3, -2.1], [0.0, 0.0]), ([4.1, -1.7], [0.75, 0.4]), ([5.2, -1.2], [1.1, 0.5])];
        for entry in registry().iter().filter(|e| !e.sequential) {
            let estimator = (entry.default)().build().unwrap();
            let (start, sigma) = ([9.0, -6.5], 12.0);
            let mut tracker = estimator.tracker(start, sigma);
            let mut position = start;
            for (k, (min, motion_in)) in frames.into_iter().enumerate() {
                let seed = 7 + k as u64;
                let (a, b) = (Bowl::at(min), Bowl::at(min));
                let tracked = tracker.update(&FrameInput { criterion: &a, motion_in, seed }).unwrap();
                let start = [position[0] + motion_in[0], position[1] + motion_in[1]];
                let by_hand = estimator.estimate(&SearchInput { criterion: &b, start, sigma_in: sigma, seed }).unwrap();
                position = by_hand.position;
                assert_eq!(format!("{tracked:?}"), format!("{by_hand:?}"), "{} frame {k}", entry.name);
                assert_eq!(tracker.position().map(f64::to_bits), position.map(f64::to_bits), "{}", entry.name);
                assert_eq!(a.evaluations(), b.evaluations(), "{}", entry.name);
            }
        }
    }

    #[test]
    fn a_tracker_from_a_boxed_estimator_borrows_it() {
        let boxed: Box<dyn Estimator> = Box::new(HalfWay::default());
        let bowl = Bowl::at([0.0, 0.0]);
        let from_box = {
            let mut t = boxed.tracker([4.0, 4.0], 1.0);
            t.update(&FrameInput { criterion: &bowl, motion_in: [0.0, 0.0], seed: 0 }).unwrap();
            t.position()
        };
        let dyn_ref: &dyn Estimator = &*boxed;
        let mut chained = Chained::new(dyn_ref, [4.0, 4.0], 1.0);
        chained.update(&FrameInput { criterion: &bowl, motion_in: [0.0, 0.0], seed: 0 }).unwrap();
        assert_eq!(from_box, chained.position());
    }
}
