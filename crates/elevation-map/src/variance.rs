//! Measurement-variance models: how uncertain one beam's tip altitude is.
//!
//! | model | measurement variance R | prior P0 | before each update |
//! |---|---|---|---|
//! | [`VarianceModel::Listing`] | `sigma_scan^2(R_meas) sin^2(theta7) + 0.232` | 144000 | nothing |
//! | [`VarianceModel::Text`] | `sigma_scan^2(R_meas) sin^2(theta7)` (Eq. 4.15) | 14400 = 120^2 | `P += 0.232` (Eq. 3.7) |
//! | [`VarianceModel::Propagated`] | `(dalt/dR)^2 sigma_scan^2 + \|grad h\|^2 sigma_xy^2` | 14400 | nothing |
//!
//! `sigma_scan^2 = sigma0^2 + sigma1^2 R_meas^2` is evaluated at the measured
//! range, the only range the filter knows (the listing does the same, line
//! 1598). `theta7` is the beam's scanner elevation in the pattern.
//!
//! # Where the text's 0.232 goes
//!
//! Eq. (3.7) defines `P_k(-) = sigma_z^2 + (dz/dx)^2 sigma_x^2 + (dz/dy)^2
//! sigma_y^2` and Eqs. (4.12)-(4.14) set the two slope terms to
//! `0.116 x 1` each. Read literally, `P(-)` would be rebuilt from the current
//! measurement every time, the filter would forget its history and the gain
//! would be `(R + 0.232) / (2R + 0.232) >= 1/2` forever: the estimate would be
//! a short exponential average of the last two or three scans, which cannot
//! give the 0.25-in agreement the thesis reports. The text also keeps a
//! stored `sigma_old^2`, initialised to `120^2` for an unobserved cell
//! (line 784), which only makes sense recursively. driftlock therefore reads
//! the slope terms as **process noise added to the stored variance before
//! every update** (`P(-) = P(+)_previous + 0.232`, including the first,
//! `P0 + 0.232`), i.e. a random-walk prediction step. A consequence worth
//! knowing: the variance never falls below the steady state
//! `(-Q + sqrt(Q^2 + 4 Q R)) / 2` (about 0.18 in^2 for `R = 0.33`), so old
//! scans are slowly forgotten. The listing instead adds 0.232 to `R`, which
//! keeps the filter an unweighted-ish running mean.
//!
//! # The propagated model
//!
//! `alt = -(z + origin_z + R direction_z)`, so `dalt/dR = -direction_z` for
//! the beam at the believed attitude ([`altitude_range_derivative`]); for a
//! level body that is `sin(-theta7)`, for a tilted one it is not. The
//! horizontal term `|grad h|^2 sigma_xy^2` treats a horizontal position error
//! of variance `sigma_xy^2` per axis (default 1 in^2, as Eqs. 4.12-4.13 set)
//! as independent of the range noise. The slope comes from the bilinear
//! surface of a stored terrain when the map has one
//! ([`ElevationMap::with_slope_terrain`](crate::ElevationMap::with_slope_terrain)),
//! otherwise from central differences of the map's own estimates (one-sided
//! when one neighbour is unobserved); an axis with no information uses
//! `fallback_slope_sq` (default 0.116, Eq. 4.14). Neglected: range noise also
//! moves the tip horizontally along the beam (`direction_xy dR`), which on a
//! smooth surface adds `grad h . direction_xy` to `dalt/dR`; on the blocky
//! surface the cell altitude is constant under the tip, so that term is zero
//! except at cell walls.
//!
//! # What every model leaves out: the `walls` term
//!
//! Each model treats a tip's altitude error as if the tip were known to lie
//! in the cell it is assigned to. On the blocky surface it may not: the
//! tip's horizontal position is uncertain, by the pose's `sigma_xy^2` per
//! axis and by the range noise along the beam (`direction_xy dR`, which the
//! propagated model neglects), and a tip that truly lies across a cell wall
//! measures the neighbour's altitude. With the option
//! [`UnmodelledVariance::Walls`] every model's `R` gains
//!
//! ```text
//! W = sum over the four walls w of  Phi(-d_w / sigma_w) * Delta_w^2
//! sigma_w^2 = sigma_xy^2 + sigma_scan^2(R_meas) direction_a^2   (a = x or y, the wall's normal axis)
//! ```
//!
//! where `d_w` is the tip's distance to wall `w`, `Phi` the standard normal
//! distribution function (so `Phi(-d/sigma)` is the chance the true tip is
//! across that wall, per axis, Gaussian) and `Delta_w` the altitude step
//! across it: the stored slope terrain's cells when the map has one, else
//! the map's own estimates (the measurement itself for a cell not yet
//! observed), and `fallback_slope_sq x cell^2` for `Delta^2` when the
//! neighbour is unobserved or off the grid ([`wall_variance`]). `W` is the
//! second moment of the cell-assignment error, not its variance: the error
//! is `Delta` with chance `p` and 0 otherwise, mean `p Delta`, so `W`
//! counts the bias as variance (conservative). Neglected: corners (the two
//! axes are treated as independent and summed), the correlation between the
//! range error that moves a tip across a wall and its own altitude error,
//! and beams that hit a wall's vertical face (their tip lies on the wall,
//! `d = 0`, `p = 1/2`, for an error spread over `[0, Delta]`, whose second
//! moment is `Delta^2 / 3`). On flat ground every `Delta` is zero and so is
//! `W`; far from every wall (`d >> sigma`) it vanishes too.
//!
//! # Several beams in one cell: the `cells` term
//!
//! The filter treats every measurement as independent. Several beams of one
//! scan that land in one cell are not: they share the cell's walls, its
//! slope error and the pose, so their errors are correlated. With
//! [`UnmodelledVariance::Cells`] each of the `n` measurements a frame
//! gives a cell is fused with `n R` ([`cell_correlation_variance`]): if
//! their errors are fully correlated, the `n` together are worth one
//! measurement (for equal `R`, exactly one of variance `R`); a cell hit by
//! one beam is unchanged. `n` counts the frame's tips on the cell at the
//! believed pose before any is fused. Neglected: partial correlation (the
//! range noise of different beams is independent, so for it this
//! undercounts the information; conservative).
//!
//! # Errors that repeat from scan to scan: the `floor` term
//!
//! A stationary walker sees the same geometry every scan, so the part of a
//! tip's error that depends only on the geometry repeats and does not
//! average out as `P = R / n` assumes. Two parts are modelled
//! ([`systematic_variance`]): the range quantisation of the ranging method
//! (the march's ranges are whole inches minus 0.5, an error uniform over
//! `[-1/2, 1/2)` in, `q = 1`; exact ranging `q = 0`), turned into altitude by
//! `dalt/dR`, `(dalt/dR)^2 q^2 / 12`; and the tip's mean cell-assignment
//! error `B = sum_w Phi(-d_w / sigma_w) |Delta_w|` ([`wall_bias`], with
//! the `walls` term's `d`, `sigma` and `Delta`; `|Delta|` makes it an upper
//! bound, the walls' signs being ignored), `B^2`. With
//! [`UnmodelledVariance::Floor`], after each update of a cell
//! `P = max(P, F)`, `F` the mean of `S` over the frame's tips on the cell
//! (the tips' systematic errors treated as fully correlated, as the `cells`
//! term treats them): no number of repeated scans brings `P` below the
//! variance of what they all share. The map is given `q` by
//! [`ElevationMapParams::range_quantum_in`](crate::ElevationMapParams::range_quantum_in)
//! (default 0). Neglected: systematic errors the geometry does not predict
//! (the march's warm start, a pose error), and that a moving walker's scans
//! do not share them (there the floor is conservative).

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// The thesis's slope term `2 x 0.116 x 1 in^2` (Eqs. 4.12-4.14), square inches.
pub const THESIS_SLOPE_VARIANCE_IN2: f64 = 0.232;
/// The thesis's average squared slope per axis, `(dz/dx)^2 = 0.116` (Eq. 4.14).
pub const THESIS_SLOPE_SQ: f64 = 0.116;
/// The listing's prior variance of an unobserved cell (line 1612), square inches.
pub const LISTING_PRIOR_VARIANCE_IN2: f64 = 144_000.0;
/// The text's prior variance, "the square of the vehicle's height" `120^2` (line 784).
pub const TEXT_PRIOR_VARIANCE_IN2: f64 = 14_400.0;
/// Default Mahalanobis gate, standard deviations.
pub const DEFAULT_GATE_SIGMA: f64 = 2.5;
/// Default number of applied measurements before the gate engages.
pub const DEFAULT_GATE_MIN_COUNT: u32 = 2;

/// How a beam's measurement variance (and the cell prior) is modelled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum VarianceModel {
    /// The listing (lines 1597-1599): `R = sigma_scan^2 sin^2(theta7) + 0.232`, `P0 = 144000`.
    #[default]
    Listing,
    /// The text (Eqs. 3.7, 4.15): `R = sin^2(theta7) sigma_scan^2`, `P0 = 14400`,
    /// and 0.232 added to `P` before each update.
    Text,
    /// Corrected: range variance propagated through the beam geometry plus
    /// slope times horizontal variance, `P0 = 14400`.
    Propagated,
}

/// Names the variance models accept in configs and on the command line.
pub const VARIANCE_MODEL_NAMES: &[&str] = &["listing", "text", "propagated"];

impl VarianceModel {
    /// Parses `listing`, `text` or `propagated`.
    pub fn parse(text: &str) -> Result<Self, String> {
        match text {
            "listing" => Ok(VarianceModel::Listing),
            "text" => Ok(VarianceModel::Text),
            "propagated" => Ok(VarianceModel::Propagated),
            _ => Err(format!("unknown variance model `{text}`; valid: {}", VARIANCE_MODEL_NAMES.join(", "))),
        }
    }

    /// The name `parse` accepts.
    pub fn name(&self) -> &'static str {
        match self {
            VarianceModel::Listing => "listing",
            VarianceModel::Text => "text",
            VarianceModel::Propagated => "propagated",
        }
    }

    /// The model's prior variance `P0` of an unobserved cell, square inches.
    pub fn default_prior_variance_in2(&self) -> f64 {
        match self {
            VarianceModel::Listing => LISTING_PRIOR_VARIANCE_IN2,
            VarianceModel::Text | VarianceModel::Propagated => TEXT_PRIOR_VARIANCE_IN2,
        }
    }

    /// Variance added to a cell's `P` before each update (the text's 0.232), square inches.
    pub fn process_variance_in2(&self) -> f64 {
        match self {
            VarianceModel::Text => THESIS_SLOPE_VARIANCE_IN2,
            VarianceModel::Listing | VarianceModel::Propagated => 0.0,
        }
    }
}

impl FromStr for VarianceModel {
    type Err = String;

    /// [`VarianceModel::parse`].
    fn from_str(text: &str) -> Result<Self, String> {
        VarianceModel::parse(text)
    }
}

/// Writes [`VarianceModel::name`], which [`VarianceModel::parse`] reads back.
impl fmt::Display for VarianceModel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// `d(tip altitude)/d(range)` of a beam with unit `direction` (world, z
/// down): altitude is `-z`, so it is `-direction.z`.
#[inline]
pub fn altitude_range_derivative(direction: &Vector3<f64>) -> f64 {
    -direction.z
}

/// The listing's measurement variance `sigma_scan^2 sin^2(theta7) + 0.232`.
#[inline]
pub fn listing_variance(sigma_scan_sq_in2: f64, sin2_theta7: f64) -> f64 {
    sigma_scan_sq_in2 * sin2_theta7 + THESIS_SLOPE_VARIANCE_IN2
}

/// The text's measurement variance `sin^2(theta7) sigma_scan^2` (Eq. 4.15).
#[inline]
pub fn text_variance(sigma_scan_sq_in2: f64, sin2_theta7: f64) -> f64 {
    sigma_scan_sq_in2 * sin2_theta7
}

/// The propagated measurement variance
/// `(dalt/dR)^2 sigma_scan^2 + slope_sq sigma_xy^2`, with `slope_sq = |grad h|^2`.
#[inline]
pub fn propagated_variance(
    sigma_scan_sq_in2: f64,
    dalt_drange: f64,
    slope_sq: f64,
    horizontal_variance_in2: f64,
) -> f64 {
    dalt_drange * dalt_drange * sigma_scan_sq_in2 + slope_sq * horizontal_variance_in2
}

/// What the measurement variance leaves out and can be added back to it
/// (the module docs give each term's formula): `walls` (a tip across a
/// cell wall), `cells` (several beams in one cell in one scan counted as
/// one), `floor` (errors that repeat from scan to scan bound `P` below),
/// alone or combined with `+` in that order (`walls+cells+floor`). The
/// default adds nothing, so a map without the option fuses exactly as
/// before it existed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
pub enum UnmodelledVariance {
    /// Nothing added: `R` is the variance model's.
    #[default]
    #[serde(rename = "none")]
    None,
    /// `R += W`, the tip landing across a cell wall ([`wall_variance`]).
    #[serde(rename = "walls")]
    Walls,
    /// `R *= n`, `n` the frame's measurements in the cell ([`cell_correlation_variance`]).
    #[serde(rename = "cells")]
    Cells,
    /// `P >= F` after each update, `F` the frame's systematic tip variance in the cell ([`systematic_variance`]).
    #[serde(rename = "floor")]
    Floor,
    /// `walls` and `cells`.
    #[serde(rename = "walls+cells")]
    WallsCells,
    /// `walls` and `floor`.
    #[serde(rename = "walls+floor")]
    WallsFloor,
    /// `cells` and `floor`.
    #[serde(rename = "cells+floor")]
    CellsFloor,
    /// All three terms.
    #[serde(rename = "walls+cells+floor")]
    WallsCellsFloor,
}

/// Names [`UnmodelledVariance`] accepts in configs and on the command line
/// (a combination's terms in any order parse too; these are the names it is written as).
pub const UNMODELLED_NAMES: &[&str] =
    &["none", "walls", "cells", "floor", "walls+cells", "walls+floor", "cells+floor", "walls+cells+floor"];

/// The single terms a combination is made of, in their canonical order.
const UNMODELLED_TERMS: &[&str] = &["walls", "cells", "floor"];

impl UnmodelledVariance {
    /// Every value, in the order of [`UNMODELLED_NAMES`].
    pub const ALL: [UnmodelledVariance; 8] = [
        UnmodelledVariance::None,
        UnmodelledVariance::Walls,
        UnmodelledVariance::Cells,
        UnmodelledVariance::Floor,
        UnmodelledVariance::WallsCells,
        UnmodelledVariance::WallsFloor,
        UnmodelledVariance::CellsFloor,
        UnmodelledVariance::WallsCellsFloor,
    ];

    /// The value with the given terms switched on.
    pub fn of_terms(walls: bool, cells: bool, floor: bool) -> Self {
        match (walls, cells, floor) {
            (false, false, false) => UnmodelledVariance::None,
            (true, false, false) => UnmodelledVariance::Walls,
            (false, true, false) => UnmodelledVariance::Cells,
            (false, false, true) => UnmodelledVariance::Floor,
            (true, true, false) => UnmodelledVariance::WallsCells,
            (true, false, true) => UnmodelledVariance::WallsFloor,
            (false, true, true) => UnmodelledVariance::CellsFloor,
            (true, true, true) => UnmodelledVariance::WallsCellsFloor,
        }
    }

    /// Parses `none`, a term (`walls`, `cells`, `floor`) or terms joined by
    /// `+` (each at most once, `none` only alone).
    pub fn parse(text: &str) -> Result<Self, String> {
        let err = || format!("unknown unmodelled variance `{text}`; valid: {}", UNMODELLED_NAMES.join(", "));
        if text == "none" {
            return Ok(UnmodelledVariance::None);
        }
        let mut on = [false; 3];
        for part in text.split('+') {
            let Some(i) = UNMODELLED_TERMS.iter().position(|t| *t == part) else { return Err(err()) };
            if on[i] {
                return Err(format!("unmodelled variance `{text}`: `{part}` is given twice"));
            }
            on[i] = true;
        }
        Ok(Self::of_terms(on[0], on[1], on[2]))
    }

    /// The name `parse` accepts (terms in the order walls, cells, floor).
    pub fn name(&self) -> &'static str {
        match self {
            UnmodelledVariance::None => "none",
            UnmodelledVariance::Walls => "walls",
            UnmodelledVariance::Cells => "cells",
            UnmodelledVariance::Floor => "floor",
            UnmodelledVariance::WallsCells => "walls+cells",
            UnmodelledVariance::WallsFloor => "walls+floor",
            UnmodelledVariance::CellsFloor => "cells+floor",
            UnmodelledVariance::WallsCellsFloor => "walls+cells+floor",
        }
    }

    fn bits(&self) -> usize {
        match self {
            UnmodelledVariance::None => 0,
            UnmodelledVariance::Walls => 1,
            UnmodelledVariance::Cells => 2,
            UnmodelledVariance::WallsCells => 3,
            UnmodelledVariance::Floor => 4,
            UnmodelledVariance::WallsFloor => 5,
            UnmodelledVariance::CellsFloor => 6,
            UnmodelledVariance::WallsCellsFloor => 7,
        }
    }

    /// Whether `R` gains the wall term `W`.
    pub fn walls(&self) -> bool {
        self.bits() & 1 != 0
    }

    /// Whether `R` is multiplied by the frame's measurement count in the cell.
    pub fn cells(&self) -> bool {
        self.bits() & 2 != 0
    }

    /// Whether `P` is held at or above the systematic variance floor.
    pub fn floor(&self) -> bool {
        self.bits() & 4 != 0
    }
}
impl FromStr for UnmodelledVariance {
    type Err = String;

    /// [`UnmodelledVariance::parse`].
    fn from_str(text: &str) -> Result<Self, String> {
        UnmodelledVariance::parse(text)
    }
}

/// Writes [`UnmodelledVariance::name`], which [`UnmodelledVariance::parse`] reads back.
impl fmt::Display for UnmodelledVariance {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The standard normal upper tail `1 - Phi(x) = erfc(x / sqrt 2) / 2`
/// (the Chebyshev fit of `erfc` in Numerical Recipes, `erfcc`: fractional
/// error below 1.2e-7 everywhere).
pub fn normal_upper_tail(x: f64) -> f64 {
    let z = x.abs() / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98 + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let erfc = t * poly.exp();
    if x >= 0.0 {
        0.5 * erfc
    } else {
        1.0 - 0.5 * erfc
    }
}

/// The chance `Phi(-d / sigma)` that a tip measured `d` inside a wall
/// truly lies across it, with `sigma` its horizontal standard deviation
/// across that wall; with `sigma = 0` it is 1/2 on the wall (`d <= 0`) and 0 elsewhere.
pub fn wall_crossing_chance(d: f64, sigma: f64) -> f64 {
    if sigma > 0.0 {
        normal_upper_tail(d / sigma)
    } else if d <= 0.0 {
        0.5
    } else {
        0.0
    }
}

/// The wall term `W = sum_w Phi(-d_w / sigma_w) Delta_w^2` of the module
/// docs, one entry per wall: `(d_w, sigma_w, Delta_w^2)` in inches and
/// square inches. A wall with `sigma_w = 0` counts only when the tip lies
/// on it (`d_w <= 0`, chance 1/2).
pub fn wall_variance(walls: &[(f64, f64, f64)]) -> f64 {
    walls.iter().map(|&(d, sigma, step_sq)| wall_crossing_chance(d, sigma) * step_sq).sum()
}

/// The bound `B = sum_w Phi(-d_w / sigma_w) |Delta_w|` on the mean
/// cell-assignment error of a tip (the entries as for [`wall_variance`]):
/// the part of `W` that repeats when the same beam lands at the same place
/// scan after scan (the module docs' `floor`).
pub fn wall_bias(walls: &[(f64, f64, f64)]) -> f64 {
    walls.iter().map(|&(d, sigma, step_sq)| wall_crossing_chance(d, sigma) * step_sq.sqrt()).sum()
}

/// The `floor` term's systematic variance of one tip's altitude,
/// `S = (dalt/dR)^2 q^2 / 12 + B^2`: a range quantised to steps of `q`
/// inches (rounded to the step's middle, as the march's `L - 0.5`) has an
/// error uniform over `[-q/2, q/2)`, variance `q^2 / 12`, which the beam
/// geometry turns into altitude; `B` is the tip's cell-assignment bias
/// ([`wall_bias`]). Both repeat from scan to scan when the geometry does.
pub fn systematic_variance(dalt_drange: f64, quantum_in: f64, wall_bias_in: f64) -> f64 {
    dalt_drange * dalt_drange * quantum_in * quantum_in / 12.0 + wall_bias_in * wall_bias_in
}

/// The `cells` term: `n` measurements of one cell in one frame whose
/// errors are fully correlated carry the information of one, so each is
/// fused with `n R` (one measurement, `n = 1`, is unchanged): `n` updates
/// with `n R` give `P^-1 + n / (n R) = P^-1 + 1 / R`.
pub fn cell_correlation_variance(variance_in2: f64, in_cell: u32) -> f64 {
    variance_in2 * f64::from(in_cell.max(1))
}

/// What the Mahalanobis gate does with a measurement beyond it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum GateMode {
    /// Drop the measurement; the cell is unchanged and its `rejected` count grows.
    #[default]
    Reject,
    /// Apply it with its variance inflated to `d^2 / g^2 - P`, so that its
    /// normalised innovation is exactly the gate `g` (a Huber-like weight: the
    /// estimate moves by at most `g^2 P / |d|`).
    Inflate,
}

/// The gate's verdict for innovation `d = z - zhat`, prior `p`, measurement
/// variance `r` and gate `g` standard deviations: `None` when
/// `|d| / sqrt(p + r) <= g` (keep as is), else `Some(r')`, the variance that
/// puts the measurement exactly on the gate (`r' = d^2/g^2 - p > r`).
#[inline]
pub fn gate_inflation(d: f64, p: f64, r: f64, g: f64) -> Option<f64> {
    let s = p + r;
    if d * d <= g * g * s {
        None
    } else {
        Some(d * d / (g * g) - p)
    }
}

#[cfg(test)]
#[path = "variance_tests.rs"]
mod tests;
