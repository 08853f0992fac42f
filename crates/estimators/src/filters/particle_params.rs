//! [`ParticleParams`]: the keys of `particle`, their defaults and checks.

use super::*;

/// Parameters of [`Particle`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ParticleParams {
    /// Particles (default 500).
    pub particles: usize,
    /// Resample when the effective sample size falls below this fraction
    /// of the particles; also the effective size each progressive-correction
    /// stage keeps (default 0.5).
    pub ess_threshold: f64,
    /// Roughening constant K: after the end-of-frame resampling each particle
    /// moves by `N(0, (K E_j N^(-1/2))^2)` along axis j, `E_j` the particles'
    /// extent along it (Gordon et al. 1993; default 0.2).
    pub roughening: f64,
    /// Most progressive-correction stages per frame (default 12).
    pub max_stages: u32,
    /// Scale of the Metropolis moves between stages, times `2.38 / sqrt(2)`
    /// of the particles' spread (default 1).
    pub move_scale: f64,
    /// Range noise `sigma0^2`, square inches (default 0.02, the listing's).
    pub sigma0_sq: f64,
    /// Range noise `sigma1^2` (default 0.0001, the listing's).
    pub sigma1_sq: f64,
    /// Variance added to every beam's residual, square inches (default 0).
    pub model_variance_in2: f64,
    /// Outlier fraction of the mixture likelihood (default 0.05; 0 for a
    /// Gaussian likelihood).
    pub outlier_fraction: f64,
    /// Width of the uniform outlier density, inches (default 384).
    pub outlier_range_in: f64,
    /// INS drift between frames: the standard deviation per axis of the
    /// random walk added per frame, inches (default 0: stationary).
    pub process_noise_in: f64,
    /// With a heading search: the heading drift between frames, degrees per
    /// frame (default 0).
    pub heading_process_noise_deg: f64,
    /// The estimate is suspect when more weight than this lies outside the
    /// cluster around the densest bin (default 0.05).
    pub multimodal_mass: f64,
    /// False-alarm probability of the residual consistency test (default 0.001).
    pub suspect_probability: f64,
    /// Degenerate when the Fisher information bounds the weak axis worse
    /// than this, inches (default 3).
    pub degenerate_std_in: f64,
}

impl Default for ParticleParams {
    fn default() -> Self {
        ParticleParams {
            particles: 500,
            ess_threshold: 0.5,
            roughening: 0.2,
            max_stages: 12,
            move_scale: 1.0,
            sigma0_sq: 0.02,
            sigma1_sq: 0.0001,
            model_variance_in2: 0.0,
            outlier_fraction: 0.05,
            outlier_range_in: 384.0,
            process_noise_in: 0.0,
            heading_process_noise_deg: 0.0,
            multimodal_mass: 0.05,
            suspect_probability: 1e-3,
            degenerate_std_in: 3.0,
        }
    }
}

impl EstimatorParams for ParticleParams {
    const NAME: &'static str = "particle";
    const DESCRIPTION: &'static str =
        "particle filter over (x, y): particles from N(start, sigma^2) seeded from the search seed (ChaCha8), the point-mass filter's likelihood applied in progressive-correction stages with systematic resampling and Metropolis moves, resampling below ess_threshold and roughening between frames; estimate = weighted mean, covariance = weighted covariance";
    const STOCHASTIC: bool = true;
    const IN_ALL: bool = false;
    const SEQUENTIAL: bool = true;
    const HEADING: bool = true;
    const BOWL_TOLERANCE_IN: Option<f64> = Some(0.1);
    type Estimator = Particle;

    fn check(&self) -> Result<Particle, ParamError> {
        in_range(Self::NAME, "particles", self.particles, 10, 1_000_000)?;
        if !(self.ess_threshold > 0.0 && self.ess_threshold < 1.0) {
            return Err(ParamError::new(
                Self::NAME,
                "ess_threshold",
                format!("must be in (0, 1), got {}", self.ess_threshold),
            ));
        }
        positive(Self::NAME, "roughening", self.roughening)?;
        in_range(Self::NAME, "max_stages", self.max_stages, 1, 1000)?;
        positive(Self::NAME, "move_scale", self.move_scale)?;
        crate::search::non_negative(Self::NAME, "heading_process_noise_deg", self.heading_process_noise_deg)?;
        let likelihood = likelihood_params(
            Self::NAME,
            self.sigma0_sq,
            self.sigma1_sq,
            self.model_variance_in2,
            self.outlier_fraction,
            self.outlier_range_in,
        )?;
        check_common(
            Self::NAME,
            self.process_noise_in,
            self.multimodal_mass,
            self.suspect_probability,
            self.degenerate_std_in,
        )?;
        Ok(Particle { params: self.clone(), likelihood })
    }
}
