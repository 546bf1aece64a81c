//! The Honker 2000 spawned from its URDF into a user's bevy_rapier3d world, in one call, and driven
//! at 5 m/s (`SpeedHold`: throttle and brake on its tyres) over the user's own obstacles (a flat
//! ground with two rows of low ramps), headless:
//!
//!     cargo run --release --example spawn_honker
//!
//! It prints the mean and peak wheel-load variation W and the peak coil current with the paper's
//! controller, from the plugin's telemetry.

use std::time::Duration;

use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use bevy_rapier3d::prelude::*;
use mrd::bevy::{MrdPlugin, SpawnUrdfVehicle, SpeedHold, UrdfVehicle, VehicleTelemetry};

const HZ: f64 = 1000.0;

#[derive(Resource)]
struct Honker(Entity);

fn world(mut commands: Commands) {
    commands.spawn((
        RigidBody::Fixed,
        Collider::cuboid(100.0, 0.1, 10.0),
        Transform::from_xyz(50.0, -0.1, 0.0),
    ));
    // Ramps 6 cm high under the left wheels, then under the right ones (bevy z = -URDF y).
    for (x, z) in [(12.0, -0.8), (20.0, 0.8), (28.0, -0.8)] {
        commands.spawn((
            RigidBody::Fixed,
            Collider::cuboid(1.0, 0.03, 0.4),
            Transform::from_xyz(x, 0.0, z).with_rotation(Quat::from_rotation_z(0.03)),
        ));
    }
    let honker = UrdfVehicle::honker().with_controller("wheel-load").with_velocity(Vec3::X * 5.0);
    let pose = Transform::from_xyz(0.0, honker.static_ride_height_m(), 0.0);
    let spawned = commands.spawn_urdf_vehicle(&honker, pose).expect("the shipped URDF spawns");
    // Hold the speed against rolling resistance and the ramps (a `DriveInput` drives it by hand).
    commands.entity(spawned.vehicle).insert(SpeedHold::new(5.0));
    commands.insert_resource(Honker(spawned.vehicle));
}

fn main() {
    let mut app = App::new();
    app.add_plugins(MinimalPlugins)
        .add_plugins(TransformPlugin)
        .add_plugins(RapierPhysicsPlugin::<NoUserData>::default().in_fixed_schedule())
        .add_plugins(MrdPlugin::default())
        .insert_resource(Time::<Fixed>::from_hz(HZ))
        .insert_resource(TimestepMode::Fixed { dt: (1.0 / HZ) as f32, substeps: 1 })
        .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(1.0 / HZ)))
        .add_systems(Startup, world);
    let (mut sum, mut n, mut peak, mut current) = (0.0, 0, 0.0f64, 0.0f64);
    for _ in 0..(8.0 * HZ) as usize {
        app.update();
        let honker = app.world().resource::<Honker>().0;
        if let Some(t) = app.world().get::<VehicleTelemetry>(honker) {
            if t.ticks > 1000 && t.w.is_finite() {
                sum += t.w;
                n += 1;
                peak = peak.max(t.w);
                current = t.currents_a.iter().fold(current, |a, b| a.max(*b));
            }
        }
    }
    println!(
        "Honker over ramps, wheel-load: mean W {:.4}, peak W {peak:.4}, peak current {current:.2} A",
        sum / n.max(1) as f64
    );
}
