//! The tyre in the ground plane: longitudinal and lateral forces from slip, for vehicles that
//! drive.
//!
//! **Steady state: the brush model.** A tyre whose tread elements stick to the ground over the
//! front of the contact patch and slide over its rear, with a parabolic pressure (Pacejka, *Tyre
//! and Vehicle Dynamics*, 3rd ed., 2012, §3.2). Its force grows with slip as
//!
//! ```text
//! F = mu Fz (3 psi - 3 psi^2 + psi^3)   for psi < 1,    F = mu Fz   beyond (all sliding)
//! psi = |(C_kappa kappa, C_alpha tan(alpha))| / (3 mu Fz)
//! ```
//!
//! so its slope at zero slip is the slip stiffness `C_kappa` (N per unit slip) and the cornering
//! stiffness `C_alpha` (N/rad), and it levels out at the friction limit `mu Fz`. Under combined
//! slip the force points along the stiffness-weighted slip vector `(C_kappa kappa, C_alpha
//! tan(alpha))`, and the two components share one friction circle of radius `mu Fz`.
//!
//! **Transient: the relaxation length.** The contact patch deflects before it slides. The slips
//! the brush curve reads are the patch's deflection over the relaxation length `sigma`
//! (Pacejka §7.2, the single-contact-point model):
//!
//! ```text
//! d(u)/dt = -v_slip - |V_x| u / sigma,     slip = u / sigma
//! ```
//!
//! where `v_slip` is the velocity of the tyre's contact point against the ground (forward `V_x -
//! omega r`, sideways `V_y`) and `V_x` the wheel centre's forward speed. In steady rolling this
//! is the practical slip, `kappa = (omega r - V_x) / |V_x|` and `tan(alpha) = -V_y / |V_x|` (the
//! force opposes the sliding); at rest the deflection is a spring of `C / sigma` N/m, so a
//! braked vehicle stands on a slope instead of creeping down it. A deflection beyond the one the
//! friction limit allows is not kept: the patch slides. Below `LOW_SPEED_MPS` a damping that
//! fades with speed keeps that spring from ringing (Pacejka §8.6).
//!
//! **Rolling resistance** is a torque on the wheel, `f_r Fz r` against its spin.

use std::f32::consts::PI;

use glam::Vec2;

/// Below this forward speed (m/s) the contact patch's deflection is damped (see the module).
pub const LOW_SPEED_MPS: f32 = 2.0;

/// A tyre's grip on the ground.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "bevy", derive(bevy::reflect::Reflect))]
pub struct TyreGrip {
    /// Longitudinal slip stiffness `C_kappa`, N per unit slip.
    pub slip_stiffness_n: f32,
    /// Cornering stiffness `C_alpha`, N/rad.
    pub cornering_stiffness_nprad: f32,
    /// Friction coefficient on a ground that gives none of its own, -.
    pub mu: f32,
    /// Relaxation length `sigma`, m.
    pub relaxation_length_m: f32,
    /// Rolling resistance coefficient `f_r`, -.
    pub rolling_resistance: f32,
}

impl Default for TyreGrip {
    /// A light-truck tyre on dry ground: 100 kN per unit slip, 70 kN/rad, mu 0.9, 0.4 m,
    /// rolling resistance 0.015.
    fn default() -> Self {
        Self {
            slip_stiffness_n: 100_000.0,
            cornering_stiffness_nprad: 70_000.0,
            mu: 0.9,
            relaxation_length_m: 0.4,
            rolling_resistance: 0.015,
        }
    }
}

/// Where the contact patch is: its deflection, forward and sideways in the tyre's frame, m.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "bevy", derive(bevy::reflect::Reflect))]
pub struct ContactPatch {
    /// Deflection over the relaxation length: the slips the brush curve reads (`kappa`,
    /// `tan alpha`), -.
    pub slip: Vec2,
}

impl TyreGrip {
    /// Check the grip's numbers: every one finite, the stiffnesses, `mu` and `sigma` positive
    /// (`mu` at most 3, `sigma` at most 5 m), `f_r` in [0, 0.5].
    pub fn check(&self) -> Result<(), String> {
        let all = [
            ("slip_stiffness_n", self.slip_stiffness_n, 1e9),
            ("cornering_stiffness_nprad", self.cornering_stiffness_nprad, 1e9),
            ("mu", self.mu, 3.0),
            ("relaxation_length_m", self.relaxation_length_m, 5.0),
        ];
        for (name, v, max) in all {
            if !(v.is_finite() && v > 0.0 && v <= max) {
                return Err(format!("`{name}` must be positive and at most {max}, found {v}"));
            }
        }
        let fr = self.rolling_resistance;
        if !(fr.is_finite() && (0.0..=0.5).contains(&fr)) {
            return Err(format!("`rolling_resistance` must be in [0, 0.5], found {fr}"));
        }
        Ok(())
    }

    /// The steady-state force (N, forward and left in the tyre's frame) at load `fz` (N), slips
    /// `slip` (`kappa`, `tan alpha`; positive pushes forward and left) and friction `mu`.
    pub fn force_n(&self, fz: f32, slip: Vec2, mu: f32) -> Vec2 {
        let limit = mu * fz;
        if limit <= 0.0 {
            return Vec2::ZERO;
        }
        let weighted =
            Vec2::new(self.slip_stiffness_n * slip.x, self.cornering_stiffness_nprad * slip.y);
        let n = weighted.length();
        if n == 0.0 {
            return Vec2::ZERO;
        }
        let psi = n / (3.0 * limit);
        let f = if psi < 1.0 { limit * psi * (3.0 - 3.0 * psi + psi * psi) } else { limit };
        weighted * (f / n)
    }

    /// Advance the contact patch over `dt_s` (s) and return the force on the wheel (N, forward
    /// and left in the tyre's frame): load `fz` (N), friction `mu`, the wheel centre's forward
    /// speed over the ground `vx` (m/s) and the contact point's sliding velocity `v_slip` (m/s,
    /// forward `vx - omega r`, left the centre's sideways speed).
    pub fn step(
        &self,
        patch: &mut ContactPatch,
        fz: f32,
        mu: f32,
        vx: f32,
        v_slip: Vec2,
        dt_s: f32,
    ) -> Vec2 {
        if fz <= 0.0 || mu <= 0.0 {
            // Off the ground the patch relaxes at once.
            *patch = ContactPatch::default();
            return Vec2::ZERO;
        }
        let sigma = self.relaxation_length_m;
        // Implicit in the relaxation term: stable at any step and speed.
        let slip = (patch.slip - v_slip * (dt_s / sigma)) / (1.0 + dt_s * vx.abs() / sigma);
        // The deflection the friction limit allows (psi = 1), no more: the patch slides.
        let limit = 3.0 * mu * fz;
        let weighted =
            Vec2::new(self.slip_stiffness_n * slip.x, self.cornering_stiffness_nprad * slip.y);
        let n = weighted.length();
        patch.slip = if n > limit { slip * (limit / n) } else { slip };
        let mut f = self.force_n(fz, patch.slip, mu);
        let fade = (1.0 - vx.abs() / LOW_SPEED_MPS).max(0.0);
        if fade > 0.0 {
            // About critical for the patch spring on a wheel's share of a vehicle
            // (C / sigma N/m against the load's mass Fz / g).
            let mass = fz / crate::metrics::G_MPS2 as f32;
            let c = Vec2::new(
                2.0 * (self.slip_stiffness_n / sigma * mass).sqrt(),
                2.0 * (self.cornering_stiffness_nprad / sigma * mass).sqrt(),
            );
            f -= c * v_slip * fade;
            let m = f.length();
            if m > mu * fz {
                f *= mu * fz / m;
            }
        }
        f
    }

    /// The rolling resistance torque on a wheel (N m, against its spin): `f_r Fz r`, faded in
    /// over the first 0.1 m/s of rolling speed `omega_r_mps` so that a wheel at rest is not
    /// pushed back and forth.
    pub fn rolling_torque_nm(&self, fz: f32, radius_m: f32, omega_r_mps: f32) -> f32 {
        -self.rolling_resistance * fz.max(0.0) * radius_m * (omega_r_mps / 0.1).clamp(-1.0, 1.0)
    }
}

/// How a vehicle drives, brakes and steers (the URDF's `<honker:drive>`).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "bevy", derive(bevy::reflect::Reflect))]
pub struct Drivetrain {
    /// The driven wheels, FL FR RL RR: each gets an equal share of the drive torque, as open
    /// differentials give it.
    pub driven: [bool; 4],
    /// The steered wheels (the front ones turn by Ackermann's geometry).
    pub steered: [bool; 4],
    /// Drive torque at full throttle, all driven wheels together, N m.
    pub drive_torque_nm: f32,
    /// Brake torque at full brake, all wheels together, N m.
    pub brake_torque_nm: f32,
    /// The front wheels' share of the brake torque, -.
    pub brake_front_share: f32,
    /// The largest steering angle (the bicycle model's road-wheel angle), rad.
    pub max_steer_rad: f32,
}

impl Default for Drivetrain {
    /// No drive, no brakes, no steering.
    fn default() -> Self {
        Self {
            driven: [false; 4],
            steered: [false; 4],
            drive_torque_nm: 0.0,
            brake_torque_nm: 0.0,
            brake_front_share: 0.6,
            max_steer_rad: 0.0,
        }
    }
}

impl Drivetrain {
    /// Check the numbers: torques in [0, 1e6] N m, the share in [0, 1], the angle in [0, 1.2] rad.
    pub fn check(&self) -> Result<(), String> {
        for (name, v, max) in [
            ("drive_torque_nm", self.drive_torque_nm, 1e6),
            ("brake_torque_nm", self.brake_torque_nm, 1e6),
            ("brake_front_share", self.brake_front_share, 1.0),
            ("max_steer_rad", self.max_steer_rad, 1.2),
        ] {
            if !(v.is_finite() && (0.0..=max).contains(&v)) {
                return Err(format!("`{name}` must be in [0, {max}], found {v}"));
            }
        }
        Ok(())
    }

    /// Per wheel, FL FR RL RR: the drive torque (N m) at `throttle` (0..1, negative reverses)
    /// and the brake torque (N m) at `brake` (0..1).
    pub fn torques_nm(&self, throttle: f32, brake: f32) -> [(f32, f32); 4] {
        let n = self.driven.iter().filter(|d| **d).count().max(1) as f32;
        let drive = self.drive_torque_nm * throttle.clamp(-1.0, 1.0) / n;
        let b = self.brake_torque_nm * brake.clamp(0.0, 1.0);
        let share = [self.brake_front_share, 1.0 - self.brake_front_share];
        std::array::from_fn(|i| (if self.driven[i] { drive } else { 0.0 }, 0.5 * b * share[i / 2]))
    }
}

/// Road-wheel angles (rad, left positive) of the left and right front wheels for a bicycle
/// model's steering angle `delta` (rad) on a vehicle of wheelbase `l_m` and track `t_m` (m),
/// by Ackermann's geometry: both wheels turn about the rear axle's line.
pub fn ackermann_rad(delta: f32, l_m: f32, t_m: f32) -> [f32; 2] {
    if delta.abs() < 1e-6 {
        return [delta, delta];
    }
    let r = l_m / delta.tan(); // turn radius at the rear axle's centre, signed (left positive)
    let half = 0.5 * t_m;
    let wrap = |a: f32| {
        if a > PI / 2.0 {
            a - PI
        } else if a < -PI / 2.0 {
            a + PI
        } else {
            a
        }
    };
    [wrap((l_m / (r - half)).atan()), wrap((l_m / (r + half)).atan())]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The brush curve's slope at zero slip is the stiffness it was given, and it levels out at
    /// mu Fz (Pacejka 2012, eq. 3.14 and its sliding limit).
    #[test]
    fn the_brush_curve_starts_at_its_stiffness_and_ends_at_the_friction_limit() {
        let g = TyreGrip::default();
        let fz = 8000.0;
        let small = 1e-5;
        let fx = g.force_n(fz, Vec2::new(small, 0.0), 0.9).x;
        let fy = g.force_n(fz, Vec2::new(0.0, small), 0.9).y;
        assert!((fx / small / g.slip_stiffness_n - 1.0).abs() < 1e-3, "C_kappa {}", fx / small);
        assert!(
            (fy / small / g.cornering_stiffness_nprad - 1.0).abs() < 1e-3,
            "C_alpha {}",
            fy / small
        );
        // Sliding starts at psi = 1: kappa = 3 mu Fz / C_kappa.
        let full = 3.0 * 0.9 * fz / g.slip_stiffness_n;
        for k in [full, 2.0 * full, 1.0] {
            let f = g.force_n(fz, Vec2::new(k, 0.0), 0.9).x;
            assert!((f - 0.9 * fz).abs() < 1e-2, "kappa {k}: {f} N against mu Fz {}", 0.9 * fz);
        }
        // Halfway to sliding: F = mu Fz (1.5 - 0.75 + 0.125).
        let f = g.force_n(fz, Vec2::new(0.5 * full, 0.0), 0.9).x;
        assert!((f / (0.9 * fz) - 0.875).abs() < 1e-5, "{f}");
    }

    /// Combined slip shares one friction circle: the force never leaves it, and at full
    /// sliding it lies on it, pointing along the stiffness-weighted slip.
    #[test]
    fn combined_slip_stays_inside_the_friction_circle() {
        let g = TyreGrip::default();
        let fz = 6000.0;
        for i in 0..200 {
            let a = i as f32 * 0.0314;
            for m in [0.001, 0.01, 0.05, 0.2, 1.0] {
                let s = Vec2::new(a.cos(), a.sin()) * m;
                let f = g.force_n(fz, s, 0.7);
                assert!(f.length() <= 0.7 * fz * (1.0 + 1e-6), "{s}: {f}");
                let w = Vec2::new(g.slip_stiffness_n * s.x, g.cornering_stiffness_nprad * s.y);
                assert!(f.perp_dot(w).abs() <= 1e-3 * f.length() * w.length(), "{s}: {f} off {w}");
            }
        }
    }

    /// Rolling at a constant slip, the patch reaches the practical slip with the time
    /// constant sigma / V (the first-order lag of Pacejka's eq. 7.10).
    #[test]
    fn the_patch_relaxes_to_the_practical_slip_over_its_relaxation_length() {
        let g = TyreGrip::default();
        let (vx, fz, dt) = (10.0, 7000.0, 1e-4);
        let v_slip = Vec2::new(0.02, -0.05); // wheel 0.2 % slower than the ground, drifting right
        let mut p = ContactPatch::default();
        let tau = g.relaxation_length_m / vx;
        let steps = (tau / dt).round() as usize;
        for _ in 0..steps {
            g.step(&mut p, fz, 0.9, vx, v_slip, dt);
        }
        let target = -v_slip / vx;
        let reached = p.slip / target;
        let e = 1.0 - (-1.0f32).exp();
        assert!(
            (reached.x - e).abs() < 2e-3 && (reached.y - e).abs() < 2e-3,
            "after tau: {reached}"
        );
        for _ in 0..20 * steps {
            g.step(&mut p, fz, 0.9, vx, v_slip, dt);
        }
        assert!((p.slip - target).length() < 1e-6, "{} against {}", p.slip, target);
    }

    /// At rest the patch is a spring of C / sigma: a displacement of 1 mm gives C / sigma * 1e-3
    /// N, and no more than mu Fz however far it is pushed.
    #[test]
    fn at_rest_the_patch_is_a_spring_up_to_sliding() {
        let g = TyreGrip::default();
        let (fz, dt) = (7000.0, 1e-3);
        let mut p = ContactPatch::default();
        // 1 mm pushed forward over 10 steps, then held.
        for _ in 0..10 {
            g.step(&mut p, fz, 0.9, 0.0, Vec2::new(0.1e-3 / dt, 0.0), dt);
        }
        let f = g.step(&mut p, fz, 0.9, 0.0, Vec2::ZERO, dt);
        let spring = g.slip_stiffness_n / g.relaxation_length_m * 1e-3;
        let brush = g.force_n(fz, Vec2::new(-1e-3 / g.relaxation_length_m, 0.0), 0.9).x;
        assert!((f.x - brush).abs() < 1e-3 * spring, "{} against {brush}", f.x);
        assert!((brush / -spring - 1.0).abs() < 0.05, "{brush} against the linear {spring}");
        for _ in 0..1000 {
            let f = g.step(&mut p, fz, 0.9, 0.0, Vec2::new(0.5, 0.0), dt);
            assert!(f.length() <= 0.9 * fz * (1.0 + 1e-6), "{f}");
        }
        let f = g.step(&mut p, fz, 0.9, 0.0, Vec2::ZERO, dt);
        assert!((f.x + 0.9 * fz).abs() < 1.0, "sliding: {} against {}", f.x, -0.9 * fz);
    }

    /// Ackermann: both wheels' axes meet on the rear axle's line; the inner wheel turns more.
    #[test]
    fn ackermann_wheels_turn_about_one_point() {
        let (l, t) = (2.9, 1.6);
        for delta in [0.05f32, 0.3, -0.2] {
            let [left, right] = ackermann_rad(delta, l, t);
            let r = l / delta.tan();
            // Each wheel's turn centre on the rear axle's line, at the same point.
            assert!((l / left.tan() + 0.5 * t - r).abs() < 1e-3, "{delta}: left {left}");
            assert!((l / right.tan() - 0.5 * t - r).abs() < 1e-3, "{delta}: right {right}");
            let (inner, outer) = if delta > 0.0 { (left, right) } else { (right, left) };
            assert!(
                inner.abs() > delta.abs() && outer.abs() < delta.abs(),
                "{delta}: {left} {right}"
            );
        }
    }
}
