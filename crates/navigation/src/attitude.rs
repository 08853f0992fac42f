//! The body attitude of each frame: fixed (the walk's, heading along the
//! path), or from the terrain slope under the vehicle.
//!
//! With [`AttitudeMode::Slope`] the body lies on the bilinear surface under
//! its position: its forward axis along the path's heading in the surface,
//! its down axis along the surface's normal. With the altitude gradient
//! `g = (dh/dx, dh/dy)` and heading `psi`, the slope ahead is
//! `s_f = g . (cos psi, sin psi)` and to the right `s_r = g . (-sin psi,
//! cos psi)`; the body elevation (theta5, positive nose up) is
//! `atan(s_f)` and the roll (theta6, positive shifts the footprint toward
//! -y, i.e. left side down) is `-atan(s_r cos(elevation))`, which puts the
//! D-H chain's body down axis on the normal `(dh/dx, dh/dy, 1)` (z down).

use crate::nav_bail;
use crate::NavigationError;
use serde::{Deserialize, Serialize};
use terrain_sim::{Pose, Terrain};

/// How each frame's body attitude is set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AttitudeMode {
    /// The walk's fixed elevation and roll (level by default), heading along the path.
    #[default]
    Fixed,
    /// Elevation and roll from the bilinear terrain gradient under the vehicle, heading along the path.
    Slope,
}

impl AttitudeMode {
    /// The name in files and reports.
    pub fn name(self) -> &'static str {
        match self {
            AttitudeMode::Fixed => "fixed",
            AttitudeMode::Slope => "slope",
        }
    }
}

/// The body elevation and roll (degrees) of a vehicle at `(x_in, y_in)`
/// heading `heading_deg` on the bilinear surface of `terrain`; `None` off
/// the terrain or over a hole.
pub fn slope_attitude(terrain: &Terrain, x_in: f64, y_in: f64, heading_deg: f64) -> Option<(f64, f64)> {
    let (_, gx, gy) = terrain.altitude_bilinear_with_gradient(x_in, y_in)?;
    let (s, c) = heading_deg.to_radians().sin_cos();
    let ahead = gx * c + gy * s;
    let right = -gx * s + gy * c;
    let elevation = ahead.atan();
    let roll = -(right * elevation.cos()).atan();
    Some((elevation.to_degrees(), roll.to_degrees()))
}

/// The poses with their attitude set by `mode` (positions and headings
/// kept; [`AttitudeMode::Fixed`] returns them as they are). Names the
/// first frame with no terrain under it.
pub fn apply(mode: AttitudeMode, poses: &[Pose], terrain: &Terrain) -> Result<Vec<Pose>, NavigationError> {
    match mode {
        AttitudeMode::Fixed => Ok(poses.to_vec()),
        AttitudeMode::Slope => poses
            .iter()
            .enumerate()
            .map(|(k, p)| match slope_attitude(terrain, p.x_in, p.y_in, p.azimuth_deg) {
                Some((elevation_deg, roll_deg)) => Ok(Pose { elevation_deg, roll_deg, ..*p }),
                None => nav_bail!(
                    "`attitude` = \"slope\": no terrain under frame {k} at ({:.1}, {:.1}) in to take the slope of",
                    p.x_in,
                    p.y_in
                ),
            })
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use terrain_sim::generators::PlaneTerrain;
    use terrain_sim::BodyFrame;

    /// The body's down axis (the beam at theta7 = 90, theta8 = 180, straight down when level) and forward axis (180, 180).
    fn axes(pose: &Pose) -> ([f64; 3], [f64; 3]) {
        let body = BodyFrame::new(pose);
        let v = |t7: f64, t8: f64| {
            let d = body.beam(t7, t8).direction;
            [d.x, d.y, d.z]
        };
        (v(90.0, 180.0), v(180.0, 180.0))
    }

    #[test]
    fn on_a_tilted_plane_the_attitude_is_the_planes_slope() {
        let (sx, sy) = (0.1, -0.05);
        let plane = PlaneTerrain { slope_x: sx, slope_y: sy, ..Default::default() }.generate().unwrap();
        let (x0, x1, y0, y1) = plane.extent_in();
        let (x, y) = (0.5 * (x0 + x1) + 1.3, 0.5 * (y0 + y1) - 2.1);
        // Heading +x: pitched up by the x slope, rolled by the y slope.
        let (el, roll) = slope_attitude(&plane, x, y, 0.0).unwrap();
        assert!((el - sx.atan().to_degrees()).abs() < 1e-9, "{el}");
        assert!((roll - (-(sy * sx.atan().cos()).atan()).to_degrees()).abs() < 1e-9, "{roll}");
        // Heading +y: the y slope ahead (downhill: nose down), the x slope to the left.
        let (el, _) = slope_attitude(&plane, x, y, 90.0).unwrap();
        assert!((el - sy.atan().to_degrees()).abs() < 1e-9, "{el}");
        // A plane rising to the right only: level pitch, the roll its angle (left side down).
        let side = PlaneTerrain { slope_x: 0.0, slope_y: 0.2, ..Default::default() }.generate().unwrap();
        let (el, roll) = slope_attitude(&side, x, y, 0.0).unwrap();
        assert!(el.abs() < 1e-9 && (roll + 0.2f64.atan().to_degrees()).abs() < 1e-9, "{el} {roll}");
        // In every heading the body lies on the plane: down along its normal, forward in it and along the heading.
        let n = {
            let l = (sx * sx + sy * sy + 1.0f64).sqrt();
            [sx / l, sy / l, 1.0 / l]
        };
        for heading in [0.0f64, 30.0, 90.0, 135.0, -100.0, 250.0] {
            let (elevation_deg, roll_deg) = slope_attitude(&plane, x, y, heading).unwrap();
            let pose = Pose { azimuth_deg: heading, elevation_deg, roll_deg, ..Pose::level(x, y, -120.0) };
            let (down, fwd) = axes(&pose);
            for i in 0..3 {
                assert!((down[i] - n[i]).abs() < 1e-12, "heading {heading}: down {down:?}, normal {n:?}");
            }
            let dot = fwd[0] * n[0] + fwd[1] * n[1] + fwd[2] * n[2];
            assert!(dot.abs() < 1e-12, "heading {heading}: forward {fwd:?} leaves the plane");
            let (s, c) = heading.to_radians().sin_cos();
            assert!((-fwd[0] * s + fwd[1] * c).abs() < 1e-12, "heading {heading}: forward {fwd:?} off the heading");
            assert!(fwd[0] * c + fwd[1] * s > 0.0, "heading {heading}: forward {fwd:?} points back");
        }
    }

    #[test]
    fn fixed_keeps_the_poses_and_slope_names_a_frame_off_the_terrain() {
        let plane = PlaneTerrain::default().generate().unwrap();
        let (x0, _, y0, _) = plane.extent_in();
        let poses = [Pose::level(x0 + 10.0, y0 + 10.0, -120.0), Pose::level(x0 - 1000.0, y0, -120.0)];
        assert_eq!(apply(AttitudeMode::Fixed, &poses, &plane).unwrap(), poses.to_vec());
        let e = apply(AttitudeMode::Slope, &poses, &plane).unwrap_err().0;
        assert!(e.contains("frame 1"), "{e}");
        let sloped = apply(AttitudeMode::Slope, &poses[..1], &plane).unwrap();
        assert!(sloped[0].elevation_deg > 0.0 && sloped[0].roll_deg < 0.0, "{:?}", sloped[0]);
    }
}
