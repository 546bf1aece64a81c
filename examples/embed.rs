//! A user's own bevy_rapier3d car, built in code (a box on four wheels on prismatic joints, no
//! URDF), with the MR damper plugin's springs, tyres and dampers on each corner. It drives over a
//! generated ISO 8608 class C road (a heightfield collider), headless, once per controller, and prints the mean wheel-load variation W:
//!
//!     cargo run --release --example embed
//!
//! prints `mean W: soft X, wheel-load Y` (the dampers at 0 A against the paper's controller) and a
//! line for `clipped-lq`, designed for this car from its [`VehicleModel`]. The same numbers on
//! every run: the app is deterministic.
//!
//! The dampers are the paper's simulation damper (`paper-sim`), weak at 0 A. With the shipped
//! `hardware-like` damper, whose force at 0 A already damps this light car about as well as any
//! current can on this road, no controller beats `soft` (measured: soft 0.0765, wheel-load
//! 0.0787, clipped-lq 0.0782): semi-active control needs a damper whose range reaches below the
//! best passive setting.

use std::time::Duration;

use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use bevy_rapier3d::prelude::*;
use mrd::bevy::{
    MrDamper, MrdPlugin, MrdVehicle, SuspensionCorner, SuspensionSpring, Tyre, VehicleModel,
    VehicleTelemetry,
};
use mrd::vehicle::VehicleParams;

const HZ: f64 = 1000.0;
const G: f32 = 9.81;
const BODY_KG: f32 = 1200.0;
const WHEEL_KG: f32 = 40.0;
const SPRING_NPM: f32 = 35_000.0;
const TYRE_NPM: f32 = 200_000.0;
const TYRE_NSPM: f32 = 100.0;
const RADIUS_M: f32 = 0.35;
const HALF_WHEELBASE_M: f32 = 1.4;
const HALF_TRACK_M: f32 = 0.75;
const SPEED_MPS: f32 = 10.0;
const SECONDS: f64 = 10.0;
const SETTLE_S: f64 = 2.0;

/// The car as the model-based controllers see it: independent wheels are an axle of twice a
/// wheel's mass with the roll inertia of two wheels at the half track.
fn car_model() -> VehicleParams {
    let (l, h, w) = (3.6f64, 0.6f64, 1.6f64);
    let m = BODY_KG as f64;
    let axle = 2.0 * WHEEL_KG as f64;
    let roll = axle * (HALF_TRACK_M as f64).powi(2);
    VehicleParams {
        body_mass_kg: m,
        body_roll_inertia_kgm2: m / 12.0 * (h * h + w * w),
        body_pitch_inertia_kgm2: m / 12.0 * (l * l + h * h),
        front_axle_mass_kg: axle,
        rear_axle_mass_kg: axle,
        front_axle_roll_inertia_kgm2: roll,
        rear_axle_roll_inertia_kgm2: roll,
        spring_rate_npm: [SPRING_NPM as f64; 4],
        tyre_rate_npm: [TYRE_NPM as f64; 4],
        tyre_damping_nspm: [TYRE_NSPM as f64; 4],
        front_axle_offset_m: HALF_WHEELBASE_M as f64,
        rear_axle_offset_m: HALF_WHEELBASE_M as f64,
        seat_half_spacing_m: HALF_TRACK_M as f64,
        half_track_m: HALF_TRACK_M as f64,
        gravity_mps2: G as f64,
    }
}

fn ground(mut commands: Commands, class: Res<RoadChoice>) {
    // 150 m x 4 m of an ISO 8608 road (the terrain crate), 5 cm cells, seeded: the same road on
    // every run.
    let road = terrain::IsoProfile::class(class.0, 150.0, 0.05, 7);
    let field = terrain::HeightField::iso(&road, 4.0, 0.05).expect("a valid road");
    let (collider, [x, y, z]) = field.to_collider();
    commands.spawn((RigidBody::Fixed, collider, Transform::from_xyz(x, y, z)));
}

/// The road's ISO 8608 class.
#[derive(Resource)]
struct RoadChoice(terrain::RoadClass);

fn car(mut commands: Commands, choice: Res<ControllerChoice>) {
    let p = car_model();
    let wheel_load = (BODY_KG / 4.0 + WHEEL_KG) * G;
    let wheel_y = RADIUS_M - wheel_load / TYRE_NPM; // static tyre sag
    let body_y = wheel_y + 0.5;
    let body = commands
        .spawn((
            RigidBody::Dynamic,
            Collider::cuboid(1.8, 0.3, 0.8),
            ColliderMassProperties::Density(0.0),
            AdditionalMassProperties::MassProperties(MassProperties {
                mass: BODY_KG,
                // bevy's y is up: roll is about x, pitch about z
                principal_inertia: Vec3::new(
                    p.body_roll_inertia_kgm2 as f32,
                    1500.0,
                    p.body_pitch_inertia_kgm2 as f32,
                ),
                ..default()
            }),
            Velocity::linear(Vec3::X * SPEED_MPS),
            Transform::from_xyz(0.0, body_y, 0.0),
        ))
        .id();
    let mut corners = [Entity::PLACEHOLDER; 4];
    let corner_xz = [(1.0, -1.0), (1.0, 1.0), (-1.0, -1.0), (-1.0, 1.0)]; // FL FR RL RR
    for (i, (sx, sz)) in corner_xz.into_iter().enumerate() {
        let (x, z) = (sx * HALF_WHEELBASE_M, sz * HALF_TRACK_M);
        let wheel = commands
            .spawn((
                RigidBody::Dynamic,
                AdditionalMassProperties::MassProperties(MassProperties {
                    mass: WHEEL_KG,
                    principal_inertia: Vec3::splat(1.0),
                    ..default()
                }),
                Velocity::linear(Vec3::X * SPEED_MPS),
                Transform::from_xyz(x, wheel_y, z),
                // The wheel slides up and down under the body; the bump stops are the limits.
                ImpulseJoint::new(
                    body,
                    PrismaticJointBuilder::new(Vec3::Y)
                        .local_anchor1(Vec3::new(x, wheel_y - body_y, z))
                        .limits([-0.15, 0.15]),
                ),
            ))
            .id();
        // The plugin's components: spring, damper and tyre of this corner.
        corners[i] = commands
            .spawn((
                SuspensionCorner {
                    sprung: body,
                    unsprung: wheel,
                    sprung_seat: Vec3::new(x, 0.0, z),
                    unsprung_seat: Vec3::ZERO,
                    spring_rate_npm: SPRING_NPM,
                    unsprung_mass_kg: WHEEL_KG,
                    static_load_n: wheel_load,
                },
                SuspensionSpring {
                    rate_npm: SPRING_NPM,
                    preload_n: BODY_KG * G / 4.0,
                    static_gap_m: Some(body_y - wheel_y),
                    friction_n: 0.0,
                    friction_decay_m: 0.0,
                },
                MrDamper { sprung_mount: Vec3::new(x, -0.3, z), ..default() },
                Tyre {
                    wheel,
                    centre: Vec3::ZERO,
                    radius_m: RADIUS_M,
                    rate_npm: TYRE_NPM,
                    damping_nspm: TYRE_NSPM,
                    grip: None,
                    axle: Entity::PLACEHOLDER,
                    spin_axis: Vec3::Z,
                },
            ))
            .id();
    }
    let vehicle = commands
        .spawn((
            MrdVehicle {
                corners,
                q_st_n: (BODY_KG + 4.0 * WHEEL_KG) * G,
                controller: choice.0.clone(),
                up: Vec3::Y,
            },
            VehicleModel(p),
        ))
        .id();
    commands.insert_resource(Car(vehicle));
}

/// Which controller this run uses.
#[derive(Resource)]
struct ControllerChoice(String);

#[derive(Resource)]
struct Car(Entity);

fn mean_w(controller: &str) -> f64 {
    let mut app = App::new();
    app.add_plugins(MinimalPlugins)
        .add_plugins(RapierPhysicsPlugin::<NoUserData>::default().in_fixed_schedule())
        .add_plugins(MrdPlugin::default().with_default_damper("paper-sim"))
        .insert_resource(Time::<Fixed>::from_hz(HZ))
        .insert_resource(TimestepMode::Fixed { dt: (1.0 / HZ) as f32, substeps: 1 })
        .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(1.0 / HZ)))
        .insert_resource(ControllerChoice(controller.into()))
        .insert_resource(RoadChoice(terrain::RoadClass::C))
        .add_systems(Startup, (ground, car));
    let (mut sum, mut n) = (0.0, 0usize);
    for k in 0..(SECONDS * HZ) as usize {
        app.update();
        let t = app.world().get::<VehicleTelemetry>(app.world().resource::<Car>().0);
        if let Some(t) = t.filter(|t| t.w.is_finite() && k as f64 / HZ >= SETTLE_S) {
            sum += t.w;
            n += 1;
        }
    }
    sum / n.max(1) as f64
}

fn main() {
    let soft = mean_w("soft");
    let controlled = mean_w("wheel-load");
    println!("mean W: soft {soft:.4}, wheel-load {controlled:.4}");
    println!("mean W: clipped-lq {:.4}", mean_w("clipped-lq"));
}
