//! Tyres that drive: the grip of each [`Tyre`] that has one (the brush model of
//! [`crate::tyre`]), wheel spin, drive and brake torques, steering, and what turns a driver's
//! [`DriveInput`] into them.
//!
//! A tyre with a grip pushes the wheel along the ground plane at its contact point, from the
//! slip of the wheel's spin against the ground; the drive, brake and rolling-resistance torques
//! turn the wheel about its spin axis, the drive's and the brake's reaction on the body the
//! wheel spins on (its axle). Steering turns the tyre's frame about the ground's normal: the
//! force and the slip are the steered wheel's, the wheel body keeps its axle.

use bevy::prelude::*;
use bevy_rapier3d::prelude::ReadMassProperties;

use super::components::{MrdVehicle, Tyre};
use super::systems::{kin, BodyQuery};
use crate::rigid::BodyKin;
use crate::tyre::{ackermann_rad, ContactPatch, Drivetrain};

/// A driver's inputs on an [`MrdVehicle`] with a [`VehicleDrive`].
#[derive(Component, Reflect, Clone, Copy, Debug, Default, PartialEq)]
#[reflect(Component)]
pub struct DriveInput {
    /// Throttle, 0..1 (negative: reverse).
    pub throttle: f32,
    /// Brake pedal, 0..1.
    pub brake: f32,
    /// Steering: the bicycle model's road-wheel angle, rad, left positive (clamped to the
    /// drivetrain's largest).
    pub steering_rad: f32,
}

/// How an [`MrdVehicle`] drives: its drivetrain and the geometry Ackermann's steering needs.
#[derive(Component, Reflect, Clone, Copy, Debug, PartialEq)]
#[reflect(Component)]
#[require(DriveInput)]
pub struct VehicleDrive {
    /// Driven, braked and steered wheels and their torques.
    pub train: Drivetrain,
    /// Wheelbase, m.
    pub wheelbase_m: f32,
    /// Front track, m.
    pub track_m: f32,
}

/// Hold a speed with the throttle and the brake (a PI loop on the speed of the vehicle's first
/// corner's sprung body along its heading): for scripted runs.
#[derive(Component, Reflect, Clone, Copy, Debug, PartialEq)]
#[reflect(Component)]
pub struct SpeedHold {
    /// The speed to hold, m/s.
    pub target_mps: f32,
    /// Throttle per m/s of speed error, 1/(m/s).
    pub gain_per_mps: f32,
    /// Throttle per m of accumulated speed error, 1/m.
    pub integral_per_m: f32,
    /// The accumulated speed error, m.
    pub integral_m: f32,
}

impl SpeedHold {
    /// Hold `target_mps` (m/s) with a gain of 0.5 per m/s and an integral of 0.2 per m.
    pub fn new(target_mps: f32) -> Self {
        Self { target_mps, gain_per_mps: 0.5, integral_per_m: 0.2, integral_m: 0.0 }
    }
}

/// The ground's friction coefficient (-), on a collider entity or on its rigid body: tyres on
/// it use it instead of their own `mu`.
#[derive(Component, Reflect, Clone, Copy, Debug, PartialEq)]
#[reflect(Component)]
pub struct GroundFriction(pub f32);

/// What a corner's wheel is asked for this tick: written from the vehicle's [`DriveInput`], or
/// by your own systems for a vehicle without a [`VehicleDrive`].
#[derive(Component, Reflect, Clone, Copy, Debug, Default, PartialEq)]
#[reflect(Component)]
pub struct WheelDrive {
    /// Drive torque on the wheel about its spin axis, N m (forward positive).
    pub drive_torque_nm: f32,
    /// The most brake torque, N m (it stops the wheel's spin, never reverses it).
    pub brake_torque_nm: f32,
    /// Road-wheel angle, rad, left positive.
    pub steer_rad: f32,
}

/// What a tyre with a grip did this tick (on the corner entity, with the tyre).
#[derive(Component, Reflect, Clone, Copy, Debug, Default, PartialEq)]
#[reflect(Component)]
pub struct TyreGripState {
    /// The contact patch's deflection (the transient slips).
    pub patch: ContactPatch,
    /// Longitudinal and lateral force, N (forward and left of the steered wheel).
    pub force_n: Vec2,
    /// Forward speed of the wheel centre over the ground, m/s.
    pub speed_mps: f32,
    /// The wheel's spin relative to its axle, rad/s (rolling forward positive).
    pub spin_radps: f32,
    /// Practical longitudinal slip `(omega r - V) / |V|` (0 below 0.1 m/s), -.
    pub slip: f32,
    /// Slip angle, rad (0 below 0.1 m/s).
    pub slip_angle_rad: f32,
}

/// The forces a tyre's grip and its wheel's torques put on the bodies this tick.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Traction {
    /// Ground-plane force on the wheel at the contact point, N.
    pub force: Vec3,
    /// Torque on the wheel, N m.
    pub wheel_torque: Vec3,
    /// Torque on the axle the wheel spins on, N m.
    pub axle_torque: Vec3,
}

/// A wheel's moment of inertia about the world axis `axis` (unit), kg m².
fn inertia_about(mass: &ReadMassProperties, rotation: Quat, axis: Vec3) -> f32 {
    let m = mass.get();
    let local = (rotation * m.principal_inertia_local_frame).inverse() * axis;
    (m.principal_inertia * local * local).element_sum()
}

/// One tyre's grip and torques, its load `load_n` (N) at `point` (m) on the ground of normal
/// `normal` moving at `v_ground` (m/s), `dist_m` (m) below the wheel centre.
#[allow(clippy::too_many_arguments)]
pub(crate) fn traction(
    tyre: &Tyre,
    wheel: &BodyKin,
    axle: Option<&BodyKin>,
    wheel_mass: Option<&ReadMassProperties>,
    ask: WheelDrive,
    state: &mut TyreGripState,
    ground: (f32, Vec3, Vec3, f32, f32),
    dt_s: f32,
) -> Traction {
    let (load_n, normal, v_ground, dist_m, mu_ground) = ground;
    let Some(grip) = tyre.grip else {
        return Traction::default();
    };
    let axis = (wheel.rotation * tyre.spin_axis).normalize_or_zero();
    let spin = (wheel.angular - axle.map(|a| a.angular).unwrap_or(Vec3::ZERO)).dot(axis);
    state.spin_radps = spin;
    if !(load_n > 0.0 && dist_m.is_finite() && dt_s > 0.0) {
        // Off the ground: the patch relaxes, and only the drive and the brake turn the wheel.
        *state = TyreGripState { spin_radps: spin, ..Default::default() };
        let inertia = wheel_mass.map(|m| inertia_about(m, wheel.rotation, axis)).unwrap_or(1.0);
        let brake = if dt_s > 0.0 {
            -(inertia * spin / dt_s + ask.drive_torque_nm)
                .clamp(-ask.brake_torque_nm, ask.brake_torque_nm)
        } else {
            0.0
        };
        let t = ask.drive_torque_nm + brake;
        return Traction { force: Vec3::ZERO, wheel_torque: axis * t, axle_torque: -axis * t };
    }
    let mu = if mu_ground.is_finite() { mu_ground } else { grip.mu };
    let centre_v = wheel.velocity_at(wheel.point(tyre.centre));
    // The unsteered wheel's forward direction on the ground, then the steered one.
    let ahead = axis.cross(normal).normalize_or_zero();
    let forward = Quat::from_axis_angle(normal, ask.steer_rad) * ahead;
    let left = normal.cross(forward);
    let v = centre_v - v_ground;
    let (vx, vy) = (v.dot(forward), v.dot(left));
    let r = dist_m.max(0.0);
    let v_slip = Vec2::new(vx - spin * r, vy);
    let f = grip.step(&mut state.patch, load_n, mu, vx, v_slip, dt_s);
    let force = forward * f.x + left * f.y;
    // Applied at the contact point, the force turns the wheel about its own axle by
    // -r F.ahead; a steered wheel's spin feels -r F.forward: the difference is passed on.
    let spin_fix = -r * (f.x - force.dot(ahead));
    let rolling = grip.rolling_torque_nm(load_n, r, spin * r);
    let drive = if ask.drive_torque_nm.is_finite() { ask.drive_torque_nm } else { 0.0 };
    let mut brake = 0.0;
    if ask.brake_torque_nm > 0.0 {
        // The brake torque that stops the spin within this tick, as far as the brake reaches.
        let inertia = wheel_mass.map(|m| inertia_about(m, wheel.rotation, axis)).unwrap_or(1.0);
        let others = drive + rolling - r * f.x;
        brake = -(inertia * spin / dt_s + others).clamp(-ask.brake_torque_nm, ask.brake_torque_nm);
    }
    state.force_n = f;
    state.speed_mps = vx;
    let rolling_speed = vx.abs() > 0.1;
    state.slip = if rolling_speed { (spin * r - vx) / vx.abs() } else { 0.0 };
    state.slip_angle_rad = if rolling_speed { (-vy / vx.abs()).atan() } else { 0.0 };
    let reacted = drive + brake;
    Traction {
        force,
        wheel_torque: axis * (reacted + rolling + spin_fix),
        axle_torque: -axis * (reacted + spin_fix),
    }
}

/// Turn each [`VehicleDrive`] vehicle's [`DriveInput`] into its corners' [`WheelDrive`].
pub fn drive_wheels(
    vehicles: Query<(&MrdVehicle, &VehicleDrive, &DriveInput)>,
    mut wheels: Query<&mut WheelDrive>,
) {
    for (v, d, input) in &vehicles {
        let torques = d.train.torques_nm(input.throttle, input.brake);
        let max = d.train.max_steer_rad;
        let delta = input.steering_rad.clamp(-max, max);
        let [left, right] = ackermann_rad(delta, d.wheelbase_m, d.track_m);
        for (i, &c) in v.corners.iter().enumerate() {
            let Ok(mut w) = wheels.get_mut(c) else {
                continue;
            };
            let steer = if !d.train.steered[i] {
                0.0
            } else if i % 2 == 0 {
                left
            } else {
                right
            };
            *w = WheelDrive {
                drive_torque_nm: torques[i].0,
                brake_torque_nm: torques[i].1,
                steer_rad: steer,
            };
        }
    }
}

/// [`SpeedHold`]: the throttle (or the brake, below zero) from the speed error.
pub fn hold_speed(
    time: Res<Time>,
    mut vehicles: Query<(&MrdVehicle, &mut SpeedHold, &mut DriveInput)>,
    corners: Query<&super::components::SuspensionCorner>,
    bodies: BodyQuery,
) {
    let dt = time.delta_secs();
    for (v, mut hold, mut input) in &mut vehicles {
        let Some(body) = corners.get(v.corners[0]).ok().and_then(|c| kin(&bodies, c.sprung)) else {
            continue;
        };
        let up = v.up.normalize_or(Vec3::Y);
        // The body's heading: its x axis (URDF forward) on the ground plane.
        let heading = (body.rotation * Vec3::X).reject_from(up).normalize_or_zero();
        let error = hold.target_mps - body.linear.dot(heading);
        hold.integral_m = (hold.integral_m + error * dt).clamp(-5.0, 5.0);
        let u = hold.gain_per_mps * error + hold.integral_per_m * hold.integral_m;
        input.throttle = u.clamp(0.0, 1.0);
        input.brake = (-u).clamp(0.0, 1.0);
    }
}
