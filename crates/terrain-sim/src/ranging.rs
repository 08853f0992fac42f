//! Ranging: where each beam meets the terrain (SPEC section 5).
//!
//! - [`Ranging::March`]: the listing's 1-inch march with its 0.5-in back-up
//!   and the row warm start; ranges are always an integer minus 0.5.
//! - [`Ranging::Exact`]: the first intersection with the blocky surface (cell
//!   tops and walls), found by walking the cells the ray crosses.
//! - [`Ranging::ExactBilinear`]: the first intersection with the bilinear
//!   surface through cell centres, one quadratic per patch crossed.
//!
//! A beam that leaves the map, reaches a hole or passes the maximum range
//! is a dropout (`None`).

use crate::geometry::{BodyFrame, Pose, Ray};
use crate::noise::RangeNoise;
use crate::pattern::ScanPattern;
use crate::terrain::Terrain;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// The ERIM scanner's maximum range, 32 ft.
pub const DEFAULT_MAX_RANGE_IN: f64 = 384.0;

/// How a beam's range is found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Ranging {
    /// The listing's 1-in march (quantized, warm-started per row).
    #[default]
    March,
    /// First intersection with the blocky (cell-constant) surface.
    Exact,
    /// First intersection with the bilinear surface through cell centres.
    ExactBilinear,
}

/// Names `--ranging` accepts.
pub const RANGING_NAMES: &[&str] = &["march", "exact", "exact-bilinear"];

impl Ranging {
    /// Parses `march`, `exact` or `exact-bilinear`.
    pub fn parse(text: &str) -> Result<Self, String> {
        match text {
            "march" => Ok(Ranging::March),
            "exact" => Ok(Ranging::Exact),
            "exact-bilinear" => Ok(Ranging::ExactBilinear),
            _ => Err(format!("unknown ranging `{text}`; valid ranging methods: {}", RANGING_NAMES.join(", "))),
        }
    }

    /// The name `parse` accepts.
    pub fn name(&self) -> &'static str {
        match self {
            Ranging::March => "march",
            Ranging::Exact => "exact",
            Ranging::ExactBilinear => "exact-bilinear",
        }
    }

    /// The step its noise-free ranges are quantised to, inches: 1 for the
    /// march (whole inches minus 0.5, so the error is uniform over
    /// `[-1/2, 1/2)`), 0 for the exact methods.
    pub fn quantum_in(&self) -> f64 {
        match self {
            Ranging::March => 1.0,
            Ranging::Exact | Ranging::ExactBilinear => 0.0,
        }
    }
}

/// A scanner: which beams, how they are ranged and how far they reach.
#[derive(Debug, Clone, PartialEq)]
pub struct Scanner {
    /// The scan pattern.
    pub pattern: ScanPattern,
    /// The ranging method.
    pub ranging: Ranging,
    /// Maximum range, inches (default 384).
    pub max_range_in: f64,
}

impl Scanner {
    /// A scanner with the default maximum range.
    pub fn new(pattern: ScanPattern, ranging: Ranging) -> Self {
        Scanner { pattern, ranging, max_range_in: DEFAULT_MAX_RANGE_IN }
    }

    /// Precomputes the beams for a body attitude, relative to the vehicle
    /// position, so that ranging at many positions costs no trigonometry.
    pub fn prepare(&self, attitude: &Pose) -> PreparedScan {
        let frame = BodyFrame::new(attitude);
        PreparedScan {
            rays: self.pattern.beams().iter().map(|b| frame.beam(b.elevation_deg, b.azimuth_deg)).collect(),
            row_len: self.pattern.row_len(),
            ranging: self.ranging,
            max_range_in: self.max_range_in,
            tracks: TrackCache::default(),
        }
    }

    /// Noise-free ranges from a pose, one per beam in pattern order.
    pub fn ranges(&self, terrain: &Terrain, pose: &Pose) -> Vec<Option<f64>> {
        self.prepare(pose).ranges(terrain, pose.position())
    }

    /// A measured frame: ranges from the true `pose` with frame
    /// `frame_index`'s noise (see [`RangeNoise::apply`]).
    pub fn measure(
        &self,
        terrain: &Terrain,
        pose: &Pose,
        noise: &RangeNoise,
        seed: u64,
        frame_index: u64,
    ) -> Vec<Option<f64>> {
        let mut r = self.ranges(terrain, pose);
        noise.apply(&mut r, seed, frame_index);
        r
    }
}

/// Beams of a pattern for a fixed attitude, ready to range from any position.
#[derive(Debug, Clone, PartialEq)]
pub struct PreparedScan {
    rays: Vec<Ray>,
    row_len: usize,
    ranging: Ranging,
    max_range_in: f64,
    /// The exact casters' per-beam constants for the cell size first ranged on.
    tracks: TrackCache,
}

/// What the exact casters compute per beam from its direction and the map's
/// cell size alone: the ground track's direction in grid units per inch of
/// range, and the range between successive cell boundaries on each axis
/// (infinite along an axis the track does not move on). Computed once per
/// frame instead of once per beam and evaluation; the same divisions, so
/// the same bits.
#[derive(Debug, Clone, Copy, PartialEq)]
struct TrackConsts {
    dg: (f64, f64),
    dt: (f64, f64),
}

impl TrackConsts {
    fn of(direction: &Vector3<f64>, cell_in: f64) -> Self {
        let dg = (direction.x / cell_in, -direction.y / cell_in);
        let dt = (
            if dg.0 == 0.0 { f64::INFINITY } else { 1.0 / dg.0.abs() },
            if dg.1 == 0.0 { f64::INFINITY } else { 1.0 / dg.1.abs() },
        );
        TrackConsts { dg, dt }
    }
}

/// [`TrackConsts`] of every beam for one cell size (its bits), filled on
/// first use; a scan ranged on maps of another cell size computes them per
/// beam. Not part of a scan's value: two scans are equal whatever their caches hold.
#[derive(Debug, Clone, Default)]
struct TrackCache(std::sync::OnceLock<(u64, Vec<TrackConsts>)>);

impl PartialEq for TrackCache {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl PreparedScan {
    /// Number of beams.
    pub fn len(&self) -> usize {
        self.rays.len()
    }

    /// Whether there are no beams.
    pub fn is_empty(&self) -> bool {
        self.rays.is_empty()
    }

    /// Beam `i` relative to the vehicle position.
    pub fn ray(&self, i: usize) -> &Ray {
        &self.rays[i]
    }

    /// All beams relative to the vehicle position.
    pub fn rays(&self) -> &[Ray] {
        &self.rays
    }

    /// The ranging method.
    pub fn ranging(&self) -> Ranging {
        self.ranging
    }

    /// Maximum range, inches.
    pub fn max_range_in(&self) -> f64 {
        self.max_range_in
    }

    /// The beam tip at range `range_in` from `position`.
    pub fn tip(&self, i: usize, position: Vector3<f64>, range_in: f64) -> Vector3<f64> {
        position + self.rays[i].at(range_in)
    }

    /// Noise-free ranges from `position`, one per beam.
    pub fn ranges(&self, terrain: &Terrain, position: Vector3<f64>) -> Vec<Option<f64>> {
        let mut out = vec![None; self.rays.len()];
        self.ranges_into(terrain, position, &mut out);
        out
    }

    /// Noise-free ranges from `position` into `out` (length = number of beams).
    pub fn ranges_into(&self, terrain: &Terrain, position: Vector3<f64>, out: &mut [Option<f64>]) {
        assert_eq!(out.len(), self.rays.len(), "output length must equal the number of beams");
        self.range_beams(terrain, position, 0, out, &mut ());
    }

    /// [`ranges_into`](Self::ranges_into), counting the work it does: what
    /// the cost model of `docs/performance.md` counts. The
    /// ranges are the same, bit for bit.
    pub fn ranges_counting(&self, terrain: &Terrain, position: Vector3<f64>, out: &mut [Option<f64>]) -> RangingWork {
        assert_eq!(out.len(), self.rays.len(), "output length must equal the number of beams");
        let mut counts = (0u64, 0u64);
        self.range_beams(terrain, position, 0, out, &mut counts);
        RangingWork {
            beams: out.len(),
            returns: out.iter().flatten().count(),
            cell_steps: counts.0,
            skipped_boundaries: counts.1,
        }
    }

    /// Beams per row of the pattern: the march's warm start never crosses a
    /// row, so rows can be ranged one at a time (see [`range_rows`](Self::range_rows)).
    pub fn row_len(&self) -> usize {
        self.row_len
    }

    /// Number of rows of the pattern (the last may be short).
    pub fn row_count(&self) -> usize {
        self.rays.len().div_ceil(self.row_len)
    }

    /// Noise-free ranges of the beams of rows `rows` from `position`, into
    /// those beams' slots of `out` (length = number of beams); the other
    /// slots are left alone. Ranging all rows in any grouping gives exactly
    /// [`ranges_into`](Self::ranges_into)'s values.
    pub fn range_rows(
        &self,
        terrain: &Terrain,
        position: Vector3<f64>,
        rows: std::ops::Range<usize>,
        out: &mut [Option<f64>],
    ) {
        assert_eq!(out.len(), self.rays.len(), "output length must equal the number of beams");
        let start = (rows.start * self.row_len).min(self.rays.len());
        let end = (rows.end * self.row_len).min(self.rays.len());
        self.range_beams(terrain, position, start, &mut out[start..end], &mut ());
    }

    /// Every `stride`-th beam of every `stride`-th row, with the indices of
    /// the beams kept (in pattern order), as a pattern of its own: its rows
    /// are the kept beams of each kept row, so the march's warm start runs
    /// along them as along the full rows. `stride = 1` keeps every beam.
    ///
    /// # Panics
    /// If `stride` is 0.
    pub fn strided(&self, stride: usize) -> (PreparedScan, Vec<usize>) {
        assert!(stride > 0, "the stride must be at least 1");
        let kept: Vec<usize> = (0..self.row_count())
            .step_by(stride)
            .flat_map(|row| {
                let start = row * self.row_len;
                (start..(start + self.row_len).min(self.rays.len())).step_by(stride)
            })
            .collect();
        let rays = kept.iter().map(|&i| self.rays[i]).collect();
        let row_len = self.row_len.div_ceil(stride).max(1);
        (
            PreparedScan {
                rays,
                row_len,
                ranging: self.ranging,
                max_range_in: self.max_range_in,
                tracks: TrackCache::default(),
            },
            kept,
        )
    }

    /// Noise-free ranges from `position` of the `out.len()` beams from the
    /// start of row `first_row` on, into `out`: what
    /// [`range_rows`](Self::range_rows) gives for those beams, for a caller
    /// that ranges disjoint blocks of rows into slices of its own (in
    /// parallel, say).
    ///
    /// # Panics
    /// If the beams run past the end of the pattern.
    pub fn range_from_row(&self, terrain: &Terrain, position: Vector3<f64>, first_row: usize, out: &mut [Option<f64>]) {
        let first = first_row * self.row_len;
        assert!(first + out.len() <= self.rays.len(), "beams past the end of the pattern");
        self.range_beams(terrain, position, first, out, &mut ());
    }

    /// Ranges beams `first..first + out.len()` (`first` at a row start).
    fn range_beams(
        &self,
        terrain: &Terrain,
        position: Vector3<f64>,
        first: usize,
        out: &mut [Option<f64>],
        steps: &mut impl Steps,
    ) {
        let rays = &self.rays[first..first + out.len()];
        match self.ranging {
            Ranging::March => {
                let mut warm: Option<i64> = None;
                for (i, (ray, slot)) in rays.iter().zip(out.iter_mut()).enumerate() {
                    if i % self.row_len == 0 {
                        warm = None;
                    }
                    let world = Ray { origin: ray.origin + position, direction: ray.direction };
                    let length = march_skipping(terrain, &world, warm, self.max_range_in, true, steps);
                    warm = length;
                    *slot = length.map(|l| l as f64 - 0.5).filter(|&r| r <= self.max_range_in);
                }
            }
            Ranging::Exact | Ranging::ExactBilinear => {
                let cell = terrain.cell_in();
                let (bits, all) = self.tracks.0.get_or_init(|| {
                    (cell.to_bits(), self.rays.iter().map(|r| TrackConsts::of(&r.direction, cell)).collect())
                });
                let tracks = (*bits == cell.to_bits()).then(|| &all[first..first + out.len()]);
                for (i, (ray, slot)) in rays.iter().zip(out.iter_mut()).enumerate() {
                    let world = Ray { origin: ray.origin + position, direction: ray.direction };
                    let track = tracks.map_or_else(|| TrackConsts::of(&ray.direction, cell), |t| t[i]);
                    *slot = if self.ranging == Ranging::Exact {
                        exact_blocky_skipping(terrain, &world, track, self.max_range_in, true, steps)
                    } else {
                        exact_bilinear_skipping(terrain, &world, track, self.max_range_in, true, steps)
                    };
                }
            }
        }
    }
}

/// The work of ranging a frame ([`PreparedScan::ranges_counting`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RangingWork {
    /// Beams ranged.
    pub beams: usize,
    /// Beams with a return.
    pub returns: usize,
    /// Cell look-ups: for the march, tips tested against the cell under
    /// them (one per 1-in step, the warm start's steps back included); for
    /// the exact casters, cells (`exact`) or patches (`exact-bilinear`)
    /// tested for a crossing. The air skipped above the map is not counted
    /// here: it costs no look-up.
    pub cell_steps: u64,
    /// Cell boundaries the exact casters cross without a look-up while they
    /// skip the air above the map (one running sum step each, kept for bit
    /// identity with the walk that visits every cell); 0 for the march,
    /// whose skip is one multiplication.
    pub skipped_boundaries: u64,
}

impl RangingWork {
    /// Cell look-ups per beam.
    pub fn steps_per_beam(&self) -> f64 {
        self.cell_steps as f64 / self.beams.max(1) as f64
    }

    /// Cells crossed per beam: look-ups and skipped boundaries.
    pub fn crossed_per_beam(&self) -> f64 {
        (self.cell_steps + self.skipped_boundaries) as f64 / self.beams.max(1) as f64
    }
}

/// Counts the cell look-ups of a cast for [`RangingWork`]; `()` counts
/// nothing and compiles away.
trait Steps {
    /// One cell look-up.
    fn step(&mut self);
    /// `n` cell boundaries crossed without a look-up (the air skipped).
    fn cross(&mut self, n: u64);
}

impl Steps for () {
    #[inline(always)]
    fn step(&mut self) {}
    #[inline(always)]
    fn cross(&mut self, _: u64) {}
}

/// Look-ups and boundaries crossed without one.
impl Steps for (u64, u64) {
    #[inline(always)]
    fn step(&mut self) {
        self.0 += 1;
    }
    #[inline(always)]
    fn cross(&mut self, n: u64) {
        self.1 += n;
    }
}

/// Where the listing's march stands at an integer length.
enum MarchTip {
    /// Tip above the cell under it.
    Above,
    /// Tip at or below the cell under it.
    AtOrBelow,
    /// Off the map or over a hole.
    NoReturn,
}

#[inline]
fn march_tip(terrain: &Terrain, ray: &Ray, length: i64) -> MarchTip {
    let tip = ray.at(length as f64);
    match terrain.cell_at_listing(tip.x, tip.y) {
        None => MarchTip::NoReturn,
        Some((k, l)) => {
            let melev = terrain.cell_altitude_raw(k, l);
            if melev.is_nan() {
                MarchTip::NoReturn
            } else if -tip.z > melev {
                MarchTip::Above
            } else {
                MarchTip::AtOrBelow
            }
        }
    }
}

/// The listing's march for one beam. Returns the first integer length whose
/// tip is at or below the terrain (the caller subtracts 0.5), `None` for a
/// dropout. With `warm = Some(L)` (the previous beam of the row) it first
/// steps back from L while the tip is at or below the terrain, then forward
/// until it is again, exactly as lines 1310-1330 do; the first step in each
/// direction is always taken.
pub fn march(terrain: &Terrain, ray: &Ray, warm: Option<i64>, max_range_in: f64) -> Option<i64> {
    march_skipping(terrain, ray, warm, max_range_in, true, &mut ())
}

/// [`march`], with the air above the map skipped (`skip`) or stepped
/// through one inch at a time as the listing does; the two agree exactly.
fn march_skipping(
    terrain: &Terrain,
    ray: &Ray,
    warm: Option<i64>,
    max_range_in: f64,
    skip: bool,
    steps: &mut impl Steps,
) -> Option<i64> {
    let limit = max_range_in.ceil() as i64 + 1;
    let mut length = match warm {
        None if skip => air_steps(terrain, ray, limit),
        None => 0,
        Some(l) => {
            let mut length = l;
            loop {
                length -= 1;
                if length <= 0 {
                    break;
                }
                steps.step();
                if !matches!(march_tip(terrain, ray, length), MarchTip::AtOrBelow) {
                    break;
                }
            }
            length.max(0)
        }
    };
    loop {
        length += 1;
        if length > limit {
            return None;
        }
        steps.step();
        match march_tip(terrain, ray, length) {
            MarchTip::Above => {}
            MarchTip::AtOrBelow => return Some(length),
            MarchTip::NoReturn => return None,
        }
    }
}

/// How many of a cold march's first steps can be skipped: the largest `L0`
/// in `0..=limit` such that the tips at lengths `1..=L0` are all on the map
/// and above the terrain's ceiling, so that [`march_tip`] would find each of
/// them `Above`. The tip altitude is the march's own expression and is
/// monotone in the length, and the map's look-up region is a rectangle, so
/// checking the two ends proves every step between; 0 where the map has a
/// hole (a hole under the air would end the march) or nothing can be skipped.
/// Skipping them changes no result: it is where a cold march spends most of
/// its steps.
fn air_steps(terrain: &Terrain, ray: &Ray, limit: i64) -> i64 {
    let Some(ceiling) = terrain.ceiling_in() else { return 0 };
    // NaN-safe: a tip that is not provably above stops the skip.
    let above = |length: i64| -ray.at(length as f64).z > ceiling;
    if limit < 1 || !above(1) {
        return 0;
    }
    let dz = ray.direction.z;
    let mut last =
        if dz > 0.0 { ((-ray.origin.z - ceiling) / dz).floor().clamp(1.0, limit as f64) as i64 } else { limit };
    while last > 1 && !above(last) {
        last -= 1;
    }
    let on_map = |length: i64| {
        let tip = ray.at(length as f64);
        terrain.cell_at_listing(tip.x, tip.y).is_some()
    };
    if on_map(1) && on_map(last) {
        last
    } else {
        0
    }
}

/// How far along a ray the exact casters may skip without visiting cells,
/// for a ray with altitude `a0 + da t` over `[t0, t1]`: `Some(t)` with the
/// parameter where the ray comes within [`AIR_MARGIN_IN`] of the terrain's
/// ceiling (`-inf` when there is nothing to skip: a map with holes, or a ray
/// that starts that low), `None` when the ray stays above it all the way
/// (a dropout). Every cell the ray leaves before `t` would have been
/// rejected: the ray is at least the margin above every cell there, far
/// beyond the rounding of the casters' own tests.
fn air_skip(terrain: &Terrain, a0: f64, da: f64, (t0, t1): (f64, f64)) -> Option<f64> {
    let Some(ceiling) = terrain.ceiling_in() else { return Some(f64::NEG_INFINITY) };
    let top = ceiling + AIR_MARGIN_IN;
    let starts_above = a0 + da * t0 > top;
    if !starts_above {
        return Some(f64::NEG_INFINITY);
    }
    if da >= 0.0 {
        return None;
    }
    let t = (top - a0) / da;
    (t < t1).then_some(t)
}

/// The clearance above the ceiling within which the exact casters stop
/// skipping and test cells again, inches.
const AIR_MARGIN_IN: f64 = 1e-6;

/// The part `[t_in, t_out]` of `[0, t_max]` during which the ray's ground
/// track lies inside `[lo_x, hi_x) x [lo_y, hi_y)` (grid units, `g(t) = g0 + t dg`).
fn clip(g0: (f64, f64), dg: (f64, f64), lo: (f64, f64), hi: (f64, f64), t_max: f64) -> Option<(f64, f64)> {
    let (mut t0, mut t1) = (0.0f64, t_max);
    for (g, d, l, h) in [(g0.0, dg.0, lo.0, hi.0), (g0.1, dg.1, lo.1, hi.1)] {
        if d == 0.0 {
            if g < l || g >= h {
                return None;
            }
        } else if l + 1e-9 < g && g < h - 1e-9 && d.abs() < 1e200 {
            // Starting inside on this axis, the entry parameter is negative
            // (by far more than an underflow) and leaves t0 as it is: only the
            // exit's division, the same one the general case takes.
            t1 = t1.min(if d > 0.0 { (h - g) / d } else { (l - g) / d });
        } else {
            let (a, b) = ((l - g) / d, (h - g) / d);
            let (a, b) = if a < b { (a, b) } else { (b, a) };
            t0 = t0.max(a);
            t1 = t1.min(b);
        }
    }
    (t0 <= t1).then_some((t0, t1))
}

/// Walks the unit cells of a grid crossed by `g(t) = g0 + t dg` for t in
/// `[t0, t1]`, calling `visit(ix, iy, t_enter, t_exit)` in order until it
/// returns `Some`. Indices are clamped to `0..nx`, `0..ny`.
///
/// Cells left before `skip_to` are not visited (the caller knows `visit`
/// would return `None` there): the walk takes every cell boundary before it
/// at once, with the same running sums as the step-by-step walk, so the
/// state it resumes from, and every `t` it passes on, is bit for bit the one
/// the step-by-step walk would have reached.
fn walk_cells<R>(
    g0: (f64, f64),
    TrackConsts { dg, dt: (dtx, dty) }: TrackConsts,
    (t0, t1): (f64, f64),
    (nx, ny): (usize, usize),
    skip_to: f64,
    steps: &mut impl Steps,
    mut visit: impl FnMut(usize, usize, f64, f64) -> Option<R>,
) -> Option<R> {
    let start = (g0.0 + t0 * dg.0, g0.1 + t0 * dg.1);
    let mut ix = floor_i64(start.0).clamp(0, nx as i64 - 1);
    let mut iy = floor_i64(start.1).clamp(0, ny as i64 - 1);
    let step_x: i64 = if dg.0 > 0.0 { 1 } else { -1 };
    let step_y: i64 = if dg.1 > 0.0 { 1 } else { -1 };
    let next_boundary = |i: i64, step: i64, g: f64, d: f64| -> f64 {
        if d == 0.0 {
            f64::INFINITY
        } else {
            let edge = if step > 0 { (i + 1) as f64 } else { i as f64 };
            (edge - g) / d
        }
    };
    let mut tx = next_boundary(ix, step_x, g0.0, dg.0);
    let mut ty = next_boundary(iy, step_y, g0.1, dg.1);
    let mut t = t0;
    if skip_to > t0 && skip_to <= t1 {
        // The step-by-step walk takes boundaries in increasing order (ties to
        // y first), so after all those below skip_to its state is: each
        // axis's running sum past them, and t the last one taken.
        let (mut last_x, mut last_y) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
        let (mut kx, mut ky) = (0i64, 0i64);
        while tx < skip_to {
            last_x = tx;
            tx += dtx;
            kx += 1;
        }
        while ty < skip_to {
            last_y = ty;
            ty += dty;
            ky += 1;
        }
        if kx + ky > 0 {
            t = last_x.max(last_y);
        }
        steps.cross((kx + ky) as u64);
        ix += kx * step_x;
        iy += ky * step_y;
        // Indices move monotonically: out of range now means the walk left
        // the grid on the way, where it would have stopped.
        if ix < 0 || iy < 0 || ix >= nx as i64 || iy >= ny as i64 {
            return None;
        }
    }
    loop {
        let t_exit = tx.min(ty).min(t1);
        steps.step();
        if let Some(r) = visit(ix as usize, iy as usize, t, t_exit) {
            return Some(r);
        }
        if t_exit >= t1 {
            return None;
        }
        if tx < ty {
            ix += step_x;
            t = tx;
            tx += dtx;
        } else {
            iy += step_y;
            t = ty;
            ty += dty;
        }
        if ix < 0 || iy < 0 || ix >= nx as i64 || iy >= ny as i64 {
            return None;
        }
    }
}

/// `x.floor() as i64`, without the call to libm's `floor` that the
/// baseline x86-64 target makes for it (no SSE4.1 rounding instruction):
/// truncate, then step down where truncation went up. The same value for
/// every input, NaN (0) and the infinities (saturated) included.
#[inline]
fn floor_i64(x: f64) -> i64 {
    let t = x as i64;
    if (t as f64) > x {
        t.saturating_sub(1)
    } else {
        t
    }
}

/// The ray's ground track's start in grid coordinates.
fn grid_start(terrain: &Terrain, ray: &Ray) -> (f64, f64) {
    terrain.grid_coords(ray.origin.x, ray.origin.y)
}

/// First intersection of a ray with the blocky surface, `None` for a dropout.
pub fn exact_blocky(terrain: &Terrain, ray: &Ray, max_range_in: f64) -> Option<f64> {
    let track = TrackConsts::of(&ray.direction, terrain.cell_in());
    exact_blocky_skipping(terrain, ray, track, max_range_in, true, &mut ())
}

/// [`exact_blocky`], with the cells under the air above the map skipped or
/// visited one by one; the two agree exactly.
fn exact_blocky_skipping(
    terrain: &Terrain,
    ray: &Ray,
    track: TrackConsts,
    max_range_in: f64,
    skip: bool,
    steps: &mut impl Steps,
) -> Option<f64> {
    let (g0, dg) = (grid_start(terrain, ray), track.dg);
    let (nx, ny) = (terrain.cols(), terrain.rows());
    let span = clip(g0, dg, (0.0, 0.0), (nx as f64, ny as f64), max_range_in)?;
    let (a0, da) = (-ray.origin.z, -ray.direction.z);
    let skip_to = if skip { air_skip(terrain, a0, da, span)? } else { f64::NEG_INFINITY };
    walk_cells(g0, track, span, (nx, ny), skip_to, steps, |l, k, ta, tb| {
        let h = terrain.cell_altitude_raw(k, l);
        if h.is_nan() {
            return Some(None);
        }
        if a0 + da * ta <= h {
            return Some(Some(ta));
        }
        if da < 0.0 {
            let t = (h - a0) / da;
            if t <= tb {
                return Some(Some(t.max(ta)));
            }
        }
        None
    })
    .flatten()
}

/// First intersection of a ray with the bilinear surface through cell
/// centres (clamped in the border half-cells, as
/// [`Terrain::altitude_bilinear`]), `None` for a dropout.
pub fn exact_bilinear(terrain: &Terrain, ray: &Ray, max_range_in: f64) -> Option<f64> {
    let track = TrackConsts::of(&ray.direction, terrain.cell_in());
    exact_bilinear_skipping(terrain, ray, track, max_range_in, true, &mut ())
}

/// [`exact_bilinear`], with the patches under the air above the map skipped
/// or visited one by one; the two agree exactly.
fn exact_bilinear_skipping(
    terrain: &Terrain,
    ray: &Ray,
    track: TrackConsts,
    max_range_in: f64,
    skip: bool,
    steps: &mut impl Steps,
) -> Option<f64> {
    let (g0, dg) = (grid_start(terrain, ray), track.dg);
    let (nx, ny) = (terrain.cols(), terrain.rows());
    let span = clip(g0, dg, (0.0, 0.0), (nx as f64, ny as f64), max_range_in)?;
    // Patch p spans centre coordinates [p - 1, p]: shift by half a cell.
    let p0 = (g0.0 + 0.5, g0.1 + 0.5);
    let (a0, da) = (-ray.origin.z, -ray.direction.z);
    let skip_to = if skip { air_skip(terrain, a0, da, span)? } else { f64::NEG_INFINITY };
    walk_cells(p0, track, span, (nx + 1, ny + 1), skip_to, steps, |p, q, ta, tb| {
        let i0 = p.saturating_sub(1).min(nx - 1);
        let i1 = p.min(nx - 1);
        let j0 = q.saturating_sub(1).min(ny - 1);
        let j1 = q.min(ny - 1);
        let h00 = terrain.cell_altitude_raw(j0, i0);
        let h10 = terrain.cell_altitude_raw(j0, i1);
        let h01 = terrain.cell_altitude_raw(j1, i0);
        let h11 = terrain.cell_altitude_raw(j1, i1);
        if h00.is_nan() || h10.is_nan() || h01.is_nan() || h11.is_nan() {
            return Some(None);
        }
        // Local coordinates move only where the patch is interior on that axis.
        let (u0, du) = if i0 == i1 { (0.0, 0.0) } else { (p0.0 - p as f64, dg.0) };
        let (v0, dv) = if j0 == j1 { (0.0, 0.0) } else { (p0.1 - q as f64, dg.1) };
        let (hx, hy, e) = (h10 - h00, h01 - h00, h00 - h10 - h01 + h11);
        let c0 = a0 - (h00 + hx * u0 + hy * v0 + e * u0 * v0);
        let c1 = da - (hx * du + hy * dv + e * (u0 * dv + v0 * du));
        let c2 = -(e * du * dv);
        let f = |t: f64| c0 + t * (c1 + t * c2);
        if f(ta) <= 0.0 {
            return Some(Some(ta));
        }
        if f(tb) > 0.0 && c2 <= 0.0 {
            // Concave or linear in t and positive at both ends: no crossing.
            return None;
        }
        first_root(c0, c1, c2, ta, tb).map(|t| Some(Some(t))).unwrap_or(None)
    })
    .flatten()
}

/// Smallest t in `(ta, tb]` where `c0 + c1 t + c2 t^2` falls to zero, given
/// it is positive at `ta`.
fn first_root(c0: f64, c1: f64, c2: f64, ta: f64, tb: f64) -> Option<f64> {
    let mut roots = [f64::NAN; 2];
    if c2.abs() < 1e-12 * (c1.abs() + c0.abs()).max(1e-300) {
        if c1 != 0.0 {
            roots[0] = -c0 / c1;
        }
    } else {
        let disc = c1 * c1 - 4.0 * c2 * c0;
        if disc < 0.0 {
            return None;
        }
        let sq = disc.sqrt();
        let q = -0.5 * (c1 + c1.signum() * sq);
        roots = [q / c2, if q != 0.0 { c0 / q } else { f64::NAN }];
    }
    roots
        .into_iter()
        .filter(|t| t.is_finite() && *t > ta && *t <= tb)
        .fold(None, |m: Option<f64>, t| Some(m.map_or(t, |m| m.min(t))))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generators::{FlatTerrain, PlaneTerrain, ThesisTerrain};

    fn level_ray(x: f64, y: f64, z: f64, el: f64, az: f64) -> Ray {
        let p = Pose::level(x, y, z);
        BodyFrame::new(&p).world_beam(&p, el, az)
    }

    #[test]
    fn exact_on_flat_ground_is_height_over_sine() {
        let t = FlatTerrain::default().generate().unwrap();
        let ray = level_ray(150.0, -303.125, -120.0, -30.0, 0.0);
        let r = exact_blocky(&t, &ray, 384.0).unwrap();
        let tip = ray.at(r);
        assert!(tip.z.abs() < 1e-9, "tip altitude {}", -tip.z);
        let rb = exact_bilinear(&t, &ray, 384.0).unwrap();
        assert!((r - rb).abs() < 1e-9);
    }

    #[test]
    fn exact_bilinear_lands_on_a_plane() {
        let t = PlaneTerrain::default().generate().unwrap();
        let ray = level_ray(150.0, -303.125, -120.0, -40.0, 3.0);
        let r = exact_bilinear(&t, &ray, 384.0).unwrap();
        let tip = ray.at(r);
        let h = t.altitude_bilinear(tip.x, tip.y).unwrap();
        assert!((-tip.z - h).abs() < 1e-9, "tip {} surface {}", -tip.z, h);
    }

    #[test]
    fn beams_that_leave_the_map_or_pass_max_range_are_dropouts() {
        let t = FlatTerrain { rows: 10, cols: 10, ..Default::default() }.generate().unwrap();
        // Looking forward from near the east edge: leaves the map.
        assert_eq!(exact_blocky(&t, &level_ray(50.0, -30.0, -120.0, -20.0, 0.0), 384.0), None);
        assert_eq!(march(&t, &level_ray(50.0, -30.0, -120.0, -20.0, 0.0), None, 384.0), None);
        // Ground 120 in below at -10 degrees is 690 in away: beyond 384.
        let big = FlatTerrain { rows: 200, cols: 200, ..Default::default() }.generate().unwrap();
        assert_eq!(exact_blocky(&big, &level_ray(10.0, -600.0, -120.0, -10.0, 0.0), 384.0), None);
        assert!(exact_blocky(&big, &level_ray(10.0, -600.0, -120.0, -10.0, 0.0), 1000.0).is_some());
    }

    #[test]
    fn holes_give_no_return() {
        let mut alt = vec![0.0; 100 * 100];
        for a in alt.iter_mut() {
            *a = f64::NAN;
        }
        let t = Terrain::from_rows(100, 100, 6.0, 0.0, 0.0, alt);
        let ray = level_ray(150.0, -300.0, -120.0, -30.0, 0.0);
        assert_eq!(exact_blocky(&t, &ray, 384.0), None);
        assert_eq!(exact_bilinear(&t, &ray, 384.0), None);
        assert_eq!(march(&t, &ray, None, 384.0), None);
    }

    /// Skipping the air changes no range, bit for bit: many seeded rays,
    /// from inside and outside the maps, down, level and up, on terrains
    /// with and without holes, through the three casters (and the march
    /// both cold and warm-started).
    /// A prepared scan keeps per-beam constants for the first cell size it
    /// ranges at: the ranges are those of the single-ray casters bit for
    /// bit, on that map and on others (another cell size, where it computes
    /// them per beam; another altitude).
    #[test]
    fn cached_track_constants_change_no_range() {
        use crate::generators::TerrainSpec;
        use crate::pattern::ScanPattern;
        let thesis = TerrainSpec::parse("thesis").unwrap().build().unwrap();
        let fbm = TerrainSpec::parse("fbm:rows=96,cols=80,cell_in=4").unwrap().build().unwrap();
        assert_ne!(thesis.cell_in(), fbm.cell_in());
        for ranging in [Ranging::Exact, Ranging::ExactBilinear] {
            let pose = Pose::reference();
            let scan = Scanner::new(ScanPattern::thesis(), ranging).prepare(&pose);
            for (terrain, z) in [(&thesis, -120.0), (&thesis, -150.0), (&fbm, -120.0), (&thesis, -120.0)] {
                for (dx, dy) in [(0.0, 0.0), (3.7, -2.2), (-11.0, 6.5)] {
                    let position = Vector3::new(pose.x_in + dx, pose.y_in + dy, z);
                    let got = scan.ranges(terrain, position);
                    for (i, r) in got.iter().enumerate() {
                        let ray = scan.ray(i);
                        let world = Ray { origin: ray.origin + position, direction: ray.direction };
                        let want = match ranging {
                            Ranging::Exact => exact_blocky(terrain, &world, scan.max_range_in()),
                            _ => exact_bilinear(terrain, &world, scan.max_range_in()),
                        };
                        assert_eq!(r.map(f64::to_bits), want.map(f64::to_bits), "{ranging:?} beam {i} at {position:?}");
                    }
                }
            }
        }
    }

    /// The general clip, with no shortcut for a start inside.
    fn clip_reference(
        g0: (f64, f64),
        dg: (f64, f64),
        lo: (f64, f64),
        hi: (f64, f64),
        t_max: f64,
    ) -> Option<(f64, f64)> {
        let (mut t0, mut t1) = (0.0f64, t_max);
        for (g, d, l, h) in [(g0.0, dg.0, lo.0, hi.0), (g0.1, dg.1, lo.1, hi.1)] {
            if d == 0.0 {
                if g < l || g >= h {
                    return None;
                }
            } else {
                let (a, b) = ((l - g) / d, (h - g) / d);
                let (a, b) = if a < b { (a, b) } else { (b, a) };
                t0 = t0.max(a);
                t1 = t1.min(b);
            }
        }
        (t0 <= t1).then_some((t0, t1))
    }

    #[test]
    fn clip_is_the_general_clip_bit_for_bit() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let bits = |c: Option<(f64, f64)>| c.map(|(a, b)| (a.to_bits(), b.to_bits()));
        let specials = [0.0, -0.0, 1e-12, -1e-12, 128.0, 127.999_999_999, 1e-300, f64::NAN, f64::INFINITY];
        for k in 0..50_000 {
            let pick = |rng: &mut rand_chacha::ChaCha8Rng| {
                if rng.random_range(0..8) == 0 {
                    specials[rng.random_range(0..specials.len())]
                } else {
                    rng.random_range(-20.0..150.0)
                }
            };
            let g0 = (pick(&mut rng), pick(&mut rng));
            let d = |rng: &mut rand_chacha::ChaCha8Rng| {
                if rng.random_range(0..10) == 0 {
                    0.0
                } else {
                    rng.random_range(-0.2..0.2)
                }
            };
            let dg = (d(&mut rng), d(&mut rng));
            let (lo, hi, t_max) = ((0.0, 0.0), (128.0, 96.0), if k % 7 == 0 { f64::INFINITY } else { 384.0 });
            assert_eq!(bits(clip(g0, dg, lo, hi, t_max)), bits(clip_reference(g0, dg, lo, hi, t_max)), "{g0:?} {dg:?}");
        }
    }

    #[test]
    fn floor_i64_is_floor_as_i64() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        use rand::{Rng, SeedableRng};
        let mut cases = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            -1.5,
            2.999_999_999_999_999_6,
            -2.000_000_000_000_000_4,
            1e300,
            -1e300,
            9.3e18,
            -9.3e18,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        cases.extend((0..10_000).map(|_| rng.random_range(-300.0..300.0)));
        cases.extend((0..1000).map(|_| f64::from(rng.random_range(-300i32..300))));
        for x in cases {
            assert_eq!(floor_i64(x), x.floor() as i64, "{x:e}");
        }
    }

    #[test]
    fn skipping_the_air_changes_no_range() {
        use crate::generators::TerrainSpec;
        use rand::{Rng, SeedableRng};
        let mut terrains: Vec<Terrain> = ["thesis", "fbm:rows=96,cols=80", "ripples", "plane", "flat"]
            .iter()
            .map(|t| TerrainSpec::parse(t).unwrap().build().unwrap())
            .collect();
        let mut holes = terrains[1].altitudes().to_vec();
        holes.iter_mut().step_by(37).for_each(|a| *a = f64::NAN);
        terrains.push(Terrain::from_rows(96, 80, 6.0, 0.0, 0.0, holes));
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(15);
        let (mut hits, mut compared) = (0usize, 0usize);
        for terrain in &terrains {
            let (x0, x1, y0, y1) = terrain.extent_in();
            for _ in 0..4000 {
                let origin = Vector3::new(
                    rng.random_range(x0 - 60.0..x1 + 60.0),
                    rng.random_range(y0 - 60.0..y1 + 60.0),
                    rng.random_range(-200.0..-20.0),
                );
                let el: f64 = rng.random_range(-89.0f64..10.0).to_radians();
                let az: f64 = rng.random_range(0.0f64..360.0).to_radians();
                let direction = Vector3::new(el.cos() * az.cos(), el.cos() * az.sin(), -el.sin());
                let ray = Ray { origin, direction };
                let bits = |r: Option<f64>| r.map(f64::to_bits);
                for max in [384.0, 1000.0] {
                    let a = exact_blocky_skipping(
                        terrain,
                        &ray,
                        TrackConsts::of(&ray.direction, terrain.cell_in()),
                        max,
                        true,
                        &mut (),
                    );
                    assert_eq!(
                        bits(a),
                        bits(exact_blocky_skipping(
                            terrain,
                            &ray,
                            TrackConsts::of(&ray.direction, terrain.cell_in()),
                            max,
                            false,
                            &mut ()
                        )),
                        "{ray:?}"
                    );
                    let b = exact_bilinear_skipping(
                        terrain,
                        &ray,
                        TrackConsts::of(&ray.direction, terrain.cell_in()),
                        max,
                        true,
                        &mut (),
                    );
                    assert_eq!(
                        bits(b),
                        bits(exact_bilinear_skipping(
                            terrain,
                            &ray,
                            TrackConsts::of(&ray.direction, terrain.cell_in()),
                            max,
                            false,
                            &mut ()
                        )),
                        "{ray:?}"
                    );
                    let cold = march_skipping(terrain, &ray, None, max, true, &mut ());
                    assert_eq!(cold, march_skipping(terrain, &ray, None, max, false, &mut ()), "{ray:?}");
                    let warm = Some(rng.random_range(1..200));
                    assert_eq!(
                        march_skipping(terrain, &ray, warm, max, true, &mut ()),
                        march_skipping(terrain, &ray, warm, max, false, &mut ())
                    );
                    hits += [a.is_some(), b.is_some(), cold.is_some()].iter().filter(|h| **h).count();
                    compared += 3;
                }
            }
        }
        // Most rays meet the ground, so the skipped paths were exercised.
        assert!(hits > compared / 3, "{hits} hits of {compared}");
    }

    /// The counts of the cost model: a cold march without the skip tests
    /// one tip per inch up to its return, and with it that many fewer than
    /// it skips; the blocky caster on flat ground along a row tests every
    /// cell from the vehicle's to the hit's without the skip, and only the
    /// last with it; counting changes no range.
    #[test]
    fn the_work_counts_are_what_the_casters_do() {
        let t = FlatTerrain::default().generate().unwrap();
        let ray = level_ray(150.0, -303.0, -120.0, -30.0, 0.0);
        let (mut cold, mut skipping) = ((0u64, 0u64), (0u64, 0u64));
        let length = march_skipping(&t, &ray, None, 384.0, false, &mut cold).unwrap();
        assert_eq!(cold, (length as u64, 0));
        assert_eq!(march_skipping(&t, &ray, None, 384.0, true, &mut skipping), Some(length));
        assert_eq!(skipping, (length as u64 - air_steps(&t, &ray, 385) as u64, 0));
        assert!(skipping.0 < cold.0 / 10, "{skipping:?} of {cold:?}");
        // Along a row: every cell from the one under the scanner to the
        // one under the hit.
        let (mut all, mut few) = ((0u64, 0u64), (0u64, 0u64));
        let r = exact_blocky_skipping(&t, &ray, TrackConsts::of(&ray.direction, t.cell_in()), 384.0, false, &mut all)
            .unwrap();
        let (tip, origin) = (ray.at(r), ray.origin);
        let (row, first) = t.cell_at(origin.x, origin.y).unwrap();
        let (tip_row, last) = t.cell_at(tip.x - 1e-9, tip.y).unwrap();
        assert_eq!(row, tip_row);
        assert!(last > first + 20, "{first}..{last}");
        assert_eq!(all, ((last - first + 1) as u64, 0));
        assert_eq!(
            exact_blocky_skipping(&t, &ray, TrackConsts::of(&ray.direction, t.cell_in()), 384.0, true, &mut few)
                .map(f64::to_bits),
            Some(r.to_bits())
        );
        // Only the hit's cell is looked up; the walk crosses the others' boundaries.
        assert_eq!(few, (1, (last - first) as u64));
        let terrain = ThesisTerrain::default().generate().unwrap();
        for ranging in [Ranging::March, Ranging::Exact, Ranging::ExactBilinear] {
            let scan = Scanner::new(ScanPattern::thesis(), ranging).prepare(&Pose::reference());
            let mut counted = vec![None; scan.len()];
            let work = scan.ranges_counting(&terrain, Pose::reference().position(), &mut counted);
            assert_eq!(counted, scan.ranges(&terrain, Pose::reference().position()));
            assert_eq!((work.beams, work.returns), (385, counted.iter().flatten().count()));
            assert!(work.cell_steps >= work.returns as u64, "{ranging:?}: {work:?}");
        }
    }

    /// A strided scan keeps every k-th beam of every k-th row, rows intact,
    /// and ranges them as the full scan does wherever the warm start agrees
    /// (always for the exact casters).
    #[test]
    fn a_strided_scan_keeps_every_kth_beam_of_every_kth_row() {
        let terrain = ThesisTerrain::default().generate().unwrap();
        let pose = Pose::reference();
        for ranging in [Ranging::Exact, Ranging::ExactBilinear, Ranging::March] {
            let full = Scanner::new(ScanPattern::erim(), ranging).prepare(&pose);
            assert_eq!((full.row_len(), full.row_count()), (128, 128));
            let (sub, kept) = full.strided(4);
            assert_eq!((sub.len(), sub.row_len(), sub.row_count()), (1024, 32, 32));
            assert_eq!(&kept[..3], &[0, 4, 8]);
            assert_eq!(kept[32], 4 * 128);
            for (j, &i) in kept.iter().enumerate() {
                assert_eq!(sub.ray(j), full.ray(i));
            }
            let (all, every) = full.strided(1);
            assert_eq!((all, every), (full.clone(), (0..full.len()).collect::<Vec<_>>()));
            let (a, b) = (full.ranges(&terrain, pose.position()), sub.ranges(&terrain, pose.position()));
            let same = kept.iter().zip(&b).filter(|(&i, r)| a[i] == **r).count();
            if ranging == Ranging::March {
                assert!(same > 1000, "{same} of 1024");
            } else {
                assert_eq!(same, 1024);
            }
        }
    }

    #[test]
    fn march_agrees_with_exact_within_one_inch_at_most_beams() {
        let t = ThesisTerrain::default().generate().unwrap();
        let pose = Pose::reference();
        let march = Scanner::new(ScanPattern::thesis(), Ranging::March).ranges(&t, &pose);
        let exact = Scanner::new(ScanPattern::thesis(), Ranging::Exact).ranges(&t, &pose);
        let close = march.iter().zip(&exact).filter(|(m, e)| (m.unwrap() - e.unwrap()).abs() <= 1.0).count();
        assert!(close > 350, "{close} of 385 within 1 in");
    }
}
