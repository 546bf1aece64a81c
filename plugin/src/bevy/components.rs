//! The plugin's components: what a user puts on entities, and what the plugin keeps on them.

use bevy::prelude::*;

use crate::control::{Controller, ControllerConfig, CornerSensors, CORNERS};
use crate::damper::AnyDamper;
use crate::suspension::{SensorNoise, Suspension};

/// One wheel's suspension: the bodies it joins, its spring, and where its spring seats are.
#[derive(Component, Reflect, Clone, Debug)]
#[reflect(Component)]
#[require(CornerState)]
pub struct SuspensionCorner {
    /// The sprung body (chassis).
    pub sprung: Entity,
    /// The unsprung body (axle, knuckle or wheel carrier).
    pub unsprung: Entity,
    /// Spring seat on the sprung body, in its local frame, m.
    pub sprung_seat: Vec3,
    /// Spring seat on the unsprung body, in its local frame, m.
    pub unsprung_seat: Vec3,
    /// Spring rate, N/m (for the spring force the controller sees).
    pub spring_rate_npm: f32,
    /// Unsprung mass lumped at this seat, kg (the wheel-load estimate's `M_s`).
    pub unsprung_mass_kg: f32,
    /// Static tyre load, N (normalises W with the vehicle's Q_st).
    pub static_load_n: f32,
}

/// A leaf (or coil) spring the plugin applies between the corner's seats: tension
/// `k U - P_st`, with `U` the seats' separation along the vehicle's up axis from its static value.
/// Without it the plugin only measures the spring (the user's joint motor, say, is the spring).
#[derive(Component, Reflect, Clone, Copy, Debug)]
#[reflect(Component)]
pub struct SuspensionSpring {
    /// Rate, N/m.
    pub rate_npm: f32,
    /// Static load (compression), N: the spring's force at the static seat separation.
    pub preload_n: f32,
    /// Static separation of the seats along the vehicle's up axis, m (the first tick's when
    /// `None`).
    pub static_gap_m: Option<f32>,
    /// Interleaf friction of a multi-leaf spring ([`crate::leaf_spring`]): the friction force,
    /// N (0: a linear spring) ...
    pub friction_n: f32,
    /// ... and the deflection over which it builds up, m.
    pub friction_decay_m: f32,
}

/// A magnetorheological damper between the corner's sprung and unsprung bodies. Its law is loaded
/// when the component is added (a shipped name or a file; a file that does not load is logged and
/// the stock damper used).
#[derive(Component, Reflect, Clone, Debug)]
#[reflect(Component)]
#[require(CornerState)]
pub struct MrDamper {
    /// Mount on the sprung body, local frame, m.
    pub sprung_mount: Vec3,
    /// Mount on the unsprung body, local frame, m.
    pub unsprung_mount: Vec3,
    /// Damper: a shipped name (`hardware-like`, `paper-sim`, ...) or a file; empty = the plugin's
    /// default.
    pub damper: String,
    /// Coil field lag time constant, s (0 = none).
    pub lag_tau_s: f32,
    /// The law; set it to skip loading `damper`.
    #[reflect(ignore)]
    pub law: Option<AnyDamper>,
}

impl Default for MrDamper {
    fn default() -> Self {
        Self {
            sprung_mount: Vec3::ZERO,
            unsprung_mount: Vec3::ZERO,
            damper: String::new(),
            lag_tau_s: 0.0075,
            law: None,
        }
    }
}

/// A tyre the plugin models: a ray cast from the wheel centre along the vehicle's down axis
/// against every collider of the world but the vehicle's own, and a radial spring-damper that
/// cannot pull (it lifts off). Its load goes to the corner's [`TyreLoad`], and its force to the
/// wheel body at the contact point. With a `grip` it also drives, brakes and steers (see
/// [`super::drive`]: the forces along the ground from the wheel's slip, the corner's
/// [`super::WheelDrive`] torques); without one it carries the vertical load only.
#[derive(Component, Reflect, Clone, Copy, Debug)]
#[reflect(Component)]
#[require(TyreLoad)]
pub struct Tyre {
    /// The wheel body (or the axle that carries the wheel).
    pub wheel: Entity,
    /// Wheel centre in the wheel body's local frame, m.
    pub centre: Vec3,
    /// Free radius, m.
    pub radius_m: f32,
    /// Radial rate, N/m.
    pub rate_npm: f32,
    /// Radial damping, N s/m.
    pub damping_nspm: f32,
    /// Grip on the ground (`None`: vertical load only).
    pub grip: Option<crate::tyre::TyreGrip>,
    /// The body the wheel spins on (its axle), which takes the drive's and the brake's reaction.
    pub axle: Entity,
    /// The wheel's spin axis in the wheel body's frame (unit; forward rolling is positive about
    /// it, so it points to the vehicle's left).
    pub spin_axis: Vec3,
}

/// A vehicle: its four corners (FL, FR, RL, RR), its weight and its controller.
#[derive(Component, Reflect, Clone, Debug)]
#[reflect(Component)]
#[require(VehicleTelemetry, VehicleRuntime)]
pub struct MrdVehicle {
    /// Corner entities (with [`SuspensionCorner`] and [`MrDamper`]), FL FR RL RR.
    pub corners: [Entity; 4],
    /// Q_st, the vehicle's weight, N.
    pub q_st_n: f32,
    /// Controller name, used when the entity has no [`VehicleController`].
    pub controller: String,
    /// The vehicle's up axis in the world (bevy: +Y).
    pub up: Vec3,
}

/// The vehicle's 7-DOF parameters, for the model-based controllers (`clipped-lq`, `mpc`) named in
/// [`MrdVehicle::controller`]: put it on the vehicle entity. Without it they are designed for the
/// Honker 2000.
#[derive(Component, Clone, Copy, Debug)]
pub struct VehicleModel(pub crate::vehicle::VehicleParams);

/// Options of the controller the plugin builds by name, and of the spring-seat wheel-load
/// estimate (`seat_mass`, `accel_filter_hz`): put it on the vehicle entity. Without it, the
/// defaults, with the unsprung masses of the corners.
#[derive(Component, Clone, Copy, Debug)]
pub struct ControllerOptions(pub ControllerConfig);

/// Measurement noise and fault injection for a vehicle's sensors (seeded: runs repeat).
#[derive(Component, Clone, Copy, Debug)]
pub struct VehicleSensorNoise(pub SensorNoise);

/// The controller of a vehicle: any implementation of the core's trait. Insert it with the
/// vehicle to replace the one [`MrdVehicle::controller`] names.
#[derive(Component)]
pub struct VehicleController(pub Box<dyn Controller>);

/// A vertical tyre load, N (compression positive): written by the plugin's [`Tyre`], or by the
/// user's own tyre model. Put it on a corner entity to get the true W in the telemetry.
#[derive(Component, Reflect, Clone, Copy, Debug, Default)]
#[reflect(Component)]
pub struct TyreLoad(pub f32);

/// Per-corner memory of the plugin.
#[derive(Component, Default, Clone, Debug)]
pub struct CornerState {
    /// What the controller sees this tick (true values; noise is added in the suspension step).
    pub sensors: CornerSensors,
    /// Damper force to apply, N (tension positive).
    pub force_n: f32,
    /// Effective coil current, A.
    pub current_a: f32,
    /// Spring force to apply, N (tension positive), when the corner has a [`SuspensionSpring`].
    pub spring_n: f32,
    /// The leaf spring's interleaf friction force to apply, N (tension positive).
    pub friction_n: f32,
    /// Tyre force and its world contact point (N, m), when the corner has a [`Tyre`].
    pub tyre: Option<(f32, Vec3)>,
    pub(crate) traction: Option<super::drive::Traction>,
    pub(crate) rest_gap: Option<f32>,
    pub(crate) prev_seat_v: Option<f32>,
}

/// The plugin's per-vehicle runtime: the controller it built and the shared suspension step.
#[derive(Component, Default)]
pub struct VehicleRuntime {
    pub(crate) controller: Option<Box<dyn Controller>>,
    pub(crate) suspension: Option<Suspension>,
    pub(crate) failed: bool,
}

/// Per-vehicle telemetry, updated every tick. Corners FL FR RL RR.
#[derive(Component, Reflect, Clone, Debug, Default)]
#[reflect(Component)]
pub struct VehicleTelemetry {
    /// W from the corners' [`TyreLoad`]s (NaN when they are not all given).
    pub w: f64,
    /// W_hat from the controller's estimate.
    pub w_hat: f64,
    /// Tyre-load changes from static, N, compression positive (NaN without a [`TyreLoad`]).
    pub dn_n: [f64; CORNERS],
    /// The controller's estimate of them, N.
    pub dn_hat_n: [f64; CORNERS],
    /// Damper velocities, m/s, extension positive.
    pub damper_velocity_mps: [f64; CORNERS],
    /// Spring deflections from static, m, extension positive.
    pub travel_m: [f64; CORNERS],
    /// Wheels off the ground (a [`TyreLoad`] of zero).
    pub airborne: [bool; CORNERS],
    /// Coil currents, A.
    pub currents_a: [f64; CORNERS],
    /// Damper forces, N, tension positive.
    pub forces_n: [f64; CORNERS],
    /// Whether each corner faulted at this tick (fail-safe current commanded).
    pub fault: [bool; CORNERS],
    /// Ticks on which each corner faulted, counted.
    pub faults: [u32; CORNERS],
    /// A damper failure the monitor declared per corner (with [`DamperMonitoring`] on the
    /// vehicle).
    #[reflect(ignore)]
    pub damper_failure: [Option<crate::monitor::DamperFailure>; CORNERS],
    /// Ticks run.
    pub ticks: u64,
}

/// Put on an [`MrdVehicle`] with a [`VehicleModel`]: the suspension watches the body's momentum
/// balance for a failed damper ([`crate::monitor`]), sends that corner to its fail-safe current
/// and reports it in [`VehicleTelemetry::damper_failure`].
#[derive(Component, Clone, Copy, Debug, Default)]
pub struct DamperMonitoring;
