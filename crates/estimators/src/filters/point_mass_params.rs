//! [`PointMassParams`]: the keys of `point-mass`, their defaults and checks.

use super::*;

/// Parameters of [`PointMass`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PointMassParams {
    /// The first grid spans the prior mean +- `window_scale` prior sigmas
    /// on each axis (default 3).
    pub window_scale: f64,
    /// Nodes per axis of every grid (default 25).
    pub cells: usize,
    /// A refined grid spans its centre +- `grid_std_scale` standard
    /// deviations of the (tempered) posterior along each principal axis
    /// (default 4).
    pub grid_std_scale: f64,
    /// Most grids per frame (default 10).
    pub max_levels: u32,
    /// Smallest node spacing, inches (default 0.001: at some poses the
    /// thesis terrain's rings make the posterior's standard deviation across
    /// one axis under 0.01 in, 0.007 in at (257.06, -336.06), which a floor
    /// of 0.01 in could not resolve: its grids ran to `max_levels` and the
    /// covariance came out too small).
    pub min_spacing_in: f64,
    /// With a heading search: the bank's headings lie within +- this many
    /// INS heading sigmas of the INS heading (default 3).
    pub heading_window_scale: f64,
    /// With a heading search: the spacing of the bank's heading lattice,
    /// degrees (default 0.25, as `exhaustive`'s).
    pub heading_resolution_deg: f64,
    /// Range noise `sigma0^2`, square inches (default 0.02, the listing's).
    pub sigma0_sq: f64,
    /// Range noise `sigma1^2` (default 0.0001, the listing's).
    pub sigma1_sq: f64,
    /// Variance added to every beam's residual, square inches (default 0).
    pub model_variance_in2: f64,
    /// Outlier fraction of the mixture likelihood (default 0.05; 0 for a
    /// Gaussian likelihood).
    pub outlier_fraction: f64,
    /// Width of the uniform outlier density, inches (default 384, the
    /// maximum range).
    pub outlier_range_in: f64,
    /// INS drift between frames: the standard deviation per axis of the
    /// random walk added per frame, inches (default 0: stationary).
    pub process_noise_in: f64,
    /// The estimate is suspect when more posterior mass than this lies
    /// outside the mode around the maximum (default 0.05).
    pub multimodal_mass: f64,
    /// False-alarm probability of the residual consistency test (default 0.001).
    pub suspect_probability: f64,
    /// Degenerate when the Fisher information bounds the weak axis worse
    /// than this, inches (default 3).
    pub degenerate_std_in: f64,
}

impl Default for PointMassParams {
    fn default() -> Self {
        PointMassParams {
            window_scale: 3.0,
            cells: 25,
            grid_std_scale: 4.0,
            max_levels: 10,
            min_spacing_in: 0.001,
            heading_window_scale: 3.0,
            heading_resolution_deg: 0.25,
            sigma0_sq: 0.02,
            sigma1_sq: 0.0001,
            model_variance_in2: 0.0,
            outlier_fraction: 0.05,
            outlier_range_in: 384.0,
            process_noise_in: 0.0,
            multimodal_mass: 0.05,
            suspect_probability: 1e-3,
            degenerate_std_in: 3.0,
        }
    }
}

/// Checks the fields the two filters share.
#[allow(clippy::too_many_arguments)]
pub(crate) fn check_common(
    name: &'static str,
    process_noise_in: f64,
    multimodal_mass: f64,
    suspect_probability: f64,
    degenerate_std_in: f64,
) -> Result<(), ParamError> {
    non_negative(name, "process_noise_in", process_noise_in)?;
    if !(multimodal_mass > 0.0 && multimodal_mass <= 1.0) {
        return Err(ParamError::new(name, "multimodal_mass", format!("must be in (0, 1], got {multimodal_mass}")));
    }
    if !(suspect_probability > 0.0 && suspect_probability < 1.0) {
        return Err(ParamError::new(
            name,
            "suspect_probability",
            format!("must be in (0, 1), got {suspect_probability}"),
        ));
    }
    positive(name, "degenerate_std_in", degenerate_std_in)
}

impl EstimatorParams for PointMassParams {
    const NAME: &'static str = "point-mass";
    const DESCRIPTION: &'static str =
        "grid Bayes filter over (x, y): prior N(start, sigma^2) on a cells x cells grid over +-window_scale sigma, Gaussian-uniform mixture likelihood per beam, grids that follow the mass and refine (tempered) until they resolve the posterior; estimate = posterior mean, covariance = posterior covariance; with a heading search, a bank of such grids over a heading lattice (+-heading_window_scale sigma at heading_resolution_deg) weighted by their evidence";
    const IN_ALL: bool = false;
    const SEQUENTIAL: bool = true;
    const HEADING: bool = true;
    const BOWL_TOLERANCE_IN: Option<f64> = Some(0.05);
    type Estimator = PointMass;

    fn check(&self) -> Result<PointMass, ParamError> {
        positive(Self::NAME, "window_scale", self.window_scale)?;
        in_range(Self::NAME, "cells", self.cells, 5, 401)?;
        positive(Self::NAME, "grid_std_scale", self.grid_std_scale)?;
        in_range(Self::NAME, "max_levels", self.max_levels, 1, 100)?;
        positive(Self::NAME, "min_spacing_in", self.min_spacing_in)?;
        positive(Self::NAME, "heading_window_scale", self.heading_window_scale)?;
        positive(Self::NAME, "heading_resolution_deg", self.heading_resolution_deg)?;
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
        Ok(PointMass { params: self.clone(), likelihood })
    }
}
