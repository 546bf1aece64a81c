//! Manoeuvres (a scenario's `[drive]` table): the path the driver follows on the road and the
//! speed it holds, for the bevy model, whose tyres steer.
//!
//! ```toml
//! [drive]
//! manoeuvre = "slalom"   # "straight", "slalom", "lane-change" or "circle"
//! speed_mps = 10.0       # held with throttle and brake (default: excitation.speed_mps)
//! start_m = 30.0         # where the manoeuvre starts, m from the vehicle's start
//! amplitude_m = 1.0      # slalom: the path's offset at each cone; lane change: the lane offset
//! spacing_m = 18.0       # slalom: cone to cone
//! length_m = 25.0        # lane change: each change's length; it holds the other lane as long
//! radius_m = 30.0        # circle: turning left
//! ```
//!
//! The driver ([`steering_rad`]) steers by the path's curvature and corrects its distance from
//! the path and its heading.

use std::f64::consts::PI;

/// A path in the road's frame (x along the route, y to the left, m), from the vehicle's start.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Manoeuvre {
    /// Straight ahead.
    Straight,
    /// Through cones `spacing_m` apart, the first one spacing after `start_m`, passing each
    /// `amplitude_m` to the side (left first).
    Slalom {
        /// Where it starts, m from the start.
        start_m: f64,
        /// The path's offset at each cone, m.
        amplitude_m: f64,
        /// Cone to cone, m.
        spacing_m: f64,
    },
    /// A double lane change: over `length_m` into the lane `amplitude_m` to the left, as long
    /// in it, and back over `length_m`, from `start_m`.
    LaneChange {
        /// Where it starts, m from the start.
        start_m: f64,
        /// The lane offset, m (left positive).
        amplitude_m: f64,
        /// Each change's length, m.
        length_m: f64,
    },
    /// A circle to the left of radius `radius_m`, entered at `start_m`.
    Circle {
        /// Where it starts, m from the start.
        start_m: f64,
        /// Radius, m.
        radius_m: f64,
    },
}

/// A manoeuvre and the speed held along it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Drive {
    /// The path.
    pub manoeuvre: Manoeuvre,
    /// The speed held, m/s.
    pub speed_mps: f64,
}

impl Manoeuvre {
    /// The names `manoeuvre` takes.
    pub const NAMES: [&'static str; 4] = ["straight", "slalom", "lane-change", "circle"];

    /// The path's lateral offset (m) at `s` m along it (for the circle: the point's y).
    fn offset_m(&self, s: f64) -> f64 {
        match *self {
            Manoeuvre::Straight => 0.0,
            Manoeuvre::Slalom { start_m, amplitude_m, spacing_m } => {
                // The first cone at one spacing; the swing grows over that spacing, smoothly
                // (no step in the path's curvature at the start).
                let u = ((s - start_m) / spacing_m).max(0.0);
                let grow = if u < 1.0 { u * u * (3.0 - 2.0 * u) } else { 1.0 };
                amplitude_m * grow * (PI * (u - 0.5)).sin()
            }
            Manoeuvre::LaneChange { start_m, amplitude_m, length_m } => {
                let ramp = |u: f64| 0.5 - 0.5 * (PI * u.clamp(0.0, 1.0)).cos();
                let u = (s - start_m) / length_m;
                amplitude_m * (ramp(u) - ramp(u - 2.0))
            }
            Manoeuvre::Circle { start_m, radius_m } => {
                let a = ((s - start_m) / radius_m).max(0.0);
                radius_m * (1.0 - a.cos())
            }
        }
    }

    /// The path's point (m, road frame) `s` m along it.
    pub fn point_m(&self, s: f64) -> [f64; 2] {
        match *self {
            Manoeuvre::Circle { start_m, radius_m } if s > start_m => {
                [start_m + radius_m * ((s - start_m) / radius_m).sin(), self.offset_m(s)]
            }
            _ => [s, self.offset_m(s)],
        }
    }

    /// How far along the path (m) the point nearest `p` (m, road frame) is, near `s_hint`.
    pub fn along_m(&self, p: [f64; 2]) -> f64 {
        match *self {
            Manoeuvre::Circle { start_m, radius_m } if p[0] > start_m || p[1] > 0.5 * radius_m => {
                let a = (p[0] - start_m).atan2(radius_m - p[1]).rem_euclid(2.0 * PI);
                start_m + radius_m * a
            }
            _ => p[0],
        }
    }

    /// The largest lateral offset of the path (m) and the farthest it goes along x (m), over
    /// `distance_m` of travel: what the terrain must hold.
    pub fn extent_m(&self, distance_m: f64) -> (f64, f64) {
        match *self {
            Manoeuvre::Circle { start_m, radius_m } => {
                let reach = if distance_m > start_m + 0.5 * PI * radius_m {
                    start_m + radius_m
                } else {
                    distance_m
                };
                (2.0 * radius_m, reach)
            }
            Manoeuvre::Straight => (0.0, distance_m),
            Manoeuvre::Slalom { amplitude_m, .. } | Manoeuvre::LaneChange { amplitude_m, .. } => {
                (amplitude_m.abs(), distance_m)
            }
        }
    }
}

/// The driver's steering angle (rad, left positive) for a vehicle of wheelbase `l_m` (m) whose
/// rear axle's centre is at `rear` (m, road frame), heading `heading_rad` (rad, from the road's x
/// towards its y), at `speed_mps` (m/s), to follow `path`: the path's curvature ahead
/// (feedforward, [`PREVIEW_S`] of travel ahead) and feedback on the rear axle's distance from
/// the path and its heading against the path's, placed so that on the kinematic bicycle model
/// the distance decays as a second-order system of [`DRIVER_HZ`] and damping ratio
/// [`DRIVER_DAMPING`] (Rajamani, *Vehicle Dynamics and Control*, 2nd ed., §3.2).
pub fn steering_rad(
    path: &Manoeuvre,
    rear: [f64; 2],
    heading_rad: f64,
    speed_mps: f64,
    l_m: f64,
) -> f64 {
    let s = path.along_m(rear);
    let p = path.point_m(s);
    let (tangent, _) = path.frame(s);
    let normal = [-tangent[1], tangent[0]];
    let e_y = (rear[0] - p[0]) * normal[0] + (rear[1] - p[1]) * normal[1];
    let e_psi = (heading_rad - tangent[1].atan2(tangent[0]) + PI).rem_euclid(2.0 * PI) - PI;
    let v = speed_mps.abs().max(1.0);
    let (_, kappa) = path.frame(s + PREVIEW_S * v);
    let w = 2.0 * PI * DRIVER_HZ;
    let k = kappa - w * w / (v * v) * e_y - 2.0 * DRIVER_DAMPING * w / v * e_psi;
    (l_m * k).atan()
}

/// How far ahead the driver reads the path's curvature, s of travel.
pub const PREVIEW_S: f64 = 0.25;
/// The driver's correction of its distance from the path: natural frequency, Hz.
pub const DRIVER_HZ: f64 = 0.3;
/// And damping ratio, -.
pub const DRIVER_DAMPING: f64 = 1.0;

impl Manoeuvre {
    /// The path's unit tangent and curvature (1/m, left positive) `s` m along it, by central
    /// differences over 0.5 m.
    fn frame(&self, s: f64) -> ([f64; 2], f64) {
        let h = 0.5;
        let (a, b, c) = (self.point_m(s - h), self.point_m(s), self.point_m(s + h));
        let d1 = [(c[0] - a[0]) / (2.0 * h), (c[1] - a[1]) / (2.0 * h)];
        let d2 = [(c[0] - 2.0 * b[0] + a[0]) / (h * h), (c[1] - 2.0 * b[1] + a[1]) / (h * h)];
        let n = d1[0].hypot(d1[1]).max(1e-12);
        ([d1[0] / n, d1[1] / n], (d1[0] * d2[1] - d1[1] * d2[0]) / (n * n * n))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The slalom passes each cone at its offset, alternately left and right; the lane change
    /// reaches its lane and comes back; the circle keeps its radius about its centre.
    #[test]
    fn the_paths_have_their_shape() {
        let s = Manoeuvre::Slalom { start_m: 10.0, amplitude_m: 1.0, spacing_m: 18.0 };
        for k in 0..5 {
            let y = s.point_m(10.0 + 18.0 + 18.0 * k as f64)[1];
            let want = if k % 2 == 0 { 1.0 } else { -1.0 };
            assert!((y - want).abs() < 1e-9, "cone {k}: {y}");
        }
        let l = Manoeuvre::LaneChange { start_m: 10.0, amplitude_m: 3.5, length_m: 20.0 };
        assert_eq!(l.point_m(5.0)[1], 0.0);
        assert!((l.point_m(40.0)[1] - 3.5).abs() < 1e-9);
        assert!(l.point_m(80.0)[1].abs() < 1e-9);
        let c = Manoeuvre::Circle { start_m: 5.0, radius_m: 30.0 };
        for s in [10.0, 40.0, 100.0, 200.0] {
            let [x, y] = c.point_m(s);
            let r = (x - 5.0).hypot(y - 30.0);
            assert!((r - 30.0).abs() < 1e-9, "{s}: {r}");
            assert!((c.along_m([x, y]) - s).abs() < 1e-6 || s > 5.0 + 2.0 * PI * 30.0, "{s}");
        }
    }

    /// On the path and along it, the driver steers by the path's curvature: the circle's
    /// Ackermann angle atan(L / R); off it, back towards it.
    #[test]
    fn the_driver_steers_a_circle_by_its_curvature_and_back_to_a_line() {
        let c = Manoeuvre::Circle { start_m: 0.0, radius_m: 30.0 };
        let a: f64 = 0.7;
        let rear = [30.0 * a.sin(), 30.0 * (1.0 - a.cos())];
        let delta = steering_rad(&c, rear, a, 5.0, 2.9);
        assert!((delta - (2.9f64 / 30.0).atan()).abs() < 1e-4, "{delta}");
        let straight = Manoeuvre::Straight;
        assert!(steering_rad(&straight, [3.0, 0.0], 0.0, 5.0, 2.9).abs() < 1e-12);
        assert!(steering_rad(&straight, [3.0, 0.5], 0.0, 5.0, 2.9) < 0.0, "left of the line");
        assert!(steering_rad(&straight, [3.0, 0.0], -0.1, 5.0, 2.9) > 0.0, "heading right");
    }
}
