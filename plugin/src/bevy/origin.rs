//! A floating origin for drives of more than a few kilometres (see [`crate::origin`] for why).
//!
//! With a [`FloatingOrigin`] resource the world's origin follows a rigid body: once that body is
//! [`FloatingOrigin::step_m`] from the origin along bevy's x or z, every physics root (a root
//! entity with a `RigidBody` or a `Collider`: the vehicles' bodies, the terrain) moves back by
//! whole steps ([`crate::origin::origin_shift`]), between the plugin's
//! [`MrdSet::Last`](super::MrdSet::Last) and bevy_rapier's `PhysicsSet::SyncBackend`, which hands
//! the move to rapier. Joints, velocities and forces are relative and do not change. On the
//! Honker's class D hour the bevy model's mean W was 13-15 % below the reference model's in its
//! last third without it, and within 0.3 % in every five minutes with it.
//!
//! Other root entities (cameras, lights) are the app's to move: [`FloatingOrigin::moved_m`] says
//! how far the world has moved back so far.
//!
//! ```no_run
//! # use bevy::prelude::*;
//! # fn spawn(mut commands: Commands, body: Entity) {
//! commands.insert_resource(mrd::bevy::FloatingOrigin::following(body));
//! # }
//! ```

use bevy::math::DVec3;
use bevy::prelude::*;
use bevy_rapier3d::prelude::{Collider, RigidBody};

/// Keep the world's origin near a rigid body: the physics roots move back under it by whole
/// `step_m` (see [`crate::origin`] for why, and [`keep_origin_near`]). Units in each field.
#[derive(Resource, Clone, Copy, Debug, PartialEq)]
pub struct FloatingOrigin {
    /// The rigid body the origin follows (a vehicle's body: a root entity).
    pub follow: Entity,
    /// How far the followed body may get from the origin along bevy's x or z before the world
    /// moves back by this much, m (default [`crate::origin::ORIGIN_STEP_M`]).
    pub step_m: f32,
    /// How far the world has moved back so far, m (bevy axes, f64): a physics root's translation
    /// plus this is where it is in the world as it was spawned.
    pub moved_m: DVec3,
}

impl FloatingOrigin {
    /// Follow `body`, moving the world back [`crate::origin::ORIGIN_STEP_M`] at a time.
    pub fn following(body: Entity) -> Self {
        Self { follow: body, step_m: crate::origin::ORIGIN_STEP_M, moved_m: DVec3::ZERO }
    }
}

/// The physics roots: root entities in rapier's world (a body, or a collider of none).
type PhysicsRoots<'w, 's> = Query<
    'w,
    's,
    (&'static mut Transform, &'static mut GlobalTransform),
    (Without<ChildOf>, Or<(With<RigidBody>, With<Collider>)>),
>;

/// Move every physics root back by whole [`FloatingOrigin::step_m`] along x and z where the
/// followed body is that far from the origin (at once, however far). Their `GlobalTransform` is
/// set with their `Transform` (a root's is its own), so that bevy_rapier's sync sees the move in
/// the same tick.
///
/// A followed entity that is not a physics root, or a step that is not a positive number, moves
/// nothing and is logged once.
pub fn keep_origin_near(
    origin: Option<ResMut<FloatingOrigin>>,
    mut roots: PhysicsRoots,
    mut warned: Local<bool>,
) {
    let Some(mut origin) = origin else {
        return;
    };
    let step_ok = origin.step_m > 0.0 && origin.step_m.is_finite();
    let Ok(t) = roots.get(origin.follow).map(|(tf, _)| tf.translation) else {
        if !*warned {
            log::warn!(
                "mrd: FloatingOrigin follows {:?}, which is not a root entity with a RigidBody or \
                 Collider: the world's origin stays where it is",
                origin.follow
            );
            *warned = true;
        }
        return;
    };
    if !step_ok {
        if !*warned {
            log::warn!(
                "mrd: FloatingOrigin::step_m is {} m (it must be a positive number of metres): \
                 the world's origin stays where it is",
                origin.step_m
            );
            *warned = true;
        }
        return;
    }
    let back = |x: f32| crate::origin::origin_shift(x, origin.step_m);
    let shift = Vec3::new(back(t.x), 0.0, back(t.z));
    if shift == Vec3::ZERO {
        return;
    }
    for (mut tf, mut gt) in &mut roots {
        tf.translation -= shift;
        *gt = GlobalTransform::from(*tf);
    }
    origin.moved_m += shift.as_dvec3();
}
