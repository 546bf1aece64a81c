//! A user's car for the plugin's tests and benchmarks.
#![allow(dead_code)]

use bevy::prelude::*;
use bevy_rapier3d::prelude::*;
use mrd::bevy::{MrDamper, MrdVehicle, SuspensionCorner};

/// The user's own force on the car body, N (it must survive the plugin's forces).
pub const USER_FORCE: Vec3 = Vec3::new(30.0, 0.0, 0.0);

/// A user's car: a box body on four wheel carriers (prismatic joints with the user's own springs),
/// ball wheels on the ground. Dropped from a little height so that it moves.
pub fn spawn_car(world: &mut World, z: f32, controller: &str) -> (Entity, Entity) {
    let body = world
        .spawn((
            RigidBody::Dynamic,
            Collider::cuboid(1.2, 0.25, 0.6),
            ColliderMassProperties::Mass(800.0),
            Velocity::zero(),
            ExternalForce { force: USER_FORCE, torque: Vec3::ZERO },
            Transform::from_xyz(0.0, 0.9, z),
        ))
        .id();
    let mut corners = [Entity::PLACEHOLDER; 4];
    for (i, (x, zz)) in [(1.0, -0.6), (1.0, 0.6), (-1.0, -0.6), (-1.0, 0.6)].into_iter().enumerate()
    {
        let joint = PrismaticJointBuilder::new(Vec3::Y)
            .local_anchor1(Vec3::new(x, -0.45, zz))
            .limits([-0.25, 0.25])
            .motor_position(-0.05, 30_000.0, 0.0);
        let wheel = world
            .spawn((
                RigidBody::Dynamic,
                Collider::ball(0.3),
                ColliderMassProperties::Mass(40.0),
                Velocity::zero(),
                ImpulseJoint::new(body, joint),
                Transform::from_xyz(x, 0.45, z + zz),
            ))
            .id();
        corners[i] = world
            .spawn((
                SuspensionCorner {
                    sprung: body,
                    unsprung: wheel,
                    sprung_seat: Vec3::new(x, -0.45, zz),
                    unsprung_seat: Vec3::ZERO,
                    spring_rate_npm: 30_000.0,
                    unsprung_mass_kg: 40.0,
                    static_load_n: 2354.0,
                },
                MrDamper {
                    sprung_mount: Vec3::new(x, -0.2, zz),
                    unsprung_mount: Vec3::ZERO,
                    ..default()
                },
            ))
            .id();
    }
    let vehicle = world
        .spawn(MrdVehicle { corners, q_st_n: 9417.6, controller: controller.into(), up: Vec3::Y })
        .id();
    (vehicle, body)
}
