//! `MrdPlugin`: semi-active MR dampers for any bevy_rapier3d vehicle.
//!
//! Add the plugin beside bevy_rapier's, put an [`MrDamper`] and a [`SuspensionCorner`] on one
//! entity per wheel (naming the sprung and unsprung rigid bodies and the mounts), and an
//! [`MrdVehicle`] naming the four corners (FL, FR, RL, RR):
//!
//! ```no_run
//! use bevy::prelude::*;
//! use bevy_rapier3d::prelude::*;
//! use mrd::bevy::{MrdPlugin, MrdVehicle, MrDamper, SuspensionCorner};
//!
//! App::new()
//!     .add_plugins(MinimalPlugins)
//!     .add_plugins(RapierPhysicsPlugin::<NoUserData>::default().in_fixed_schedule())
//!     .add_plugins(MrdPlugin::default().with_default_damper("hardware-like"))
//!     .insert_resource(Time::<Fixed>::from_hz(1000.0))
//!     .insert_resource(TimestepMode::Fixed { dt: 1e-3, substeps: 1 })
//!     .run();
//! ```
//!
//! # Contract
//!
//! Each tick of the plugin's schedule (by default `FixedUpdate`, at the physics rate) the systems
//! run in [`MrdSet`] order, all before bevy_rapier's `PhysicsSet::SyncBackend`:
//!
//! 1. [`MrdSet::Sense`] reads each corner's sprung and unsprung bodies' pose and `Velocity` as
//!    the last physics step left them (both bodies need a `Velocity` component): damper velocity
//!    along the vehicle's up axis, spring deflection from the static position, seat acceleration
//!    from the velocity change over the last tick (one tick old, as on a vehicle); a corner with a
//!    [`SuspensionSpring`] gets its spring force, one with a [`Tyre`] its tyre load (a ray cast
//!    against the world's colliders, the vehicle's own excluded) in its [`TyreLoad`]; a vehicle
//!    with a [`VehicleDrive`] turns its [`DriveInput`] (or [`SpeedHold`]) into each corner's
//!    [`WheelDrive`], and a tyre with a grip its slip into forces along the ground
//!    ([`drive`]).
//! 2. [`MrdSet::Control`] runs the one suspension step of the core
//!    ([`crate::suspension::Suspension`], the same the command line's vehicle models call):
//!    sensor noise if the vehicle has [`VehicleSensorNoise`], the vehicle's controller
//!    ([`VehicleController`], any [`crate::control::Controller`]; else built by name from
//!    [`MrdVehicle::controller`] with [`ControllerOptions`] and [`VehicleModel`] on the first
//!    tick, which it also controls), the coil lag, the damper law (its hysteresis advanced), the
//!    wheel-load estimate; it writes [`VehicleTelemetry`] and a [`TelemetryMessage`].
//! 3. [`MrdSet::Apply`] adds each damper's, spring's and tyre's forces, and the wheels' drive,
//!    brake and rolling-resistance torques, to the bodies' `ExternalForce` (inserted if
//!    missing).
//!
//! Damper laws are loaded when the [`MrDamper`] is added; problems are logged through the `log`
//! facade (bevy's `LogPlugin` shows them) and never stop the app.
//!
//! The plugin does not set the app's `Time<Fixed>`: set it, and bevy_rapier's
//! `TimestepMode::Fixed { dt, substeps: 1 }`, to the same step (the plugin warns once when they
//! differ). [`spawn`] spawns a URDF vehicle with the `honker:` extension (the Honker 2000 of
//! `assets/honker.urdf`, or any vehicle described the same way) with all of these components.
//!
//! # Determinism
//!
//! The same app run twice gives the same telemetry bit for bit: the plugin's per-body
//! bookkeeping is ordered, its sets are chained before bevy_rapier's `PhysicsSet::SyncBackend`,
//! and the sensor noise is seeded (`tests/bevy_honker.rs` of the workspace checks every tick).
//!
//! `MrdSet::First` and `MrdSet::Last` are empty hooks to order your own systems against.
//!
//! # Long drives
//!
//! Positions are f32: beyond a few kilometres from the origin a vehicle's travel over a step
//! rounds to the millimetre and it drives at the wrong speed (6 % slow at 15 km/h, 10 km out).
//! Insert a [`FloatingOrigin`] following the vehicle's body and the world moves back under it
//! every 64 m (after [`MrdSet::Last`], before bevy_rapier's sync).
//!
//! # Forces and rates
//!
//! bevy_rapier holds an `ExternalForce` as the body's **total** user force and applies it,
//! unchanged, over every substep of a physics tick. The plugin therefore owns only its own share:
//! it remembers what it added last tick and, unless your systems have written the component since
//! (then their value is taken as yours), replaces its old share by the new one. Your force
//! survives untouched either way. Because the share is constant over a tick, the controller
//! effectively runs at the tick rate: run the plugin in the same fixed schedule as physics, one
//! physics step per tick (`TimestepMode::Fixed { substeps: 1, .. }`), at 1 kHz or so; with several
//! substeps per tick the damper force is held over all of them, as a zero-order hold.
//!
//! Sensor values that are not finite send their corner to the damper's fail-safe current (0 A)
//! and count a fault on that corner in the telemetry; the app keeps running.

use bevy::ecs::intern::Interned;
use bevy::ecs::schedule::ScheduleLabel;
use bevy::prelude::*;
use bevy_rapier3d::prelude::PhysicsSet;

mod components;
pub mod drive;
mod origin;
pub mod spawn;
mod systems;
mod telemetry;

pub use components::{
    ControllerOptions, CornerState, DamperMonitoring, MrDamper, MrdVehicle, SuspensionCorner,
    SuspensionSpring, Tyre, TyreLoad, VehicleController, VehicleModel, VehicleRuntime,
    VehicleSensorNoise, VehicleTelemetry,
};
pub use drive::{
    drive_wheels, hold_speed, DriveInput, GroundFriction, SpeedHold, TyreGripState, VehicleDrive,
    WheelDrive,
};
pub use origin::{keep_origin_near, FloatingOrigin};
pub use spawn::{SpawnUrdfVehicle, SpawnedVehicle, UrdfVehicle, URDF_TO_BEVY};
pub use systems::{apply, control, load_damper, release_orphan_shares, sense, MrdForceShare};
pub use telemetry::{record_csv, TelemetryCsv, TelemetryMessage};

/// The plugin. Private fields, consuming `with_*` builders.
///
/// ```
/// use mrd::bevy::MrdPlugin;
/// let plugin = MrdPlugin::default()
///     .with_default_damper("hardware-like")
///     .with_telemetry(true)
///     .with_csv("out/mrd-telemetry.csv");
/// # let _ = plugin;
/// ```
pub struct MrdPlugin {
    schedule: Interned<dyn ScheduleLabel>,
    default_damper: String,
    telemetry: bool,
    csv: Option<std::path::PathBuf>,
}

impl Default for MrdPlugin {
    fn default() -> Self {
        Self {
            schedule: FixedUpdate.intern(),
            default_damper: "hardware-like".into(),
            telemetry: true,
            csv: None,
        }
    }
}

impl MrdPlugin {
    /// Run the plugin's systems in this schedule (default `FixedUpdate`, where bevy_rapier's
    /// `in_fixed_schedule()` runs).
    pub fn with_schedule(mut self, schedule: impl ScheduleLabel) -> Self {
        self.schedule = schedule.intern();
        self
    }
    /// Damper for an [`MrDamper`] whose `damper` is empty: a shipped name or a file path.
    pub fn with_default_damper(mut self, damper: impl Into<String>) -> Self {
        self.default_damper = damper.into();
        self
    }
    /// Record every vehicle's telemetry each tick to a CSV file (`tick, vehicle, w, w_hat`, the
    /// four currents in A, forces in N and fault counts).
    pub fn with_csv(mut self, path: impl Into<std::path::PathBuf>) -> Self {
        self.csv = Some(path.into());
        self
    }
    /// Send a [`TelemetryMessage`] every tick (default on).
    pub fn with_telemetry(mut self, on: bool) -> Self {
        self.telemetry = on;
        self
    }
}

/// The plugin's system sets, in order, all before bevy_rapier's `PhysicsSet::SyncBackend`.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MrdSet {
    /// Empty hook before sensing.
    First,
    /// Read the sensors, springs and tyres.
    Sense,
    /// Run the suspension step (controllers, coil lags, damper laws).
    Control,
    /// Add the damper, spring and tyre forces.
    Apply,
    /// Empty hook after applying.
    Last,
}

/// The plugin's settings as a resource (from its builders).
#[derive(Resource, Clone, Debug)]
pub struct MrdSettings {
    default_damper: String,
    telemetry: bool,
}

impl Plugin for MrdPlugin {
    fn build(&self, app: &mut App) {
        let s = self.schedule;
        app.insert_resource(MrdSettings {
            default_damper: self.default_damper.clone(),
            telemetry: self.telemetry,
        })
        .add_message::<TelemetryMessage>()
        .register_type::<MrDamper>()
        .register_type::<SuspensionCorner>()
        .register_type::<SuspensionSpring>()
        .register_type::<Tyre>()
        .register_type::<MrdVehicle>()
        .register_type::<VehicleTelemetry>()
        .register_type::<TyreLoad>()
        .register_type::<DriveInput>()
        .register_type::<VehicleDrive>()
        .register_type::<SpeedHold>()
        .register_type::<GroundFriction>()
        .register_type::<WheelDrive>()
        .register_type::<TyreGripState>()
        .add_observer(load_damper)
        .configure_sets(
            s,
            (MrdSet::First, MrdSet::Sense, MrdSet::Control, MrdSet::Apply, MrdSet::Last)
                .chain()
                .before(PhysicsSet::SyncBackend),
        )
        .add_systems(
            s,
            (systems::check_timestep, hold_speed, drive_wheels, sense)
                .chain()
                .in_set(MrdSet::Sense),
        )
        .add_systems(s, control.in_set(MrdSet::Control))
        .add_systems(s, (apply, release_orphan_shares).chain().in_set(MrdSet::Apply))
        .add_systems(s, keep_origin_near.after(MrdSet::Last).before(PhysicsSet::SyncBackend));
        if let Some(path) = &self.csv {
            match TelemetryCsv::create(path) {
                Ok(rec) => {
                    app.insert_resource(rec).add_systems(s, record_csv.in_set(MrdSet::Last));
                }
                Err(e) => {
                    log::error!("mrd: {}: cannot create the telemetry CSV: {e}", path.display())
                }
            }
        }
    }
}
