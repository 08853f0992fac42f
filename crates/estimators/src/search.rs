//! Book-keeping every estimator shares: counting evaluations from the start
//! of a search, recording the trajectory, turning the end into an
//! [`Estimate`], and the parameter checks behind each `check()`.

pub(crate) use crate::core::mat2::{inverse2, positive_definite};
use crate::core::{Criterion, Estimate, EstimatorError, ParamError, SearchInput, Status, TrajectoryPoint};
use crate::uncertainty::{assess, Checks};

/// One search in progress.
pub(crate) struct Search<'a> {
    criterion: &'a dyn Criterion,
    evaluations_before: u64,
    /// Evaluations made on other criteria (e.g. rebuilt for another heading).
    elsewhere: u64,
    trajectory: Vec<TrajectoryPoint>,
}

impl<'a> Search<'a> {
    /// Starts a search: evaluates Phi at the start (one evaluation), records
    /// it as the first trajectory point with step `step_in`, and fails with
    /// [`EstimatorError::NoData`] where the start has no usable beam.
    pub(crate) fn start(input: &SearchInput<'a>, step_in: f64) -> Result<(Self, f64), EstimatorError> {
        let mut search = Search {
            criterion: input.criterion,
            evaluations_before: input.criterion.evaluations(),
            elsewhere: 0,
            trajectory: Vec::new(),
        };
        let phi = search.phi(input.start);
        if !phi.is_finite() {
            return Err(EstimatorError::NoData { x: input.start[0], y: input.start[1] });
        }
        search.record(input.start, phi, step_in);
        Ok((search, phi))
    }

    /// Phi at `xy` (infinite where no beam is usable).
    #[inline]
    pub(crate) fn phi(&self, xy: [f64; 2]) -> f64 {
        self.criterion.value(xy).phi
    }

    /// Phi at `xy` where it may be at most `bound`, and `+inf` where the
    /// criterion finds early that it is above (one evaluation either way):
    /// for searches that only compare a candidate with their best so far,
    /// taking it when strictly smaller, or smaller or equal; an infinite
    /// answer then loses exactly as the full value would have.
    #[inline]
    pub(crate) fn phi_at_most(&self, xy: [f64; 2], bound: f64) -> f64 {
        self.criterion.value_at_most(xy, bound).map_or(f64::INFINITY, |e| e.phi)
    }

    /// The criterion being minimised.
    pub(crate) fn criterion(&self) -> &'a dyn Criterion {
        self.criterion
    }

    /// Counts `n` evaluations made on another criterion of the same frame.
    pub(crate) fn add_evaluations(&mut self, n: u64) {
        self.elsewhere += n;
    }

    /// Appends an accepted point.
    pub(crate) fn record(&mut self, position: [f64; 2], phi: f64, step_in: f64) {
        self.trajectory.push(TrajectoryPoint { position, phi, step_in });
    }

    /// Appends accepted points recorded elsewhere (e.g. by an argmin observer).
    pub(crate) fn extend(&mut self, points: impl IntoIterator<Item = TrajectoryPoint>) {
        self.trajectory.extend(points);
    }

    /// The last point recorded.
    pub(crate) fn last(&self) -> Option<&TrajectoryPoint> {
        self.trajectory.last()
    }

    /// The estimate; a non-finite `phi` at the end overrides `status` with
    /// [`Status::LeftMap`]. After the search, the estimate gets its checks
    /// (`uncertainty`'s module docs: a Laplace covariance where `covariance`
    /// is `None`, degeneracy, consistency), whose evaluations are counted in
    /// `check_evaluations`, not `evaluations`.
    pub(crate) fn finish(
        self,
        position: [f64; 2],
        phi: f64,
        iterations: u64,
        status: Status,
        covariance: Option<[[f64; 2]; 2]>,
    ) -> Estimate {
        let criterion = self.criterion;
        let mut e = self.finish_unchecked(position, phi, iterations, status);
        e.covariance = covariance;
        assess(criterion, &mut e, &Checks::DEFAULT, true);
        e
    }

    /// The estimate without the checks (for estimators that make their own).
    pub(crate) fn finish_unchecked(self, position: [f64; 2], phi: f64, iterations: u64, status: Status) -> Estimate {
        let status = if phi.is_finite() { status } else { Status::LeftMap };
        let evaluations = self.criterion.evaluations() - self.evaluations_before + self.elsewhere;
        Estimate::new(position, phi, evaluations, iterations, status, self.trajectory)
    }
}

/// `value` must be finite and `> 0`.
pub(crate) fn positive(estimator: &'static str, param: &'static str, value: f64) -> Result<(), ParamError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ParamError::new(estimator, param, format!("must be a positive finite number, got {value}")))
    }
}

/// `value` must be finite and `>= 0`.
pub(crate) fn non_negative(estimator: &'static str, param: &'static str, value: f64) -> Result<(), ParamError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(ParamError::new(estimator, param, format!("must be a non-negative finite number, got {value}")))
    }
}

/// `value` must lie in `lo..=hi`.
pub(crate) fn in_range<T: PartialOrd + std::fmt::Display>(
    estimator: &'static str,
    param: &'static str,
    value: T,
    lo: T,
    hi: T,
) -> Result<(), ParamError> {
    if value >= lo && value <= hi {
        Ok(())
    } else {
        Err(ParamError::new(estimator, param, format!("must be in {lo}..={hi}, got {value}")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checks_name_the_parameter_and_the_value() {
        let e = positive("grid", "sigma_scale", -1.0).unwrap_err();
        assert_eq!(e.to_string(), "estimator `grid`: parameter `sigma_scale` must be a positive finite number, got -1");
        assert!(positive("grid", "x", f64::NAN).is_err());
        assert!(non_negative("grid", "x", 0.0).is_ok());
        assert!(in_range("grid", "levels", 0u32, 1, 10).unwrap_err().to_string().contains("1..=10, got 0"));
    }
}
