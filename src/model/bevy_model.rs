//! `--model bevy`: the scenario's vehicle spawned from its URDF into a headless bevy App
//! (`MinimalPlugins`, bevy_rapier3d, [`mrd::bevy::MrdPlugin`]) over the scenario's ground, the
//! path a bevy developer embeds. The plugin runs the controller, coil lag, damper law and tyres;
//! this module builds the world and reads the telemetry into the same ride metrics, time series
//! and summary as the other models.
//!
//! The ground: a rig's four posts are kinematic cuboids moved with the excitation (each tick the
//! post is sent to where the road will be at the end of the step, so that the tyres see the road
//! of the current time, as in the other models); a road is the terrain's heightfield collider.
//! The vehicle starts at its static ride height over the mean road height under its wheels.

use std::time::{Duration, Instant};

use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use bevy_rapier3d::prelude::*;
use mrd::bevy::{
    ControllerOptions, MrdPlugin, MrdSet, SpawnUrdfVehicle, SpawnedVehicle, UrdfVehicle,
    VehicleController, VehicleSensorNoise, VehicleTelemetry, URDF_TO_BEVY,
};
use mrd::control::Controller;
use mrd::metrics::{RideMetrics, RideSample};

use crate::input::scenario::Scenario;
use crate::input::urdf::HonkerUrdf;
use crate::model::params::VehicleParams;
use crate::model::plant::Road;
use crate::model::sim::{Recorder, Row, RunSummary};
use crate::Error;

/// Half height of a rig post, m (as the rapier model's).
const POST_HALF_HEIGHT: f32 = 0.05;

/// A URDF point (x forward, y left, z up; m) in bevy's world.
pub fn to_bevy(x: f64, y: f64, z: f64) -> Vec3 {
    URDF_TO_BEVY * Vec3::new(x as f32, y as f32, z as f32)
}

/// A vehicle's rig: its four posts and the road that moves them (on the vehicle entity).
#[derive(Component)]
pub struct Rig {
    road: Road,
    params: VehicleParams,
    /// The post entities, FL FR RL RR.
    pub posts: [Entity; 4],
    xy: [[f64; 2]; 4],
    offset: Vec3,
    dt: f64,
    tick: u64,
}

/// A scenario's driver (`[drive]`): [`crate::model::manoeuvre::steering_rad`] along the manoeuvre's path, on the vehicle
/// entity beside its [`mrd::bevy::SpeedHold`].
#[derive(Component)]
pub struct Driver {
    /// The path, from the vehicle's start.
    pub manoeuvre: crate::model::manoeuvre::Manoeuvre,
    /// The vehicle's body.
    pub body: Entity,
    /// Where the path's origin is in bevy's world as spawned, m (the rear axle's centre at the
    /// start).
    pub origin: Vec3,
    /// The body's centre of mass ahead of the rear axle, m.
    pub rear_axle_offset_m: f64,
    /// Wheelbase, m.
    pub wheelbase_m: f64,
}

/// Steer each [`Driver`]'s vehicle along its path.
fn steer(
    drivers: Query<(&Driver, &mut mrd::bevy::DriveInput)>,
    bodies: Query<(&Transform, &Velocity)>,
    origin: Option<Res<mrd::bevy::FloatingOrigin>>,
) {
    let moved = origin.map_or(Vec3::ZERO, |o| o.moved_m.as_vec3());
    for (d, mut input) in drivers {
        let Ok((t, v)) = bodies.get(d.body) else {
            continue;
        };
        // The road's frame: URDF axes from the path's origin.
        let to_road = URDF_TO_BEVY.inverse();
        let heading = to_road * (t.rotation * Vec3::X);
        let h = [heading.x as f64, heading.y as f64];
        let n = h[0].hypot(h[1]).max(1e-9);
        let body = to_road * (t.translation + moved - d.origin);
        let rear = [
            body.x as f64 - d.rear_axle_offset_m * h[0] / n,
            body.y as f64 - d.rear_axle_offset_m * h[1] / n,
        ];
        let speed = v.linear.length() as f64;
        input.steering_rad = crate::model::manoeuvre::steering_rad(
            &d.manoeuvre,
            rear,
            h[1].atan2(h[0]),
            speed,
            d.wheelbase_m,
        ) as f32;
    }
}

/// Send each post to the road height at the end of this tick's step.
fn move_posts(mut rigs: Query<&mut Rig>, mut posts: Query<&mut Transform>) {
    for mut rig in &mut rigs {
        rig.tick += 1;
        let t = rig.tick as f64 * rig.dt;
        let (z, _) = rig.road.at(t, &rig.params);
        for i in 0..4 {
            if let Ok(mut tf) = posts.get_mut(rig.posts[i]) {
                tf.translation = to_bevy(rig.xy[i][0], rig.xy[i][1], z[i]) + rig.offset
                    - Vec3::Y * POST_HALF_HEIGHT;
            }
        }
    }
}

/// The ride metrics and rows of a vehicle's run, filled every tick from its telemetry (on the
/// vehicle entity).
#[derive(Component)]
pub struct RunRecord {
    metrics: RideMetrics,
    /// The time series.
    pub rows: Vec<Row>,
    keep_rows: bool,
    body: Entity,
    seat: Vec3,
    dt: f64,
    prev_seat_v: Option<f32>,
    /// Sum and count of W over every tick (settling included), for comparing runs of any length.
    w_all: (f64, u64),
    /// The last W, and the ticks recorded.
    last_w: f64,
}

impl RunRecord {
    /// The ride metrics so far.
    pub fn ride(&self) -> mrd::metrics::RideSummary {
        self.metrics.summary()
    }

    /// Mean W over every tick recorded, settling included (NaN before the first).
    pub fn mean_w_all(&self) -> f64 {
        self.w_all.0 / self.w_all.1 as f64
    }

    /// Ticks recorded.
    pub fn ticks(&self) -> u64 {
        self.w_all.1
    }

    /// W at the last tick.
    pub fn last_w(&self) -> f64 {
        self.last_w
    }
}

fn record(
    mut vehicles: Query<(&mut RunRecord, &VehicleTelemetry)>,
    bodies: Query<(&Transform, &Velocity)>,
) {
    for (mut rec, t) in &mut vehicles {
        if t.ticks == 0 {
            continue;
        }
        let Ok((tf, v)) = bodies.get(rec.body) else {
            continue;
        };
        let p = tf.translation + tf.rotation * rec.seat;
        // The body is the root link: its centre of mass is its origin in the URDF.
        let vs = (v.linear + v.angular.cross(p - tf.translation)).y;
        let dt = rec.dt;
        let accel = match rec.prev_seat_v {
            Some(prev) if dt > 0.0 => ((vs - prev) as f64) / dt,
            _ => 0.0,
        };
        rec.prev_seat_v = Some(vs);
        let t_s = (t.ticks - 1) as f64 * dt;
        let (w, w_hat) = rec.metrics.push(&RideSample {
            t_s,
            dn_n: t.dn_n,
            dn_hat_n: t.dn_hat_n,
            seat_accel_mps2: accel,
            travel_m: t.travel_m,
            airborne: t.airborne,
        });
        rec.w_all.0 += w;
        rec.w_all.1 += 1;
        rec.last_w = t.w;
        if rec.keep_rows {
            let row = Row {
                t_s,
                w,
                w_hat,
                dn_n: t.dn_n,
                dn_hat_n: t.dn_hat_n,
                v_mps: t.damper_velocity_mps,
                force_n: t.forces_n,
                current_a: t.currents_a,
                fault: t.fault,
            };
            rec.rows.push(row);
        }
    }
}

/// The bevy model's systems: the rig posts' motion (before the plugin senses) and the ride
/// record (after it applies). Headless and rendered apps add it alike.
pub struct BevyModelPlugin;

impl Plugin for BevyModelPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(FixedUpdate, (move_posts, steer).chain().in_set(MrdSet::First))
            .add_systems(FixedUpdate, record.in_set(MrdSet::Last));
    }
}

/// Add bevy_rapier3d (in `FixedUpdate`, one step of `dt` s per tick), `MrdPlugin` and
/// [`BevyModelPlugin`] to an app that has bevy's time and transforms.
pub fn add_physics(app: &mut App, dt: f64) {
    app.add_plugins(RapierPhysicsPlugin::<NoUserData>::default().in_fixed_schedule())
        .add_plugins(MrdPlugin::default().with_telemetry(false))
        .add_plugins(BevyModelPlugin)
        .insert_resource(Time::<Fixed>::from_seconds(dt))
        .insert_resource(TimestepMode::Fixed { dt: dt as f32, substeps: 1 });
}

/// Once the app has been updated (its physics context exists): gravity (m/s², along -y) and
/// rapier's solver iterations.
pub fn configure_physics(world: &mut World, gravity: f64, solver_iterations: usize) {
    let mut q = world.query::<&mut RapierConfiguration>();
    for mut c in q.iter_mut(world) {
        c.gravity = Vec3::NEG_Y * gravity as f32;
    }
    let mut q = world.query::<&mut bevy_rapier3d::plugin::context::RapierContextSimulation>();
    for mut sim in q.iter_mut(world) {
        sim.integration_parameters.num_solver_iterations = solver_iterations.max(1);
    }
}

/// A headless bevy App (`MinimalPlugins`, `TransformPlugin`, bevy_rapier3d in `FixedUpdate`,
/// `MrdPlugin`, [`BevyModelPlugin`]) stepping `dt` (s) per update, with gravity `gravity` (m/s²,
/// along -y) and rapier's solver iterations; updated once, so that the physics context exists.
pub fn headless_app(dt: f64, gravity: f64, solver_iterations: usize) -> App {
    let mut app = App::new();
    app.add_plugins(MinimalPlugins)
        .add_plugins(TransformPlugin)
        .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(dt)));
    add_physics(&mut app, dt);
    app.finish();
    app.cleanup();
    app.update();
    configure_physics(app.world_mut(), gravity, solver_iterations);
    app
}

/// One vehicle of a bevy world and its ground.
#[derive(Clone, Debug)]
pub struct Lane {
    /// The spawned vehicle.
    pub vehicle: SpawnedVehicle,
    /// The rig's posts, on a rig.
    pub posts: Option<[Entity; 4]>,
    /// The terrain's collider, on a road.
    pub terrain: Option<Entity>,
}

/// What the bevy model does not simulate, refused before anything is spawned.
fn refuse_what_bevy_lacks(s: &Scenario) -> Result<(), Error> {
    if s.injected_failure.is_some() {
        return Err(Error::Usage(format!(
            "{}: `damper_faults.inject_corner`: the bevy model injects no damper failures (use \
             --model reference or rapier; its monitor runs with `monitor = true`)",
            s.source
        )));
    }
    if s.noise.look_ahead_m > 0.0 {
        return Err(Error::Usage(format!(
            "{}: `sensors.look_ahead_m`: the bevy model has no look-ahead road sensor (use \
             --model reference or rapier)",
            s.source
        )));
    }
    Ok(())
}

/// The ground at `offset`: a profile road's heightfield collider, or else the rig's four posts
/// under the wheels at `xy` (m, the road's frame) with their tops at `z0` (m).
fn spawn_ground(
    world: &mut World,
    road: &Road,
    hf: Option<terrain::HeightField>,
    xy: [[f64; 2]; 4],
    z0: [f64; 4],
    offset: Vec3,
) -> (Option<[Entity; 4]>, Option<Entity>) {
    match (road, hf) {
        (Road::Profile { .. }, Some(hf)) => {
            let (collider, [x, y, z]) = hf.to_collider();
            let terrain = world
                .spawn((
                    RigidBody::Fixed,
                    collider,
                    Transform::from_translation(Vec3::new(x, y, z) + offset),
                ))
                .id();
            (None, Some(terrain))
        }
        _ => {
            let posts = [0, 1, 2, 3].map(|i| {
                world
                    .spawn((
                        RigidBody::KinematicPositionBased,
                        Collider::cuboid(0.4, POST_HALF_HEIGHT, 0.3),
                        Velocity::default(),
                        Transform::from_translation(
                            to_bevy(xy[i][0], xy[i][1], z0[i]) + offset
                                - Vec3::Y * POST_HALF_HEIGHT,
                        ),
                    ))
                    .id()
            });
            (Some(posts), None)
        }
    }
}

/// Spawn the scenario's vehicle with `controller` at static ride height on its own ground (rig
/// posts or the terrain heightfield), all shifted by `offset` (bevy world, m), into `world`.
pub fn populate(
    world: &mut World,
    s: &Scenario,
    controller: Box<dyn Controller>,
    offset: Vec3,
    keep_rows: bool,
) -> Result<Lane, Error> {
    refuse_what_bevy_lacks(s)?;
    let mut urdf = HonkerUrdf::for_scenario(s.urdf.as_ref())?;
    if let Some(f) = s.leaf_friction {
        urdf.leaf_friction = [Some(f); 4];
    }
    let p = urdf.params;
    let (road, hf) = crate::model::road_and_ground(s, &p, true)?;
    let dt = s.dt_s;
    let (speed, start) = road.speed_and_start();
    let (z0, _) = road.at(0.0, &p);
    let body_x = start + p.rear_axle_offset_m;
    let xy = p.wheel_xy_m(start);
    let (posts, terrain) = spawn_ground(world, &road, hf, xy, z0, offset);
    let [f, r] = &s.dampers;
    let spec = UrdfVehicle::new(urdf)
        .with_controller(controller.name().to_string())
        .with_dampers([f.clone(), f.clone(), r.clone(), r.clone()])
        .with_lag_tau_s(if s.lag { s.lag_tau_s as f32 } else { 0.0 })
        .with_velocity(to_bevy(s.drive.map_or(speed, |d| d.speed_mps), 0.0, 0.0))
        .with_grip(s.drive.is_some());
    let ground_z = z0.iter().sum::<f64>() / 4.0;
    let pose = Transform::from_translation(
        to_bevy(body_x, 0.0, ground_z + spec.static_ride_height_m() as f64) + offset,
    );
    let vehicle = world.spawn_urdf_vehicle(&spec, pose)?;
    let body = vehicle.links.get(&spec.urdf.body_link).copied().unwrap_or(Entity::PLACEHOLDER);
    if posts.is_none() {
        // On a road the world's origin follows the vehicle (the last spawned, of several lanes
        // driving together): f32 positions 10 km out would round its travel (see
        // `mrd::bevy::FloatingOrigin`).
        world.insert_resource(mrd::bevy::FloatingOrigin::following(body));
    } else {
        world.remove_resource::<mrd::bevy::FloatingOrigin>();
    }
    let mut e = world.entity_mut(vehicle.vehicle);
    if s.damper_monitor {
        e.insert(mrd::bevy::DamperMonitoring);
    }
    e.insert((
        VehicleController(controller),
        ControllerOptions(s.controller),
        VehicleSensorNoise(s.noise),
        RunRecord {
            metrics: RideMetrics::new(p.q_st_n(), p.static_tyre_load_n(), s.settle_s, dt),
            rows: Vec::new(),
            keep_rows,
            body,
            seat: Vec3::new(s.seat_x_m as f32, s.seat_y_m as f32, 0.0),
            dt,
            prev_seat_v: None,
            w_all: (0.0, 0),
            last_w: 0.0,
        },
    ));
    if let Some(posts) = posts {
        e.insert(Rig { road, params: p, posts, xy, offset, dt, tick: 0 });
    }
    if let Some(d) = s.drive {
        e.insert((
            mrd::bevy::SpeedHold::new(d.speed_mps as f32),
            Driver {
                manoeuvre: d.manoeuvre,
                body,
                origin: to_bevy(start, 0.0, ground_z) + offset,
                rear_axle_offset_m: p.rear_axle_offset_m,
                wheelbase_m: p.wheelbase_m(),
            },
        ));
    }
    Ok(Lane { vehicle, posts, terrain })
}

/// One lane per controller, `gap_m` apart along bevy's z (the vehicle's right), each with its own
/// copy of the ground: [`populate`] for each, in order.
pub fn populate_lanes(
    world: &mut World,
    s: &Scenario,
    controllers: &[String],
    gap_m: f32,
) -> Result<Vec<Lane>, Error> {
    let p = crate::app::jobs::vehicle_params(s)?;
    let mut lanes = Vec::with_capacity(controllers.len());
    for (k, name) in controllers.iter().enumerate() {
        let ctrl = crate::app::jobs::make_controller(name, s, &p)?;
        lanes.push(populate(world, s, ctrl, Vec3::Z * k as f32 * gap_m, false)?);
    }
    Ok(lanes)
}

/// A headless bevy App with the scenario's vehicle on its ground, ready to step one physics step
/// per `update()`.
pub struct BevyHonker {
    /// The app.
    pub app: App,
    /// The spawned vehicle.
    pub vehicle: SpawnedVehicle,
    steps: u64,
}

impl BevyHonker {
    /// The scenario's vehicle with `controller`, at static ride height on the scenario's ground.
    pub fn new(
        s: &Scenario,
        controller: Box<dyn Controller>,
        keep_rows: bool,
    ) -> Result<Self, Error> {
        let g = crate::app::jobs::vehicle_params(s)?.gravity_mps2;
        let mut app = headless_app(s.dt_s, g, s.rapier_solver_iterations);
        let lane = populate(app.world_mut(), s, controller, Vec3::ZERO, keep_rows)?;
        Ok(Self { app, vehicle: lane.vehicle, steps: 0 })
    }

    /// One physics step (one app update).
    pub fn step(&mut self) {
        self.step_many(1);
    }

    /// `n` physics steps, as many to an app update as bevy's virtual clock lets through (it
    /// advances at most `Time<Virtual>::max_delta`, 0.25 s by default, an update: a longer
    /// update would run fewer fixed ticks than asked).
    pub fn step_many(&mut self, n: u64) {
        let dt = self.app.world().resource::<Time<Fixed>>().timestep();
        let max = self.app.world().resource::<Time<Virtual>>().max_delta();
        let per_update = ((max.as_secs_f64() / dt.as_secs_f64()).floor() as u64).max(1);
        let mut left = n;
        while left > 0 {
            let k = left.min(per_update);
            self.app.insert_resource(TimeUpdateStrategy::ManualDuration(dt * k as u32));
            self.app.update();
            left -= k;
        }
        self.steps += n;
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Keep every step's row in the vehicle's [`RunRecord`] from now on (for a time series), or
    /// stop keeping them.
    pub fn keep_rows(&mut self, keep: bool) {
        if let Some(mut rec) = self.app.world_mut().get_mut::<RunRecord>(self.vehicle.vehicle) {
            rec.keep_rows = keep;
        }
    }

    /// The rows kept since the last call (see [`Self::keep_rows`]), taken out of the record.
    pub fn take_rows(&mut self) -> Vec<Row> {
        self.app
            .world_mut()
            .get_mut::<RunRecord>(self.vehicle.vehicle)
            .map(|mut rec| std::mem::take(&mut rec.rows))
            .unwrap_or_default()
    }

    /// The vehicle's record so far.
    pub fn record(&self) -> &RunRecord {
        self.app.world().get::<RunRecord>(self.vehicle.vehicle).expect("the vehicle has its record")
    }
}

/// Run a scenario on its bevy model `m` ([`BevyHonker::new`], not yet stepped); `recorder` gets
/// every step's row.
/// `progress` is told the steps done after each app update.
pub fn run(
    s: &Scenario,
    mut m: BevyHonker,
    recorder: Option<&mut dyn Recorder>,
    progress: &mut dyn FnMut(u64),
) -> Result<RunSummary, Error> {
    let name = m
        .app
        .world()
        .get::<mrd::bevy::MrdVehicle>(m.vehicle.vehicle)
        .map(|v| v.controller.clone())
        .unwrap_or_default();
    let p = crate::app::jobs::vehicle_params(s)?;
    m.keep_rows(recorder.is_some());
    let steps = s.steps();
    let start = Instant::now();
    // Many fixed ticks per app update: the plugin and bevy_rapier run in `FixedUpdate`, once per
    // physics step, whatever the frame; fewer frames spare the main schedule's own work.
    const PER_UPDATE: u64 = 100;
    let mut left = steps;
    let recording_s = match recorder {
        // The rows go to the recorder, on a thread of its own, as they come (a long run keeps
        // none of them); the time the app waits for it is left out of the run's own, as in the
        // run loop.
        Some(rec) => {
            let (result, waited_s) = crate::model::sim::record_beside(rec, |batch| {
                let n = left.min(PER_UPDATE);
                m.step_many(n);
                left -= n;
                progress(steps - left);
                batch.extend_from_slice(&m.take_rows());
                left > 0
            });
            result?;
            waited_s
        }
        None => {
            while left > 0 {
                let n = left.min(PER_UPDATE);
                m.step_many(n);
                left -= n;
                progress(steps - left);
            }
            0.0
        }
    };
    let wall_s = (start.elapsed().as_secs_f64() - recording_s).max(1e-9);
    let world = m.app.world();
    let rec = m.record();
    let tele = world.get::<VehicleTelemetry>(m.vehicle.vehicle).cloned().unwrap_or_default();
    let faults = tele.faults.map(|f| f as u64);
    let sim_s = steps as f64 * s.dt_s;
    Ok(RunSummary {
        ride: rec.ride(),
        faults: faults.iter().sum(),
        faults_per_corner: faults,
        // (the plugin keeps the controller; its telemetry does not carry solver failures)
        solver_failures: 0,
        damper_failures: tele.damper_failure,
        // the telemetry keeps which corners failed, not when
        damper_failure_detected_s: [None; 4],
        sim_s,
        wall_s,
        real_time_factor: sim_s / wall_s,
        steps,
        scenario: s.name.clone(),
        scenario_file: s.source.clone(),
        controller: name,
        model: "bevy".into(),
        dampers: s.damper_names.clone(),
        version: env!("CARGO_PKG_VERSION").to_string(),
        q_st_n: p.q_st_n(),
        dt_s: s.dt_s,
        peak_rss_mb: crate::model::sim::peak_rss_mb(),
    })
}
