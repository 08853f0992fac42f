//! Synthetic terrains beyond the thesis's: flat, plane, ridges, ripples, fbm.
//! All are placed like the thesis map (x >= 0, y <= 0) and sampled at cell centres.

use super::{check_grid, Generator, GeneratorError};
use crate::terrain::{Terrain, TerrainParam, MAX_TERRAIN_CELLS};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

fn check_finite(name: &'static str, p: &'static str, v: f64) -> Result<(), GeneratorError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(GeneratorError::invalid(name, p, "must be finite"))
    }
}

/// Samples `f(x, y)` at every cell centre of a thesis-placed grid.
fn sample(rows: usize, cols: usize, cell_in: f64, f: impl Fn(f64, f64) -> f64) -> Vec<f64> {
    let mut alt = Vec::with_capacity(rows * cols);
    for k in 0..rows {
        let y = -(k as f64 + 0.5) * cell_in;
        for l in 0..cols {
            alt.push(f((l as f64 + 0.5) * cell_in, y));
        }
    }
    alt
}

fn grid_params(rows: usize, cols: usize, cell_in: f64) -> Vec<TerrainParam> {
    vec![TerrainParam::new("rows", rows), TerrainParam::new("cols", cols), TerrainParam::new("cell_in", cell_in)]
}

/// Constant altitude.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FlatTerrain {
    /// Rows (default 128).
    pub rows: usize,
    /// Columns (default 128).
    pub cols: usize,
    /// Cell size, inches (default 6).
    pub cell_in: f64,
    /// Altitude, inches (default 0).
    pub altitude_in: f64,
}

impl Default for FlatTerrain {
    fn default() -> Self {
        FlatTerrain { rows: 128, cols: 128, cell_in: 6.0, altitude_in: 0.0 }
    }
}

impl FlatTerrain {
    /// Makes the terrain: [`Generator::generate`], callable without the trait in scope.
    pub fn generate(&self) -> Result<Terrain, GeneratorError> {
        Generator::generate(self)
    }
}

impl Generator for FlatTerrain {
    const NAME: &'static str = "flat";
    const DESCRIPTION: &'static str = "constant altitude";

    fn generate(&self) -> Result<Terrain, GeneratorError> {
        check_grid(Self::NAME, self.rows, self.cols, self.cell_in)?;
        check_finite(Self::NAME, "altitude_in", self.altitude_in)?;
        let alt = vec![self.altitude_in; self.rows * self.cols];
        let mut p = grid_params(self.rows, self.cols, self.cell_in);
        p.push(TerrainParam::new("altitude_in", self.altitude_in));
        Ok(Terrain::from_rows(self.rows, self.cols, self.cell_in, 0.0, 0.0, alt).with_description(Self::NAME, p))
    }
}

/// A tilted plane: `altitude = altitude_in + slope_x * x + slope_y * y`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlaneTerrain {
    /// Rows (default 128).
    pub rows: usize,
    /// Columns (default 128).
    pub cols: usize,
    /// Cell size, inches (default 6).
    pub cell_in: f64,
    /// Altitude at x = y = 0, inches (default 0).
    pub altitude_in: f64,
    /// Rise per inch along +x (default 0.1).
    pub slope_x: f64,
    /// Rise per inch along +y (default 0.05).
    pub slope_y: f64,
}

impl Default for PlaneTerrain {
    fn default() -> Self {
        PlaneTerrain { rows: 128, cols: 128, cell_in: 6.0, altitude_in: 0.0, slope_x: 0.1, slope_y: 0.05 }
    }
}

impl PlaneTerrain {
    /// Makes the terrain: [`Generator::generate`], callable without the trait in scope.
    pub fn generate(&self) -> Result<Terrain, GeneratorError> {
        Generator::generate(self)
    }
}

impl Generator for PlaneTerrain {
    const NAME: &'static str = "plane";
    const DESCRIPTION: &'static str = "a tilted plane: altitude_in + slope_x x + slope_y y";

    fn generate(&self) -> Result<Terrain, GeneratorError> {
        check_grid(Self::NAME, self.rows, self.cols, self.cell_in)?;
        check_finite(Self::NAME, "altitude_in", self.altitude_in)?;
        check_finite(Self::NAME, "slope_x", self.slope_x)?;
        check_finite(Self::NAME, "slope_y", self.slope_y)?;
        let s = *self;
        let alt = sample(s.rows, s.cols, s.cell_in, |x, y| s.altitude_in + s.slope_x * x + s.slope_y * y);
        let mut p = grid_params(s.rows, s.cols, s.cell_in);
        p.extend([
            TerrainParam::new("altitude_in", s.altitude_in),
            TerrainParam::new("slope_x", s.slope_x),
            TerrainParam::new("slope_y", s.slope_y),
        ]);
        Ok(Terrain::from_rows(s.rows, s.cols, s.cell_in, 0.0, 0.0, alt).with_description(Self::NAME, p))
    }
}

/// Straight periodic ridges: `amplitude cos(2 pi (x cos a + y sin a) / period)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RidgesTerrain {
    /// Rows (default 128).
    pub rows: usize,
    /// Columns (default 128).
    pub cols: usize,
    /// Cell size, inches (default 6).
    pub cell_in: f64,
    /// Amplitude, inches (default 20).
    pub amplitude_in: f64,
    /// Crest-to-crest distance, inches (default 180, the thesis rings' period).
    pub period_in: f64,
    /// Direction across the ridges, degrees from +x toward +y (default 30).
    pub azimuth_deg: f64,
}

impl Default for RidgesTerrain {
    fn default() -> Self {
        RidgesTerrain { rows: 128, cols: 128, cell_in: 6.0, amplitude_in: 20.0, period_in: 180.0, azimuth_deg: 30.0 }
    }
}

impl RidgesTerrain {
    /// Makes the terrain: [`Generator::generate`], callable without the trait in scope.
    pub fn generate(&self) -> Result<Terrain, GeneratorError> {
        Generator::generate(self)
    }
}

impl Generator for RidgesTerrain {
    const NAME: &'static str = "ridges";
    const DESCRIPTION: &'static str = "periodic straight cosine ridges across azimuth_deg";

    fn generate(&self) -> Result<Terrain, GeneratorError> {
        check_grid(Self::NAME, self.rows, self.cols, self.cell_in)?;
        check_finite(Self::NAME, "amplitude_in", self.amplitude_in)?;
        check_finite(Self::NAME, "azimuth_deg", self.azimuth_deg)?;
        if !(self.period_in.is_finite() && self.period_in > 0.0) {
            return Err(GeneratorError::invalid(Self::NAME, "period_in", "must be positive"));
        }
        let s = *self;
        let (sa, ca) = s.azimuth_deg.to_radians().sin_cos();
        let k = std::f64::consts::TAU / s.period_in;
        let alt = sample(s.rows, s.cols, s.cell_in, |x, y| s.amplitude_in * (k * (x * ca + y * sa)).cos());
        let mut p = grid_params(s.rows, s.cols, s.cell_in);
        p.extend([
            TerrainParam::new("amplitude_in", s.amplitude_in),
            TerrainParam::new("period_in", s.period_in),
            TerrainParam::new("azimuth_deg", s.azimuth_deg),
        ]);
        Ok(Terrain::from_rows(s.rows, s.cols, s.cell_in, 0.0, 0.0, alt).with_description(Self::NAME, p))
    }
}

/// A sum of `count` radial cosines `a_i cos(2 pi |p - c_i| / period_i)` with
/// random centres on the map, periods uniform in `[period_min_in, period_max_in]`
/// and amplitudes that add up to `amplitude_in`: several thesis-like ring sets.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RipplesTerrain {
    /// Rows (default 128).
    pub rows: usize,
    /// Columns (default 128).
    pub cols: usize,
    /// Cell size, inches (default 6).
    pub cell_in: f64,
    /// Number of ring sets (default 6).
    pub count: usize,
    /// Total amplitude, inches (default 31, the thesis's).
    pub amplitude_in: f64,
    /// Shortest period, inches (default 90).
    pub period_min_in: f64,
    /// Longest period, inches (default 360).
    pub period_max_in: f64,
    /// Seed (default 1).
    pub seed: u64,
}

impl Default for RipplesTerrain {
    fn default() -> Self {
        RipplesTerrain {
            rows: 128,
            cols: 128,
            cell_in: 6.0,
            count: 6,
            amplitude_in: 31.0,
            period_min_in: 90.0,
            period_max_in: 360.0,
            seed: 1,
        }
    }
}

impl RipplesTerrain {
    /// Makes the terrain: [`Generator::generate`], callable without the trait in scope.
    pub fn generate(&self) -> Result<Terrain, GeneratorError> {
        Generator::generate(self)
    }
}

impl Generator for RipplesTerrain {
    const NAME: &'static str = "ripples";
    const DESCRIPTION: &'static str = "a sum of random radial cosines, like the thesis's rings";

    fn seed_mut(&mut self) -> Option<&mut u64> {
        Some(&mut self.seed)
    }

    fn generate(&self) -> Result<Terrain, GeneratorError> {
        let s = *self;
        check_grid(Self::NAME, s.rows, s.cols, s.cell_in)?;
        check_finite(Self::NAME, "amplitude_in", s.amplitude_in)?;
        if s.count == 0 || s.count > 1000 {
            return Err(GeneratorError::invalid(Self::NAME, "count", "must be in 1..=1000"));
        }
        if !(s.period_min_in > 0.0 && s.period_max_in >= s.period_min_in && s.period_max_in.is_finite()) {
            return Err(GeneratorError::invalid(
                Self::NAME,
                "period_max_in",
                "needs 0 < period_min_in <= period_max_in",
            ));
        }
        let mut rng = ChaCha8Rng::seed_from_u64(s.seed);
        let (w, h) = (s.cols as f64 * s.cell_in, s.rows as f64 * s.cell_in);
        let weights: Vec<f64> = (0..s.count).map(|_| rng.random_range(0.5..1.0)).collect();
        let total: f64 = weights.iter().sum();
        let rings: Vec<(f64, f64, f64, f64)> = weights
            .iter()
            .map(|wt| {
                let cx = rng.random_range(0.0..w);
                let cy = -rng.random_range(0.0..h);
                let period = if s.period_max_in > s.period_min_in {
                    rng.random_range(s.period_min_in..s.period_max_in)
                } else {
                    s.period_min_in
                };
                (cx, cy, std::f64::consts::TAU / period, s.amplitude_in * wt / total)
            })
            .collect();
        let alt = sample(s.rows, s.cols, s.cell_in, |x, y| {
            rings.iter().map(|&(cx, cy, k, a)| a * (k * (x - cx).hypot(y - cy)).cos()).sum()
        });
        let mut p = grid_params(s.rows, s.cols, s.cell_in);
        p.extend([
            TerrainParam::new("count", s.count),
            TerrainParam::new("amplitude_in", s.amplitude_in),
            TerrainParam::new("period_min_in", s.period_min_in),
            TerrainParam::new("period_max_in", s.period_max_in),
            TerrainParam::new("seed", s.seed),
        ]);
        Ok(Terrain::from_rows(s.rows, s.cols, s.cell_in, 0.0, 0.0, alt).with_description(Self::NAME, p))
    }
}

/// The most lattice values [`FbmTerrain`] may draw over all octaves: 256 Mi
/// (2 GiB). Each octave's lattice covers the map at its spacing, so many
/// octaves over a large map or a short `base_period_in` are rejected before
/// allocating.
pub const MAX_FBM_LATTICE_VALUES: usize = 4 * MAX_TERRAIN_CELLS;

/// Fractal Brownian motion: `octaves` layers of smooth value noise, the first
/// with lattice spacing `base_period_in`, each next one at half the spacing and
/// `gain` times the amplitude (gain = 2^-H for Hurst exponent H). Scaled so the
/// largest absolute altitude is `amplitude_in`. The lattices may hold at most
/// [`MAX_FBM_LATTICE_VALUES`] values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FbmTerrain {
    /// Rows (default 128).
    pub rows: usize,
    /// Columns (default 128).
    pub cols: usize,
    /// Cell size, inches (default 6).
    pub cell_in: f64,
    /// Peak absolute altitude, inches (default 30).
    pub amplitude_in: f64,
    /// Lattice spacing of the first octave, inches (default 192).
    pub base_period_in: f64,
    /// Number of octaves (default 5).
    pub octaves: u32,
    /// Amplitude ratio between octaves, in (0, 1] (default 0.5).
    pub gain: f64,
    /// Seed (default 1).
    pub seed: u64,
}

impl Default for FbmTerrain {
    fn default() -> Self {
        FbmTerrain {
            rows: 128,
            cols: 128,
            cell_in: 6.0,
            amplitude_in: 30.0,
            base_period_in: 192.0,
            octaves: 5,
            gain: 0.5,
            seed: 1,
        }
    }
}

impl FbmTerrain {
    /// Makes the terrain: [`Generator::generate`], callable without the trait in scope.
    pub fn generate(&self) -> Result<Terrain, GeneratorError> {
        Generator::generate(self)
    }
}

impl Generator for FbmTerrain {
    const NAME: &'static str = "fbm";
    const DESCRIPTION: &'static str =
        "fractal Brownian surface (octaves of smooth value noise), scaled to amplitude_in";

    fn seed_mut(&mut self) -> Option<&mut u64> {
        Some(&mut self.seed)
    }

    fn generate(&self) -> Result<Terrain, GeneratorError> {
        let s = *self;
        check_grid(Self::NAME, s.rows, s.cols, s.cell_in)?;
        check_finite(Self::NAME, "amplitude_in", s.amplitude_in)?;
        if s.octaves == 0 || s.octaves > 16 {
            return Err(GeneratorError::invalid(Self::NAME, "octaves", "must be in 1..=16"));
        }
        if !(s.gain > 0.0 && s.gain <= 1.0) {
            return Err(GeneratorError::invalid(Self::NAME, "gain", "must be in (0, 1]"));
        }
        if !(s.base_period_in.is_finite() && s.base_period_in > 0.0) {
            return Err(GeneratorError::invalid(Self::NAME, "base_period_in", "must be positive"));
        }
        let (w, h) = (s.cols as f64 * s.cell_in, s.rows as f64 * s.cell_in);
        // One lattice of n x n uniform values per octave, large enough to cover
        // the map; their sizes are checked before any is allocated.
        let sizes: Vec<(f64, usize)> = (0..s.octaves)
            .map(|o| {
                let spacing = s.base_period_in / f64::from(1u32 << o);
                (spacing, ((w.max(h) / spacing).ceil() as usize).saturating_add(2))
            })
            .collect();
        let values = sizes.iter().try_fold(0usize, |sum, &(_, n)| n.checked_mul(n).and_then(|nn| sum.checked_add(nn)));
        if values.is_none_or(|v| v > MAX_FBM_LATTICE_VALUES) {
            return Err(GeneratorError::invalid(
                Self::NAME,
                "octaves",
                format!(
                    "with base_period_in = {} needs lattices of more than {MAX_FBM_LATTICE_VALUES} values \
                     (256 Mi) over the map; use fewer octaves or a longer base_period_in",
                    s.base_period_in
                ),
            ));
        }
        let mut rng = ChaCha8Rng::seed_from_u64(s.seed);
        let layers: Vec<(f64, usize, Vec<f64>)> = sizes
            .into_iter()
            .map(|(spacing, n)| (spacing, n, (0..n * n).map(|_| rng.random_range(-1.0..1.0)).collect()))
            .collect();
        let smooth = |t: f64| t * t * (3.0 - 2.0 * t);
        let mut alt = sample(s.rows, s.cols, s.cell_in, |x, y| {
            let mut amp = 1.0;
            let mut v = 0.0;
            for (spacing, n, lattice) in &layers {
                let (gx, gy) = (x / spacing, -y / spacing);
                let (i, j) = (gx.floor() as usize, gy.floor() as usize);
                let (u, t) = (smooth(gx - i as f64), smooth(gy - j as f64));
                let at = |a: usize, b: usize| lattice[b.min(n - 1) * n + a.min(n - 1)];
                let top = at(i, j) * (1.0 - u) + at(i + 1, j) * u;
                let bottom = at(i, j + 1) * (1.0 - u) + at(i + 1, j + 1) * u;
                v += amp * (top * (1.0 - t) + bottom * t);
                amp *= s.gain;
            }
            v
        });
        let peak = alt.iter().fold(0.0f64, |m, a| m.max(a.abs()));
        if peak > 0.0 {
            alt.iter_mut().for_each(|a| *a *= s.amplitude_in / peak);
        }
        let mut p = grid_params(s.rows, s.cols, s.cell_in);
        p.extend([
            TerrainParam::new("amplitude_in", s.amplitude_in),
            TerrainParam::new("base_period_in", s.base_period_in),
            TerrainParam::new("octaves", s.octaves),
            TerrainParam::new("gain", s.gain),
            TerrainParam::new("seed", s.seed),
        ]);
        Ok(Terrain::from_rows(s.rows, s.cols, s.cell_in, 0.0, 0.0, alt).with_description(Self::NAME, p))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fbm_ripples_and_ridges_make_terrains_larger_than_a_walk() {
        // 1024 x 1024 cells of 6 in: 512 ft square, room for a walk of a few hundred feet.
        let fbm = FbmTerrain { rows: 1024, cols: 1024, ..Default::default() }.generate().unwrap();
        let ripples = RipplesTerrain { rows: 1024, cols: 1024, ..Default::default() }.generate().unwrap();
        let ridges = RidgesTerrain { rows: 1024, cols: 1024, ..Default::default() }.generate().unwrap();
        for t in [&fbm, &ripples, &ridges] {
            assert_eq!((t.rows(), t.cols()), (1024, 1024), "{}", t.name());
            assert_eq!(t.extent_in(), (0.0, 6144.0, -6144.0, 0.0), "{}", t.name());
            let s = t.stats();
            assert!(s.max_in > s.min_in, "{} is not flat", t.name());
            assert!(t.altitudes().iter().all(|v| v.is_finite()), "{}", t.name());
        }
    }

    #[test]
    fn flat_is_flat() {
        let s = FlatTerrain { altitude_in: 4.0, ..Default::default() }.generate().unwrap().stats();
        assert_eq!((s.min_in, s.max_in, s.cells), (4.0, 4.0, 128 * 128));
    }

    #[test]
    fn plane_has_its_slopes_under_bilinear_interpolation() {
        let t = PlaneTerrain::default().generate().unwrap();
        let (_, gx, gy) = t.altitude_bilinear_with_gradient(300.0, -300.0).unwrap();
        assert!((gx - 0.1).abs() < 1e-9 && (gy - 0.05).abs() < 1e-9, "{gx} {gy}");
    }

    #[test]
    fn ridges_repeat_with_their_period() {
        let r = RidgesTerrain { azimuth_deg: 0.0, period_in: 60.0, ..Default::default() };
        let t = r.generate().unwrap();
        for l in 0..100 {
            assert!((t.cell_altitude(5, l).unwrap() - t.cell_altitude(5, l + 10).unwrap()).abs() < 1e-9);
        }
        let s = t.stats();
        assert!(s.max_in <= 20.0 + 1e-9 && s.min_in >= -20.0 - 1e-9);
    }

    #[test]
    fn ripples_depend_on_the_seed_only() {
        let a = RipplesTerrain::default().generate().unwrap();
        let b = RipplesTerrain::default().generate().unwrap();
        let c = RipplesTerrain { seed: 2, ..Default::default() }.generate().unwrap();
        assert_eq!(a, b);
        assert_ne!(a.altitudes(), c.altitudes());
        assert!(a.stats().max_in <= 31.0 + 1e-9);
    }

    #[test]
    fn fbm_is_seeded_and_scaled_to_its_amplitude() {
        let a = FbmTerrain::default().generate().unwrap();
        assert_eq!(a, FbmTerrain::default().generate().unwrap());
        let s = a.stats();
        assert!((s.max_in.max(-s.min_in) - 30.0).abs() < 1e-9);
        assert_ne!(a.altitudes(), FbmTerrain { seed: 9, ..Default::default() }.generate().unwrap().altitudes());
    }

    #[test]
    fn bad_parameters_name_the_parameter() {
        let e = FbmTerrain { gain: 0.0, ..Default::default() }.generate().unwrap_err().to_string();
        assert!(e.contains("`gain`"), "{e}");
        let e = RidgesTerrain { period_in: -1.0, ..Default::default() }.generate().unwrap_err().to_string();
        assert!(e.contains("`period_in`"), "{e}");
        let e = FlatTerrain { rows: 0, ..Default::default() }.generate().unwrap_err().to_string();
        assert!(e.contains("`rows`"), "{e}");
    }

    /// Grids beyond the limits are rejected before anything is allocated
    /// (a 100000 x 100000 grid would be 80 GB).
    #[test]
    fn oversized_grids_and_lattices_are_rejected_before_allocating() {
        let e = FlatTerrain { rows: 100_000, cols: 100_000, ..Default::default() }.generate().unwrap_err();
        assert!(e.to_string().contains("`rows` must be in 1..=8192"), "{e}");
        let e = RipplesTerrain { cols: usize::MAX, ..Default::default() }.generate().unwrap_err();
        assert!(e.to_string().contains("`cols` must be in 1..=8192"), "{e}");
        let big = FlatTerrain { rows: 8192, cols: 8192, ..Default::default() };
        assert_eq!(big.rows * big.cols, MAX_TERRAIN_CELLS, "the side limit is the cell limit");
        let e = FbmTerrain { octaves: 16, ..Default::default() }.generate().unwrap_err().to_string();
        assert!(e.contains("`octaves`") && e.contains("268435456 values"), "{e}");
        let e = FbmTerrain { base_period_in: 1e-300, ..Default::default() }.generate().unwrap_err().to_string();
        assert!(e.contains("268435456 values"), "{e}");
        // 11 octaves over the default map need about 5.6 Mi values: allowed.
        let sizes: usize =
            (0..11).map(|o| (768.0 / (192.0 / f64::from(1u32 << o))).ceil() as usize + 2).map(|n| n * n).sum();
        assert!(sizes < MAX_FBM_LATTICE_VALUES, "{sizes}");
    }
}
