//! Paths over the terrain and the true poses of a walk along one.
//!
//! Every path is a polyline in the terrain's x-y plane (a closed loop is a
//! circle drawn with [`CIRCLE_SEGMENTS`] chords). A [`Walk`] moves along it
//! at a constant speed and samples a pose per frame at the scan rate: the
//! position on the path, the fixed altitude and attitude, and the heading
//! along the current segment (azimuth `atan2(dy, dx)`, positive toward +y).

use crate::nav_bail;
use crate::NavigationError;
use serde::{Deserialize, Serialize};
use std::path::Path;
use terrain_sim::Pose;

/// The ERIM scanner's frame rate, frames per second (the default scan rate).
pub const DEFAULT_SCAN_RATE_HZ: f64 = 2.0;

/// Chords of a closed loop.
pub const CIRCLE_SEGMENTS: usize = 720;

/// The most waypoints a path may have.
pub const MAX_WAYPOINTS: usize = 100_000;

/// A path over the terrain, inches.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Trajectory {
    /// A straight line from `start_in` with heading `heading_deg` (0 = +x, 90 = +y), `length_in` long.
    Line {
        /// Start `[x, y]`.
        start_in: [f64; 2],
        /// Heading, degrees from +x toward +y.
        heading_deg: f64,
        /// Length, inches.
        length_in: f64,
    },
    /// A closed loop: a circle about `center_in`, walked counter-clockwise
    /// (from +x toward +y) from the point at `start_deg`; a walk longer
    /// than the circumference goes round again.
    Circle {
        /// Centre `[x, y]`.
        center_in: [f64; 2],
        /// Radius, inches.
        radius_in: f64,
        /// Where the walk starts, degrees about the centre from +x toward +y.
        #[serde(default)]
        start_deg: f64,
    },
    /// A lawnmower: `legs` parallel legs of `leg_in` along `heading_deg`,
    /// `spacing_in` apart (each next leg to the left of the first's
    /// direction, at +90 degrees), joined by straight cross-overs.
    Lawnmower {
        /// Start of the first leg `[x, y]`.
        start_in: [f64; 2],
        /// Direction of the first leg, degrees from +x toward +y.
        #[serde(default)]
        heading_deg: f64,
        /// Length of a leg, inches.
        leg_in: f64,
        /// Distance between legs, inches.
        spacing_in: f64,
        /// Number of legs.
        legs: usize,
    },
    /// Waypoints joined by straight segments (read from a CSV with [`read_waypoints`]).
    Waypoints {
        /// The points `[x, y]`, at least two.
        points_in: Vec<[f64; 2]>,
    },
}

impl Trajectory {
    /// The path's vertices and whether it is closed (a closed path wraps around).
    pub fn vertices(&self) -> Result<(Vec<[f64; 2]>, bool), NavigationError> {
        let finite = |what: &str, v: &[f64]| -> Result<(), NavigationError> {
            if v.iter().all(|x| x.is_finite() && x.abs() <= terrain_sim::MAX_LENGTH_IN) {
                Ok(())
            } else {
                nav_bail!(
                    "trajectory `{what}` = {v:?}: must be finite and within +-{:e} in",
                    terrain_sim::MAX_LENGTH_IN
                )
            }
        };
        let positive = |what: &str, v: f64| -> Result<(), NavigationError> {
            finite(what, &[v])?;
            if v > 0.0 {
                Ok(())
            } else {
                nav_bail!("trajectory `{what}` = {v}: must be a positive number of inches")
            }
        };
        match self {
            Trajectory::Line { start_in, heading_deg, length_in } => {
                finite("start_in", start_in)?;
                finite("heading_deg", &[*heading_deg])?;
                positive("length_in", *length_in)?;
                let (s, c) = heading_deg.to_radians().sin_cos();
                Ok((vec![*start_in, [start_in[0] + length_in * c, start_in[1] + length_in * s]], false))
            }
            Trajectory::Circle { center_in, radius_in, start_deg } => {
                finite("center_in", center_in)?;
                positive("radius_in", *radius_in)?;
                finite("start_deg", &[*start_deg])?;
                let points = (0..=CIRCLE_SEGMENTS)
                    .map(|i| {
                        let a = start_deg.to_radians() + std::f64::consts::TAU * i as f64 / CIRCLE_SEGMENTS as f64;
                        [center_in[0] + radius_in * a.cos(), center_in[1] + radius_in * a.sin()]
                    })
                    .collect();
                Ok((points, true))
            }
            Trajectory::Lawnmower { start_in, heading_deg, leg_in, spacing_in, legs } => {
                finite("start_in", start_in)?;
                finite("heading_deg", &[*heading_deg])?;
                positive("leg_in", *leg_in)?;
                positive("spacing_in", *spacing_in)?;
                if *legs == 0 || *legs > 1000 {
                    nav_bail!("trajectory `legs` = {legs}: must be in 1..=1000");
                }
                let (s, c) = heading_deg.to_radians().sin_cos();
                let (along, across) = ([c, s], [-s, c]);
                let at = |a: f64, b: f64| {
                    [start_in[0] + a * along[0] + b * across[0], start_in[1] + a * along[1] + b * across[1]]
                };
                let mut points = Vec::with_capacity(2 * legs);
                for leg in 0..*legs {
                    let b = leg as f64 * spacing_in;
                    let (a0, a1) = if leg % 2 == 0 { (0.0, *leg_in) } else { (*leg_in, 0.0) };
                    points.push(at(a0, b));
                    points.push(at(a1, b));
                }
                Ok((points, false))
            }
            Trajectory::Waypoints { points_in } => {
                if points_in.len() < 2 || points_in.len() > MAX_WAYPOINTS {
                    nav_bail!("trajectory waypoints: {} points; need 2..={MAX_WAYPOINTS}", points_in.len());
                }
                for p in points_in {
                    finite("points_in", p)?;
                }
                if points_in.windows(2).all(|w| w[0] == w[1]) {
                    nav_bail!("trajectory waypoints: all points are the same; the path has no length");
                }
                Ok((points_in.clone(), false))
            }
        }
    }
}

/// One row of a waypoints CSV: `x_in,y_in`.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
struct WaypointRow {
    x_in: f64,
    y_in: f64,
}

/// The most bytes a waypoints CSV may have (64 bytes a point).
pub const MAX_WAYPOINTS_BYTES: u64 = 64 * MAX_WAYPOINTS as u64 + 4096;

/// Reads waypoints from a CSV with the header `x_in,y_in` (inches).
///
/// The file may be at most [`MAX_WAYPOINTS_BYTES`] (refused from its size,
/// or as soon as a pipe or device yields more), so `/dev/zero` is refused
/// at once instead of read without end.
pub fn read_waypoints(path: &Path) -> Result<Trajectory, NavigationError> {
    let bytes = terrain_sim::input::read_limited(path, MAX_WAYPOINTS_BYTES, "a waypoints CSV")
        .map_err(|e| NavigationError(format!("waypoints {}: {e}", path.display())))?;
    parse_waypoints(&bytes, path)
}

/// Parses the bytes of a waypoints CSV (as [`read_waypoints`] reads them;
/// `path` only names the source in errors).
pub fn parse_waypoints(bytes: &[u8], path: &Path) -> Result<Trajectory, NavigationError> {
    let mut reader = csv::Reader::from_reader(bytes);
    let headers = reader.headers().map_err(|e| NavigationError(format!("waypoints {}: {e}", path.display())))?.clone();
    if headers.iter().collect::<Vec<_>>() != ["x_in", "y_in"] {
        nav_bail!(
            "waypoints {}: header must be `x_in,y_in`, found `{}`",
            path.display(),
            headers.iter().collect::<Vec<_>>().join(",")
        );
    }
    let mut points_in = Vec::new();
    for (i, row) in reader.deserialize::<WaypointRow>().enumerate() {
        let row = row.map_err(|e| NavigationError(format!("waypoints {} line {}: {e}", path.display(), i + 2)))?;
        if points_in.len() == MAX_WAYPOINTS {
            nav_bail!("waypoints {}: more than {MAX_WAYPOINTS} points", path.display());
        }
        points_in.push([row.x_in, row.y_in]);
    }
    let t = Trajectory::Waypoints { points_in };
    t.vertices().map_err(|e| NavigationError(format!("waypoints {}: {e}", path.display())))?;
    Ok(t)
}

/// How the vehicle moves between and during frames.
///
/// In both modes a frame's beams are all taken from one pose (the motion
/// during a real ERIM frame, 6 in at 12 in/s and 2 Hz, is not modelled),
/// and the frames are at the same places on the path, `speed_in_s /
/// scan_rate_hz` apart. What differs is time: continuously, frame k is at
/// `k / scan_rate_hz`; stopping to scan (the thesis's way), the vehicle
/// walks to the next stop at `speed_in_s` (`1 / scan_rate_hz` seconds)
/// and stands `frame_time_s` while the frame is taken, so frame k is at
/// `k (1 / scan_rate_hz + frame_time_s)`. Standing, the INS error keeps
/// growing with time as the drift model says (bias times time, the random
/// walk's variance `q^2 t`, the heading drift), with no displacement for a
/// heading error to rotate.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum WalkMode {
    /// Walking without stopping, one frame every `1 / scan_rate_hz` seconds.
    #[default]
    Continuous,
    /// Stopping at each frame for `frame_time_s` seconds.
    StopAndScan {
        /// Time standing at each stop while its frame is taken, seconds.
        frame_time_s: f64,
    },
}

impl WalkMode {
    /// The name in files and reports.
    pub fn name(&self) -> &'static str {
        match self {
            WalkMode::Continuous => "continuous",
            WalkMode::StopAndScan { .. } => "stop-and-scan",
        }
    }

    /// Seconds standing per frame (0 when walking continuously).
    pub fn frame_time_s(&self) -> f64 {
        match self {
            WalkMode::Continuous => 0.0,
            WalkMode::StopAndScan { frame_time_s } => *frame_time_s,
        }
    }
}

/// The longest stop per frame, seconds (an hour).
pub const MAX_FRAME_TIME_S: f64 = 3600.0;

/// A walk: a path, a speed, a frame rate, a number of frames, whether the
/// vehicle stops to scan, and its fixed altitude and attitude.
#[derive(Debug, Clone, PartialEq)]
pub struct Walk {
    /// The path's vertices.
    vertices: Vec<[f64; 2]>,
    /// Cumulative arc length at each vertex.
    arc: Vec<f64>,
    closed: bool,
    /// Speed along the path, inches per second.
    pub speed_in_s: f64,
    /// Frames per second.
    pub rate_hz: f64,
    /// Number of frames (frame 0 at time 0 at the path's start).
    pub frames: usize,
    /// Altitude and attitude (`x_in`, `y_in` and `azimuth_deg` are ignored: they follow the path).
    pub attitude: Pose,
    /// Continuous or stop-and-scan ([`Walk::with_mode`]).
    pub mode: WalkMode,
}

impl Walk {
    /// Checks the walk: the speed and rate positive, the walk no longer than an open path.
    pub fn new(
        trajectory: &Trajectory,
        speed_in_s: f64,
        rate_hz: f64,
        frames: usize,
        attitude: Pose,
    ) -> Result<Walk, NavigationError> {
        let (vertices, closed) = trajectory.vertices()?;
        if !((0.0..=1e4).contains(&speed_in_s)) {
            nav_bail!("`speed_in_s` = {speed_in_s}: must be in 0..=10000 inches per second");
        }
        if !(rate_hz.is_finite() && rate_hz > 0.0 && rate_hz <= 1000.0) {
            nav_bail!("`scan_rate_hz` = {rate_hz}: must be in (0, 1000] frames per second");
        }
        if frames == 0 {
            nav_bail!("`frames` = 0: must be at least 1");
        }
        let mut arc = vec![0.0];
        for w in vertices.windows(2) {
            arc.push(arc.last().unwrap() + (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]));
        }
        let walk = Walk { vertices, arc, closed, speed_in_s, rate_hz, frames, attitude, mode: WalkMode::Continuous };
        let needed = walk.distance_in(frames - 1);
        if !closed && needed > walk.length_in() * (1.0 + 1e-12) {
            nav_bail!(
                "the walk covers {needed} in ({frames} frames at {speed_in_s} in/s and {rate_hz} Hz) but the path is only {} in long",
                walk.length_in()
            );
        }
        Ok(walk)
    }

    /// The path's length, inches.
    pub fn length_in(&self) -> f64 {
        *self.arc.last().expect("at least two vertices")
    }

    /// The same walk in another mode; checks a stop's time (finite, in 0..=[`MAX_FRAME_TIME_S`]).
    pub fn with_mode(mut self, mode: WalkMode) -> Result<Walk, NavigationError> {
        let t = mode.frame_time_s();
        if !(t.is_finite() && (0.0..=MAX_FRAME_TIME_S).contains(&t)) {
            nav_bail!("`frame_time_s` = {t}: must be in 0..={MAX_FRAME_TIME_S} seconds");
        }
        self.mode = mode;
        Ok(self)
    }

    /// The time of frame `k`, seconds: `k / rate` walking continuously,
    /// `k (1 / rate + frame_time_s)` stopping to scan ([`WalkMode`]).
    pub fn time_s(&self, k: usize) -> f64 {
        k as f64 * (1.0 / self.rate_hz + self.mode.frame_time_s())
    }

    /// Distance along the path at frame `k`, inches (the same in both modes).
    pub fn distance_in(&self, k: usize) -> f64 {
        self.speed_in_s * (k as f64 / self.rate_hz)
    }

    /// Position and heading (degrees) at arc length `s`.
    pub fn at(&self, s: f64) -> ([f64; 2], f64) {
        let len = self.length_in();
        let s = if self.closed && len > 0.0 { s.rem_euclid(len) } else { s.clamp(0.0, len) };
        // The segment holding s (the first of zero length skipped).
        let i = match self.arc.partition_point(|&a| a <= s) {
            0 => 0,
            n => (n - 1).min(self.vertices.len() - 2),
        };
        let mut j = i;
        while j + 1 < self.vertices.len() - 1 && self.arc[j + 1] - self.arc[j] <= 0.0 {
            j += 1;
        }
        let (a, b) = (self.vertices[j], self.vertices[j + 1]);
        let seg = self.arc[j + 1] - self.arc[j];
        let t = if seg > 0.0 { ((s - self.arc[j]) / seg).clamp(0.0, 1.0) } else { 0.0 };
        let p = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
        (p, (b[1] - a[1]).atan2(b[0] - a[0]).to_degrees())
    }

    /// The true pose of every frame: on the path, heading along it, at the fixed altitude and attitude.
    pub fn poses(&self) -> Vec<Pose> {
        (0..self.frames)
            .map(|k| {
                let (p, heading) = self.at(self.distance_in(k));
                Pose { x_in: p[0], y_in: p[1], azimuth_deg: heading, ..self.attitude }
            })
            .collect()
    }

    /// The path's vertices (for drawing it).
    pub fn vertices(&self) -> &[[f64; 2]] {
        &self.vertices
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn walk(t: &Trajectory, speed: f64, frames: usize) -> Walk {
        Walk::new(t, speed, 2.0, frames, Pose::level(0.0, 0.0, -120.0)).unwrap()
    }

    #[test]
    fn a_line_is_walked_at_the_speed_with_its_heading() {
        let t = Trajectory::Line { start_in: [10.0, -20.0], heading_deg: 90.0, length_in: 100.0 };
        let poses = walk(&t, 12.0, 9).poses();
        assert_eq!(poses.len(), 9);
        let last = poses[8];
        assert!((last.x_in - 10.0).abs() < 1e-9 && (last.y_in - 28.0).abs() < 1e-9, "{last:?}");
        assert!((last.azimuth_deg - 90.0).abs() < 1e-9);
        assert_eq!(last.z_in, -120.0);
    }

    #[test]
    fn stopping_to_scan_keeps_the_stops_and_adds_the_standing_time() {
        let t = Trajectory::Line { start_in: [0.0, 0.0], heading_deg: 0.0, length_in: 100.0 };
        let go = walk(&t, 12.0, 9);
        let stop = go.clone().with_mode(WalkMode::StopAndScan { frame_time_s: 1.5 }).unwrap();
        assert_eq!(go.poses(), stop.poses(), "the same places");
        for k in [0usize, 1, 8] {
            assert_eq!(go.time_s(k), k as f64 * 0.5);
            assert_eq!(stop.time_s(k), k as f64 * (0.5 + 1.5));
            assert_eq!(go.distance_in(k), stop.distance_in(k));
        }
        // Standing, the INS bias keeps adding: the INS-only error at the last frame is b t_k.
        let model = crate::InsModel { velocity_bias_in_s: [0.3, 0.0], ..Default::default() };
        let xy: Vec<[f64; 2]> = stop.poses().iter().map(|p| [p.x_in, p.y_in]).collect();
        let times: Vec<f64> = (0..9).map(|k| stop.time_s(k)).collect();
        let p = model.dead_reckon(&xy, &times, 1).positions();
        assert!((p[8][0] - xy[8][0] - 0.3 * 16.0).abs() < 1e-9, "{:?}", p[8]);
        for bad in [-1.0, f64::NAN, 1e9] {
            let e = go.clone().with_mode(WalkMode::StopAndScan { frame_time_s: bad }).unwrap_err();
            assert!(e.0.contains("frame_time_s"), "{e}");
        }
    }

    #[test]
    fn a_walk_longer_than_an_open_path_is_refused_and_a_loop_wraps() {
        let t = Trajectory::Line { start_in: [0.0, 0.0], heading_deg: 0.0, length_in: 10.0 };
        let e = Walk::new(&t, 12.0, 2.0, 3, Pose::level(0.0, 0.0, -120.0)).unwrap_err();
        assert!(e.0.contains("only 10 in long"), "{e}");
        let c = Trajectory::Circle { center_in: [0.0, 0.0], radius_in: 100.0, start_deg: 0.0 };
        let w = walk(&c, 10.0, 3);
        let around = w.length_in();
        let (p0, _) = w.at(0.0);
        let (p1, h1) = w.at(around + 1e-6);
        assert!((p0[0] - p1[0]).abs() < 1e-3 && (p0[1] - p1[1]).abs() < 1e-3);
        assert!((h1 - 90.0).abs() < 1.0, "counter-clockwise from +x heads toward +y: {h1}");
    }

    #[test]
    fn a_lawnmower_turns_at_the_end_of_each_leg() {
        let t =
            Trajectory::Lawnmower { start_in: [0.0, 0.0], heading_deg: 0.0, leg_in: 100.0, spacing_in: 20.0, legs: 3 };
        let w = walk(&t, 10.0, 1);
        assert_eq!(w.length_in(), 340.0);
        assert_eq!(w.at(110.0), ([100.0, 10.0], 90.0));
        let (p, h) = w.at(170.0);
        assert_eq!((p, h), ([50.0, 20.0], 180.0));
    }

    #[test]
    fn waypoints_are_read_from_a_csv_with_one_line_errors() {
        let dir = std::env::temp_dir().join(format!("navigation-waypoints-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let good = dir.join("good.csv");
        std::fs::write(&good, "x_in,y_in\n0,0\n30,40\n").unwrap();
        let t = read_waypoints(&good).unwrap();
        assert_eq!(walk(&t, 1.0, 1).length_in(), 50.0);
        let bad = dir.join("bad.csv");
        std::fs::write(&bad, "x_in,y_in\n0,0\n30,oops\n").unwrap();
        let e = read_waypoints(&bad).unwrap_err().0;
        assert!(e.contains("bad.csv line 3"), "{e}");
        std::fs::write(&bad, "x,y\n0,0\n1,1\n").unwrap();
        assert!(read_waypoints(&bad).unwrap_err().0.contains("header must be `x_in,y_in`"));
        let e = read_waypoints(Path::new("/dev/zero")).unwrap_err().0;
        assert!(e.contains("/dev/zero") && e.contains("the limit for a waypoints CSV"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
