//! Beams prepared for fusion at one body attitude: the rays and the per-beam
//! `sin^2(theta7)` the thesis's variance models need, computed once so a
//! frame costs no trigonometry.

use crate::error::ElevationMapError;
use terrain_sim::{Pose, PreparedScan, Ray, ScanPattern, Scanner};

/// A scan pattern's beams at one body attitude, relative to the vehicle
/// position (`tip = position + origin + range * direction`).
#[derive(Debug, Clone, PartialEq)]
pub struct FusionBeams {
    attitude_deg: (f64, f64, f64),
    rays: Vec<Ray>,
    sin2_theta7: Vec<f64>,
}

impl FusionBeams {
    /// Prepares a scanner's beams for a pose's attitude (its position is ignored).
    pub fn new(scanner: &Scanner, attitude: &Pose) -> Self {
        let prepared = scanner.prepare(attitude);
        Self::assemble(attitude, prepared.rays().to_vec(), &scanner.pattern)
    }

    /// Uses an already prepared scan; `pattern` must be the one it was prepared from.
    pub fn from_prepared(
        prepared: &PreparedScan,
        pattern: &ScanPattern,
        attitude: &Pose,
    ) -> Result<Self, ElevationMapError> {
        if prepared.len() != pattern.len() {
            return Err(ElevationMapError::PatternMismatch { pattern: pattern.len(), prepared: prepared.len() });
        }
        Ok(Self::assemble(attitude, prepared.rays().to_vec(), pattern))
    }

    fn assemble(attitude: &Pose, rays: Vec<Ray>, pattern: &ScanPattern) -> Self {
        let sin2_theta7 = pattern
            .beams()
            .iter()
            .map(|b| {
                let s = b.elevation_deg.to_radians().sin();
                s * s
            })
            .collect();
        FusionBeams { attitude_deg: attitude_of(attitude), rays, sin2_theta7 }
    }

    /// Number of beams.
    pub fn len(&self) -> usize {
        self.rays.len()
    }

    /// Whether there are no beams.
    pub fn is_empty(&self) -> bool {
        self.rays.is_empty()
    }

    /// The body (azimuth, elevation, roll) the beams were prepared for, degrees.
    pub fn attitude_deg(&self) -> (f64, f64, f64) {
        self.attitude_deg
    }

    /// Whether the beams fit a pose's attitude (exact `==` on each angle,
    /// so `-0.0` matches `0.0`; the rays would be identical).
    pub fn matches(&self, pose: &Pose) -> bool {
        self.attitude_deg == attitude_of(pose)
    }

    /// Beam `i` relative to the vehicle position.
    #[inline]
    pub fn ray(&self, i: usize) -> &Ray {
        &self.rays[i]
    }

    /// `sin^2(theta7)` of beam `i`.
    #[inline]
    pub fn sin2_theta7(&self, i: usize) -> f64 {
        self.sin2_theta7[i]
    }
}

fn attitude_of(p: &Pose) -> (f64, f64, f64) {
    (p.azimuth_deg, p.elevation_deg, p.roll_deg)
}
