//! Scanner geometry: the vehicle pose and the nine-link Denavit-Hartenberg
//! chain of the thesis's Table 2 (SPEC section 3).
//!
//! [`dh_chain`] multiplies the nine link matrices with nalgebra; [`BodyFrame`]
//! is the closed form of the listing's `computematrix()` with exact pi,
//! factored so that a beam is a straight ray `origin + d9 * direction`.

use nalgebra::{Matrix3, Matrix4, Vector3};
use serde::{Deserialize, Serialize};

/// The listing's distance between the scanner mirrors, `a7 = -5` in.
pub const A7_IN: f64 = -5.0;

/// The largest magnitude a length given as input may have (a position, an
/// offset, a sigma, an altitude), inches: 10^7 in (about 250 km), far
/// beyond any map, and small enough that squares and sums of lengths stay
/// finite and exact to well below an inch.
pub const MAX_LENGTH_IN: f64 = 1e7;

/// The largest magnitude an attitude angle given as input may have, degrees.
pub const MAX_ANGLE_DEG: f64 = 3600.0;

/// Vehicle pose: INS position (inches, z down) and body attitude (degrees).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Forward position, inches (d2 of the chain).
    pub x_in: f64,
    /// Rightward position, inches (d3).
    pub y_in: f64,
    /// Downward position, inches (d1); the scanner is at altitude `-z_in`.
    pub z_in: f64,
    /// Body azimuth theta4, degrees; positive turns the footprint toward +y.
    pub azimuth_deg: f64,
    /// Body elevation theta5, degrees; positive tilts the footprint up.
    pub elevation_deg: f64,
    /// Body roll theta6, degrees; positive shifts the footprint toward -y.
    pub roll_deg: f64,
}

impl Pose {
    /// A level pose at a position.
    pub fn level(x_in: f64, y_in: f64, z_in: f64) -> Self {
        Pose { x_in, y_in, z_in, azimuth_deg: 0.0, elevation_deg: 0.0, roll_deg: 0.0 }
    }

    /// The thesis reference pose of SPEC section 11: (150, -303.125, -120), level.
    pub fn reference() -> Self {
        Pose::level(150.0, -303.125, -120.0)
    }

    /// [`Pose::reference`] as `--pose` writes it.
    pub const REFERENCE_TEXT: &'static str = "150,-303.125,-120";

    /// The same attitude at another horizontal position.
    pub fn with_xy(&self, x_in: f64, y_in: f64) -> Self {
        Pose { x_in, y_in, ..*self }
    }

    /// Position as a vector.
    pub fn position(&self) -> Vector3<f64> {
        Vector3::new(self.x_in, self.y_in, self.z_in)
    }

    /// Parses `X,Y,Z[,AZ,EL,ROLL]`; every field must be a finite number.
    pub fn parse(text: &str) -> Result<Self, String> {
        let parts: Vec<&str> = text.split(',').map(str::trim).collect();
        if parts.len() != 3 && parts.len() != 6 {
            return Err(format!(
                "pose `{text}` must be X,Y,Z or X,Y,Z,AZ,EL,ROLL (inches, degrees); got {} fields",
                parts.len()
            ));
        }
        let names = ["X", "Y", "Z", "AZ", "EL", "ROLL"];
        let mut v = [0.0; 6];
        for (i, p) in parts.iter().enumerate() {
            let x: f64 = p.parse().map_err(|_| format!("pose `{text}`: {} = `{p}` is not a number", names[i]))?;
            if !x.is_finite() {
                return Err(format!("pose `{text}`: {} = `{p}` must be finite", names[i]));
            }
            let (limit, unit) = if i < 3 { (MAX_LENGTH_IN, "inches") } else { (MAX_ANGLE_DEG, "degrees") };
            if x.abs() > limit {
                return Err(format!("pose `{text}`: {} = `{p}` must be within +-{limit} {unit}", names[i]));
            }
            v[i] = x;
        }
        Ok(Pose { x_in: v[0], y_in: v[1], z_in: v[2], azimuth_deg: v[3], elevation_deg: v[4], roll_deg: v[5] })
    }
}

/// One Denavit-Hartenberg link matrix `Rot_z(theta) Trans_z(d) Trans_x(a) Rot_x(alpha)`.
pub fn dh_link(theta_deg: f64, d: f64, alpha_deg: f64, a: f64) -> Matrix4<f64> {
    let (st, ct) = theta_deg.to_radians().sin_cos();
    let (sa, ca) = alpha_deg.to_radians().sin_cos();
    Matrix4::new(
        ct,
        -st * ca,
        st * sa,
        a * ct, //
        st,
        ct * ca,
        -ct * sa,
        a * st, //
        0.0,
        sa,
        ca,
        d, //
        0.0,
        0.0,
        0.0,
        1.0,
    )
}

/// The product of the nine link matrices of Eq. (3.1) with Table 2's links
/// (a6 = 0, a7 = -5 in). Its last column is the beam tip in world coordinates.
pub fn dh_chain(pose: &Pose, theta7_deg: f64, theta8_deg: f64, d9_in: f64) -> Matrix4<f64> {
    let links = [
        dh_link(90.0, pose.z_in, 90.0, 0.0),
        dh_link(90.0, pose.x_in, 90.0, 0.0),
        dh_link(90.0, pose.y_in, 90.0, 0.0),
        dh_link(pose.azimuth_deg + 180.0, 0.0, 90.0, 0.0),
        dh_link(pose.elevation_deg - 90.0, 0.0, 90.0, 0.0),
        dh_link(pose.roll_deg + 180.0, 0.0, 90.0, 0.0),
        dh_link(theta7_deg - 90.0, 0.0, -90.0, A7_IN),
        dh_link(theta8_deg - 90.0, 0.0, 90.0, 0.0),
        dh_link(0.0, d9_in, 0.0, 0.0),
    ];
    links.iter().fold(Matrix4::identity(), |acc, l| acc * l)
}

/// A beam as a ray: `tip(d9) = origin + d9 * direction`, `direction` a unit vector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray {
    /// The tip at zero range (the mirror offset applied), world inches.
    pub origin: Vector3<f64>,
    /// Unit direction of growing range.
    pub direction: Vector3<f64>,
}

impl Ray {
    /// The tip at range `d9_in`.
    #[inline]
    pub fn at(&self, d9_in: f64) -> Vector3<f64> {
        self.origin + self.direction * d9_in
    }

    /// The same ray moved horizontally.
    #[inline]
    pub fn shifted(&self, dx_in: f64, dy_in: f64) -> Ray {
        Ray { origin: self.origin + Vector3::new(dx_in, dy_in, 0.0), direction: self.direction }
    }
}

/// The body rotation of a pose (the 3 x 3 block of `computematrix()`),
/// evaluated once per attitude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyFrame {
    rotation: Matrix3<f64>,
}

impl BodyFrame {
    /// The rotation for a pose's attitude (position ignored).
    pub fn new(pose: &Pose) -> Self {
        let (s4, c4) = (pose.azimuth_deg + 180.0).to_radians().sin_cos();
        let (s5, c5) = (pose.elevation_deg - 90.0).to_radians().sin_cos();
        let (s6, c6) = (pose.roll_deg + 180.0).to_radians().sin_cos();
        let rotation = Matrix3::new(
            c4 * c5 * c6 + s4 * s6,
            c4 * s5,
            c4 * c5 * s6 - s4 * c6, //
            s4 * c5 * c6 - c4 * s6,
            s4 * s5,
            s4 * c5 * s6 + c4 * c6, //
            s5 * c6,
            -c5,
            s5 * s6,
        );
        BodyFrame { rotation }
    }

    /// The beam for scanner elevation theta7 and azimuth theta8 (degrees),
    /// relative to the vehicle position: `tip = position + origin + d9 direction`.
    pub fn beam(&self, theta7_deg: f64, theta8_deg: f64) -> Ray {
        let (s7, c7) = (theta7_deg - 90.0).to_radians().sin_cos();
        let (s8, c8) = (theta8_deg - 90.0).to_radians().sin_cos();
        Ray {
            origin: self.rotation * Vector3::new(A7_IN * c7, A7_IN * s7, 0.0),
            direction: self.rotation * Vector3::new(c7 * s8, s7 * s8, c8),
        }
    }

    /// The beam in world coordinates for a pose.
    pub fn world_beam(&self, pose: &Pose, theta7_deg: f64, theta8_deg: f64) -> Ray {
        let r = self.beam(theta7_deg, theta8_deg);
        Ray { origin: r.origin + pose.position(), direction: r.direction }
    }
}

/// The closed form of SPEC section 3: the beam tip for a pose, angles and range.
pub fn tip_closed_form(pose: &Pose, theta7_deg: f64, theta8_deg: f64, d9_in: f64) -> Vector3<f64> {
    BodyFrame::new(pose).world_beam(pose, theta7_deg, theta8_deg).at(d9_in)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn level_scan_looks_forward_and_down() {
        let p = Pose::level(0.0, 0.0, -120.0);
        let r = BodyFrame::new(&p).world_beam(&p, -30.0, 0.0);
        assert!(r.direction.x > 0.0 && r.direction.z > 0.0 && r.direction.y.abs() < 1e-12);
        assert!((r.direction.z / r.direction.x - 30f64.to_radians().tan()).abs() < 1e-12);
        let r = BodyFrame::new(&p).world_beam(&p, -30.0, 10.0);
        assert!(r.direction.y > 0.0, "theta8 > 0 turns toward +y");
    }

    #[test]
    fn body_angles_move_the_footprint_as_spec_says() {
        let tip = |p: Pose| tip_closed_form(&p, -30.0, 0.0, 100.0);
        let level = tip(Pose::level(0.0, 0.0, -120.0));
        let az = tip(Pose { azimuth_deg: 10.0, ..Pose::level(0.0, 0.0, -120.0) });
        let el = tip(Pose { elevation_deg: 10.0, ..Pose::level(0.0, 0.0, -120.0) });
        let roll = tip(Pose { roll_deg: 10.0, ..Pose::level(0.0, 0.0, -120.0) });
        assert!(az.y > level.y, "azimuth > 0 toward +y");
        assert!(el.z < level.z, "elevation > 0 tilts up");
        assert!(roll.y < level.y, "roll > 0 toward -y");
    }

    #[test]
    fn the_reference_pose_text_is_the_reference_pose() {
        assert_eq!(Pose::parse(Pose::REFERENCE_TEXT).unwrap(), Pose::reference());
    }

    #[test]
    fn pose_parse_rejects_bad_input() {
        assert_eq!(Pose::parse("150,-303.125,-120").unwrap(), Pose::reference());
        assert!(Pose::parse("1,2").unwrap_err().contains("X,Y,Z"));
        assert!(Pose::parse("1,2,NaN").unwrap_err().contains("finite"));
        assert!(Pose::parse("1,b,3").unwrap_err().contains("Y = `b`"));
    }

    proptest! {
        #[test]
        fn dh_chain_matches_closed_form(
            x in -500.0f64..500.0, y in -500.0f64..500.0, z in -300.0f64..0.0,
            az in -180.0f64..180.0, el in -30.0f64..30.0, roll in -30.0f64..30.0,
            th7 in -90.0f64..0.0, th8 in -45.0f64..45.0, d9 in 0.0f64..400.0,
        ) {
            let pose = Pose { x_in: x, y_in: y, z_in: z, azimuth_deg: az, elevation_deg: el, roll_deg: roll };
            let m = dh_chain(&pose, th7, th8, d9);
            let closed = tip_closed_form(&pose, th7, th8, d9);
            for i in 0..3 {
                prop_assert!((m[(i, 3)] - closed[i]).abs() < 1e-9, "axis {} chain {} closed {}", i, m[(i, 3)], closed[i]);
            }
            prop_assert!((tip_closed_form(&pose, th7, th8, 0.0) - tip_closed_form(&pose, th7, th8, 1.0)).norm() - 1.0 < 1e-12);
        }
    }
}
