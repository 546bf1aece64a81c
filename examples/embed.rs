//! A user's own bevy_rapier3d car, built in code (boxes, balls and joints, no URDF), with the MR
//! damper plugin added in a few lines. It drives over a bumpy heightfield twice, headless: first
//! with the dampers at 0 A (`soft`), then with the paper's `wheel-load` controller, and prints the
//! mean wheel-load variation W of both.
//!
//!     cargo run --release --example embed
//!
//! The car's tyres are its wheel balls' contacts with the ground; a small system of the user's
//! turns rapier's contact-force messages into each corner's `TyreLoad`, which gives the plugin
//! the true W besides its own estimate W_hat.

use std::time::Duration;

use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use bevy_rapier3d::prelude::*;
use mrd::bevy::{
    MrDamper, MrdPlugin, MrdSet, MrdVehicle, SuspensionCorner, TyreLoad, VehicleTelemetry,
};

const HZ: f64 = 500.0;
const CHASSIS_KG: f32 = 1200.0;
const WHEEL_KG: f32 = 40.0;
const SPRING_NPM: f32 = 35_000.0;
const SPEED_MPS: f32 = 8.0;
const SECONDS: f64 = 10.0;
const SETTLE_S: f64 = 2.0;

/// Wheel collider -> its corner, for the tyre-load system.
#[derive(Component)]
struct WheelOf(Entity);

fn ground(mut commands: Commands) {
    // 120 m x 8 m of gentle random-looking bumps (a few sines), 0.1 m cells.
    let (nx, nz) = (1201, 81);
    let mut heights = Vec::with_capacity(nx * nz);
    for j in 0..nx {
        for i in 0..nz {
            let x = j as f32 * 0.1;
            let z = i as f32 * 0.1;
            let h = 0.025 * (x * 1.7).sin()
                + 0.015 * (x * 4.3 + z * 0.7).sin()
                + 0.01 * (x * 9.1 + 1.3).sin();
            heights.push(h);
        }
    }
    commands.spawn((
        RigidBody::Fixed,
        Collider::heightfield(heights, nz, nx, Vec3::new(120.0, 1.0, 8.0)),
        Transform::from_xyz(55.0, 0.0, 0.0),
    ));
}

fn car(mut commands: Commands, choice: Res<ControllerChoice>) {
    let body = commands
        .spawn((
            RigidBody::Dynamic,
            Collider::cuboid(1.8, 0.3, 0.8),
            ColliderMassProperties::Mass(CHASSIS_KG),
            Velocity::linear(Vec3::X * SPEED_MPS),
            Transform::from_xyz(0.0, 0.95, 0.0),
        ))
        .id();
    let g = 9.81;
    let q_st = (CHASSIS_KG + 4.0 * WHEEL_KG) * g;
    let mut corners = [Entity::PLACEHOLDER; 4];
    for (i, (x, z)) in [(1.4, -0.75), (1.4, 0.75), (-1.4, -0.75), (-1.4, 0.75)]
        .into_iter()
        .enumerate()
    {
        // The user's spring: a prismatic joint's position motor, preloaded by the static sag.
        let sag = CHASSIS_KG * g / 4.0 / SPRING_NPM;
        let joint = PrismaticJointBuilder::new(Vec3::Y)
            .local_anchor1(Vec3::new(x, -0.6, z))
            .limits([-0.2, 0.2])
            .motor_position(-sag, SPRING_NPM, 0.0);
        let corner = commands.spawn_empty().id();
        let wheel = commands
            .spawn((
                RigidBody::Dynamic,
                Collider::ball(0.35),
                ColliderMassProperties::Mass(WHEEL_KG),
                Friction::coefficient(0.0),
                ActiveEvents::CONTACT_FORCE_EVENTS,
                ContactForceEventThreshold(0.0),
                Velocity::linear(Vec3::X * SPEED_MPS),
                ImpulseJoint::new(body, joint),
                Transform::from_xyz(x, 0.35, z),
                WheelOf(corner),
            ))
            .id();
        // The plugin's two components: where the spring and the damper are.
        commands.entity(corner).insert((
            SuspensionCorner {
                sprung: body,
                unsprung: wheel,
                sprung_seat: Vec3::new(x, -0.6, z),
                unsprung_seat: Vec3::ZERO,
                spring_rate_npm: SPRING_NPM,
                unsprung_mass_kg: WHEEL_KG,
                static_load_n: q_st / 4.0,
            },
            MrDamper {
                sprung_mount: Vec3::new(x, -0.3, z),
                unsprung_mount: Vec3::ZERO,
                ..default()
            },
            TyreLoad(q_st / 4.0),
        ));
        corners[i] = corner;
    }
    let vehicle = commands
        .spawn(MrdVehicle {
            corners,
            q_st_n: q_st,
            controller: choice.0.clone(),
            up: Vec3::Y,
        })
        .id();
    commands.insert_resource(Car(vehicle));
}

/// Which controller this run uses.
#[derive(Resource)]
struct ControllerChoice(String);

#[derive(Resource)]
struct Car(Entity);

/// The user's tyre model: the vertical contact force on each wheel this tick.
fn tyre_loads(
    mut events: MessageReader<ContactForceEvent>,
    wheels: Query<&WheelOf>,
    mut loads: Query<&mut TyreLoad>,
) {
    let mut sums: Vec<(Entity, f32)> = Vec::new();
    for e in events.read() {
        for (collider, sign) in [(e.collider1, -1.0f32), (e.collider2, 1.0)] {
            if let Ok(w) = wheels.get(collider) {
                let fy = (sign * e.total_force.y).abs();
                match sums.iter_mut().find(|(c, _)| *c == w.0) {
                    Some(s) => s.1 += fy,
                    None => sums.push((w.0, fy)),
                }
            }
        }
    }
    for w in &wheels {
        if let Ok(mut l) = loads.get_mut(w.0) {
            l.0 = sums
                .iter()
                .find(|(c, _)| *c == w.0)
                .map(|s| s.1)
                .unwrap_or(0.0);
        }
    }
}

fn mean_w(controller: &str) -> f64 {
    // The lines a user adds are the MrdPlugin line and the components in `car`.
    let mut app = App::new();
    app.add_plugins(MinimalPlugins)
        .add_plugins(TransformPlugin)
        .add_plugins(RapierPhysicsPlugin::<NoUserData>::default().in_fixed_schedule())
        .add_plugins(
            MrdPlugin::default()
                .with_physics_hz(HZ)
                .with_default_damper("hardware-like"),
        )
        .insert_resource(TimestepMode::Fixed {
            dt: (1.0 / HZ) as f32,
            substeps: 1,
        })
        .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(
            1.0 / HZ,
        )))
        .add_systems(Startup, (ground, car))
        .insert_resource(ControllerChoice(controller.into()))
        .add_systems(FixedUpdate, tyre_loads.in_set(MrdSet::First));
    let steps = (SECONDS * HZ) as usize;
    let (mut sum, mut n) = (0.0, 0usize);
    for k in 0..steps {
        app.update();
        if k as f64 / HZ >= SETTLE_S {
            let car = app.world().resource::<Car>().0;
            let t = app.world().get::<VehicleTelemetry>(car).unwrap();
            if t.w.is_finite() {
                sum += t.w as f64;
                n += 1;
            }
        }
    }
    sum / n.max(1) as f64
}

fn main() {
    let soft = mean_w("soft");
    let controlled = mean_w("wheel-load");
    println!("mean W: soft {soft:.4}, wheel-load {controlled:.4}");
}
