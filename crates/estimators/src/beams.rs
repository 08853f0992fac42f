//! Per-beam residuals computed from a [`FrameView`] with `terrain_sim`
//! types alone, the same residuals the `range` and `height` criteria square
//! and sum (unscaled), with each beam's noise gain ([`BeamResidual`]).

use crate::core::{BeamResidual, FrameView, ResidualKind};
use nalgebra::Vector3;

/// A measured beam of the height criterion: its tip relative to the vehicle
/// at the measured range, the beam's direction and the range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Tip {
    /// `ray.at(range)`: the tip relative to the vehicle position.
    pub(crate) offset: Vector3<f64>,
    /// The beam's unit direction.
    pub(crate) direction: Vector3<f64>,
    /// The measured range, inches.
    pub(crate) range_in: f64,
}

/// The measured beams' tips, in pattern order (measured dropouts left out).
pub(crate) fn tips(view: &FrameView<'_>) -> Vec<Tip> {
    view.scan
        .rays()
        .iter()
        .zip(view.measured)
        .filter_map(|(ray, m)| m.map(|r| Tip { offset: ray.at(r), direction: ray.direction, range_in: r }))
        .collect()
}

/// The height residual of one tip with the vehicle at `xy`: the tip's
/// altitude minus the bilinear map's, and the gain `|d_z + grad h . d_xy|`.
#[inline]
pub(crate) fn height_residual(view: &FrameView<'_>, tip: &Tip, xy: [f64; 2]) -> BeamResidual {
    let (tx, ty) = (xy[0] + tip.offset.x, xy[1] + tip.offset.y);
    let altitude = -(view.z_in + tip.offset.z);
    let d = tip.direction;
    match view.map.altitude_bilinear_with_gradient(tx, ty) {
        Some((h, hx, hy)) => BeamResidual {
            residual: Some(altitude - h),
            range_in: tip.range_in,
            gain: (d.z + hx * d.x + hy * d.y).abs(),
            slope: Some([hx, hy]),
        },
        None => BeamResidual { residual: None, range_in: tip.range_in, gain: d.z.abs(), slope: None },
    }
}

/// Fills `out` with the beam residuals at `xy` (one per measured beam).
/// `tips` must be [`tips`] of the view (used for `height`), `predicted` a
/// buffer of one slot per beam (used for `range`).
pub(crate) fn beam_residuals(
    view: &FrameView<'_>,
    tips: &[Tip],
    predicted: &mut [Option<f64>],
    xy: [f64; 2],
    out: &mut Vec<BeamResidual>,
) {
    out.clear();
    match view.residual {
        ResidualKind::Range => {
            view.scan.ranges_into(view.map, Vector3::new(xy[0], xy[1], view.z_in), predicted);
            for (m, p) in view.measured.iter().zip(predicted.iter()) {
                if let Some(m) = m {
                    // The noise model's range is the predicted one where there is
                    // one: R_measured ~ N(R(p), var(R(p))); a variance taken at the
                    // measured range would correlate with the noise and bias a fix.
                    out.push(BeamResidual {
                        residual: p.map(|p| m - p),
                        range_in: p.unwrap_or(*m),
                        gain: 1.0,
                        slope: None,
                    });
                }
            }
        }
        ResidualKind::Height => out.extend(tips.iter().map(|t| height_residual(view, t, xy))),
    }
}
