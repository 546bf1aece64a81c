//! `MrdPlugin` in a headless app with bevy_rapier3d, `MinimalPlugins` and manual time.
#![cfg(feature = "bevy")]
#![allow(clippy::needless_range_loop)]

use std::time::Duration;

use bevy::ecs::schedule::{LogLevel, ScheduleBuildSettings};
use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use bevy_rapier3d::prelude::*;
use mrd::bevy::{
    CornerState, MrDamper, MrdForceShare, MrdPlugin, MrdVehicle, SuspensionCorner, VehicleTelemetry,
};

mod common;
use common::{spawn_car, USER_FORCE};

const HZ: f64 = 500.0;

fn app() -> App {
    let mut app = App::new();
    app.add_plugins(MinimalPlugins)
        .add_plugins(TransformPlugin)
        .add_plugins(RapierPhysicsPlugin::<NoUserData>::default().in_fixed_schedule())
        .insert_resource(Time::<Fixed>::from_hz(HZ))
        .add_plugins(MrdPlugin::default().with_default_damper("hardware-like"))
        .insert_resource(TimestepMode::Fixed { dt: (1.0 / HZ) as f32, substeps: 1 })
        .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(1.0 / HZ)));
    app.edit_schedule(FixedUpdate, |s| {
        s.set_build_settings(ScheduleBuildSettings {
            ambiguity_detection: LogLevel::Error,
            ..default()
        });
    });
    app.world_mut().spawn((
        RigidBody::Fixed,
        Collider::cuboid(50.0, 0.1, 50.0),
        Transform::from_xyz(0.0, -0.1, 0.0),
    ));
    app
}

fn run(app: &mut App, ticks: usize, mut each: impl FnMut(&mut App)) {
    for _ in 0..ticks {
        app.update();
        each(app);
    }
}

#[test]
fn dampers_only_dissipate_and_the_users_force_survives() {
    // the paper's controller and the model-based ones (designed for the Honker: the toy car is not
    // their vehicle, which is what a user who names them without a `VehicleModel` gets)
    for name in ["wheel-load", "clipped-lq", "mpc"] {
        let mut app = app();
        let (vehicle, body) = spawn_car(app.world_mut(), 0.0, name);
        let mut checked = 0;
        let mut max_current = 0.0f64;
        run(&mut app, 600, |app| {
            let t = app.world().get::<VehicleTelemetry>(vehicle).unwrap();
            max_current = t.currents_a.iter().fold(max_current, |a, b| a.max(*b));
            let mut q = app.world_mut().query::<&CornerState>();
            for st in q.iter(app.world()) {
                let p = st.force_n as f64 * st.sensors.damper_velocity_mps;
                assert!(
                    p >= -1e-6,
                    "{name}: damper power {p} W < 0 (force {} N, v {} m/s)",
                    st.force_n,
                    st.sensors.damper_velocity_mps
                );
                checked += 1;
            }
            let ef = *app.world().get::<ExternalForce>(body).unwrap();
            if let Some(share) = app.world().get::<MrdForceShare>(body) {
                let user = ef.force - share.force();
                assert!((user - USER_FORCE).length() < 1e-3, "{name}: user force became {user:?}");
            }
        });
        assert!(checked > 1000, "{name}: only {checked} corner-ticks checked");
        let t = app.world().get::<VehicleTelemetry>(vehicle).unwrap();
        assert!(t.ticks > 200 && t.w_hat.is_finite(), "{name}: telemetry {t:?}");
        assert!(max_current > 0.0, "{name}: no current ever commanded: {t:?}");
    }
}

#[test]
fn removing_a_damper_stops_its_force() {
    let mut app = app();
    let (vehicle, _) = spawn_car(app.world_mut(), 0.0, "firm");
    run(&mut app, 200, |_| {});
    let corner = app.world().get::<MrdVehicle>(vehicle).unwrap().corners[0];
    let wheel = app.world().get::<SuspensionCorner>(corner).unwrap().unsprung;
    let before = app.world().get::<ExternalForce>(wheel).unwrap().force;
    app.world_mut().entity_mut(corner).remove::<MrDamper>();
    run(&mut app, 5, |_| {});
    let after = app.world().get::<ExternalForce>(wheel).unwrap().force;
    assert!(
        after.length() < 1e-6,
        "wheel force {after:?} after removing its damper (was {before:?})"
    );
}

/// Bodies moved by a script instead of a physics engine: the plugin's inputs are then exactly the
/// same from run to run. (Two identical bevy_rapier apps in one process were seen to differ in
/// the last bits from the second tick on: that is the physics backend's own ordering, not this
/// plugin's.)
#[derive(Component)]
struct Scripted {
    phase: f32,
    amplitude: f32,
}

fn script(
    time: Res<Time>,
    mut q: Query<(&Scripted, &mut Transform, &mut GlobalTransform, &mut Velocity)>,
) {
    let t = time.elapsed_secs();
    for (s, mut tr, mut gt, mut v) in &mut q {
        let w = 2.0 * std::f32::consts::PI * 3.0;
        tr.translation.y = 0.5 + s.amplitude * (w * t + s.phase).sin();
        v.linear = Vec3::new(0.0, s.amplitude * w * (w * t + s.phase).cos(), 0.0);
        *gt = GlobalTransform::from(*tr);
    }
}

fn scripted_app() -> App {
    let mut app = App::new();
    app.add_plugins(MinimalPlugins)
        .add_plugins(MrdPlugin::default())
        .insert_resource(Time::<Fixed>::from_hz(HZ))
        .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(1.0 / HZ)))
        .add_systems(FixedUpdate, script.in_set(mrd::bevy::MrdSet::First));
    app.edit_schedule(FixedUpdate, |s| {
        s.set_build_settings(ScheduleBuildSettings {
            ambiguity_detection: LogLevel::Error,
            ..default()
        });
    });
    app
}

fn spawn_scripted(world: &mut World, controller: &str, phase: f32) -> Entity {
    let body = world
        .spawn((
            Scripted { phase, amplitude: 0.0 },
            Transform::default(),
            GlobalTransform::default(),
            Velocity::zero(),
        ))
        .id();
    let mut corners = [Entity::PLACEHOLDER; 4];
    for (i, c) in corners.iter_mut().enumerate() {
        let wheel = world
            .spawn((
                Scripted { phase: phase + i as f32, amplitude: 0.03 },
                Transform::default(),
                GlobalTransform::default(),
                Velocity::zero(),
            ))
            .id();
        *c = world
            .spawn((
                SuspensionCorner {
                    sprung: body,
                    unsprung: wheel,
                    sprung_seat: Vec3::ZERO,
                    unsprung_seat: Vec3::ZERO,
                    spring_rate_npm: 30_000.0,
                    unsprung_mass_kg: 40.0,
                    static_load_n: 2354.0,
                },
                MrDamper::default(),
            ))
            .id();
    }
    world
        .spawn(MrdVehicle { corners, q_st_n: 9417.6, controller: controller.into(), up: Vec3::Y })
        .id()
}

#[test]
fn two_vehicles_run_side_by_side_without_sharing_state_and_runs_repeat_bit_for_bit() {
    let telemetry = || {
        let mut app = scripted_app();
        let a = spawn_scripted(app.world_mut(), "wheel-load", 0.0);
        let b = spawn_scripted(app.world_mut(), "soft", 1.0);
        let mut trace = Vec::new();
        run(&mut app, 400, |app| {
            let ta = app.world().get::<VehicleTelemetry>(a).unwrap().clone();
            let tb = app.world().get::<VehicleTelemetry>(b).unwrap().clone();
            trace.push((
                ta.w_hat.to_bits(),
                ta.currents_a.map(f64::to_bits),
                tb.currents_a.map(f64::to_bits),
            ));
        });
        trace
    };
    let first = telemetry();
    let second = telemetry();
    let diff = first.iter().zip(&second).position(|(a, b)| a != b);
    assert!(diff.is_none(), "the same inputs gave different telemetry from tick {diff:?}");
    let soft_zero = first.iter().all(|(_, _, b)| b.iter().all(|i| f64::from_bits(*i) == 0.0));
    assert!(soft_zero, "the soft vehicle's currents moved: it shares state with the other");
    assert!(
        first.iter().any(|(_, a, _)| a.iter().any(|i| f64::from_bits(*i) > 0.0)),
        "wheel-load never commanded current"
    );
}

#[test]
fn nan_in_a_sensor_faults_that_corner_only() {
    let mut app = app();
    let (vehicle, _) = spawn_car(app.world_mut(), 0.0, "wheel-load");
    fn poison(v: Query<&MrdVehicle>, mut c: Query<&mut CornerState>) {
        for v in &v {
            if let Ok(mut st) = c.get_mut(v.corners[1]) {
                st.sensors.seat_accel_mps2 = f64::NAN;
            }
        }
    }
    app.add_systems(FixedUpdate, poison.after(mrd::bevy::sense).before(mrd::bevy::control));
    run(&mut app, 100, |_| {});
    let t = app.world().get::<VehicleTelemetry>(vehicle).unwrap();
    assert!(t.faults[1] > 90, "FR faults {:?}", t.faults);
    assert_eq!(t.faults[0] + t.faults[2] + t.faults[3], 0, "other corners faulted: {:?}", t.faults);
    assert_eq!(t.currents_a[1], 0.0, "FR current {} A", t.currents_a[1]);
    assert!(t.w_hat.is_finite());
}

#[test]
fn the_ambiguity_check_is_armed() {
    // Two unordered systems writing one resource must make the schedule refuse to build: the
    // other tests run with the same settings, so their passing means the plugin has none.
    #[derive(Resource, Default)]
    struct Shared(u32);
    fn a(mut s: ResMut<Shared>) {
        s.0 += 1;
    }
    fn b(mut s: ResMut<Shared>) {
        s.0 *= 2;
    }
    let mut app = scripted_app();
    app.init_resource::<Shared>().add_systems(FixedUpdate, (a, b));
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        for _ in 0..3 {
            app.update();
        }
    }));
    assert!(r.is_err(), "an ambiguous pair was accepted: the check would not catch the plugin's");
}

#[test]
fn the_csv_recorder_writes_one_row_per_vehicle_and_tick() {
    let path = std::env::temp_dir().join(format!("mrd-telemetry-{}.csv", std::process::id()));
    let mut app = App::new();
    app.add_plugins(MinimalPlugins)
        .add_plugins(MrdPlugin::default().with_csv(&path))
        .insert_resource(Time::<Fixed>::from_hz(HZ))
        .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(1.0 / HZ)))
        .add_systems(FixedUpdate, script.in_set(mrd::bevy::MrdSet::First));
    spawn_scripted(app.world_mut(), "wheel-load", 0.0);
    run(&mut app, 50, |_| {});
    drop(app);
    let text = std::fs::read_to_string(&path).unwrap();
    let rows = text.lines().count() - 1;
    assert!((45..=50).contains(&rows), "{rows} rows for 50 ticks:\n{text}");
    assert!(text.starts_with("tick,vehicle,w,w_hat,"), "{}", &text[..40]);
}

/// The same bevy_rapier car run twice in fresh apps gives the same telemetry at every tick, to
/// the bit (the plugin's per-body bookkeeping is ordered by entity, so the first tick's component
/// insertions, and so rapier's order of bodies, do not depend on a hash seed).
#[test]
fn a_rapier_car_repeats_bit_for_bit_in_fresh_apps() {
    let trace = || {
        let mut app = app();
        let (vehicle, body) = spawn_car(app.world_mut(), 0.3, "wheel-load");
        let mut out = Vec::new();
        run(&mut app, 300, |app| {
            let t = app.world().get::<VehicleTelemetry>(vehicle).unwrap();
            let v = app.world().get::<Velocity>(body).unwrap();
            out.push((
                t.w_hat.to_bits(),
                t.currents_a.map(f64::to_bits),
                t.forces_n.map(f64::to_bits),
                v.linear.to_array().map(f32::to_bits),
            ));
        });
        out
    };
    let (a, b) = (trace(), trace());
    let first = a.iter().zip(&b).position(|(x, y)| x != y);
    assert!(first.is_none(), "the runs part at tick {first:?}");
}

/// The plugin's control system is the core's suspension step: fed the sensors the plugin saw at
/// each tick, a [`mrd::suspension::Suspension`] stepped by hand gives the same forces and currents
/// bit for bit, with a hysteretic damper (its state must advance every tick) and the coil lag.
#[test]
fn the_plugin_steps_the_cores_suspension() {
    use mrd::control::{controller_by_name, ControllerConfig, Sensors};
    use mrd::damper::DamperFile;
    use mrd::suspension::{corner_laws, Suspension};
    let mut app = scripted_app();
    let vehicle = spawn_scripted(app.world_mut(), "wheel-load", 0.0);
    let corners = app.world().get::<MrdVehicle>(vehicle).unwrap().corners;
    let law = DamperFile::named_or_file("spencer-bouc-wen").unwrap().law;
    for c in corners {
        app.world_mut().get_mut::<MrDamper>(c).unwrap().law = Some(law.clone());
    }
    let mut cfg = ControllerConfig::default();
    cfg.wheel_load.front_axle_mass_kg = 80.0;
    cfg.wheel_load.rear_axle_mass_kg = 80.0;
    let mut ctrl = controller_by_name("wheel-load", &cfg).unwrap();
    let mut direct = Suspension::new(
        corner_laws(&law, &law, &*ctrl),
        MrDamper::default().lag_tau_s as f64, // the component's f32 time constant
        true,
        cfg.wheel_load,
    );
    let mut compared = 0;
    let mut moved = false;
    for _ in 0..300 {
        app.update();
        let w = app.world();
        let ticks = w.get::<VehicleTelemetry>(vehicle).unwrap().ticks;
        if ticks == 0 {
            continue;
        }
        let states = corners.map(|c| w.get::<CornerState>(c).unwrap().clone());
        let sensors = Sensors {
            dt_s: 1.0 / HZ,
            corners: states.clone().map(|s| s.sensors),
            road_ahead_m: None,
        };
        let out = direct.step(&mut *ctrl, (ticks - 1) as f64 / HZ, &sensors);
        for i in 0..4 {
            assert_eq!(
                (states[i].force_n.to_bits(), states[i].current_a.to_bits()),
                ((out.force_n[i] as f32).to_bits(), (out.current_a[i] as f32).to_bits()),
                "tick {ticks} corner {i}: plugin {} N {} A, core {} N {} A",
                states[i].force_n,
                states[i].current_a,
                out.force_n[i],
                out.current_a[i]
            );
            moved |= out.current_a[i] > 0.1;
        }
        compared += 1;
    }
    assert!(compared > 250 && moved, "{compared} ticks compared, currents moved: {moved}");
}

/// A [`mrd::bevy::FloatingOrigin`] keeps a body's travel true far from the origin. Two balls 9 km
/// out, 10 m apart, coasting at 15 km/h without gravity for 5 s at 500 Hz: a step's 8.3 mm of
/// travel rounds, in f32 9 km out, to a whole number of 0.98 mm (measured: 6 % short). With the
/// origin following the first ball the distance driven is within 0.1 % of speed times time
/// (measured 0.07 % short: the app's first update runs no physics tick, 1.6 ticks of travel) and
/// the balls stay 10 m apart to the millimetre; without it, the same run is more than 1 % off
/// (so the run does show what the origin is for).
#[test]
fn the_floating_origin_keeps_travel_true_far_out() {
    let speed = 4.1667f32;
    let ticks = 2500;
    let drive = |origin: bool| -> (f64, f64) {
        let mut app = app();
        let ball = |x: f32| {
            (
                RigidBody::Dynamic,
                Collider::ball(0.2),
                GravityScale(0.0),
                Velocity::linear(Vec3::X * speed),
                Transform::from_xyz(x, 5.0, 0.0),
            )
        };
        let a = app.world_mut().spawn(ball(9000.0)).id();
        let b = app.world_mut().spawn(ball(9010.0)).id();
        if origin {
            app.insert_resource(mrd::bevy::FloatingOrigin::following(a));
        }
        run(&mut app, ticks, |_| {});
        let moved =
            app.world().get_resource::<mrd::bevy::FloatingOrigin>().map_or(0.0, |o| o.moved_m.x);
        let x = |e: Entity| app.world().get::<Transform>(e).unwrap().translation.x as f64;
        (x(a) + moved - 9000.0, x(b) - x(a))
    };
    let want = speed as f64 * ticks as f64 / HZ;
    let (driven, gap) = drive(true);
    assert!(
        (driven / want - 1.0).abs() < 1e-3 && (gap - 10.0).abs() < 1e-3,
        "with the origin following: drove {driven:.4} m (want {want:.4}), the balls {gap:.4} m apart"
    );
    let (driven_f32, _) = drive(false);
    eprintln!(
        "drove {driven:.4} m with the origin following, {driven_f32:.4} m without (want {want:.4})"
    );
    assert!(
        (driven_f32 / want - 1.0).abs() > 0.01,
        "without it: drove {driven_f32:.4} m (want {want:.4}): f32 9 km out did not round the travel"
    );
}

/// A floating origin that cannot follow (an entity that is not a physics root, a step that is
/// not a positive number) moves nothing: the app runs on, the body where rapier put it.
#[test]
fn a_floating_origin_that_cannot_follow_moves_nothing() {
    for bad in 0..2 {
        let mut app = app();
        let body = app
            .world_mut()
            .spawn((
                RigidBody::Dynamic,
                GravityScale(0.0),
                Velocity::linear(Vec3::X * 10.0),
                Transform::from_xyz(100.0, 5.0, 0.0),
            ))
            .id();
        let child =
            app.world_mut().spawn((Collider::ball(0.2), Transform::default(), ChildOf(body))).id();
        let mut origin = mrd::bevy::FloatingOrigin::following(body);
        match bad {
            0 => origin.follow = child,
            _ => origin.step_m = f32::NAN,
        }
        app.insert_resource(origin);
        run(&mut app, 50, |_| {});
        let x = app.world().get::<Transform>(body).unwrap().translation.x;
        let moved = app.world().resource::<mrd::bevy::FloatingOrigin>().moved_m;
        assert!(
            moved == bevy::math::DVec3::ZERO && (x - 101.0).abs() < 0.05,
            "case {bad}: the world moved by {moved:?}, the body is at x = {x} m (100 m + 50 ticks of 20 mm)"
        );
    }
}
