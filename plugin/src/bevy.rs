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
//!     .add_plugins(MrdPlugin::default().with_physics_hz(1000.0).with_default_damper("hardware-like"))
//!     .run();
//! ```
//!
//! # Contract
//!
//! Each tick of the plugin's schedule (by default `FixedUpdate`, at the physics rate) the systems
//! run in [`MrdSet`] order, all before bevy_rapier's `PhysicsSet::SyncBackend`:
//!
//! 1. [`MrdSet::Sense`] reads each corner's sprung and unsprung bodies' `GlobalTransform` and
//!    `Velocity` (both bodies need a `Velocity` component): damper velocity along the vehicle's up
//!    axis, spring deflection from the first tick's (static) position, seat acceleration from the
//!    velocity change over the last tick (one tick old, as on a vehicle).
//! 2. [`MrdSet::Control`] runs the vehicle's controller ([`VehicleController`], any
//!    [`crate::control::Controller`]; built by name from [`MrdVehicle::controller`] when absent),
//!    the coil lag, and the damper law; it writes [`VehicleTelemetry`] and a
//!    [`TelemetryMessage`].
//! 3. [`MrdSet::Apply`] adds each damper's equal and opposite forces at its mounts to the two
//!    bodies' `ExternalForce` (inserted if missing).
//!
//! `MrdSet::First` and `MrdSet::Last` are empty hooks to order your own systems against.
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

use std::collections::BTreeMap;

use bevy::ecs::intern::Interned;
use bevy::ecs::schedule::ScheduleLabel;
use bevy::ecs::system::SystemChangeTick;
use bevy::prelude::*;
use bevy_rapier3d::prelude::{ExternalForce, PhysicsSet, Velocity};

use crate::control::{
    try_controller_by_name, Command, Controller, ControllerConfig, CornerSensors, Sensors, CORNERS,
};
use crate::damper::{AnyDamper, DamperFile, DamperLaw, FieldLag};
use crate::metrics::wheel_load_variation;

/// The plugin. Private fields, consuming `with_*` builders.
///
/// ```
/// use mrd::bevy::MrdPlugin;
/// let plugin = MrdPlugin::default()
///     .with_physics_hz(1000.0)
///     .with_default_damper("hardware-like")
///     .with_telemetry(true)
///     .with_csv("out/mrd-telemetry.csv");
/// # let _ = plugin;
/// ```
pub struct MrdPlugin {
    schedule: Interned<dyn ScheduleLabel>,
    physics_hz: f64,
    default_damper: String,
    telemetry: bool,
    csv: Option<std::path::PathBuf>,
}

impl Default for MrdPlugin {
    fn default() -> Self {
        Self {
            schedule: FixedUpdate.intern(),
            physics_hz: 1000.0,
            default_damper: "hardware-like".into(),
            telemetry: true,
            csv: None,
        }
    }
}

impl MrdPlugin {
    /// Run the plugin's systems in this schedule (default `FixedUpdate`).
    pub fn with_schedule(mut self, schedule: impl ScheduleLabel) -> Self {
        self.schedule = schedule.intern();
        self
    }
    /// The fixed rate, Hz, set on `Time<Fixed>` when the schedule is `FixedUpdate` (default 1000).
    pub fn with_physics_hz(mut self, hz: f64) -> Self {
        self.physics_hz = hz;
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
    /// Read the sensors.
    Sense,
    /// Run the controllers and damper laws.
    Control,
    /// Add the damper forces.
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
        if s == FixedUpdate.intern() {
            app.insert_resource(Time::<Fixed>::from_hz(self.physics_hz));
        }
        app.insert_resource(MrdSettings {
            default_damper: self.default_damper.clone(),
            telemetry: self.telemetry,
        })
        .add_message::<TelemetryMessage>()
        .register_type::<MrDamper>()
        .register_type::<SuspensionCorner>()
        .register_type::<MrdVehicle>()
        .register_type::<VehicleTelemetry>()
        .register_type::<TyreLoad>()
        .configure_sets(
            s,
            (
                MrdSet::First,
                MrdSet::Sense,
                MrdSet::Control,
                MrdSet::Apply,
                MrdSet::Last,
            )
                .chain()
                .before(PhysicsSet::SyncBackend),
        )
        .add_systems(s, sense.in_set(MrdSet::Sense))
        .add_systems(s, control.in_set(MrdSet::Control))
        .add_systems(
            s,
            (apply, release_orphan_shares).chain().in_set(MrdSet::Apply),
        );
        if let Some(path) = &self.csv {
            match TelemetryCsv::create(path) {
                Ok(rec) => {
                    app.insert_resource(rec)
                        .add_systems(s, record_csv.in_set(MrdSet::Last));
                }
                Err(e) => eprintln!(
                    "mrd: {}: cannot create the telemetry CSV: {e}",
                    path.display()
                ),
            }
        }
    }
}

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

/// A magnetorheological damper between the corner's sprung and unsprung bodies.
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
    /// The loaded law (filled on first use).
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

/// A vehicle: its four corners (FL, FR, RL, RR), its weight and its controller.
#[derive(Component, Reflect, Clone, Debug)]
#[reflect(Component)]
#[require(VehicleTelemetry)]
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

/// The controller of a vehicle: any implementation of the core's trait.
#[derive(Component)]
pub struct VehicleController(pub Box<dyn Controller>);

/// A tyre load the user's tyre model measures, N (compression positive). Put it on a corner
/// entity to get the true W in the telemetry.
#[derive(Component, Reflect, Clone, Copy, Debug, Default)]
#[reflect(Component)]
pub struct TyreLoad(pub f32);

/// Per-corner memory of the plugin.
#[derive(Component, Default, Clone, Debug)]
pub struct CornerState {
    /// What the controller sees this tick.
    pub sensors: CornerSensors,
    /// Damper force to apply, N (tension positive).
    pub force_n: f32,
    /// Effective coil current, A.
    pub current_a: f32,
    rest_gap: Option<f32>,
    prev_seat_v: Option<f32>,
    lag: Option<FieldLag>,
    faulted: bool,
}

/// Per-vehicle telemetry, updated every tick.
#[derive(Component, Reflect, Clone, Debug, Default)]
#[reflect(Component)]
pub struct VehicleTelemetry {
    /// W from the corners' [`TyreLoad`]s (NaN when they are not all given).
    pub w: f32,
    /// W_hat from the controller's estimate.
    pub w_hat: f32,
    /// Coil currents, A, FL FR RL RR.
    pub currents_a: [f32; 4],
    /// Damper forces, N.
    pub forces_n: [f32; 4],
    /// Ticks on which each corner faulted, counted.
    pub faults: [u32; 4],
    /// Ticks run.
    pub ticks: u64,
}

/// The telemetry of one vehicle at one tick.
#[derive(Message, Clone, Debug)]
pub struct TelemetryMessage {
    /// The vehicle.
    pub vehicle: Entity,
    /// Its telemetry.
    pub telemetry: VehicleTelemetry,
}

fn world_point(t: &GlobalTransform, local: Vec3) -> Vec3 {
    t.transform_point(local)
}

fn point_velocity(t: &GlobalTransform, v: &Velocity, p: Vec3) -> Vec3 {
    v.linear + v.angular.cross(p - t.translation())
}

/// [`MrdSet::Sense`]: read every corner's sensors from its bodies.
pub fn sense(
    time: Res<Time>,
    vehicles: Query<&MrdVehicle>,
    mut corners: Query<(&SuspensionCorner, &MrDamper, &mut CornerState)>,
    bodies: Query<(&GlobalTransform, &Velocity)>,
) {
    let dt = time.delta_secs();
    for v in &vehicles {
        let up = v.up.normalize_or(Vec3::Y);
        for &c in &v.corners {
            let Ok((corner, damper, mut st)) = corners.get_mut(c) else {
                continue;
            };
            let (Ok((ts, vs)), Ok((tu, vu))) =
                (bodies.get(corner.sprung), bodies.get(corner.unsprung))
            else {
                st.sensors = CornerSensors {
                    damper_velocity_mps: f64::NAN,
                    ..Default::default()
                };
                continue;
            };
            let ps = world_point(ts, corner.sprung_seat);
            let pu = world_point(tu, corner.unsprung_seat);
            let gap = (ps - pu).dot(up);
            let rest = *st.rest_gap.get_or_insert(gap);
            let ms = world_point(ts, damper.sprung_mount);
            let mu = world_point(tu, damper.unsprung_mount);
            let v_damper = (point_velocity(ts, vs, ms) - point_velocity(tu, vu, mu)).dot(up);
            let v_body = point_velocity(ts, vs, ps).dot(up);
            let v_axle = point_velocity(tu, vu, pu).dot(up);
            let accel = match st.prev_seat_v {
                Some(p) if dt > 0.0 => (v_axle - p) / dt,
                _ => 0.0,
            };
            st.prev_seat_v = Some(v_axle);
            let u = gap - rest;
            st.sensors = CornerSensors {
                damper_velocity_mps: v_damper as f64,
                spring_deflection_m: u as f64,
                spring_force_n: (corner.spring_rate_npm * u) as f64,
                seat_accel_mps2: accel as f64,
                body_velocity_mps: v_body as f64,
                axle_velocity_mps: v_axle as f64,
            };
        }
    }
}

/// [`MrdSet::Control`]: controllers, coil lag, damper laws, telemetry.
#[allow(clippy::type_complexity)]
pub fn control(
    mut commands: Commands,
    settings: Res<MrdSettings>,
    time: Res<Time>,
    mut vehicles: Query<(
        Entity,
        &MrdVehicle,
        Option<&mut VehicleController>,
        &mut VehicleTelemetry,
        Option<&VehicleModel>,
    )>,
    mut corners: Query<(
        &SuspensionCorner,
        &mut MrDamper,
        &mut CornerState,
        Option<&TyreLoad>,
    )>,
    mut messages: MessageWriter<TelemetryMessage>,
    mut commands_out: Local<BTreeMap<Entity, Command>>,
) {
    let dt = time.delta_secs_f64();
    for (entity, v, ctrl, mut tele, model) in &mut vehicles {
        let Some(mut ctrl) = ctrl else {
            // Build the named controller, with the vehicle's unsprung masses for the estimate.
            let mut cfg = ControllerConfig::default();
            let masses: Vec<f32> = v
                .corners
                .iter()
                .map(|c| corners.get(*c).map(|x| x.0.unsprung_mass_kg).unwrap_or(0.0))
                .collect();
            cfg.wheel_load.front_axle_mass_kg = (masses[0] + masses[1]) as f64;
            cfg.wheel_load.rear_axle_mass_kg = (masses[2] + masses[3]) as f64;
            // the model-based controllers: this vehicle, this step, the first damper's lag
            if let Some(m) = model {
                cfg.lq.vehicle = m.0;
            }
            if dt > 0.0 {
                cfg.lq.dt_s = dt;
            }
            if let Some(tau) = v
                .corners
                .first()
                .and_then(|c| corners.get(*c).ok())
                .map(|x| x.1.lag_tau_s as f64)
            {
                cfg.lq.lag_tau_s = tau.max(0.0);
            }
            match try_controller_by_name(&v.controller, &cfg) {
                Ok(c) => {
                    commands.entity(entity).insert(VehicleController(c));
                }
                Err(e) => eprintln!("mrd: MrdVehicle {entity:?}: {e}"),
            }
            continue;
        };
        let mut sensors = Sensors {
            dt_s: dt,
            corners: [CornerSensors::default(); CORNERS],
            road_ahead_m: None,
        };
        let mut laws: [AnyDamper; 4] = [0; 4].map(|_| AnyDamper::stock());
        let mut ok = [false; 4];
        for (i, &c) in v.corners.iter().enumerate() {
            let Ok((_, mut damper, st, _)) = corners.get_mut(c) else {
                continue;
            };
            if damper.law.is_none() {
                let spec = if damper.damper.is_empty() {
                    settings.default_damper.clone()
                } else {
                    damper.damper.clone()
                };
                match DamperFile::named_or_file(&spec) {
                    Ok(f) => damper.law = Some(f.law),
                    Err(e) => {
                        eprintln!("mrd: {e}; the stock damper is used");
                        damper.law = Some(AnyDamper::stock());
                    }
                }
            }
            laws[i] = damper.law.clone().unwrap_or_else(AnyDamper::stock);
            sensors.corners[i] = st.sensors;
            ok[i] = true;
        }
        if ok.iter().any(|x| !x) {
            continue;
        }
        let cmd = commands_out.entry(entity).or_default();
        let refs: [&dyn DamperLaw; 4] = [&laws[0], &laws[1], &laws[2], &laws[3]];
        ctrl.0.step(&sensors, refs, cmd);
        let mut dn_hat = [0.0; 4];
        let mut dn = [0.0; 4];
        let mut all_loads = true;
        for (i, &c) in v.corners.iter().enumerate() {
            let Ok((corner, damper, mut st, load)) = corners.get_mut(c) else {
                continue;
            };
            let tau = damper.lag_tau_s as f64;
            let safe = laws[i].fail_safe_current();
            let lag = st.lag.get_or_insert_with(|| {
                let mut l = FieldLag::new(tau, tau > 0.0);
                l.reset(safe);
                l
            });
            let current = lag.step(cmd.corners[i].current_a, dt);
            let vel = sensors.corners[i].damper_velocity_mps;
            let f = if vel.is_finite() {
                laws[i].force(vel, current)
            } else {
                laws[i].force(0.0, current)
            };
            st.force_n = f as f32;
            st.current_a = current as f32;
            st.faulted = cmd.corners[i].fault;
            if st.faulted {
                tele.faults[i] += 1;
            }
            let s = &sensors.corners[i];
            let a = if s.seat_accel_mps2.is_finite() {
                s.seat_accel_mps2
            } else {
                0.0
            };
            let sf = if s.spring_force_n.is_finite() {
                s.spring_force_n
            } else {
                0.0
            };
            dn_hat[i] = -(sf + f) + corner.unsprung_mass_kg as f64 * a;
            match load {
                Some(l) => dn[i] = l.0 as f64 - corner.static_load_n as f64,
                None => all_loads = false,
            }
            tele.currents_a[i] = current as f32;
            tele.forces_n[i] = f as f32;
        }
        tele.w_hat = wheel_load_variation(&dn_hat, v.q_st_n as f64) as f32;
        tele.w = if all_loads {
            wheel_load_variation(&dn, v.q_st_n as f64) as f32
        } else {
            f32::NAN
        };
        tele.ticks += 1;
        if settings.telemetry {
            messages.write(TelemetryMessage {
                vehicle: entity,
                telemetry: tele.clone(),
            });
        }
    }
}

/// What the plugin added to a body's `ExternalForce` at its last write, and when.
#[derive(Component, Default, Clone, Copy, Debug)]
pub struct MrdForceShare {
    force: Vec3,
    torque: Vec3,
    written: Option<bevy::ecs::change_detection::Tick>,
}

impl MrdForceShare {
    /// The force this plugin adds to the body, N.
    pub fn force(&self) -> Vec3 {
        self.force
    }
    /// The torque this plugin adds to the body, N m.
    pub fn torque(&self) -> Vec3 {
        self.torque
    }
}

/// [`MrdSet::Apply`]: add the damper forces to the bodies' `ExternalForce`.
#[allow(clippy::type_complexity)]
pub fn apply(
    mut commands: Commands,
    ticks: SystemChangeTick,
    vehicles: Query<&MrdVehicle>,
    corners: Query<(&SuspensionCorner, &MrDamper, &CornerState)>,
    transforms: Query<&GlobalTransform>,
    mut bodies: Query<(&mut ExternalForce, &mut MrdForceShare)>,
    mut shares: Local<BTreeMap<Entity, (Vec3, Vec3)>>,
) {
    shares.clear();
    for v in &vehicles {
        let up = v.up.normalize_or(Vec3::Y);
        for &c in &v.corners {
            let Ok((corner, damper, st)) = corners.get(c) else {
                continue;
            };
            let (Ok(ts), Ok(tu)) = (
                transforms.get(corner.sprung),
                transforms.get(corner.unsprung),
            ) else {
                continue;
            };
            let f = up * st.force_n;
            let ms = world_point(ts, damper.sprung_mount);
            let mu = world_point(tu, damper.unsprung_mount);
            // Tension pulls the sprung mount down and the unsprung mount up.
            let e = shares.entry(corner.sprung).or_default();
            e.0 -= f;
            e.1 += (ms - ts.translation()).cross(-f);
            let e = shares.entry(corner.unsprung).or_default();
            e.0 += f;
            e.1 += (mu - tu.translation()).cross(f);
        }
    }
    // Bodies that had a share last tick and none now lose it too.
    for (entity, (force, torque)) in shares.iter() {
        match bodies.get_mut(*entity) {
            Ok((mut ef, mut share)) => {
                let user_wrote = share.written != Some(ef.last_changed());
                let (bf, bt) = if user_wrote {
                    (ef.force, ef.torque)
                } else {
                    (ef.force - share.force, ef.torque - share.torque)
                };
                ef.force = bf + *force;
                ef.torque = bt + *torque;
                share.force = *force;
                share.torque = *torque;
                share.written = Some(ticks.this_run());
            }
            Err(_) => {
                // First tick for this body: insert the components; the force starts next tick.
                commands.entity(*entity).insert((MrdForceShare::default(),));
                commands
                    .entity(*entity)
                    .entry::<ExternalForce>()
                    .or_default();
            }
        }
    }
}

/// Remove this plugin's force share from bodies whose dampers went away.
pub fn release_orphan_shares(
    ticks: SystemChangeTick,
    corners: Query<&SuspensionCorner, With<MrDamper>>,
    mut bodies: Query<(Entity, &mut ExternalForce, &mut MrdForceShare)>,
) {
    let used: Vec<Entity> = corners
        .iter()
        .flat_map(|c| [c.sprung, c.unsprung])
        .collect();
    for (e, mut ef, mut share) in &mut bodies {
        if !used.contains(&e) && (share.force != Vec3::ZERO || share.torque != Vec3::ZERO) {
            if share.written == Some(ef.last_changed()) {
                ef.force -= share.force;
                ef.torque -= share.torque;
            }
            share.force = Vec3::ZERO;
            share.torque = Vec3::ZERO;
            share.written = Some(ticks.this_run());
        }
    }
}

/// The optional CSV recorder of [`MrdPlugin::with_csv`].
#[derive(Resource)]
pub struct TelemetryCsv {
    w: csv::Writer<std::io::BufWriter<std::fs::File>>,
}

impl TelemetryCsv {
    fn create(path: &std::path::Path) -> std::io::Result<Self> {
        if let Some(dir) = path.parent() {
            if !dir.as_os_str().is_empty() {
                std::fs::create_dir_all(dir)?;
            }
        }
        let mut w = csv::Writer::from_writer(std::io::BufWriter::new(std::fs::File::create(path)?));
        w.write_record([
            "tick",
            "vehicle",
            "w",
            "w_hat",
            "i_fl_a",
            "i_fr_a",
            "i_rl_a",
            "i_rr_a",
            "f_fl_n",
            "f_fr_n",
            "f_rl_n",
            "f_rr_n",
            "faults_fl",
            "faults_fr",
            "faults_rl",
            "faults_rr",
        ])?;
        Ok(Self { w })
    }
}

/// Write each vehicle's telemetry to the CSV recorder.
pub fn record_csv(mut rec: ResMut<TelemetryCsv>, vehicles: Query<(Entity, &VehicleTelemetry)>) {
    for (e, t) in &vehicles {
        let mut row = vec![
            t.ticks.to_string(),
            format!("{e:?}"),
            t.w.to_string(),
            t.w_hat.to_string(),
        ];
        row.extend(t.currents_a.iter().map(|x| x.to_string()));
        row.extend(t.forces_n.iter().map(|x| x.to_string()));
        row.extend(t.faults.iter().map(|x| x.to_string()));
        if let Err(err) = rec.w.write_record(&row) {
            eprintln!("mrd: telemetry CSV: {err}");
        }
    }
    let _ = rec.w.flush();
}
