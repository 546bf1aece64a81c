//! The Honker spawned from its URDF into a headless bevy App and driven by `MrdPlugin`
//! (`--model bevy`), against the 7-DOF reference model and against itself.

use std::path::Path;

mod common;

use bevy::ecs::schedule::{LogLevel, ScheduleBuildSettings};
use bevy::prelude::*;
use bevy_rapier3d::prelude::*;
use honker::input::scenario::Scenario;
use honker::model::bevy_model::BevyHonker;
use honker::model::sim::MemoryRecorder;
use mrd::bevy::{
    CornerState, MrdForceShare, SpawnUrdfVehicle, TyreLoad, UrdfVehicle, VehicleTelemetry,
};
use mrd::suspension::SensorNoise;

fn scenario(name: &str) -> Scenario {
    Scenario::load(Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios").join(name))
        .unwrap()
}

fn run(s: &Scenario, controller: &str, model: &str, mem: Option<&mut MemoryRecorder>) -> f64 {
    honker::app::jobs::run(
        s,
        controller,
        model,
        honker::app::jobs::RunOptions { memory: mem, ..Default::default() },
    )
    .unwrap()
    .ride
    .w_mean
}

/// The bevy path and the reference model are two integrations of the same vehicle: rapier's
/// joints and ray-cast tyres against the exact linear step. Each gap is held at about three
/// times its measurement (passive 0.27 % on the paper case, 0.11 % on 30 s of offroad-1;
/// wheel-load 0.03-0.05 %: rapier's one solver
/// iteration, the posts' one-step-old velocity), 0.15 % at least.
#[test]
fn the_bevy_honker_agrees_with_the_reference_model() {
    let mut offroad = scenario("offroad-1.toml");
    offroad.duration_s = 30.0;
    for (s, tolerances) in [(scenario("paper.toml"), [0.008, 0.0015]), (offroad, [0.0035, 0.0015])]
    {
        for (c, tolerance) in ["passive", "wheel-load"].into_iter().zip(tolerances) {
            let reference = run(&s, c, "reference", None);
            let bevy = run(&s, c, "bevy", None);
            let gap = (bevy / reference - 1.0).abs();
            eprintln!(
                "{} {c}: bevy {bevy:.6}, reference {reference:.6} ({:.3} %)",
                s.name,
                100.0 * gap
            );
            assert!(
                gap < tolerance,
                "{} {c}: mean W bevy {bevy:.5}, reference {reference:.5} ({:.2} %)",
                s.name,
                100.0 * gap
            );
        }
    }
}

#[test]
fn two_bevy_runs_give_the_same_time_series_bit_for_bit() {
    let mut s = scenario("offroad-1.toml");
    s.duration_s = 5.0;
    let rows = |c: &str| {
        let mut m = MemoryRecorder::new(1);
        run(&s, c, "bevy", Some(&mut m));
        m.rows
    };
    for c in ["wheel-load", "clipped-lq"] {
        let (a, b) = (rows(c), rows(c));
        assert_eq!(a.len(), b.len());
        assert!(a.len() as f64 > 0.99 * s.duration_s / s.dt_s, "{} rows", a.len());
        for (ra, rb) in a.iter().zip(&b) {
            let bits = |r: &honker::model::sim::Row| {
                let mut v = vec![r.w.to_bits(), r.w_hat.to_bits()];
                for x in [r.dn_n, r.dn_hat_n, r.v_mps, r.force_n, r.current_a] {
                    v.extend(x.map(f64::to_bits));
                }
                v
            };
            assert_eq!(bits(ra), bits(rb), "{c}: rows differ at t = {} s", ra.t_s);
        }
    }
}

/// A bevy app with the plugin and a flat ground, stepping at 1 kHz.
fn flat_app() -> App {
    let mut app = honker::model::bevy_model::headless_app(1e-3, 9.81, 1);
    app.world_mut().spawn((
        RigidBody::Fixed,
        Collider::cuboid(50.0, 0.1, 50.0),
        Transform::from_xyz(0.0, -0.1, 0.0),
    ));
    app
}

#[test]
fn the_spawned_honker_stands_at_its_static_wheel_loads() {
    let mut s = scenario("paper.toml");
    s.excitation = honker::input::scenario::Excitation::Sine {
        amplitude_m: 0.0,
        frequency_hz: 1.5,
        phase_rad: [0.0; 4],
        ramp_s: 0.0,
    };
    let p = mrd::vehicle::VehicleParams::default();
    let ctrl = honker::app::jobs::make_controller("wheel-load", &s, &p).unwrap();
    let mut m = BevyHonker::new(&s, ctrl, false).unwrap();
    for _ in 0..2000 {
        m.step();
    }
    // Statics of the 7-DOF vehicle: each wheel carries its share of the weight.
    let want = p.static_tyre_load_n();
    for (i, &c) in m.vehicle.corners.iter().enumerate() {
        let load = m.app.world().get::<TyreLoad>(c).unwrap().0 as f64;
        assert!(
            (load - want[i]).abs() < 0.005 * want[i],
            "corner {i}: tyre load {load:.1} N after 1 s standing, statics {:.1} N",
            want[i]
        );
    }
    let t = m.app.world().get::<VehicleTelemetry>(m.vehicle.vehicle).unwrap();
    assert!(t.w < 2e-3, "W standing still: {}", t.w);
}

#[test]
fn urdf_honkers_keep_the_plugins_contract() {
    let mut app = flat_app();
    app.edit_schedule(FixedUpdate, |s| {
        s.set_build_settings(ScheduleBuildSettings {
            ambiguity_detection: LogLevel::Error,
            ..default()
        });
    });
    let world = app.world_mut();
    let spec = UrdfVehicle::honker().with_controller("wheel-load");
    let h = spec.static_ride_height_m();
    // Two Honkers side by side, one with a seat accelerometer that fails after 0.5 s; both dropped
    // from 5 cm to move the suspension.
    let a = world.spawn_urdf_vehicle(&spec, Transform::from_xyz(0.0, h + 0.05, -3.0)).unwrap();
    let b = world.spawn_urdf_vehicle(&spec, Transform::from_xyz(0.0, h + 0.05, 3.0)).unwrap();
    world.entity_mut(b.vehicle).insert(mrd::bevy::VehicleSensorNoise(SensorNoise {
        fault_corner: Some(1),
        fault_from_s: 0.5,
        ..Default::default()
    }));
    let user = Vec3::new(0.0, 0.0, 50.0);
    let body = a.links["body"];
    let mut checked = 0;
    for k in 0..1500 {
        app.update();
        let w = app.world_mut();
        // The user's own force on the body, written once, survives the plugin's writes.
        if k == 10 {
            w.get_mut::<ExternalForce>(body).unwrap().force = user;
        } else if k > 10 {
            let share = *w.get::<MrdForceShare>(body).unwrap();
            let mine = w.get::<ExternalForce>(body).unwrap().force - share.force();
            assert!((mine - user).length() < 1e-2, "tick {k}: the user's force became {mine:?}");
        }
        let mut q = w.query::<&CornerState>();
        for st in q.iter(w) {
            let power = st.force_n as f64 * st.sensors.damper_velocity_mps;
            assert!(power >= -1e-6, "damper power {power} W < 0: {st:?}");
            checked += 1;
        }
    }
    assert!(checked >= 8 * 1400, "{checked} corner-ticks");
    let ta = app.world().get::<VehicleTelemetry>(a.vehicle).unwrap().clone();
    let tb = app.world().get::<VehicleTelemetry>(b.vehicle).unwrap().clone();
    assert_eq!(ta.faults, [0; 4], "healthy Honker faulted: {ta:?}");
    assert!(
        // the effective current decays to the fail-safe 0 A through the coil lag
        tb.faults[1] >= 999 && tb.faults[1] <= 1001 && tb.currents_a[1] < 1e-9,
        "failed accelerometer: {tb:?}"
    );
    assert!(ta.w.is_finite() && tb.w.is_finite(), "{ta:?} {tb:?}");
}

#[test]
fn a_urdf_the_spawner_cannot_build_is_one_line_naming_the_joint() {
    let text = honker::input::urdf::HONKER_URDF.replace(
        r#"<joint name="wheel_fl_spin" type="continuous">"#,
        r#"<joint name="wheel_fl_spin" type="planar">"#,
    );
    let urdf = honker::input::urdf::HonkerUrdf::parse("bad.urdf", &text);
    // The loader itself refuses a spin joint that is not continuous, naming the joint.
    let e = urdf.expect_err("a planar spin joint is refused").to_string();
    assert!(e.starts_with("bad.urdf: <joint name=\"wheel_fl_spin\">") && !e.contains('\n'), "{e}");
    // A joint after a massless carrier with an offset cannot be one rapier joint.
    let text = honker::input::urdf::HONKER_URDF.replacen(
        r#"<joint name="front_suspension_roll" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>"#,
        r#"<joint name="front_suspension_roll" type="revolute">
    <origin xyz="0 0 0.1" rpy="0 0 0"/>"#,
        1,
    );
    let urdf = honker::input::urdf::HonkerUrdf::parse("offset.urdf", &text).unwrap();
    let mut world = World::new();
    let e = world
        .spawn_urdf_vehicle(&UrdfVehicle::new(urdf), Transform::IDENTITY)
        .expect_err("refused")
        .to_string();
    assert!(
        e.starts_with("offset.urdf: <joint name=\"front_suspension_roll\">") && !e.contains('\n'),
        "{e}"
    );
}

/// The spawner and the loader take any vehicle described with the extension, whatever its links
/// and joints are called: the Honker with every name changed loads to the same parameters and, in
/// the same world, moves as the Honker does.
#[test]
fn a_vehicle_with_other_names_spawns_and_moves_as_the_honker() {
    let mut text = honker::input::urdf::HONKER_URDF.to_string();
    for (from, to) in [
        ("\"body\"", "\"rahmen\""),
        ("\"front_axle\"", "\"vorderachse\""),
        ("\"rear_axle\"", "\"hinterachse\""),
        ("front_heave", "vorne_traeger"),
        ("rear_heave", "hinten_traeger"),
        ("front_suspension_heave", "vorne_hub"),
        ("rear_suspension_heave", "hinten_hub"),
        ("front_suspension_roll", "vorne_wank"),
        ("rear_suspension_roll", "hinten_wank"),
    ] {
        text = text.replace(from, to);
    }
    for (c, d) in [("fl", "vl"), ("fr", "vr"), ("rl", "hl"), ("rr", "hr")] {
        text = text
            .replace(&format!("wheel_{c}_spin"), &format!("rad_{d}_dreh"))
            .replace(&format!("\"wheel_{c}\""), &format!("\"rad_{d}\""));
    }
    assert!(!text.contains("wheel_fl") && !text.contains("\"body\""));
    let renamed = honker::input::urdf::HonkerUrdf::parse("umbenannt.urdf", &text).unwrap();
    let shipped = honker::input::urdf::HonkerUrdf::shipped();
    assert_eq!(renamed.params, shipped.params);
    assert_eq!(renamed.body_link, "rahmen");
    let mut app = flat_app();
    let world = app.world_mut();
    let a = UrdfVehicle::honker().with_controller("wheel-load");
    let b = UrdfVehicle::new(renamed).with_controller("wheel-load");
    let h = a.static_ride_height_m();
    assert_eq!(h, b.static_ride_height_m());
    let va = world.spawn_urdf_vehicle(&a, Transform::from_xyz(0.0, h + 0.05, -3.0)).unwrap();
    let vb = world.spawn_urdf_vehicle(&b, Transform::from_xyz(0.0, h + 0.05, 3.0)).unwrap();
    assert!(vb.links.contains_key("rahmen") && vb.links.contains_key("rad_vl"));
    for _ in 0..1000 {
        app.update();
    }
    let ta = app.world().get::<VehicleTelemetry>(va.vehicle).unwrap();
    let tb = app.world().get::<VehicleTelemetry>(vb.vehicle).unwrap();
    // Mirror images in one world: the same to rounding (1e-9 of W).
    assert!(
        ta.ticks == tb.ticks && (ta.w - tb.w).abs() < 1e-9 && ta.w > 1e-4,
        "Honker W {} after {} ticks, renamed {} after {}",
        ta.w,
        ta.ticks,
        tb.w,
        tb.ticks
    );
}

/// Stepping many physics steps at once runs every one of them: bevy's virtual clock advances at
/// most a quarter of a second an update, so a long request is split across updates. On a flat
/// road at 15 km/h the body then travels speed times the steps' time (the wheels roll freely).
#[test]
fn many_steps_at_once_are_all_taken() {
    let s = common::scenario_of(&common::road_at_15_kmh(
        12.0,
        "[[excitation.terrain.section]]\nlength_m = 100.0",
    ));
    let p = mrd::vehicle::VehicleParams::default();
    let ctrl = honker::app::jobs::make_controller("passive", &s, &p).unwrap();
    let mut m = BevyHonker::new(&s, ctrl, false).unwrap();
    let x = |m: &BevyHonker| {
        m.app.world().get::<Transform>(m.vehicle.links["body"]).unwrap().translation.x as f64
    };
    let x0 = x(&m);
    // 10 s in one call: forty times the virtual clock's 0.25 s an update.
    m.step_many(10_000);
    let travelled = x(&m) - x0;
    // f32 positions near x = 40 m: a few micrometres; the bodies' slight pitch on the flat.
    assert!(
        (travelled - 41.667).abs() < 0.01,
        "travelled {travelled:.4} m in 10 000 steps of 1 ms at 4.1667 m/s (want 41.667 m)"
    );
    assert_eq!(m.steps(), 10_000);
}

/// With interleaf friction in the leaf springs (400 N over 5 mm, `mrd::leaf_spring`, through the
/// one suspension step), the rapier and bevy Honkers agree with the reference model as they do
/// without it: 30 s of offroad-1, measured 0.11-0.12 % passive and 0.05 % wheel-load (without
/// friction: 0.11 % passive on the bevy path); held at about three times that. The friction changes W itself by more than that
/// (passive 0.0630 to 0.0644), so the agreement is not the linear spring's.
#[test]
fn the_three_models_agree_with_leaf_spring_friction() {
    let mut s = scenario("offroad-1.toml");
    s.duration_s = 30.0;
    let mut rough = s.clone();
    rough.leaf_friction = Some((400.0, 0.005));
    for c in ["passive", "wheel-load"] {
        let linear = run(&s, c, "reference", None);
        let reference = run(&rough, c, "reference", None);
        for model in ["rapier", "bevy"] {
            let tolerance = 0.0035;
            let w = run(&rough, c, model, None);
            let gap = (w / reference - 1.0).abs();
            eprintln!(
                "{c}: {model} {w:.6}, reference {reference:.6} ({:.3} %); linear {linear:.6}",
                100.0 * gap
            );
            assert!(gap < tolerance, "{c}: {model} {w:.5} against reference {reference:.5}");
        }
        assert!(
            (reference / linear - 1.0).abs() > 0.005,
            "{c}: friction changed nothing: {reference} {linear}"
        );
    }
}
