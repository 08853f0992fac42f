//! The thesis terrain (listing lines 1061-1091): concentric cosine rings whose
//! centre, period and amplitude come from the listing's `ran()`.

use super::{Generator, GeneratorError, MAX_GRID_SIDE};
use crate::terrain::{Terrain, TerrainParam, MAX_TERRAIN_CELLS};
use serde::{Deserialize, Serialize};

/// The listing's `ran()` generator, reproduced with its 32-bit float state.
///
/// `seed = (seed2 + 3.1)^2` is evaluated in double (3.1 is a C double
/// constant) and rounded to `float` when stored; `seed1 = (int)seed`;
/// `seed2 = seed - seed1`; the result is `(int)(r * seed2 + 1)`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ListingRan {
    seed2: f32,
}

impl ListingRan {
    /// A generator in the listing's initial state (`seed2 = 0`).
    pub fn new() -> Self {
        ListingRan { seed2: 0.0 }
    }

    /// One call of `ran(r)`.
    pub fn ran(&mut self, r: i32) -> i32 {
        let s = f64::from(self.seed2) + 3.1;
        let seed = (s * s) as f32;
        let seed1 = seed as i32;
        self.seed2 = seed - seed1 as f32;
        (f64::from(r) * f64::from(self.seed2) + 1.0) as i32
    }
}

/// The four integers the listing draws: ring centre column and row, the
/// frequency multiplier and the amplitude in inches.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ThesisDraws {
    /// `rand1 = ran(21)`: ring centre column.
    pub rand1: i32,
    /// `rand2 = ran(21)`: ring centre row.
    pub rand2: i32,
    /// `rand3 = ran(1)`: frequency multiplier.
    pub rand3: i32,
    /// `rand4 = ran(121)`: amplitude, inches.
    pub rand4: i32,
}

impl ThesisDraws {
    /// Draws `rand1..rand4` in the listing's order from a fresh `ran()`.
    pub fn from_listing() -> Self {
        let mut g = ListingRan::new();
        let rand1 = g.ran(21);
        let rand2 = g.ran(21);
        let rand3 = g.ran(1);
        let rand4 = g.ran(121);
        ThesisDraws { rand1, rand2, rand3, rand4 }
    }
}

/// Parameters of the thesis terrain. The default is the listing's: 128 x 128
/// cells of 6 in with the draws of [`ThesisDraws::from_listing`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ThesisTerrain {
    /// Grid size (rows = columns).
    pub size: usize,
    /// Cell size, inches.
    pub cell_in: f64,
    /// Compute each cell in 32-bit floats as the listing did (default), or in double.
    pub single_precision: bool,
}

impl Default for ThesisTerrain {
    fn default() -> Self {
        ThesisTerrain { size: 128, cell_in: 6.0, single_precision: true }
    }
}

impl ThesisTerrain {
    /// Makes the terrain: [`Generator::generate`], callable without the trait in scope.
    pub fn generate(&self) -> Result<Terrain, GeneratorError> {
        Generator::generate(self)
    }
}

impl Generator for ThesisTerrain {
    const NAME: &'static str = "thesis";
    const DESCRIPTION: &'static str =
        "the listing's rings: rand1..rand4 = 13, 17, 1, 31 from ran(); 128 x 128 cells of 6 in";

    /// Generates `array[j][i] = rand4 cos(sqrt((rand1-i)^2 + (rand2-j)^2)/30 * 6.2832 * rand3)`,
    /// with i the column and j the row, as the listing does. `size` must be
    /// in `1..=8192` (at most [`MAX_TERRAIN_CELLS`] cells).
    fn generate(&self) -> Result<Terrain, GeneratorError> {
        if self.size == 0 || self.size > MAX_GRID_SIDE {
            return Err(GeneratorError::invalid(
                Self::NAME,
                "size",
                format!("must be in 1..={MAX_GRID_SIDE} (at most {MAX_TERRAIN_CELLS} cells, 64 Mi)"),
            ));
        }
        if !(self.cell_in.is_finite() && self.cell_in > 0.0) {
            return Err(GeneratorError::invalid(Self::NAME, "cell_in", "must be a positive number of inches"));
        }
        let d = ThesisDraws::from_listing();
        let n = self.size;
        let mut alt = Vec::with_capacity(n * n);
        for j in 0..n {
            for i in 0..n {
                // 6.2832 is the listing's own constant, not TAU: kept for its values.
                #[allow(clippy::approx_constant)]
                let v = if self.single_precision {
                    // x, y, t1, w are floats; sqrt, cos and the constants are double.
                    let x = (d.rand1 - i as i32) as f32;
                    let y = (d.rand2 - j as i32) as f32;
                    let t1 = x * x + y * y;
                    let w = ((f64::from(t1).sqrt() / 30.0) * 6.2832 * f64::from(d.rand3)) as f32;
                    (f64::from(d.rand4) * f64::from(w).cos()) as f32 as f64
                } else {
                    let x = f64::from(d.rand1 - i as i32);
                    let y = f64::from(d.rand2 - j as i32);
                    f64::from(d.rand4) * ((x * x + y * y).sqrt() / 30.0 * 6.2832 * f64::from(d.rand3)).cos()
                };
                alt.push(v);
            }
        }
        let params = vec![
            TerrainParam::new("rand1", d.rand1),
            TerrainParam::new("rand2", d.rand2),
            TerrainParam::new("rand3", d.rand3),
            TerrainParam::new("rand4", d.rand4),
            TerrainParam::new("precision", if self.single_precision { "f32" } else { "f64" }),
        ];
        Ok(Terrain::from_rows(n, n, self.cell_in, 0.0, 0.0, alt).with_description(Self::NAME, params))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ran_draws_13_17_1_31() {
        let d = ThesisDraws::from_listing();
        assert_eq!((d.rand1, d.rand2, d.rand3, d.rand4), (13, 17, 1, 31));
    }

    #[test]
    fn single_precision_sums_match_spec_section_2() {
        let s = ThesisTerrain::default().generate().unwrap().stats();
        assert!((s.sum - -19009.024524).abs() < 5e-6, "sum {}", s.sum);
        assert!((s.sum_sq - 7857683.112385).abs() < 5e-6, "sum_sq {}", s.sum_sq);
    }

    #[test]
    fn double_precision_agrees_to_about_5e_5_per_cell() {
        let f = ThesisTerrain::default().generate().unwrap();
        let d = ThesisTerrain { single_precision: false, ..Default::default() }.generate().unwrap();
        let worst = f.altitudes().iter().zip(d.altitudes()).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(worst < 1e-4 && worst > 0.0, "worst {worst}");
    }

    #[test]
    fn sizes_beyond_the_cell_limit_are_rejected_before_allocating() {
        let e = ThesisTerrain { size: 100_000, ..Default::default() }.generate().unwrap_err().to_string();
        assert!(e.contains("`size` must be in 1..=8192") && e.contains("67108864 cells"), "{e}");
        let e = ThesisTerrain { size: 0, ..Default::default() }.generate().unwrap_err().to_string();
        assert!(e.contains("`size`"), "{e}");
        let e = ThesisTerrain { cell_in: -6.0, ..Default::default() }.generate().unwrap_err().to_string();
        assert!(e.contains("`cell_in`"), "{e}");
    }

    #[test]
    fn rings_are_centred_on_cell_13_17() {
        let t = ThesisTerrain::default().generate().unwrap();
        assert_eq!(t.cell_altitude(17, 13), Some(31.0));
        assert_eq!((t.rows(), t.cols(), t.cell_in()), (128, 128, 6.0));
    }
}
