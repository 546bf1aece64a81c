//! The Honker driven in bevy: its tyres' grip, the drive and brake torques and the steering
//! against the textbook results they must reproduce on flat ground: F = m a within the friction
//! limit, sliding at mu g beyond it, coast-down by rolling resistance, standing on a slope below
//! the friction angle and sliding above it, the bicycle model's understeer gradient and the
//! friction limit of cornering.
//!
//! The vehicle: 2550 kg (body 2350, axles 2 x 40, wheels 4 x 30), wheels of 1.6 kg m² spin
//! inertia on a 0.40 m free radius, 22 mm of static tyre sag (6250 N on 284 kN/m).

mod common;

use bevy::prelude::*;
use bevy_rapier3d::prelude::*;
use honker::model::bevy_model::headless_app;
use mrd::bevy::{
    DriveInput, GroundFriction, SpawnUrdfVehicle, SpeedHold, TyreGripState, UrdfVehicle,
};

const DT: f64 = 1e-3;
const G: f32 = mrd::metrics::G_MPS2 as f32;
/// Total mass, kg.
const MASS_KG: f32 = 2550.0;
/// The four wheels' spin inertia, kg m².
const SPIN_INERTIA_KGM2: f32 = 4.0 * 1.6;

/// A Honker on a flat ground of friction `mu` (the tyres' own 0.9 when `None`) with gravity
/// tilted forward by `slope_rad` (a slope going down ahead), rolling at `speed_mps`.
struct Run {
    app: App,
    body: Entity,
    vehicle: Entity,
    corners: [Entity; 4],
}

impl Run {
    fn new(
        speed_mps: f32,
        mu: Option<f32>,
        slope_rad: f32,
        edit: impl Fn(&mut UrdfVehicle),
    ) -> Self {
        let mut app = headless_app(DT, G as f64, 4);
        let world = app.world_mut();
        let mut q = world.query::<&mut RapierConfiguration>();
        for mut c in q.iter_mut(world) {
            c.gravity = G * Vec3::new(slope_rad.sin(), -slope_rad.cos(), 0.0);
        }
        let mut ground = world.spawn((
            RigidBody::Fixed,
            Collider::cuboid(2000.0, 0.5, 2000.0),
            Transform::from_xyz(0.0, -0.5, 0.0),
        ));
        if let Some(mu) = mu {
            ground.insert(GroundFriction(mu));
        }
        let mut spec =
            UrdfVehicle::honker().with_controller("passive").with_velocity(Vec3::X * speed_mps);
        edit(&mut spec);
        let pose = Transform::from_xyz(0.0, spec.static_ride_height_m(), 0.0);
        let v = world.spawn_urdf_vehicle(&spec, pose).expect("the Honker spawns");
        let body = v.links[&spec.urdf.body_link];
        Self { app, body, vehicle: v.vehicle, corners: v.corners }
    }

    fn input(&mut self, input: DriveInput) {
        *self.app.world_mut().get_mut::<DriveInput>(self.vehicle).unwrap() = input;
    }

    fn steps(&mut self, seconds: f64) {
        for _ in 0..(seconds / DT).round() as usize {
            self.app.update();
        }
    }

    fn velocity(&self) -> Velocity {
        *self.app.world().get::<Velocity>(self.body).unwrap()
    }

    fn position(&self) -> Vec3 {
        self.app.world().get::<Transform>(self.body).unwrap().translation
    }

    fn speed(&self) -> f32 {
        self.velocity().linear.length()
    }

    fn grip(&self, i: usize) -> TyreGripState {
        *self.app.world().get::<TyreGripState>(self.corners[i]).unwrap()
    }

    /// The mean over `seconds` of `f`, sampled every step.
    fn mean(&mut self, seconds: f64, f: impl Fn(&Self) -> f32) -> f32 {
        let n = (seconds / DT).round() as usize;
        let mut sum = 0.0;
        for _ in 0..n {
            self.app.update();
            sum += f(self);
        }
        sum / n as f32
    }
}

/// The Honker's loaded tyre radius, m: free radius less the static sag.
fn loaded_radius_m() -> f32 {
    0.40 - 0.25 * MASS_KG * G / 284_000.0
}

/// The effective mass of a rolling vehicle, kg: its mass and its wheels' spin inertia over r².
fn rolling_mass_kg() -> f32 {
    MASS_KG + SPIN_INERTIA_KGM2 / loaded_radius_m().powi(2)
}

/// Rolling resistance as a force, N: f_r times the weight.
fn rolling_resistance_n() -> f32 {
    0.015 * MASS_KG * G
}

/// Acceleration from `v0` to over `seconds` (m/s²), after `settle` seconds.
fn acceleration(run: &mut Run, settle: f64, seconds: f64) -> f32 {
    run.steps(settle);
    let v0 = run.velocity().linear.x;
    run.steps(seconds);
    (run.velocity().linear.x - v0) / seconds as f32
}

/// From rest at a third of the throttle (1133 N m at the wheels), the Honker accelerates as F = m
/// a with F the wheels' torque over their loaded radius less rolling resistance and m its mass
/// with the wheels' spin inertia. 2 %: the loaded radius moves with the load transfer of the
/// squat (the rear tyres take some 180 N more, 0.6 mm), and the pitch settles over the first
/// second.
#[test]
fn accelerating_from_rest_follows_f_equals_m_a() {
    let mut run = Run::new(0.0, None, 0.0, |_| {});
    run.input(DriveInput { throttle: 1.0 / 3.0, ..default() });
    let a = acceleration(&mut run, 1.0, 2.0);
    let force = 3400.0 / 3.0 / loaded_radius_m() - rolling_resistance_n();
    let expected = force / rolling_mass_kg();
    eprintln!("acceleration {a:.4} m/s², F/m {expected:.4} m/s²; slip {:.5}", run.grip(2).slip);
    assert!((a / expected - 1.0).abs() < 0.02, "{a} m/s² against F/m = {expected} m/s²");
    assert!(a < 0.9 * G, "{a} beyond the friction limit");
}

/// Braking from 15 m/s: at 30 % brake (4200 N m) the wheels keep rolling and the Honker slows
/// as F = m a; at full brake (14 000 N m, more than the 9000 N m that mu m g r is) the wheels
/// lock and it slides at mu g, whatever the wheels' inertia. 2 %: the pitch of the dive moves
/// the loads between the axles, and a locked tyre's force is mu Fz of a load that rings with it.
#[test]
fn braking_is_f_equals_m_a_below_the_lock_and_mu_g_beyond_it() {
    let mut run = Run::new(15.0, None, 0.0, |_| {});
    run.input(DriveInput { brake: 0.3, ..default() });
    let a = -acceleration(&mut run, 0.5, 1.0);
    let expected =
        (0.3 * 14_000.0 / loaded_radius_m() + rolling_resistance_n()) / rolling_mass_kg();
    eprintln!("30 % brake: {a:.4} m/s², F/m {expected:.4}; front slip {:.4}", run.grip(0).slip);
    assert!((a / expected - 1.0).abs() < 0.02, "30 % brake: {a} m/s² against F/m {expected}");
    assert!(run.grip(0).spin_radps > 10.0, "the wheels locked at 30 %: {:?}", run.grip(0));

    let mut run = Run::new(15.0, None, 0.0, |_| {});
    run.input(DriveInput { brake: 1.0, ..default() });
    let a = -acceleration(&mut run, 0.5, 1.0);
    let spin = run.grip(0).spin_radps;
    eprintln!("full brake: {a:.4} m/s², mu g {:.4}; spin {spin}", 0.9 * G);
    assert!((a / (0.9 * G) - 1.0).abs() < 0.02, "locked: {a} m/s² against mu g {}", 0.9 * G);
    assert!(spin.abs() < 0.05, "the wheels did not lock: {spin} rad/s");
}

/// Coasting from 15 m/s, only rolling resistance slows the Honker: a = f_r m g over the rolling
/// mass, 0.145 m/s², v falling in a straight line. 3 %: the loaded radius and the 0.1 m/s fade of
/// the resistance torque do not enter; what does is the patch's own slip (0.15 % here).
#[test]
fn coasting_down_loses_speed_to_rolling_resistance() {
    let mut run = Run::new(15.0, None, 0.0, |_| {});
    let a = -acceleration(&mut run, 1.0, 8.0);
    let expected = rolling_resistance_n() / rolling_mass_kg();
    eprintln!("coast-down {a:.5} m/s², f_r m g / m {expected:.5}");
    assert!((a / expected - 1.0).abs() < 0.03, "{a} m/s² against {expected} m/s²");
}

/// On a ground of mu 0.3 with the brakes on: at 15 deg (tan 0.27) the Honker stands; at 20 deg
/// (tan 0.36) it slides at g (sin - mu cos) = 0.589 m/s². Standing: less than 5 mm in 3 s after a
/// second to settle onto the slope (the patch springs take up the weight's pull, a few mm). 3 %
/// on the slide: the load moves to the lower axle, mu times the sum of loads does not change.
#[test]
fn a_braked_honker_stands_below_the_friction_angle_and_slides_above_it() {
    for (deg, slides) in [(15.0f32, false), (20.0, true)] {
        let slope = deg.to_radians();
        let mut run = Run::new(0.0, Some(0.3), slope, |_| {});
        run.input(DriveInput { brake: 1.0, ..default() });
        run.steps(1.0);
        let x0 = run.position();
        let v0 = run.velocity().linear.x;
        run.steps(3.0);
        let moved = (run.position() - x0).x;
        let a = (run.velocity().linear.x - v0) / 3.0;
        let expected = G * (slope.sin() - 0.3 * slope.cos());
        eprintln!("{deg} deg: moved {moved:.5} m, a {a:.4} m/s² (sliding would be {expected:.4})");
        if slides {
            assert!((a / expected - 1.0).abs() < 0.03, "{deg} deg: {a} m/s² against {expected}");
        } else {
            assert!(moved.abs() < 5e-3, "{deg} deg: crept {moved} m in 3 s");
        }
    }
}

/// Steady cornering at 8 m/s and 0.01 rad of steering (0.02 g), with the front tyres given 50
/// kN/rad and the rear 90 kN/rad: the steering is the Ackermann angle L/R plus the understeer
/// gradient K times a_y/g, K = W_f / C_f - W_r / C_r of the axles' static loads and cornering
/// stiffnesses (Gillespie, *Fundamentals of Vehicle Dynamics*, eq. 6-16), a linear model. 3 %:
/// measured 0.8 % here. At higher a_y two things outside the bicycle model add to K (7 % at 0.04
/// g): rapier's joints at 4 solver iterations give a little under the axles' side forces (20
/// iterations: 3.4 %), and the drive thrust that holds the speed against rolling resistance takes
/// its share of the friction circle (no rolling resistance: 3.0 %); without either, 2.3 % at
/// 0.08 g, the brush curve's own softening.
#[test]
fn steady_cornering_has_the_bicycle_models_understeer_gradient() {
    let (c_f, c_r, speed, delta) = (50_000.0f32, 90_000.0f32, 8.0f32, 0.01f32);
    let mut run = Run::new(speed, None, 0.0, |v| {
        for (i, g) in v.urdf.grip.iter_mut().enumerate() {
            g.cornering_stiffness_nprad = if i < 2 { c_f } else { c_r };
        }
    });
    run.app.world_mut().entity_mut(run.vehicle).insert(SpeedHold::new(speed));
    run.app.world_mut().get_mut::<DriveInput>(run.vehicle).unwrap().steering_rad = delta;
    run.steps(12.0);
    let yaw = run.mean(3.0, |r| r.velocity().angular.y);
    let v = run.mean(0.5, |r| r.speed());
    let p = UrdfVehicle::honker().urdf.params;
    let loads = p.static_tyre_load_n();
    let (w_f, w_r) = ((loads[0] + loads[1]) as f32, (loads[2] + loads[3]) as f32);
    let k_bicycle = w_f / (2.0 * c_f) - w_r / (2.0 * c_r);
    let l = p.wheelbase_m() as f32;
    let a_y = v * yaw;
    let k = (delta - l * yaw / v) / (a_y / G);
    eprintln!(
        "v {v:.3} m/s, yaw {yaw:.5} rad/s, a_y {a_y:.4} m/s²: K {k:.5} rad, bicycle {k_bicycle:.5}"
    );
    assert!((k / k_bicycle - 1.0).abs() < 0.03, "understeer gradient {k} rad against {k_bicycle}");
}

/// Driving a circle ever faster on a ground of mu 0.4, the lateral acceleration rises to mu g
/// and no further: at most 3 % above it (the drive thrust, which the tyres also carry, and the
/// speed loop's surges), and the Honker reaches 85 % of it.
#[test]
fn cornering_never_exceeds_mu_g() {
    let mu = 0.4;
    let mut run = Run::new(5.0, Some(mu), 0.0, |_| {});
    run.app.world_mut().get_mut::<DriveInput>(run.vehicle).unwrap().steering_rad = 0.15;
    run.app.world_mut().entity_mut(run.vehicle).insert(SpeedHold::new(5.0));
    let mut peak = 0.0f32;
    for k in 0..40 {
        run.app.world_mut().get_mut::<SpeedHold>(run.vehicle).unwrap().target_mps =
            5.0 + 0.25 * k as f32;
        let a_y = run.mean(0.5, |r| r.speed() * r.velocity().angular.y.abs());
        peak = peak.max(a_y);
    }
    eprintln!("peak lateral acceleration {peak:.4} m/s², mu g {:.4}", mu * G);
    assert!(peak <= 1.03 * mu * G, "{peak} m/s² beyond mu g = {}", mu * G);
    assert!(peak >= 0.85 * mu * G, "{peak} m/s²: never near mu g = {}", mu * G);
}

/// The shipped slalom, its road made flat (`gd_n0_m3` = 1e-12), on the bevy model, passive.
fn flat_slalom() -> honker::model::bevy_model::BevyHonker {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("assets/scenarios/slalom-class-c.toml");
    let mut table: toml::Table = toml::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let terrain = table["excitation"]["terrain"].as_table_mut().unwrap();
    terrain.remove("class");
    terrain.insert("gd_n0_m3".into(), toml::Value::from(1e-12));
    let s = honker::input::scenario::Scenario::parse_edited(
        "slalom-class-c.toml (flat)",
        &table,
        path.parent().unwrap(),
    )
    .unwrap();
    let passive = mrd::control::try_controller_by_name("passive", &s.controller).unwrap();
    honker::model::bevy_model::BevyHonker::new(&s, passive, false).unwrap()
}

/// Through the slalom on a flat road, the load the turns move from the inner tyres to the
/// outer ones is the quasi-static lateral load transfer, sum(m_i h_i) a_y / t (Gillespie,
/// *Fundamentals of Vehicle Dynamics*, ch. 8): 2350 kg at the body's 0.950 m and the axles' 200
/// kg at the wheel centres' 0.378 m over the 1.63 m track, 1416 kg. Fitted against a_y = V r over
/// 12 s of cones at 0.22 Hz, below the body's roll mode, whose inertia adds a few per cent
/// (measured 5 %); 10 %. And the driver keeps the rear axle within 0.3 m of the path (measured
/// 0.16 m at most).
#[test]
fn a_slalom_moves_the_quasi_static_lateral_load_transfer() {
    let mut run = flat_slalom();
    let body = run.vehicle.links["body"];
    run.step_many(6000);
    let (mut sxy, mut sxx, mut y_min, mut y_max, mut worst) =
        (0.0f64, 0.0f64, 0.0f32, 0.0f32, 0.0f32);
    for _ in 0..12_000 {
        run.step();
        let w = run.app.world();
        let v = w.get::<Velocity>(body).unwrap();
        let a_y = (v.linear.length() * v.angular.y) as f64;
        let dn = w.get::<mrd::bevy::VehicleTelemetry>(run.vehicle.vehicle).unwrap().dn_n;
        let transfer = 0.5 * ((dn[1] + dn[3]) - (dn[0] + dn[2]));
        sxy += a_y * transfer;
        sxx += a_y * a_y;
        // The rear axle's centre against the path, in the road's frame.
        let t = w.get::<Transform>(body).unwrap();
        let driver = w.get::<honker::model::bevy_model::Driver>(run.vehicle.vehicle).unwrap();
        let moved = w.resource::<mrd::bevy::FloatingOrigin>().moved_m.as_vec3();
        let p = t.translation + moved - driver.origin - t.rotation * Vec3::X * 1.45;
        let (x, y) = (p.x as f64, -p.z as f64);
        let off = (y - driver.manoeuvre.point_m(x)[1]).abs() as f32;
        y_min = y_min.min(-p.z);
        y_max = y_max.max(-p.z);
        worst = worst.max(off);
    }
    let slope = sxy / sxx;
    let expected = (2350.0 * 0.950 + 200.0 * loaded_radius_m() as f64) / 1.63;
    eprintln!(
        "load transfer {slope:.1} N per m/s² (quasi-static {expected:.1}); a_y rms {:.3} m/s²; rear axle y {y_min:.3}..{y_max:.3} m, off the path {worst:.3} m at most",
        (sxx / 12_000.0).sqrt()
    );
    assert!((slope / expected - 1.0).abs() < 0.10, "{slope} N/(m/s²) against {expected}");
    assert!(worst < 0.3, "the rear axle strays {worst} m from the path ({y_min}..{y_max} m)");
}

/// The slalom at 29 km/h holds its speed to 2 % with throttle and brake.
#[test]
fn the_driver_holds_the_slaloms_speed() {
    let mut run = flat_slalom();
    let body = run.vehicle.links["body"];
    run.step_many(4000);
    for _ in 0..14 {
        run.step_many(1000);
        let v = run.app.world().get::<Velocity>(body).unwrap().linear;
        assert!((v.length() / 8.0 - 1.0).abs() < 0.02, "{} m/s", v.length());
    }
}

/// A manoeuvre the model cannot drive, or one the road cannot hold, is refused in one line
/// naming the file and key, before anything runs.
#[test]
fn bad_manoeuvres_are_refused_naming_the_key() {
    let slalom = "assets/scenarios/slalom-class-c.toml";
    let run = |extra: &[&str]| {
        let mut args =
            vec!["run", "--scenario", slalom, "--no-timeseries", "--out", "/nonexistent/x"];
        args.extend_from_slice(extra);
        args.iter().map(|a| a.to_string()).collect::<Vec<_>>()
    };
    for (tag, extra, needles) in [
        ("reference", vec!["--model", "reference"], vec!["[drive]", "--model bevy"]),
        (
            "name",
            vec!["--model", "bevy", "--set", "drive.manoeuvre=\"zigzag\""],
            vec!["drive.manoeuvre", "zigzag"],
        ),
        (
            "wide",
            vec!["--model", "bevy", "--set", "drive.amplitude_m=3.5"],
            vec!["drive.amplitude_m", "width_m"],
        ),
        ("fast", vec!["--model", "bevy", "--set", "drive.speed_mps=90"], vec!["drive.speed_mps"]),
        ("nan", vec!["--model", "bevy", "--set", "drive.spacing_m=nan"], vec!["drive.spacing_m"]),
    ] {
        let args = run(&extra);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        common::expect_one_line_error(tag, &args, &needles);
    }
}
