//! What a criterion can say about the frame it was built from: the
//! [`FrameView`] (map, prepared scan, measured ranges, the vehicle's z, the
//! residual model and, where the caller gave one, what is needed to rotate
//! the scan in heading) and per-beam residuals ([`BeamResidual`]) for
//! likelihoods, bounds and the Fisher information.

use terrain_sim::{Pose, PreparedScan, Scanner, Terrain};

/// Which residual a criterion forms for a beam.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ResidualKind {
    /// Measured range minus the range predicted from the map (Eq. 3.10).
    Range,
    /// The measured tip's altitude minus the bilinear map's altitude under it.
    Height,
}

/// What a heading search needs besides the frame: the scanner (to prepare
/// the beams at another body azimuth), the attitude the criterion's scan was
/// prepared with (the INS attitude) and the INS heading sigma.
#[derive(Debug, Clone, Copy)]
pub struct HeadingFrame<'a> {
    /// The scanner (pattern, ranging, maximum range) the frame was measured with.
    pub scanner: &'a Scanner,
    /// The attitude the criterion's scan was prepared with: the INS's belief
    /// (its `azimuth_deg` is the INS heading). Position fields are ignored.
    pub attitude: Pose,
    /// The INS heading standard deviation, degrees (> 0 for a heading search).
    pub sigma_deg: f64,
}

impl HeadingFrame<'_> {
    /// The beams prepared at the INS heading plus `offset_deg`: changing the
    /// body azimuth rotates every beam (origin and direction) about the
    /// vertical through the vehicle.
    pub fn scan_at(&self, offset_deg: f64) -> PreparedScan {
        let attitude = Pose { azimuth_deg: self.attitude.azimuth_deg + offset_deg, ..self.attitude };
        self.scanner.prepare(&attitude)
    }
}

/// The frame behind a criterion, for estimators that need more than Phi:
/// likelihoods over beams, bounds over the map, the Fisher information,
/// rotated scans.
#[derive(Debug, Clone, Copy)]
#[non_exhaustive]
pub struct FrameView<'a> {
    /// The stored map.
    pub map: &'a Terrain,
    /// The beams for the known (INS) attitude, relative to the vehicle.
    pub scan: &'a PreparedScan,
    /// The measured ranges, one per beam (`None`: dropout).
    pub measured: &'a [Option<f64>],
    /// The vehicle's known z, inches (down).
    pub z_in: f64,
    /// The residual the criterion forms.
    pub residual: ResidualKind,
    /// Where the caller supplied it: how to rotate the scan in heading.
    pub heading: Option<HeadingFrame<'a>>,
}

impl<'a> FrameView<'a> {
    /// A view without heading information.
    pub fn new(
        map: &'a Terrain,
        scan: &'a PreparedScan,
        measured: &'a [Option<f64>],
        z_in: f64,
        residual: ResidualKind,
    ) -> Self {
        FrameView { map, scan, measured, z_in, residual, heading: None }
    }

    /// The same view with heading information.
    pub fn with_heading(self, heading: Option<HeadingFrame<'a>>) -> Self {
        FrameView { heading, ..self }
    }
}

/// One measured beam's residual at a hypothesised position, with what its
/// noise variance depends on: `variance = gain^2 * sigma_scan^2(range_in)`
/// under the range noise model (plus any model terms the consumer adds).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BeamResidual {
    /// The residual (measured minus predicted, unscaled); `None` where the
    /// beam was measured but has no prediction at this position (off the
    /// map, over a hole, past the maximum range).
    pub residual: Option<f64>,
    /// The range the noise variance is taken at, inches: for the range
    /// residual the predicted range (the measured one where there is no
    /// prediction), for the height residual the measured range.
    pub range_in: f64,
    /// `|d residual / d measured range|`: 1 for the range residual; for the
    /// height residual `|d_z + dh/dx d_x + dh/dy d_y|` at the tip (the
    /// thesis's `sin theta7` on level ground).
    pub gain: f64,
    /// For the height residual, the bilinear map's gradient `(dh/dx,
    /// dh/dy)` at the tip (the residual's derivative with respect to the
    /// position is its negative); `None` for the range residual and where
    /// the tip has no map under it.
    pub slope: Option<[f64; 2]>,
}
