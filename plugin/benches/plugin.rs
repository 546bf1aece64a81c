//! Where a tick of a bevy_rapier vehicle goes: bevy's schedule, rapier's step, the MRD plugin's
//! systems. One `app.update()` is one fixed-schedule tick (manual time at the physics rate), so
//! the real-time factor at 1 kHz is 1 ms over the time per iteration.

use std::time::Duration;

use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use bevy_rapier3d::plugin::context::RapierContextSimulation;
use bevy_rapier3d::prelude::*;
use criterion::{criterion_group, criterion_main, Criterion};
use mrd::bevy::{MrdPlugin, SpawnUrdfVehicle, UrdfVehicle};

#[path = "../tests/common/mod.rs"]
mod common;

const HZ: f64 = 1000.0;

/// What the app holds besides bevy's minimal plugins.
#[derive(Clone, Copy, PartialEq)]
enum Setup {
    /// No physics: bevy's schedule alone.
    Empty,
    /// bevy_rapier with the car, no MRD plugin (the car's corner components are inert).
    Rapier,
    /// bevy_rapier with the car and `MrdPlugin`, wheel-load controller on four corners.
    RapierMrd,
    /// The Honker spawned from its URDF (7 bodies, 6 joints, the plugin's springs and ray-cast
    /// tyres), `MrdPlugin` with wheel-load, rapier's solver iterations as given.
    Honker(usize),
}

fn app(setup: Setup) -> App {
    let mut app = App::new();
    app.add_plugins(MinimalPlugins)
        .add_plugins(TransformPlugin)
        .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(1.0 / HZ)));
    if setup != Setup::Empty {
        app.add_plugins(RapierPhysicsPlugin::<NoUserData>::default().in_fixed_schedule())
            .insert_resource(Time::<Fixed>::from_hz(HZ))
            .insert_resource(TimestepMode::Fixed { dt: (1.0 / HZ) as f32, substeps: 1 });
        app.world_mut().spawn((
            RigidBody::Fixed,
            Collider::cuboid(50.0, 0.1, 50.0),
            Transform::from_xyz(0.0, -0.1, 0.0),
        ));
        if let Setup::Honker(iterations) = setup {
            app.add_plugins(MrdPlugin::default());
            app.finish();
            app.cleanup();
            app.update();
            let world = app.world_mut();
            let mut q = world.query::<&mut RapierContextSimulation>();
            for mut sim in q.iter_mut(world) {
                sim.integration_parameters.num_solver_iterations = iterations;
            }
            let honker = UrdfVehicle::honker().with_controller("wheel-load");
            let pose = Transform::from_xyz(0.0, honker.static_ride_height_m() + 0.02, 0.0);
            world.spawn_urdf_vehicle(&honker, pose).unwrap();
        } else {
            common::spawn_car(app.world_mut(), 0.0, "wheel-load");
        }
        // A car at rest would fall asleep without the plugin's forces: keep it awake so that
        // rapier does the same work in both setups.
        let world = app.world_mut();
        let bodies: Vec<Entity> =
            world.query_filtered::<Entity, With<RigidBody>>().iter(world).collect();
        for e in bodies {
            world.entity_mut(e).insert(Sleeping::disabled());
        }
    }
    if setup == Setup::RapierMrd {
        app.add_plugins(MrdPlugin::default().with_default_damper("hardware-like"));
    }
    app.insert_resource(Time::<Fixed>::from_hz(HZ));
    // Past start-up and the car's first contacts.
    for _ in 0..200 {
        app.update();
    }
    app
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("bevy tick at 1 kHz");
    for (name, setup) in [
        ("MinimalPlugins alone", Setup::Empty),
        ("bevy_rapier car (5 bodies, 4 joints, ball wheels)", Setup::Rapier),
        ("the same car with MrdPlugin (wheel-load)", Setup::RapierMrd),
        ("URDF Honker with MrdPlugin, bevy_rapier's 4 solver iterations", Setup::Honker(4)),
        ("URDF Honker with MrdPlugin, 1 solver iteration (honker --model bevy)", Setup::Honker(1)),
    ] {
        let mut a = app(setup);
        g.bench_function(name, |b| b.iter(|| a.update()));
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
