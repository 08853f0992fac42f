//! [`ElevationMap`]: per-cell Kalman altitude estimates on a terrain's grid.
//!
//! Over 500 lines on purpose: almost all of it is `ElevationMap`'s one impl
//! (fusion, the per-cell update, its reports and readers), which shares the
//! cell arrays; the variance models are in `variance.rs`.

use crate::beams::FusionBeams;
use crate::cell::{kalman_update, Cell, UpdateOutcome, PRIOR_ALTITUDE_IN};
use crate::error::ElevationMapError;
use crate::grid::MapGeometry;
use crate::params::{ElevationMapParams, ElevationMapValidParams};
use crate::variance::{
    altitude_range_derivative, cell_correlation_variance, gate_inflation, listing_variance, propagated_variance,
    systematic_variance, text_variance, wall_bias, wall_variance, GateMode, VarianceModel,
};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use terrain_sim::terrain::TerrainParam;
use terrain_sim::{Pose, Scanner, Terrain};

/// Smallest measurement variance a frame applies, square inches. Only
/// reached with zero range-noise constants; keeps `P` from collapsing to 0
/// and a later `0/0` gain.
pub const MIN_MEASUREMENT_VARIANCE_IN2: f64 = 1e-12;

/// What an unobserved cell becomes when a map is turned into a [`Terrain`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum UnobservedCells {
    /// A `NaN` hole: beams reaching it get no return, look-ups give `None`.
    #[default]
    Hole,
    /// Altitude 0, as the thesis's no-pre-stored-map run initialised its map (line 966).
    Zero,
}

/// Counts of what happened to a frame's beams.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct FrameReport {
    /// Beams in the frame.
    pub beams: usize,
    /// Beams without a (finite) range.
    pub dropouts: usize,
    /// Beams whose tip at the believed pose is off the map.
    pub off_map: usize,
    /// First measurements of a cell.
    pub initialised: usize,
    /// Ordinary updates.
    pub updated: usize,
    /// Measurements the gate rejected.
    pub rejected: usize,
    /// Measurements the gate down-weighted.
    pub inflated: usize,
}

impl FrameReport {
    /// Measurements that changed the map.
    pub fn applied(&self) -> usize {
        self.initialised + self.updated + self.inflated
    }

    fn add(&mut self, other: &FrameReport) {
        self.beams += other.beams;
        self.dropouts += other.dropouts;
        self.off_map += other.off_map;
        self.initialised += other.initialised;
        self.updated += other.updated;
        self.rejected += other.rejected;
        self.inflated += other.inflated;
    }
}

/// One beam's measurement as the map saw it, for observers of
/// [`ElevationMap::update_with`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BeamFusion {
    /// Beam index in the pattern (0-based).
    pub beam: usize,
    /// Measured range, inches.
    pub range_in: f64,
    /// Tip at the believed pose, world inches.
    pub tip: Vector3<f64>,
    /// Tip altitude `-tip.z`, the measurement z, inches.
    pub altitude_in: f64,
    /// The cell under the tip, `None` off the map.
    pub cell: Option<(usize, usize)>,
    /// The measurement variance R the model gave, `None` off the map.
    pub variance_in2: Option<f64>,
    /// What the map did with it, `None` off the map.
    pub outcome: Option<UpdateOutcome>,
}

/// An observed cell with its index, as [`ElevationMap::cells`] yields it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CellEstimate {
    /// Row.
    pub row: usize,
    /// Column.
    pub col: usize,
    /// The cell's state (always observed).
    pub cell: Cell,
}

impl ElevationMapValidParams {
    /// Builds an empty map on a terrain's grid (rows, columns, cell size, placement).
    pub fn build(&self, terrain: &Terrain) -> ElevationMap {
        ElevationMap::new(*self, MapGeometry::of(terrain))
    }

    /// Builds an empty map on a grid.
    pub fn build_on(&self, geometry: MapGeometry) -> ElevationMap {
        ElevationMap::new(*self, geometry)
    }
}

impl ElevationMapParams {
    /// Validates and builds an empty map on a terrain's grid.
    pub fn build(&self, terrain: &Terrain) -> Result<ElevationMap, ElevationMapError> {
        Ok(self.check_ref()?.build(terrain))
    }

    /// Validates and builds an empty map on a grid.
    pub fn build_on(&self, geometry: MapGeometry) -> Result<ElevationMap, ElevationMapError> {
        Ok(self.check_ref()?.build_on(geometry))
    }
}

/// A Kalman altitude map: one scalar filter per terrain cell.
///
/// Build it from [`ElevationMapParams`]; fuse
/// frames with [`update`](Self::update) (or single measurements with
/// [`update_cell`](Self::update_cell)); read it with
/// [`altitude`](Self::altitude), [`predict`](Self::predict),
/// [`cells`](Self::cells), [`to_terrain`](Self::to_terrain) and
/// [`write_csv`](Self::write_csv).
#[derive(Debug, Clone, PartialEq)]
pub struct ElevationMap {
    params: ElevationMapValidParams,
    geometry: MapGeometry,
    cells: Vec<Cell>,
    slope_terrain: Option<Terrain>,
    totals: FrameReport,
}

impl ElevationMap {
    pub(crate) fn new(params: ElevationMapValidParams, geometry: MapGeometry) -> Self {
        ElevationMap {
            params,
            geometry,
            cells: vec![Cell::UNOBSERVED; geometry.len()],
            slope_terrain: None,
            totals: FrameReport::default(),
        }
    }

    /// Gives the propagated model a stored terrain whose bilinear gradient
    /// is the slope (instead of the map's own differences). Other models ignore it.
    pub fn with_slope_terrain(mut self, terrain: Terrain) -> Self {
        self.slope_terrain = Some(terrain);
        self
    }

    /// The stored slope terrain, if any.
    pub fn slope_terrain(&self) -> Option<&Terrain> {
        self.slope_terrain.as_ref()
    }

    /// The parameters.
    pub fn params(&self) -> &ElevationMapValidParams {
        &self.params
    }

    /// The grid.
    pub fn geometry(&self) -> &MapGeometry {
        &self.geometry
    }

    /// Rows.
    pub fn rows(&self) -> usize {
        self.geometry.rows
    }

    /// Columns.
    pub fn cols(&self) -> usize {
        self.geometry.cols
    }

    /// Totals over every frame fused so far (not counting [`update_cell`](Self::update_cell)).
    pub fn totals(&self) -> &FrameReport {
        &self.totals
    }

    /// A cell's state, `None` off the grid.
    pub fn cell(&self, row: usize, col: usize) -> Option<&Cell> {
        self.geometry.index(row, col).map(|i| &self.cells[i])
    }

    /// The altitude estimate of a cell, `None` when unobserved or off the grid.
    pub fn altitude(&self, row: usize, col: usize) -> Option<f64> {
        self.cell(row, col).and_then(Cell::altitude)
    }

    /// The estimate variance of a cell, `None` when unobserved or off the grid.
    pub fn variance(&self, row: usize, col: usize) -> Option<f64> {
        self.cell(row, col).and_then(Cell::variance)
    }

    /// Measurements applied to a cell (0 when unobserved or off the grid).
    pub fn count(&self, row: usize, col: usize) -> u32 {
        self.cell(row, col).map_or(0, |c| c.count)
    }

    /// Number of observed cells.
    pub fn observed_cells(&self) -> usize {
        self.cells.iter().filter(|c| c.is_observed()).count()
    }

    /// The observed cells in row-major order.
    pub fn cells(&self) -> impl Iterator<Item = CellEstimate> + '_ {
        let cols = self.geometry.cols;
        self.cells.iter().enumerate().filter(|(_, c)| c.is_observed()).map(move |(i, c)| CellEstimate {
            row: i / cols,
            col: i % cols,
            cell: *c,
        })
    }

    /// The map's altitude at a world point (blocky: the estimate of the cell
    /// under it), `None` off the map or over an unobserved cell.
    pub fn predict(&self, x_in: f64, y_in: f64) -> Option<f64> {
        let (r, c) = self.geometry.cell_at(x_in, y_in)?;
        self.altitude(r, c)
    }

    /// The map as a terrain on the same grid, unobserved cells as chosen.
    pub fn to_terrain(&self, unobserved: UnobservedCells) -> Terrain {
        let fill = match unobserved {
            UnobservedCells::Hole => f64::NAN,
            UnobservedCells::Zero => 0.0,
        };
        let alt = self.cells.iter().map(|c| c.altitude().unwrap_or(fill)).collect();
        let g = &self.geometry;
        let params = vec![
            TerrainParam { name: "variance_model".into(), value: self.params.variance_model().name().into() },
            TerrainParam { name: "observed_cells".into(), value: self.observed_cells().to_string() },
            TerrainParam { name: "unobserved".into(), value: format!("{unobserved:?}").to_lowercase() },
        ];
        Terrain::from_rows(g.rows, g.cols, g.cell_in, g.x0_in, g.y0_in, alt).with_description("elevation-map", params)
    }

    /// Applies one measurement `z` (altitude, inches) of variance `r` to a
    /// cell, with the model's prior, process noise and gate.
    pub fn update_cell(
        &mut self,
        row: usize,
        col: usize,
        altitude_in: f64,
        variance_in2: f64,
    ) -> Result<UpdateOutcome, ElevationMapError> {
        let g = &self.geometry;
        let idx =
            g.index(row, col).ok_or(ElevationMapError::CellOutOfRange { row, col, rows: g.rows, cols: g.cols })?;
        if !(altitude_in.is_finite() && variance_in2.is_finite() && variance_in2 > 0.0) {
            return Err(ElevationMapError::InvalidMeasurement { altitude_in, variance_in2 });
        }
        Ok(self.apply(idx, altitude_in, variance_in2, 0.0))
    }

    /// Fuses a frame: each beam with a range gives the altitude of its tip
    /// at the `believed` pose to the cell under that tip. `beams` must have
    /// been prepared for the believed pose's attitude.
    pub fn update(
        &mut self,
        beams: &FusionBeams,
        believed: &Pose,
        ranges: &[Option<f64>],
    ) -> Result<FrameReport, ElevationMapError> {
        self.update_with(beams, believed, ranges, |_| {})
    }

    /// [`update`](Self::update), and `observe` sees every beam that has a range.
    pub fn update_with(
        &mut self,
        beams: &FusionBeams,
        believed: &Pose,
        ranges: &[Option<f64>],
        mut observe: impl FnMut(&BeamFusion),
    ) -> Result<FrameReport, ElevationMapError> {
        if ranges.len() != beams.len() {
            return Err(ElevationMapError::RangeCount { ranges: ranges.len(), beams: beams.len() });
        }
        if !beams.matches(believed) {
            return Err(ElevationMapError::AttitudeMismatch {
                prepared: beams.attitude_deg(),
                believed: (believed.azimuth_deg, believed.elevation_deg, believed.roll_deg),
            });
        }
        let position = believed.position();
        let tip_of = |i: usize, range_in: f64| {
            let ray = beams.ray(i);
            position + ray.origin + ray.direction * range_in
        };
        // The `cells` and `floor` terms look at the whole frame first: per
        // cell, the tips landing on it and the sum of their systematic variances.
        let unmodelled = self.params.unmodelled();
        let mut frame_cells: HashMap<usize, (u32, f64)> = HashMap::new();
        if unmodelled.cells() || unmodelled.floor() {
            for (i, range) in ranges.iter().enumerate() {
                let Some(range_in) = range.filter(|r| r.is_finite()) else { continue };
                let tip = tip_of(i, range_in);
                let Some((row, col)) = self.geometry.cell_at(tip.x, tip.y) else { continue };
                let s =
                    if unmodelled.floor() { self.systematic_variance(beams, i, range_in, row, col, &tip) } else { 0.0 };
                let e = frame_cells.entry(row * self.geometry.cols + col).or_insert((0, 0.0));
                e.0 += 1;
                e.1 += s;
            }
        }
        let mut report = FrameReport { beams: ranges.len(), ..FrameReport::default() };
        for (i, range) in ranges.iter().enumerate() {
            let Some(range_in) = range.filter(|r| r.is_finite()) else {
                report.dropouts += 1;
                continue;
            };
            let tip = tip_of(i, range_in);
            let altitude_in = -tip.z;
            let mut fusion =
                BeamFusion { beam: i, range_in, tip, altitude_in, cell: None, variance_in2: None, outcome: None };
            if let Some((row, col)) = self.geometry.cell_at(tip.x, tip.y) {
                let idx = row * self.geometry.cols + col;
                let mut r = self.measurement_variance(beams, i, range_in, row, col, &tip);
                let (in_cell, systematic_sum) = frame_cells.get(&idx).copied().unwrap_or((1, 0.0));
                if unmodelled.cells() {
                    r = cell_correlation_variance(r, in_cell);
                }
                let floor = if unmodelled.floor() { systematic_sum / f64::from(in_cell) } else { 0.0 };
                let r = r.max(MIN_MEASUREMENT_VARIANCE_IN2);
                let outcome = self.apply(idx, altitude_in, r, floor);
                match outcome {
                    UpdateOutcome::Initialised => report.initialised += 1,
                    UpdateOutcome::Updated => report.updated += 1,
                    UpdateOutcome::Rejected => report.rejected += 1,
                    UpdateOutcome::Inflated => report.inflated += 1,
                }
                fusion.cell = Some((row, col));
                fusion.variance_in2 = Some(r);
                fusion.outcome = Some(outcome);
            } else {
                report.off_map += 1;
            }
            observe(&fusion);
        }
        self.totals.add(&report);
        Ok(report)
    }

    /// Prepares a scanner's beams for the believed attitude and fuses the
    /// frame. Preparing costs trigonometry per beam: reuse a
    /// [`FusionBeams`] with [`update`](Self::update) when the attitude repeats.
    pub fn fuse_scan(
        &mut self,
        scanner: &Scanner,
        believed: &Pose,
        ranges: &[Option<f64>],
    ) -> Result<FrameReport, ElevationMapError> {
        self.update(&FusionBeams::new(scanner, believed), believed, ranges)
    }

    /// The model's measurement variance R for beam `i` at measured range `range_in`.
    fn measurement_variance(
        &self,
        beams: &FusionBeams,
        i: usize,
        range_in: f64,
        row: usize,
        col: usize,
        tip: &Vector3<f64>,
    ) -> f64 {
        let sigma_scan_sq = self.params.range_variance().variance(range_in);
        let modelled = match self.params.variance_model() {
            VarianceModel::Listing => listing_variance(sigma_scan_sq, beams.sin2_theta7(i)),
            VarianceModel::Text => text_variance(sigma_scan_sq, beams.sin2_theta7(i)),
            VarianceModel::Propagated => {
                let dalt_drange = crate::variance::altitude_range_derivative(&beams.ray(i).direction);
                propagated_variance(
                    sigma_scan_sq,
                    dalt_drange,
                    self.slope_sq(row, col, tip),
                    self.params.horizontal_variance_in2(),
                )
            }
        };
        if self.params.unmodelled().walls() {
            modelled + self.wall_variance(row, col, tip, &beams.ray(i).direction, sigma_scan_sq)
        } else {
            modelled
        }
    }

    /// The `floor` term's systematic variance `S` (see [`crate::variance`])
    /// of beam `i`'s tip at measured range `range_in` in cell (`row`, `col`):
    /// the range quantum through the beam geometry plus the squared
    /// cell-assignment bias [`wall_bias`](Self::wall_bias).
    pub fn systematic_variance(
        &self,
        beams: &FusionBeams,
        i: usize,
        range_in: f64,
        row: usize,
        col: usize,
        tip: &Vector3<f64>,
    ) -> f64 {
        let direction = &beams.ray(i).direction;
        let sigma_scan_sq = self.params.range_variance().variance(range_in);
        systematic_variance(
            altitude_range_derivative(direction),
            self.params.range_quantum_in(),
            self.wall_bias(row, col, tip, direction, sigma_scan_sq),
        )
    }

    /// The `walls` term `W` (see [`crate::variance`]) of a tip at `tip` in
    /// cell (`row`, `col`) from a beam of unit `direction` whose range has
    /// variance `range_variance_in2`: per wall, the chance that the true tip
    /// lies across it times the squared altitude step across it, summed
    /// over the four walls. The steps come from the stored slope terrain
    /// when the map has one, else from the map's estimates (the tip's own
    /// altitude for an unobserved cell); an unobserved or off-grid
    /// neighbour's squared step is `fallback_slope_sq x cell^2`.
    pub fn wall_variance(
        &self,
        row: usize,
        col: usize,
        tip: &Vector3<f64>,
        direction: &Vector3<f64>,
        range_variance_in2: f64,
    ) -> f64 {
        wall_variance(&self.walls_of(row, col, tip, direction, range_variance_in2))
    }

    /// The `floor` term's cell-assignment bias bound `B = sum_w
    /// Phi(-d_w / sigma_w) |Delta_w|` of a tip, with the walls, distances,
    /// spreads and steps of [`wall_variance`](Self::wall_variance).
    pub fn wall_bias(
        &self,
        row: usize,
        col: usize,
        tip: &Vector3<f64>,
        direction: &Vector3<f64>,
        range_variance_in2: f64,
    ) -> f64 {
        wall_bias(&self.walls_of(row, col, tip, direction, range_variance_in2))
    }

    /// `(d_w, sigma_w, Delta_w^2)` of the cell's four walls for a tip.
    fn walls_of(
        &self,
        row: usize,
        col: usize,
        tip: &Vector3<f64>,
        direction: &Vector3<f64>,
        range_variance_in2: f64,
    ) -> [(f64, f64, f64); 4] {
        let g = &self.geometry;
        let cell = g.cell_in;
        let height = |r: usize, c: usize| -> Option<f64> {
            g.index(r, c)?;
            match &self.slope_terrain {
                Some(t) => {
                    let (x, y) = g.cell_centre(r, c);
                    t.altitude_blocky(x, y)
                }
                None => self.altitude(r, c),
            }
        };
        let centre = height(row, col).unwrap_or(-tip.z);
        let fallback = self.params.fallback_slope_sq() * cell * cell;
        let step_sq = |r: Option<usize>, c: Option<usize>| {
            r.zip(c).and_then(|(r, c)| height(r, c)).map_or(fallback, |h| (h - centre) * (h - centre))
        };
        let h = self.params.horizontal_variance_in2();
        let sigma_x = (h + range_variance_in2 * direction.x * direction.x).sqrt();
        let sigma_y = (h + range_variance_in2 * direction.y * direction.y).sqrt();
        // Position inside the cell: u from the west wall, v from the north wall (rows run toward -y).
        let u = ((tip.x - g.x0_in) - col as f64 * cell).clamp(0.0, cell);
        let v = ((g.y0_in - tip.y) - row as f64 * cell).clamp(0.0, cell);
        [
            (u, sigma_x, step_sq(Some(row), col.checked_sub(1))),
            (cell - u, sigma_x, step_sq(Some(row), Some(col + 1))),
            (v, sigma_y, step_sq(row.checked_sub(1), Some(col))),
            (cell - v, sigma_y, step_sq(Some(row + 1), Some(col))),
        ]
    }

    /// `|grad h|^2` for the propagated model: the stored terrain's bilinear
    /// gradient at the tip if there is one and it has data there, else the
    /// map's own differences, each axis without information `fallback_slope_sq`.
    pub fn slope_sq(&self, row: usize, col: usize, tip: &Vector3<f64>) -> f64 {
        if let Some((_, gx, gy)) =
            self.slope_terrain.as_ref().and_then(|t| t.altitude_bilinear_with_gradient(tip.x, tip.y))
        {
            return gx * gx + gy * gy;
        }
        let fallback = self.params.fallback_slope_sq();
        let h = |r: Option<usize>, c: Option<usize>| r.zip(c).and_then(|(r, c)| self.altitude(r, c));
        let centre = self.altitude(row, col);
        let cell = self.geometry.cell_in;
        let sx = axis_slope(h(Some(row), col.checked_sub(1)), centre, h(Some(row), Some(col + 1)), cell);
        // Rows run toward -y; the sign does not matter once squared.
        let sy = axis_slope(h(row.checked_sub(1), Some(col)), centre, h(Some(row + 1), Some(col)), cell);
        sx.map_or(fallback, |s| s * s) + sy.map_or(fallback, |s| s * s)
    }

    /// One measurement into cell `idx`: prior or process noise, gate,
    /// update, and the variance held at or above `floor` (0 for none).
    fn apply(&mut self, idx: usize, z: f64, r: f64, floor: f64) -> UpdateOutcome {
        let q = self.params.process_variance_in2();
        let cell = &mut self.cells[idx];
        if !cell.is_observed() {
            let (zhat, p) = kalman_update(PRIOR_ALTITUDE_IN, self.params.prior_variance_in2() + q, z, r);
            (cell.altitude_in, cell.variance_in2, cell.count) = (zhat, p.max(floor), 1);
            return UpdateOutcome::Initialised;
        }
        let p_minus = cell.variance_in2 + q;
        let mut r_used = r;
        let mut outcome = UpdateOutcome::Updated;
        if let Some(g) = self.params.gate_sigma().filter(|_| cell.count >= self.params.gate_min_count()) {
            if let Some(r_inflated) = gate_inflation(z - cell.altitude_in, p_minus, r, g) {
                match self.params.gate_mode() {
                    GateMode::Reject => {
                        cell.rejected += 1;
                        return UpdateOutcome::Rejected;
                    }
                    GateMode::Inflate => {
                        cell.inflated += 1;
                        r_used = r_inflated;
                        outcome = UpdateOutcome::Inflated;
                    }
                }
            }
        }
        let (zhat, p) = kalman_update(cell.altitude_in, p_minus, z, r_used);
        (cell.altitude_in, cell.variance_in2) = (zhat, p.max(floor));
        cell.count = cell.count.saturating_add(1);
        outcome
    }
}

/// Slope along one axis from the estimates before, at and after a cell:
/// central when both neighbours are known, one-sided with the centre
/// otherwise, `None` without two known points.
fn axis_slope(before: Option<f64>, centre: Option<f64>, after: Option<f64>, cell_in: f64) -> Option<f64> {
    match (before, centre, after) {
        (Some(a), _, Some(b)) => Some((b - a) / (2.0 * cell_in)),
        (Some(a), Some(c), None) => Some((c - a) / cell_in),
        (None, Some(c), Some(b)) => Some((b - c) / cell_in),
        _ => None,
    }
}
