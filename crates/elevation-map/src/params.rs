//! Map parameters: unchecked [`ElevationMapParams`] (builder, serde) and the
//! checked [`ElevationMapValidParams`] a map is built from (linfa's
//! `ParamGuard` shape). Their `build` and `build_on` are defined with the
//! map they build, in the `map` module.

use crate::error::ElevationMapParamsError;
use crate::variance::{
    GateMode, UnmodelledVariance, VarianceModel, DEFAULT_GATE_MIN_COUNT, DEFAULT_GATE_SIGMA, THESIS_SLOPE_SQ,
};
use serde::{Deserialize, Serialize};
use terrain_sim::RangeVariance;

/// Checked map parameters. Read them through the getters; change them
/// through [`ElevationMapParams`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ElevationMapValidParams {
    variance_model: VarianceModel,
    range_variance: RangeVariance,
    prior_variance_in2: Option<f64>,
    horizontal_variance_in2: f64,
    fallback_slope_sq: f64,
    #[serde(with = "gate_serde")]
    gate_sigma: Option<f64>,
    gate_min_count: u32,
    gate_mode: GateMode,
    unmodelled: UnmodelledVariance,
    #[serde(skip_serializing_if = "is_zero")]
    range_quantum_in: f64,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

impl Default for ElevationMapValidParams {
    fn default() -> Self {
        ElevationMapValidParams {
            variance_model: VarianceModel::Propagated,
            range_variance: RangeVariance::LISTING,
            prior_variance_in2: None,
            horizontal_variance_in2: 1.0,
            fallback_slope_sq: THESIS_SLOPE_SQ,
            gate_sigma: Some(DEFAULT_GATE_SIGMA),
            gate_min_count: DEFAULT_GATE_MIN_COUNT,
            gate_mode: GateMode::Reject,
            unmodelled: UnmodelledVariance::None,
            range_quantum_in: 0.0,
        }
    }
}

impl ElevationMapValidParams {
    /// The variance model.
    pub fn variance_model(&self) -> VarianceModel {
        self.variance_model
    }

    /// The range-variance constants the filter assumes (`sigma0^2`, `sigma1^2`).
    pub fn range_variance(&self) -> RangeVariance {
        self.range_variance
    }

    /// The prior variance `P0` of an unobserved cell: the override if set,
    /// else the model's (144000 listing, 14400 text and propagated).
    pub fn prior_variance_in2(&self) -> f64 {
        self.prior_variance_in2.unwrap_or_else(|| self.variance_model.default_prior_variance_in2())
    }

    /// The variance added to `P` before each update (0.232 for `text`, else 0).
    pub fn process_variance_in2(&self) -> f64 {
        self.variance_model.process_variance_in2()
    }

    /// Horizontal position variance `sigma_xy^2` per axis of the propagated
    /// model (and of the `walls` term, whatever the model).
    pub fn horizontal_variance_in2(&self) -> f64 {
        self.horizontal_variance_in2
    }

    /// Squared slope per axis the propagated model assumes where it has no slope information.
    pub fn fallback_slope_sq(&self) -> f64 {
        self.fallback_slope_sq
    }

    /// The Mahalanobis gate in standard deviations, `None` = off.
    pub fn gate_sigma(&self) -> Option<f64> {
        self.gate_sigma
    }

    /// Applied measurements a cell needs before the gate judges its next one.
    pub fn gate_min_count(&self) -> u32 {
        self.gate_min_count
    }

    /// What the gate does with a measurement beyond it.
    pub fn gate_mode(&self) -> GateMode {
        self.gate_mode
    }

    /// The variance added for what the model leaves out (default none).
    pub fn unmodelled(&self) -> UnmodelledVariance {
        self.unmodelled
    }

    /// The ranging method's range quantisation step `q`, inches, that the
    /// `floor` term's systematic variance uses (default 0: unquantised).
    pub fn range_quantum_in(&self) -> f64 {
        self.range_quantum_in
    }
}

/// Unchecked map parameters with consuming builder setters. Deserialize a
/// config into this type, then [`check`](Self::check) it.
///
/// [`Default`] is the corrected mode: `propagated` variance, listing range
/// constants, `sigma_xy^2 = 1`, a 2.5-sigma rejecting gate after 2
/// measurements. [`listing`](Self::listing) and [`text`](Self::text) are the
/// thesis's two filters with no gate, as they ran or were written.
///
/// ```
/// use elevation_map::{ElevationMapParams, GateMode, VarianceModel};
/// let params = ElevationMapParams::listing().gate_sigma(Some(3.0)).gate_mode(GateMode::Inflate);
/// let valid = params.check().unwrap();
/// assert_eq!(valid.variance_model(), VarianceModel::Listing);
/// assert_eq!(valid.prior_variance_in2(), 144_000.0);
/// # let terrain = terrain_sim::TerrainSpec::default().build().unwrap();
/// let map = params.build(&terrain).unwrap();
/// assert_eq!(map.observed_cells(), 0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(transparent)]
pub struct ElevationMapParams(ElevationMapValidParams);

impl ElevationMapParams {
    /// The corrected defaults (see the type docs).
    pub fn new() -> Self {
        Self::default()
    }

    /// The listing's filter: `listing` variance, `P0 = 144000`, no gate.
    pub fn listing() -> Self {
        Self::default().variance_model(VarianceModel::Listing).gate_sigma(None)
    }

    /// The text's filter: `text` variance, `P0 = 14400`, 0.232 process noise, no gate.
    pub fn text() -> Self {
        Self::default().variance_model(VarianceModel::Text).gate_sigma(None)
    }

    /// Sets the variance model (default `propagated`).
    pub fn variance_model(mut self, model: VarianceModel) -> Self {
        self.0.variance_model = model;
        self
    }

    /// Sets the range-variance constants the filter assumes (default the listing's 0.02, 0.0001).
    pub fn range_variance(mut self, variance: RangeVariance) -> Self {
        self.0.range_variance = variance;
        self
    }

    /// Overrides the prior variance `P0` (default: the model's). Infinity is a flat prior.
    pub fn prior_variance_in2(mut self, p0: Option<f64>) -> Self {
        self.0.prior_variance_in2 = p0;
        self
    }

    /// Sets `sigma_xy^2` of the propagated model (default 1 in^2).
    pub fn horizontal_variance_in2(mut self, v: f64) -> Self {
        self.0.horizontal_variance_in2 = v;
        self
    }

    /// Sets the squared slope per axis used without slope information (default 0.116).
    pub fn fallback_slope_sq(mut self, v: f64) -> Self {
        self.0.fallback_slope_sq = v;
        self
    }

    /// Sets the gate in standard deviations (default `Some(2.5)`; `None` = off).
    pub fn gate_sigma(mut self, gate: Option<f64>) -> Self {
        self.0.gate_sigma = gate;
        self
    }

    /// Sets how many applied measurements a cell needs before the gate engages (default 2).
    pub fn gate_min_count(mut self, n: u32) -> Self {
        self.0.gate_min_count = n;
        self
    }

    /// Sets the gate's action (default reject).
    pub fn gate_mode(mut self, mode: GateMode) -> Self {
        self.0.gate_mode = mode;
        self
    }

    /// Adds a variance term for what the model leaves out (default
    /// [`UnmodelledVariance::None`]; see [`crate::variance`] for `walls`).
    pub fn unmodelled(mut self, unmodelled: UnmodelledVariance) -> Self {
        self.0.unmodelled = unmodelled;
        self
    }

    /// Sets the range quantisation step `q` of the ranging method, inches
    /// (1 for the march, 0 for exact ranging; default 0), which the `floor`
    /// term's systematic variance `(dalt/dR)^2 q^2 / 12` uses. Without
    /// `floor` it changes nothing.
    pub fn range_quantum_in(mut self, q: f64) -> Self {
        self.0.range_quantum_in = q;
        self
    }

    /// Validates by reference.
    pub fn check_ref(&self) -> Result<&ElevationMapValidParams, ElevationMapParamsError> {
        let p = &self.0;
        if let Some(p0) = p.prior_variance_in2 {
            if p0.is_nan() || p0 <= 0.0 {
                return Err(ElevationMapParamsError::PriorVariance(p0));
            }
        }
        if !(p.horizontal_variance_in2.is_finite() && p.horizontal_variance_in2 >= 0.0) {
            return Err(ElevationMapParamsError::HorizontalVariance(p.horizontal_variance_in2));
        }
        if !(p.fallback_slope_sq.is_finite() && p.fallback_slope_sq >= 0.0) {
            return Err(ElevationMapParamsError::FallbackSlope(p.fallback_slope_sq));
        }
        let rv = p.range_variance;
        if !(rv.sigma0_sq.is_finite() && rv.sigma0_sq >= 0.0 && rv.sigma1_sq.is_finite() && rv.sigma1_sq >= 0.0) {
            return Err(ElevationMapParamsError::RangeVariance(rv.sigma0_sq, rv.sigma1_sq));
        }
        if let Some(g) = p.gate_sigma {
            if !(g.is_finite() && g > 0.0) {
                return Err(ElevationMapParamsError::GateSigma(g));
            }
        }
        if !(p.range_quantum_in.is_finite() && p.range_quantum_in >= 0.0) {
            return Err(ElevationMapParamsError::RangeQuantum(p.range_quantum_in));
        }
        Ok(p)
    }

    /// Validates.
    pub fn check(self) -> Result<ElevationMapValidParams, ElevationMapParamsError> {
        self.check_ref()?;
        Ok(self.0)
    }
}

/// `gate_sigma` in configs: a number, or `"off"` / `false` / `null` for no
/// gate (TOML has no null). Serialized as the number or `"off"`.
mod gate_serde {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(gate: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
        match gate {
            Some(g) => s.serialize_f64(*g),
            None => s.serialize_str("off"),
        }
    }

    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Repr {
        Number(f64),
        Flag(bool),
        Text(String),
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
        match Option::<Repr>::deserialize(d)? {
            None | Some(Repr::Flag(false)) => Ok(None),
            Some(Repr::Number(g)) => Ok(Some(g)),
            Some(Repr::Text(t)) if t == "off" || t == "none" => Ok(None),
            Some(Repr::Flag(true)) => Ok(Some(crate::variance::DEFAULT_GATE_SIGMA)),
            Some(Repr::Text(t)) => Err(serde::de::Error::custom(format!(
                "gate_sigma `{t}`: give a number of standard deviations or \"off\""
            ))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_corrected_mode() {
        let p = ElevationMapParams::default().check().unwrap();
        assert_eq!(p.variance_model(), VarianceModel::Propagated);
        assert_eq!(p.gate_sigma(), Some(2.5));
        assert_eq!(p.gate_min_count(), 2);
        assert_eq!(p.gate_mode(), GateMode::Reject);
        assert_eq!(p.horizontal_variance_in2(), 1.0);
        assert_eq!(p.prior_variance_in2(), 14_400.0);
        assert_eq!(p.unmodelled(), UnmodelledVariance::None);
        for preset in [ElevationMapParams::listing(), ElevationMapParams::text()] {
            assert_eq!(preset.check().unwrap().unmodelled(), UnmodelledVariance::None);
        }
    }

    #[test]
    fn thesis_presets_have_no_gate() {
        let l = ElevationMapParams::listing().check().unwrap();
        assert_eq!(
            (l.variance_model(), l.gate_sigma(), l.prior_variance_in2()),
            (VarianceModel::Listing, None, 144_000.0)
        );
        let t = ElevationMapParams::text().check().unwrap();
        assert_eq!((t.variance_model(), t.gate_sigma(), t.process_variance_in2()), (VarianceModel::Text, None, 0.232));
    }

    #[test]
    fn each_rule_has_its_error() {
        let e = ElevationMapParams::new().gate_sigma(Some(0.0)).check().unwrap_err();
        assert_eq!(
            e.to_string(),
            "elevation map: gate_sigma = 0 must be finite and > 0 (or unset to turn the gate off)"
        );
        assert_eq!(
            ElevationMapParams::new().prior_variance_in2(Some(-1.0)).check().unwrap_err(),
            ElevationMapParamsError::PriorVariance(-1.0)
        );
        assert!(ElevationMapParams::new().prior_variance_in2(Some(f64::INFINITY)).check().is_ok());
        assert!(matches!(
            ElevationMapParams::new().horizontal_variance_in2(f64::NAN).check(),
            Err(ElevationMapParamsError::HorizontalVariance(_))
        ));
        assert!(matches!(
            ElevationMapParams::new().fallback_slope_sq(-0.1).check(),
            Err(ElevationMapParamsError::FallbackSlope(_))
        ));
        for q in [-1.0, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                ElevationMapParams::new().range_quantum_in(q).check(),
                Err(ElevationMapParamsError::RangeQuantum(_))
            ));
        }
        assert_eq!(ElevationMapParams::new().range_quantum_in(1.0).check().unwrap().range_quantum_in(), 1.0);
        let rv = RangeVariance { sigma0_sq: -1.0, sigma1_sq: 0.0 };
        assert!(matches!(
            ElevationMapParams::new().range_variance(rv).check(),
            Err(ElevationMapParamsError::RangeVariance(..))
        ));
    }

    #[test]
    fn deserializes_with_defaults_and_rejects_unknown_fields() {
        let p: ElevationMapParams = serde_json::from_str(r#"{"variance_model":"text","gate_sigma":null}"#).unwrap();
        assert_eq!(p, ElevationMapParams::text());
        assert!(serde_json::from_str::<ElevationMapParams>(r#"{"gate":3}"#).is_err());
        for off in [r#""off""#, "false", "null"] {
            let p: ElevationMapParams = serde_json::from_str(&format!(r#"{{"gate_sigma":{off}}}"#)).unwrap();
            assert_eq!(p.check().unwrap().gate_sigma(), None, "{off}");
        }
        let p: ElevationMapParams = serde_json::from_str(r#"{"gate_sigma":3}"#).unwrap();
        assert_eq!(p.check().unwrap().gate_sigma(), Some(3.0));
        assert!(serde_json::from_str::<ElevationMapParams>(r#"{"gate_sigma":"wide"}"#).is_err());
        let p: ElevationMapParams = serde_json::from_str(r#"{"unmodelled":"walls"}"#).unwrap();
        assert_eq!(p.check().unwrap().unmodelled(), UnmodelledVariance::Walls);
        assert!(serde_json::from_str::<ElevationMapParams>(r#"{"unmodelled":"corners"}"#).is_err());
        let p: ElevationMapParams = serde_json::from_str(r#"{"unmodelled":"walls+cells+floor"}"#).unwrap();
        assert_eq!(p.check().unwrap().unmodelled(), UnmodelledVariance::WallsCellsFloor);
        // A zero quantum is not written, so the default's serialization is unchanged.
        assert!(!serde_json::to_string(&ElevationMapParams::new()).unwrap().contains("range_quantum"));
        let listing = serde_json::to_string(&ElevationMapParams::listing()).unwrap();
        assert!(listing.contains(r#""gate_sigma":"off""#), "{listing}");
        assert_eq!(serde_json::from_str::<ElevationMapParams>(&listing).unwrap(), ElevationMapParams::listing());
    }
}
