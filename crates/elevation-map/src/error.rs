//! Typed errors of the elevation map and the walker driver.

/// A rule an [`ElevationMapParams`](crate::ElevationMapParams) value broke.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ElevationMapParamsError {
    /// `prior_variance_in2` must be positive (infinity allowed: a flat prior).
    #[error("elevation map: prior_variance_in2 = {0} must be positive (infinity allowed)")]
    PriorVariance(f64),
    /// `horizontal_variance_in2` must be finite and non-negative.
    #[error("elevation map: horizontal_variance_in2 = {0} must be finite and >= 0")]
    HorizontalVariance(f64),
    /// `fallback_slope_sq` must be finite and non-negative.
    #[error("elevation map: fallback_slope_sq = {0} must be finite and >= 0")]
    FallbackSlope(f64),
    /// The range-variance constants must be finite and non-negative.
    #[error("elevation map: range variance sigma0_sq = {0}, sigma1_sq = {1} must be finite and >= 0")]
    RangeVariance(f64, f64),
    /// The gate, when set, must be finite and positive.
    #[error("elevation map: gate_sigma = {0} must be finite and > 0 (or unset to turn the gate off)")]
    GateSigma(f64),
    /// `range_quantum_in` must be finite and non-negative.
    #[error("elevation map: range_quantum_in = {0} must be finite and >= 0")]
    RangeQuantum(f64),
}

/// Why a map operation failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ElevationMapError {
    /// The parameters are invalid.
    #[error(transparent)]
    InvalidParams(#[from] ElevationMapParamsError),
    /// A cell index is outside the grid.
    #[error("cell ({row}, {col}) is outside the {rows} x {cols} map")]
    CellOutOfRange {
        /// Requested row.
        row: usize,
        /// Requested column.
        col: usize,
        /// Map rows.
        rows: usize,
        /// Map columns.
        cols: usize,
    },
    /// A measurement is not a finite altitude with a positive finite variance.
    #[error("measurement altitude {altitude_in} in with variance {variance_in2} in^2: altitude must be finite, variance finite and > 0")]
    InvalidMeasurement {
        /// The altitude given.
        altitude_in: f64,
        /// The variance given.
        variance_in2: f64,
    },
    /// The number of ranges differs from the number of prepared beams.
    #[error("frame has {ranges} ranges but the prepared scan has {beams} beams")]
    RangeCount {
        /// Ranges given.
        ranges: usize,
        /// Beams prepared.
        beams: usize,
    },
    /// The beams were prepared for another body attitude than the believed pose's.
    #[error(
        "beams were prepared for (az, el, roll) = {prepared:?} deg but the believed pose has {believed:?} deg; prepare them for the believed pose"
    )]
    AttitudeMismatch {
        /// (azimuth, elevation, roll) the beams were prepared for, degrees.
        prepared: (f64, f64, f64),
        /// (azimuth, elevation, roll) of the believed pose, degrees.
        believed: (f64, f64, f64),
    },
    /// The pattern and the prepared scan disagree in length.
    #[error("pattern has {pattern} beams but the prepared scan has {prepared}")]
    PatternMismatch {
        /// Beams in the pattern.
        pattern: usize,
        /// Beams in the prepared scan.
        prepared: usize,
    },
    /// Writing CSV failed.
    #[error("writing CSV: {0}")]
    Csv(#[from] csv::Error),
}

/// Why a walker run could not start or finish.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum WalkerError {
    /// The map failed (bad parameters, a frame that does not fit).
    #[error(transparent)]
    Map(#[from] ElevationMapError),
    /// A walker configuration value is invalid.
    #[error("walker config: {0}")]
    InvalidConfig(String),
    /// A tracked beam number is not in the pattern.
    #[error("tracked beam {beam} is not in the {pattern} pattern (beams 1..={beams}, 1-based)")]
    TrackedBeamOutOfRange {
        /// The beam number (1-based).
        beam: usize,
        /// Pattern name.
        pattern: String,
        /// Number of beams in the pattern.
        beams: usize,
    },
    /// A tracked beam has no return (or lands off the map) at the true pose.
    #[error("tracked beam {beam} has no noise-free return on the map from the true pose")]
    TrackedBeamMisses {
        /// The beam number (1-based).
        beam: usize,
    },
    /// The belief closure of [`try_run_walker_with`](crate::try_run_walker_with)
    /// failed before scan `scan` was fused; the run stopped there.
    #[error("scan {scan}: the pose correction failed: {source}")]
    Belief {
        /// The scan, 1-based.
        scan: usize,
        /// The closure's error.
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// A tracked `ROW:COL` cell is off the map.
    #[error("tracked cell {row}:{col} is outside the {rows} x {cols} terrain")]
    TrackedCellOutOfRange {
        /// Row.
        row: usize,
        /// Column.
        col: usize,
        /// Terrain rows.
        rows: usize,
        /// Terrain columns.
        cols: usize,
    },
}
