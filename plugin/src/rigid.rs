//! The rigid-body pieces of a vehicle that every multibody path shares, whatever engine steps
//! the bodies: a body's point kinematics, the wrench the suspension and tyres put on a body, and
//! the tyre: where the ground is under the wheel (a ray, and the rule for heightfields a ray
//! slips through) and the radial spring-damper that cannot pull. The rapier Honker of the
//! command line and the bevy plugin both call these. Vectors are glam's, as bevy's and rapier's
//! are; world frame, metres, seconds.

pub use glam::{Quat, Vec3};

/// A body's pose, centre of mass and velocities at one instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BodyKin {
    /// Origin of the body's frame, m.
    pub translation: Vec3,
    /// Orientation of the body's frame.
    pub rotation: Quat,
    /// Centre of mass, m.
    pub com: Vec3,
    /// Velocity of the centre of mass, m/s.
    pub linear: Vec3,
    /// Angular velocity, rad/s.
    pub angular: Vec3,
}

impl BodyKin {
    /// A body-fixed point (body frame, m) in the world (m).
    #[inline]
    pub fn point(&self, local: Vec3) -> Vec3 {
        self.rotation * local + self.translation
    }

    /// The velocity (m/s) of a world point (m) fixed to the body.
    #[inline]
    pub fn velocity_at(&self, world: Vec3) -> Vec3 {
        self.linear + self.angular.cross(world - self.com)
    }

    /// A body-fixed point (body frame, m) in the world (m) and its velocity (m/s).
    #[inline]
    pub fn point_and_velocity(&self, local: Vec3) -> (Vec3, Vec3) {
        let w = self.point(local);
        (w, self.velocity_at(w))
    }
}

/// Force (N) and torque about the centre of mass (N m) on one body, summed over the forces the
/// suspension and tyres apply at their points.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Wrench {
    /// Sum of the forces, N.
    pub force: Vec3,
    /// Sum of their moments about the centre of mass, N m.
    pub torque: Vec3,
}

impl Wrench {
    /// Add `force` (N) acting at `point` (m) on a body whose centre of mass is at `com` (m).
    #[inline]
    pub fn add_at(&mut self, force: Vec3, point: Vec3, com: Vec3) {
        self.force += force;
        self.torque += (point - com).cross(force);
    }
}

/// A tyre: a radial spring and damper between the wheel centre and the ground along the
/// vehicle's down axis, which pushes and never pulls.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TyreSpring {
    /// Unloaded radius, m.
    pub radius_m: f32,
    /// Radial rate, N/m.
    pub rate_npm: f32,
    /// Radial damping, N s/m.
    pub damping_nspm: f32,
}

impl TyreSpring {
    /// The tyre's load (N, along `up`, never below zero) with the ground `distance_m` (m) below
    /// the wheel centre along `-up` and closing on it at `closing_mps` (m/s, the distance
    /// shrinking positive).
    #[inline]
    pub fn load_n(&self, distance_m: f32, closing_mps: f32) -> f32 {
        let deflection = self.radius_m - distance_m;
        (self.rate_npm * deflection + self.damping_nspm * closing_mps).max(0.0)
    }
}

/// The rate (m/s) at which the wheel centre's height over the ground, seen along `-up`, shrinks:
/// the centre's velocity against the ground's at the contact, along the ground's `normal`,
/// over the normal's part along `up` (0 where the ground stands on its edge).
#[inline]
pub fn closing_rate_mps(v_centre: Vec3, v_ground: Vec3, normal: Vec3, up: Vec3) -> f32 {
    let nu = normal.dot(up);
    if nu.abs() > 1e-3 {
        -(v_centre - v_ground).dot(normal) / nu
    } else {
        0.0
    }
}

/// A ground hit: what was hit, the distance travelled to it (m) and the ground's unit normal.
pub type GroundHit<H> = (H, f32, Vec3);

/// What a physics engine answers about the ground: a ray's and a small ball's first hit.
pub trait GroundCast {
    /// What was hit (a collider, a body), handed back with the contact.
    type Hit;
    /// The first hit of a ray from `origin` (m) along the unit `dir` within `max_toi` (m): what
    /// it hit, the distance to it (m) and the ground's unit normal there.
    fn ray(&self, origin: Vec3, dir: Vec3, max_toi: f32) -> Option<GroundHit<Self::Hit>>;
    /// The first hit of a ball of radius `r_m` (m) moved from `origin` along `dir` within
    /// `reach` (m): what it hit, the distance the ball's centre travelled (m) and the normal.
    fn ball(&self, origin: Vec3, dir: Vec3, r_m: f32, reach: f32) -> Option<GroundHit<Self::Hit>>;
}

/// How far above the wheel centre the ground is looked for from, m (a tyre sunk into the ground
/// by less than this still finds it).
pub const LOOK_FROM_ABOVE_M: f32 = 0.5;

/// The ball cast where rays find nothing, radius m.
const BALL_M: f32 = 1e-3;

/// The ground under a wheel centre `centre` (m), looked for along `-up` to `reach_m` (m) below
/// it: what was hit, its distance below the centre (m, negative above it) and its normal. A ray
/// straight down a heightfield's cell edge or diagonal can slip through an engine's traversal of
/// the field, the more so far from the field's centre, where its f32 coordinates no longer
/// resolve the ray's offsets (a 15 km field: half a millimetre at its ends): a miss is believed
/// only after two more rays a fraction of a millimetre aside and a ball of a millimetre, which
/// cannot slip through.
pub fn ground_under<G: GroundCast>(
    ground: &G,
    centre: Vec3,
    up: Vec3,
    reach_m: f32,
) -> Option<GroundHit<G::Hit>> {
    let side = up.any_orthonormal_vector();
    let fwd = up.cross(side);
    let start = centre + up * LOOK_FROM_ABOVE_M;
    let max_toi = LOOK_FROM_ABOVE_M + reach_m;
    for (a, b) in [(1e-4f32, 1e-4f32), (3.7e-4, 2.3e-4), (-2.9e-4, 4.1e-4)] {
        if let Some((hit, toi, n)) = ground.ray(start + fwd * a + side * b, -up, max_toi) {
            return Some((hit, toi - LOOK_FROM_ABOVE_M, n));
        }
    }
    let (hit, toi, n) = ground.ball(start, -up, BALL_M, max_toi)?;
    // The ball's centre stops a radius from the surface along its normal: the surface under it
    // lies a radius over the normal's part along `up` further down.
    let nu = n.dot(up).max(1e-3);
    Some((hit, toi + BALL_M / nu - LOOK_FROM_ABOVE_M, n))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A flat floor at height 0 with a gap of `gap` (m) wide at x = 0 that rays fall through and
    /// balls do not; normal up.
    struct Floor {
        gap: f32,
    }

    impl GroundCast for Floor {
        type Hit = &'static str;
        fn ray(&self, o: Vec3, d: Vec3, max_toi: f32) -> Option<(&'static str, f32, Vec3)> {
            let toi = o.z / -d.z;
            (o.x.abs() >= self.gap / 2.0 && toi <= max_toi).then_some(("ray", toi, Vec3::Z))
        }
        fn ball(
            &self,
            o: Vec3,
            d: Vec3,
            r: f32,
            max_toi: f32,
        ) -> Option<(&'static str, f32, Vec3)> {
            let toi = (o.z - r) / -d.z;
            (toi <= max_toi).then_some(("ball", toi, Vec3::Z))
        }
    }

    /// The ground a ray finds is its distance below the centre; where rays slip through, the
    /// ball finds the same surface; out of reach, nothing.
    #[test]
    fn the_ground_is_found_by_rays_or_else_by_the_ball_at_the_same_height() {
        let centre = Vec3::new(0.3, 0.0, 0.4);
        let (hit, d, _) = ground_under(&Floor { gap: 0.0 }, centre, Vec3::Z, 1.0).unwrap();
        assert_eq!(hit, "ray");
        assert!((d - 0.4).abs() < 1e-6, "{d}");
        let centre = Vec3::new(0.0, 0.0, 0.4);
        let (hit, d, _) = ground_under(&Floor { gap: 0.01 }, centre, Vec3::Z, 1.0).unwrap();
        assert_eq!(hit, "ball");
        assert!((d - 0.4).abs() < 1e-6, "{d}");
        assert!(ground_under(&Floor { gap: 0.0 }, Vec3::new(0.0, 0.0, 2.0), Vec3::Z, 1.0).is_none());
    }

    /// The tyre pushes as its rate times the deflection plus its damping times the closing rate,
    /// never pulls; the closing rate on a slope is the horizontal motion into it.
    #[test]
    fn the_tyre_pushes_and_never_pulls() {
        let t = TyreSpring { radius_m: 0.4, rate_npm: 200_000.0, damping_nspm: 100.0 };
        assert!((t.load_n(0.39, 0.0) - 2000.0).abs() < 1e-2);
        assert!((t.load_n(0.39, 1.0) - 2100.0).abs() < 1e-2);
        assert_eq!(t.load_n(0.41, 0.0), 0.0, "a tyre off the ground");
        assert_eq!(t.load_n(0.39, -100.0), 0.0, "a tyre leaving fast does not pull");
        // a 45 degree slope rising along x, the wheel moving along x at 1 m/s: closing at 1 m/s
        let n = Vec3::new(-1.0, 0.0, 1.0).normalize();
        let c = closing_rate_mps(Vec3::X, Vec3::ZERO, n, Vec3::Z);
        assert!((c - 1.0).abs() < 1e-6, "{c}");
        // falling onto a flat post rising at 0.5 m/s
        let c = closing_rate_mps(-Vec3::Z, 0.5 * Vec3::Z, Vec3::Z, Vec3::Z);
        assert!((c - 1.5).abs() < 1e-6, "{c}");
    }

    /// A point's velocity is the body's plus the spin's at the lever from the centre of mass;
    /// a force off the centre of mass adds its moment.
    #[test]
    fn point_kinematics_and_wrenches_follow_the_rigid_body() {
        let k = BodyKin {
            translation: Vec3::new(1.0, 0.0, 0.0),
            rotation: Quat::from_rotation_z(std::f32::consts::FRAC_PI_2),
            com: Vec3::new(1.0, 0.0, 0.0),
            linear: Vec3::new(0.0, 0.0, 2.0),
            angular: Vec3::new(1.0, 0.0, 0.0),
        };
        let (p, v) = k.point_and_velocity(Vec3::X);
        assert!((p - Vec3::new(1.0, 1.0, 0.0)).length() < 1e-6, "{p}");
        assert!((v - Vec3::new(0.0, 0.0, 3.0)).length() < 1e-6, "{v}");
        let mut w = Wrench::default();
        w.add_at(Vec3::new(0.0, 0.0, 10.0), Vec3::new(2.0, 0.0, 0.0), k.com);
        assert_eq!(w.force, Vec3::new(0.0, 0.0, 10.0));
        assert!((w.torque - Vec3::new(0.0, -10.0, 0.0)).length() < 1e-6, "{}", w.torque);
    }
}
