//! The Honker in rapier: the rigid-body twin of the 7-DOF reference model.
//!
//! Built from `assets/honker.urdf` ([`HonkerUrdf`]) with the rapier that bevy_rapier3d brings
//! (`bevy_rapier3d::rapier`), in a z-up world (x forward, y left):
//!
//! - the body and the two axles (each with its wheels lumped in, as the URDF's inertials give)
//!   are dynamic rigid bodies;
//! - each axle hangs from the body on a generic joint that locks its longitudinal and lateral
//!   translation and leaves heave (z) and roll (x) free, the two freedoms the leaf springs leave
//!   an axle; its pitch and yaw are locked in the world (its rigid body's locked rotations), as
//!   the 7-DOF model's axles heave and roll only. Turning with the body's pitch, an axle added
//!   its pitch inertia to the body's (the pitch frequency 0.30 % below the linear model's; 0.26 %
//!   so). The rest is the axle swung along the road by the body's pitch (its mass times its
//!   height below the body's centre of mass squared): locked along the road on the axle
//!   instead, the frequency was the linear model's to the fourth digit, but each axle then ran
//!   on by its own f32 steps and the wheelbase drifted. The bump and rebound stops are the
//!   heave axis's joint limits (on the joint only near a stop);
//! - the leaf springs are equal and opposite forces `P_st + k U` between the body and the axle,
//!   applied at the body's centre-of-mass height above each spring seat, as in the 7-DOF model
//!   (attached at axle height, the preload tilting with the body lowered the pitch frequency by
//!   about 2 %). Explicit springs agree with the linear model's heave and pitch frequencies
//!   within 2 % at 1 kHz (tests/rapier_model.rs); the joint's position motors were tried first
//!   and not kept;
//! - the dampers are equal and opposite forces at their mounts, set every step from the
//!   controller (the MR damper's force depends on a current the solver knows nothing of);
//! - the forces on each body are summed, with their moments about its centre of mass, and handed
//!   to rapier once per body and step (user forces and torques persist in rapier until cleared);
//! - the tyres are vertical spring-dampers to the ground found by ray casts straight down from
//!   each wheel centre: onto the rig's four posts (cuboids moving with the excitation, their top
//!   face found in closed form as parry's cuboid cast finds it) or by parry onto the terrain's
//!   heightfield (cast against the cells under the wheel one by one: a ray through the whole
//!   field's traversal can slip through a cell edge); a tyre cannot pull, its force is applied
//!   at the contact point;
//! - the heading is held, as the 7-DOF model has no yaw: once the body's yaw passes 0.1 mrad it
//!   is turned back about the vertical by it, the axles' places with it (with vertical tyre
//!   forces only, roll and pitch together turn a free body about the vertical).
//!
//! The wheels' spin does not change the vertical dynamics; it is left to the drawing (the wheel
//! angle is the distance driven over the radius), which keeps the physics at three bodies.
//! The vehicle starts at its static equilibrium: the sag of springs and tyres is computed and the
//! bodies placed accordingly, so there is no settling transient.

use std::f32::consts::FRAC_PI_2;

use bevy_rapier3d::rapier::math::{Pose, Rotation, Vector};
use bevy_rapier3d::rapier::parry::query::Ray;
use bevy_rapier3d::rapier::parry::shape::SharedShape;
use bevy_rapier3d::rapier::prelude::*;

use bevy_rapier3d::rapier::parry::query::{cast_shapes, ShapeCastOptions};
use bevy_rapier3d::rapier::parry::shape::Ball;
use mrd::rigid::{closing_rate_mps, ground_under, BodyKin, GroundCast, TyreSpring, Wrench};

use crate::input::urdf::HonkerUrdf;
use crate::model::params::VehicleParams;
use crate::model::plant::{Plant, PlantTruth, Road, RoadClock};

/// The yaw the heading is let drift by before it is turned back, rad: 0.1 mrad (a tyre 1.5 m
/// from the body's centre then 0.15 mm off its line). Turning the bodies marks them changed for
/// rapier, which is dear to handle at every step.
const HEADING_TOLERANCE_RAD: f32 = 1e-4;

/// The terrain as a parry shape in this z-up world and where it lies: the y-up shape turned
/// +90 deg about x (its local y is world z, its local z world -y).
fn terrain_shape(hf: &terrain::HeightField) -> (SharedShape, Pose) {
    let (shape, c) = hf.shape();
    (shape, Pose::from_parts(Vector::new(c[0], -c[2], c[1]), Rotation::from_rotation_x(FRAC_PI_2)))
}

/// Where a ray straight down from `origin` (world, m) meets a rig post standing upright with its
/// centre at `centre` and half extents `half` (m): the time of impact along the ray (m), zero
/// for a ray that starts inside the post, `None` for one that passes beside it, starts below it
/// or would reach it only past `max_toi`. It is parry's solid ray cast on the cuboid (its slab
/// test: the top face at `(origin - centre).z - half.z`, to the bit), without the pose's
/// transforms and the two other axes' slabs: the four casts were a twentieth of the rapier
/// step (cachegrind, the paper case).
fn post_top_hit(centre: Vector, half: Vector, origin: Vector, max_toi: f32) -> Option<f32> {
    let local = origin - centre;
    if local.x.abs() > half.x || local.y.abs() > half.y || local.z < -half.z {
        return None;
    }
    let toi = (local.z - half.z).max(0.0);
    (toi <= max_toi).then_some(toi)
}

/// The yaw (rad, about the world's vertical) of a body at rotation `q` when it is
/// [`HEADING_TOLERANCE_RAD`] or more, else `None`. `|atan2(s, c)| <= |s| / c` for `c > 0`, so a
/// rotation well inside the tolerance is told without the arc tangent (the factor 0.999 keeps the
/// rounding of the product and of `atan2` on the same side): the same answer as `atan2` alone.
fn yaw_beyond_tolerance(q: Rotation) -> Option<f32> {
    let (sin_part, cos_part) = (2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z));
    if cos_part > 0.0 && sin_part.abs() < 0.999 * HEADING_TOLERANCE_RAD * cos_part {
        return None;
    }
    let yaw = sin_part.atan2(cos_part);
    (yaw.abs() >= HEADING_TOLERANCE_RAD).then_some(yaw)
}

/// Options of the rapier model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RapierOptions {
    /// Solver iterations per step (default 1: it agrees with the reference model as well as
    /// more do, tests/rapier_model.rs, and costs less).
    pub solver_iterations: usize,
    /// rapier's passes without bias after each iteration's position update (its
    /// `num_internal_stabilization_iterations`; rapier's own default 1, here 0). The pass takes
    /// the joints' error-correcting velocity back out of the bodies; the Honker's joints keep
    /// their errors at the f32 rounding's level, so the pass changes mean W far less than the
    /// solver's iteration count does.
    pub stabilization_iterations: usize,
}

impl Default for RapierOptions {
    fn default() -> Self {
        Self { solver_iterations: 1, stabilization_iterations: 0 }
    }
}

/// The ground the tyres find by parry ray casts. It is not part of rapier's world: nothing
/// collides with it but the tyre queries, so keeping it out of the pipeline keeps the step lean.
enum Ground {
    /// Four posts (cuboids, top face at the road height), one under each wheel, moved with the road.
    Rig {
        /// A post's half extents, m.
        post: Vector,
        xy: [[f32; 2]; 4],
        road: Road,
        /// The road's clock, as the reference model keeps it ([`Road::at_next`]).
        clock: RoadClock,
    },
    /// A fixed heightfield at a pose (in the world as it is now, see
    /// [`RapierHonker::recentre`]), its centre at `centre_x_m` along the road (m).
    Terrain { shape: SharedShape, pose: Pose, centre_x_m: f64 },
}

/// Half height of a rig post, m.
const POST_HALF_HEIGHT: f32 = 0.05;

/// The rapier Honker.
pub struct RapierHonker {
    world: PhysicsWorld,
    p: VehicleParams,
    body: RigidBodyHandle,
    axles: [RigidBodyHandle; 2],
    /// The axles' travel stops.
    stops: [Stops; 2],
    ground: Ground,
    /// Each corner's spring seat on the body, in the body frame, m.
    body_seat: [Vector; 4],
    /// Each corner's spring seat on its axle, in the axle frame, m.
    axle_seat: [Vector; 4],
    /// Each corner's damper mount on the body, in the body frame, m.
    body_mount: [Vector; 4],
    /// Each corner's damper mount on its axle, in the axle frame, m.
    axle_mount: [Vector; 4],
    /// Each wheel's rolling radius, m.
    radius: [f64; 4],
    /// Each leaf spring's static force (the sag it carries at rest), N.
    spring_preload: [f64; 4],
    /// Static height of the body seat above the axle seat, m.
    seat_gap: [f64; 4],
    /// Each wheel's static load, N.
    n_static: [f64; 4],
    /// The seat's point in the body frame, m.
    seat_point: Vector,
    /// Time simulated, s.
    t_s: f64,
    /// What the plant tells the suspension and the recorder at `t_s`.
    truth: PlantTruth,
    /// Each tyre's vertical force on its wheel as the last ground cast found it, N.
    tyre_force: [f64; 4],
    /// Where each tyre's force acts, in the world, m.
    tyre_point: [Vector; 4],
    /// Each axle seat's vertical velocity at the step before, m/s (its acceleration's
    /// difference).
    prev_seat_v: [f64; 4],
    /// The seat point's vertical velocity at the step before, m/s.
    prev_seat_point_v: f64,
    /// The body's and the axles' kinematics as `refresh` read them, for the next step's forces.
    kin: (BodyKin, [BodyKin; 2]),
    /// Where each corner's forces act, in the world, as `refresh` found them.
    at_w: [ForcePoints; 4],
    /// Where along the road the world's origin is now, m (see [`Self::recentre`]).
    origin_x_m: f64,
}

/// A corner's damper mounts and spring seats on the body and the axle, in the world (m).
#[derive(Clone, Copy, Default)]
struct ForcePoints {
    body_mount: Vector,
    axle_mount: Vector,
    body_seat: Vector,
    axle_seat: Vector,
}

/// One body's pose and velocities, read once per step.
fn body_kin(rb: &RigidBody) -> BodyKin {
    let pose = rb.position();
    BodyKin {
        translation: pose.translation,
        rotation: pose.rotation,
        com: rb.center_of_mass(),
        linear: rb.linvel(),
        angular: rb.angvel(),
    }
}

/// The body's pose.
fn pose_of(k: &BodyKin) -> Pose {
    Pose::from_parts(k.translation, k.rotation)
}

/// A body-fixed point (local, m) in the world and its vertical velocity (m/s).
#[inline]
fn point_vz(k: &BodyKin, local: Vector) -> (Vector, f64) {
    let (wp, v) = k.point_and_velocity(local);
    (wp, v.z as f64)
}

/// What a tyre of this model meets: its rig post (closed form) or the terrain's heightfield.
enum GroundView<'a> {
    Post { centre: Vector, half: Vector },
    Terrain { shape: &'a SharedShape, pose: &'a Pose },
}

impl GroundCast for GroundView<'_> {
    type Hit = ();
    fn ray(&self, origin: Vector, dir: Vector, max_toi: f32) -> Option<((), f32, Vector)> {
        match self {
            // (the rig's rays are straight down, as `post_top_hit` takes them)
            GroundView::Post { centre, half } => {
                post_top_hit(*centre, *half, origin, max_toi).map(|toi| ((), toi, Vector::Z))
            }
            GroundView::Terrain { shape, pose } => {
                let h =
                    shape.cast_ray_and_get_normal(pose, &Ray::new(origin, dir), max_toi, true)?;
                Some(((), h.time_of_impact, h.normal))
            }
        }
    }
    fn ball(
        &self,
        origin: Vector,
        dir: Vector,
        radius_m: f32,
        max_toi: f32,
    ) -> Option<((), f32, Vector)> {
        let GroundView::Terrain { shape, pose } = self else {
            return None; // a post's box lets no ray slip through
        };
        let options = ShapeCastOptions {
            compute_impact_geometry_on_penetration: true,
            ..ShapeCastOptions::with_max_time_of_impact(max_toi)
        };
        let ball = Ball::new(radius_m);
        let at = Pose::from_translation(origin);
        let h =
            cast_shapes(pose, Vector::ZERO, shape.as_ref(), &at, dir, &ball, options).ok()??;
        // (the normal in the heightfield's frame, turned into the world's)
        Some(((), h.time_of_impact, pose.rotation * h.normal1))
    }
}

fn v3(a: [f64; 3]) -> Vector {
    Vector::new(a[0] as f32, a[1] as f32, a[2] as f32)
}

/// A world of no bodies yet: gravity, the step and the solver's iterations.
fn empty_world(p: &VehicleParams, dt_s: f64, opts: RapierOptions) -> PhysicsWorld {
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::new(0.0, 0.0, -p.gravity_mps2 as f32);
    world.integration_parameters.dt = dt_s as f32;
    world.integration_parameters.num_solver_iterations = opts.solver_iterations;
    world.integration_parameters.num_internal_stabilization_iterations =
        opts.stabilization_iterations;
    // No continuous collision detection: the world holds no colliders (the tyres cast rays
    // against the ground outside it).
    world.integration_parameters.max_ccd_substeps = 0;
    world
}

/// The body at `at` (m) moving at `linvel` (m/s): its mass and inertias from the URDF, held on
/// the road's line and its heading (the 7-DOF model has neither lateral motion nor yaw).
fn insert_body(
    world: &mut PhysicsWorld,
    u: &HonkerUrdf,
    at: Vector,
    linvel: Vector,
) -> RigidBodyHandle {
    let p = &u.params;
    world.insert_body(
        RigidBodyBuilder::dynamic()
            .translation(at)
            .locked_axes(LockedAxes::TRANSLATION_LOCKED_Y | LockedAxes::ROTATION_LOCKED_Z)
            .linvel(linvel)
            .can_sleep(false)
            .additional_mass_properties(MassProperties::new(
                Vector::ZERO,
                p.body_mass_kg as f32,
                Vector::new(
                    p.body_roll_inertia_kgm2 as f32,
                    p.body_pitch_inertia_kgm2 as f32,
                    u.body_yaw_inertia_kgm2 as f32,
                ),
            )),
    )
}

/// The ground the tyres meet: a profile road as its heightfield collider (the y-up shape turned
/// +90 deg about x, centred on the road's origin: see `RapierHonker::new`), any other road as
/// the rig's four posts under the wheels with the rear axle at `rear_x_m` (world x, m).
fn ground_for(
    road: &Road,
    heightfield: Option<&terrain::HeightField>,
    p: &VehicleParams,
    rear_x_m: f64,
) -> Ground {
    match road {
        Road::Profile { .. } => {
            let hf = heightfield.expect("a profile road comes with its heightfield");
            let (shape, pose) = terrain_shape(hf);
            Ground::Terrain { shape, pose, centre_x_m: hf.centre_m()[0] }
        }
        other => {
            let xy = p.wheel_xy_m(rear_x_m).map(|[x, y]| [x as f32, y as f32]);
            Ground::Rig {
                post: Vector::new(0.4, 0.3, POST_HALF_HEIGHT),
                xy,
                road: other.clone(),
                clock: RoadClock::default(),
            }
        }
    }
}

/// Where an axle starts: centre x and z (m), roll (rad).
struct AxleAt {
    x_m: f64,
    z_m: f64,
    roll_rad: f64,
}

/// How near a travel stop (m) the axle comes before the stop's joint limit is put on the joint:
/// 1 mm, a thousand times the f32 positions' rounding here, so the limit is on whenever rapier,
/// reading the same poses at the start of its step, finds the axle at or past the stop.
const STOP_MARGIN_M: f32 = 1e-3;

/// An axle's bump and rebound stops: the heave limits of its joint to the body.
///
/// rapier builds and solves a limit's constraint row at every step whether or not the joint is
/// at its limit (a twentieth of the paper case's step, cachegrind); inside the limits the row's
/// impulse is bounded to zero and moves nothing. So the limit is on the joint only while the
/// axle is within [`STOP_MARGIN_M`] of a stop: the same impulses, to the bit, for the row's
/// cost on the rare steps near a stop.
#[derive(Clone, Copy)]
struct Stops {
    joint: ImpulseJointHandle,
    /// The joint's anchor on the body, body frame, m.
    anchor: Vector,
    /// Heave travel from the anchor at the rebound and the bump stop, m.
    limits_m: [f32; 2],
    /// Whether the limits are on the joint now.
    on: bool,
}

impl Stops {
    /// The axle's heave travel from its static place for an axle at `axle` hung from a body at
    /// `body` (m, up positive), as the joint's limit reads it: the axle's centre from the anchor
    /// along the anchor frame's z (the body's).
    fn travel_m(&self, body: &Pose, axle: &Pose) -> f32 {
        (axle.translation - body.transform_point(self.anchor)).dot(body.rotation * Vector::Z)
    }

    /// Put the limits on or take them off for an axle at `axle` hung from a body at `body`.
    fn update(&mut self, joints: &mut ImpulseJointSet, body: &Pose, axle: &Pose) {
        let travel = self.travel_m(body, axle);
        let [rebound, bump] = self.limits_m;
        let near = travel <= rebound + STOP_MARGIN_M || travel >= bump - STOP_MARGIN_M;
        if near == self.on {
            return;
        }
        self.on = near;
        if let Some(j) = joints.get_mut(self.joint, false) {
            if near {
                j.data.set_limits(JointAxis::LinZ, self.limits_m);
            } else {
                j.data.limit_axes.remove(JointAxesMask::LIN_Z);
            }
        }
    }
}

/// Axle `a` (0 front, 1 rear) as a rigid body with the URDF's mass and inertias (wheels lumped
/// in), hung from the body at `body_xz` (m) by a joint that holds it under its anchor along and
/// across the body, free in heave and roll (the axle's pitch and yaw locked on the axle itself),
/// its heave limited by the travel stops ([`Stops`], on when near).
fn insert_axle(
    world: &mut PhysicsWorld,
    u: &HonkerUrdf,
    a: usize,
    body: RigidBodyHandle,
    [body_x, body_z]: [f64; 2],
    at: AxleAt,
    linvel: Vector,
) -> (RigidBodyHandle, Stops) {
    let p = &u.params;
    let (m, jx) = if a == 0 {
        (p.front_axle_mass_kg, p.front_axle_roll_inertia_kgm2)
    } else {
        (p.rear_axle_mass_kg, p.rear_axle_roll_inertia_kgm2)
    };
    let [jy, jz] = u.axle_pitch_yaw_inertia_kgm2[a];
    let h = world.insert_body(
        RigidBodyBuilder::dynamic()
            .translation(Vector::new(at.x_m as f32, 0.0, at.z_m as f32))
            .rotation(Vector::new(at.roll_rad as f32, 0.0, 0.0))
            .linvel(linvel)
            .can_sleep(false)
            .locked_axes(LockedAxes::ROTATION_LOCKED_Y | LockedAxes::ROTATION_LOCKED_Z)
            .additional_mass_properties(MassProperties::new(
                Vector::ZERO,
                m as f32,
                Vector::new(jx as f32, jy as f32, jz as f32),
            )),
    );
    let lim = u.travel_limits_m[a];
    let anchor = Vector::new((at.x_m - body_x) as f32, 0.0, (at.z_m - body_z) as f32);
    // The joint holds the axle under its anchor along and across the body; its pitch and yaw
    // are held by the axle's own locked rotations instead (two rows fewer for rapier to build
    // and solve). Its travel along the road stays the joint's: locked on the
    // axle, each axle ran on by its own f32 steps and the wheelbase shrank by 9 mm in 900 m.
    let joint = GenericJointBuilder::new(JointAxesMask::LIN_X | JointAxesMask::LIN_Y)
        .local_frame1(Pose::from_translation(anchor))
        .local_frame2(Pose::IDENTITY)
        .build();
    let joint = world.insert_impulse_joint(body, h, joint);
    let mut stops = Stops { joint, anchor, limits_m: [lim[0] as f32, lim[1] as f32], on: false };
    let (pb, pa) = (*world.bodies[body].position(), *world.bodies[h].position());
    stops.update(&mut world.impulse_joints, &pb, &pa);
    (h, stops)
}

impl RapierHonker {
    /// Build the vehicle at static equilibrium on `road`, starting with the rear axle at x = 0.
    /// A profile road is laid as a heightfield `width_m` wide (`dy_m` lateral spacing).
    pub fn new(
        u: &HonkerUrdf,
        road: Road,
        dt_s: f64,
        seat_point_m: [f64; 2],
        opts: RapierOptions,
        heightfield: Option<&terrain::HeightField>,
    ) -> Self {
        let p = u.params;
        let mut world = empty_world(&p, dt_s, opts);
        let n_static = p.static_tyre_load_n();
        let tyre_sag = p.static_tyre_sag_m();
        let (speed, start) = road.speed_and_start();
        let (z0, _) = road.at(0.0, &p);
        // The world's origin at the rear axle's start (see `recentre`): rapier's f32 positions
        // are finest near it.
        let origin_x_m = start;
        // Axle centres at static ride height over the road as it is at t = 0.
        let axle_x = [start + p.wheelbase_m() - origin_x_m, start - origin_x_m];
        let axle_z = [0, 1].map(|a| {
            let (l, r) = (2 * a, 2 * a + 1);
            0.5 * ((z0[l] + u.wheel_radius_m[l] - tyre_sag[l])
                + (z0[r] + u.wheel_radius_m[r] - tyre_sag[r]))
        });
        // Body centre of mass: the URDF gives the axles' offsets below it at static ride height.
        let body_z = 0.5 * ((axle_z[0] - u.axle_z_m[0]) + (axle_z[1] - u.axle_z_m[1]));
        let body_x = start - origin_x_m + p.rear_axle_offset_m;
        let linvel = Vector::new(speed as f32, 0.0, 0.0);
        let body =
            insert_body(&mut world, u, Vector::new(body_x as f32, 0.0, body_z as f32), linvel);
        // Static spring loads (compression), N.
        let sag = p.static_spring_load_n();
        let axles = [0, 1].map(|a| {
            let roll0 = (z0[2 * a] - z0[2 * a + 1]) / (2.0 * p.half_track_m);
            let at = AxleAt { x_m: axle_x[a], z_m: axle_z[a], roll_rad: roll0 };
            insert_axle(&mut world, u, a, body, [body_x, body_z], at, linvel)
        });
        let (axles, stops) = ([axles[0].0, axles[1].0], [axles[0].1, axles[1].1]);
        let mut ground = ground_for(&road, heightfield, &p, start - origin_x_m);
        if let Ground::Terrain { pose, centre_x_m, .. } = &mut ground {
            pose.translation.x = (*centre_x_m - origin_x_m) as f32;
        }
        let b = p.seat_half_spacing_m;
        let seat_y = [b, -b, b, -b];
        // The springs act on the body at its centre-of-mass height, as in the 7-DOF model, where
        // the springs' attachment height does not enter. Attached lower (at the axle, where a
        // leaf spring's eye is) the static preload, tilting with the body, adds a destabilising
        // pitch and roll moment of `preload x height x angle`: measured here, it lowers the pitch
        // frequency by about 2 % against the linear model.
        let body_seat: [Vector; 4] = [0, 1, 2, 3].map(|i| {
            let a = i / 2;
            Vector::new((axle_x[a] - body_x) as f32, seat_y[i] as f32, 0.0)
        });
        let seat_gap = [0, 1, 2, 3].map(|i| body_z - axle_z[i / 2]);
        let axle_seat = [0, 1, 2, 3].map(|i| Vector::new(0.0, seat_y[i] as f32, 0.0));
        let body_mount = u.body_mount_m.map(v3);
        let axle_mount = u.axle_mount_m.map(v3);
        let mut m = Self {
            // (read by `refresh` below)
            kin: Default::default(),
            at_w: [ForcePoints::default(); 4],
            world,
            p,
            body,
            axles,
            stops,
            ground,
            body_seat,
            axle_seat,
            body_mount,
            axle_mount,
            radius: u.wheel_radius_m,
            spring_preload: sag,
            seat_gap,
            n_static,
            seat_point: Vector::new(seat_point_m[0] as f32, seat_point_m[1] as f32, 0.0),
            t_s: 0.0,
            truth: PlantTruth::default(),
            tyre_force: n_static,
            tyre_point: [Vector::ZERO; 4],
            prev_seat_v: [0.0; 4],
            prev_seat_point_v: 0.0,
            origin_x_m,
        };
        m.refresh(0.0);
        m
    }

    /// The body's and the two axles' kinematics now.
    fn kinematics(&self) -> (BodyKin, [BodyKin; 2]) {
        let b = &self.world.bodies;
        (body_kin(&b[self.body]), [body_kin(&b[self.axles[0]]), body_kin(&b[self.axles[1]])])
    }

    /// Tyre forces and every measured quantity at the current state; `dt` for the accelerations.
    fn refresh(&mut self, dt: f64) {
        let p = &self.p;
        let (road_z, road_zd) = match &mut self.ground {
            Ground::Rig { road, clock, .. } => road.at_next(clock, self.t_s, p),
            Ground::Terrain { .. } => ([0.0; 4], [0.0; 4]),
        };
        self.kin = self.kinematics();
        let (body, axles) = (&self.kin.0, &self.kin.1);
        for i in 0..4 {
            let a = i / 2;
            let y = if i % 2 == 0 { p.half_track_m } else { -p.half_track_m };
            let (centre, v_centre) = axles[a].point_and_velocity(Vector::new(0.0, y as f32, 0.0));
            let (view, v_ground) = match &self.ground {
                Ground::Rig { post, xy, .. } => (
                    GroundView::Post {
                        centre: Vector::new(
                            xy[i][0],
                            xy[i][1],
                            road_z[i] as f32 - POST_HALF_HEIGHT,
                        ),
                        half: *post,
                    },
                    Vector::new(0.0, 0.0, road_zd[i] as f32),
                ),
                Ground::Terrain { shape, pose, .. } => {
                    (GroundView::Terrain { shape, pose }, Vector::ZERO)
                }
            };
            let reach = self.radius[i] as f32 + 1.0;
            let (force, point) = match ground_under(&view, centre, Vector::Z, reach) {
                Some(((), dist, n)) => {
                    let tyre = TyreSpring {
                        radius_m: self.radius[i] as f32,
                        rate_npm: p.tyre_rate_npm[i] as f32,
                        damping_nspm: p.tyre_damping_nspm[i] as f32,
                    };
                    let closing = closing_rate_mps(v_centre, v_ground, n, Vector::Z);
                    (tyre.load_n(dist, closing) as f64, centre - Vector::Z * dist)
                }
                None => (0.0, centre),
            };
            self.tyre_force[i] = force;
            self.tyre_point[i] = point;
        }
        // Written in place: the truth is some 240 bytes, a copy each step.
        let t = &mut self.truth;
        for i in 0..4 {
            let a = i / 2;
            let (pb, vb) = point_vz(body, self.body_seat[i]);
            let (pa, va) = point_vz(&axles[a], self.axle_seat[i]);
            let (mb, vmb) = point_vz(body, self.body_mount[i]);
            let (ma, vma) = point_vz(&axles[a], self.axle_mount[i]);
            self.at_w[i] =
                ForcePoints { body_mount: mb, axle_mount: ma, body_seat: pb, axle_seat: pa };
            let c = &mut t.sensors.corners[i];
            c.spring_deflection_m = (pb.z - pa.z) as f64 - self.seat_gap[i];
            c.spring_force_n = p.spring_rate_npm[i] * c.spring_deflection_m;
            c.damper_velocity_mps = vmb - vma;
            c.body_velocity_mps = vb;
            c.axle_velocity_mps = va;
            c.seat_accel_mps2 = if dt > 0.0 { (va - self.prev_seat_v[i]) / dt } else { 0.0 };
            self.prev_seat_v[i] = va;
            t.dn_n[i] = self.tyre_force[i] - self.n_static[i];
            t.airborne[i] = self.tyre_force[i] <= 0.0;
        }
        let (_, vs) = point_vz(body, self.seat_point);
        t.seat_point_accel_mps2 = if dt > 0.0 { (vs - self.prev_seat_point_v) / dt } else { 0.0 };
        self.prev_seat_point_v = vs;
    }

    /// Turn the body back about the vertical through its centre of mass by the yaw the last steps
    /// left, the axles' places with it, once it passes [`HEADING_TOLERANCE_RAD`] (the velocities are
    /// left as they are: the vehicle keeps its course along x). The 7-DOF model has no yaw, and
    /// nothing here holds the heading (the tyres push vertically only): with the body's vertical
    /// rotation locked, roll and pitch oscillating together still turn it about the vertical
    /// (coning: 1.2 rad after 200 s of class D at 15 km/h, the axles then 1.2 m off the road's
    /// centre line). A real vehicle's lateral tyre grip holds its heading; this does the same.
    fn hold_heading(&mut self) {
        let rb = &self.world.bodies[self.body];
        let Some(yaw) = yaw_beyond_tolerance(*rb.rotation()) else {
            return;
        };
        let undo = Rotation::from_rotation_z(-yaw);
        let centre = rb.translation();
        for h in [self.body, self.axles[0], self.axles[1]] {
            let rb = &mut self.world.bodies[h];
            let pose = *rb.position();
            // The axles' own rotations are left: their yaw is locked and stays nought; turned
            // with the body's they took on its yaw at every turn and kept it (the wheels then
            // off square, mean W 11 % low over an hour of class D).
            let rotation = if h == self.body { undo * pose.rotation } else { pose.rotation };
            rb.set_position(
                Pose::from_parts(centre + undo * (pose.translation - centre), rotation),
                false,
            );
        }
    }

    /// Keep the vehicle near the world's origin ([`mrd::origin`]): once the body is
    /// [`mrd::origin::ORIGIN_STEP_M`] along x from it, the three bodies and the terrain move back
    /// by whole steps (the road's frame keeps the distance in `origin_x_m`, f64). Without it the
    /// vehicle drove 6 % slow 9 km out, its W 4 % low; built 9 km out, its bodies placed to the
    /// millimetre, it was thrown off the road in the first steps. A rig, which does not travel,
    /// is left as it is.
    fn recentre(&mut self) {
        let Ground::Terrain { pose, centre_x_m, .. } = &mut self.ground else {
            return;
        };
        let x = self.world.bodies[self.body].translation().x;
        let dx = mrd::origin::origin_shift(x, mrd::origin::ORIGIN_STEP_M);
        if dx == 0.0 {
            return;
        }
        for h in [self.body, self.axles[0], self.axles[1]] {
            let rb = &mut self.world.bodies[h];
            let t = rb.translation();
            rb.set_translation(Vector::new(t.x - dx, t.y, t.z), false);
        }
        self.origin_x_m += dx as f64;
        pose.translation.x = (*centre_x_m - self.origin_x_m) as f32;
    }

    /// Body centre-of-mass position along the road (x from the road's origin, y, z) and its
    /// roll, pitch and yaw (m, rad), for tests and drawing.
    pub fn body_pose(&self) -> ([f64; 3], [f64; 3]) {
        let rb = &self.world.bodies[self.body];
        let t = rb.translation();
        let (r, pch, y) = rb.rotation().to_euler(bevy_rapier3d::rapier::math::glamx::EulerRot::XYZ);
        ([t.x as f64 + self.origin_x_m, t.y as f64, t.z as f64], [r as f64, pch as f64, y as f64])
    }

    /// Each axle's heave travel from its static place along the body's vertical (m, up, towards
    /// the bump stop, positive): what its joint's travel limits act on.
    pub fn axle_travel_m(&self) -> [f64; 2] {
        let (body, axles) = self.kin;
        [0, 1].map(|a| self.stops[a].travel_m(&pose_of(&body), &pose_of(&axles[a])) as f64)
    }

    /// Give the body a heave velocity (m/s) and a pitch rate about +y (rad/s; positive lowers
    /// the front, as the 7-DOF model's theta), for free-decay tests.
    pub fn kick_body(&mut self, heave_mps: f64, pitch_rps: f64) {
        let rb = &mut self.world.bodies[self.body];
        let v = rb.linvel();
        rb.set_linvel(Vector::new(v.x, v.y, heave_mps as f32), true);
        rb.set_angvel(Vector::new(0.0, pitch_rps as f32, 0.0), true);
        self.refresh(0.0);
    }

    /// Body heave velocity (m/s) and pitch rate about +y (rad/s).
    pub fn body_rates(&self) -> (f64, f64) {
        let rb = &self.world.bodies[self.body];
        (rb.linvel().z as f64, rb.angvel().y as f64)
    }

    /// Tyre loads now, N.
    pub fn tyre_loads_n(&self) -> [f64; 4] {
        self.tyre_force
    }

    /// Poses of body and axles (translation m, x along the road; rotation quaternion xyzw), for
    /// drawing.
    pub fn poses(&self) -> [([f32; 3], [f32; 4]); 3] {
        [self.body, self.axles[0], self.axles[1]].map(|h| {
            let pose = self.world.bodies[h].position();
            let q = pose.rotation;
            (
                [
                    (pose.translation.x as f64 + self.origin_x_m) as f32,
                    pose.translation.y,
                    pose.translation.z,
                ],
                [q.x, q.y, q.z, q.w],
            )
        })
    }
}

impl Plant for RapierHonker {
    fn time_s(&self) -> f64 {
        self.t_s
    }

    /// Nothing to build ahead: rapier builds its solver from the bodies and joints every step.
    fn prepare(&mut self, _dt: f64) {}

    fn truth(&self) -> PlantTruth {
        self.truth
    }

    fn step(&mut self, damper_n: &[f64; 4], dt: f64) {
        // The state has not moved since `refresh` read it at the end of the last step.
        let (body, axles) = (&self.kin.0, &self.kin.1);
        let mut on_body = Wrench::default();
        let mut on_axle = [Wrench::default(); 2];
        for i in 0..4 {
            let a = i / 2;
            // Damper: tension F pulls the mounts together along the vertical.
            let f = damper_n[i] as f32;
            let at = &self.at_w[i];
            on_body.add_at(-f * Vector::Z, at.body_mount, body.com);
            on_axle[a].add_at(f * Vector::Z, at.axle_mount, axles[a].com);
            // Leaf spring at its seat: static preload plus k U (tension positive).
            let fs = (self.truth.sensors.corners[i].spring_force_n - self.spring_preload[i]) as f32;
            on_body.add_at(-fs * Vector::Z, at.body_seat, body.com);
            on_axle[a].add_at(fs * Vector::Z, at.axle_seat, axles[a].com);
            // Tyre: the ground pushes the axle up at the contact point.
            let tyre = self.tyre_force[i] as f32 * Vector::Z;
            on_axle[a].add_at(tyre, self.tyre_point[i], axles[a].com);
        }
        for (h, w) in
            [(self.body, on_body), (self.axles[0], on_axle[0]), (self.axles[1], on_axle[1])]
        {
            let rb = &mut self.world.bodies[h];
            // User forces and torques persist in rapier until cleared, each by its own call.
            rb.reset_forces(false);
            rb.reset_torques(false);
            rb.add_force(w.force, false);
            rb.add_torque(w.torque, false);
        }
        for (stops, axle) in self.stops.iter_mut().zip(axles) {
            stops.update(&mut self.world.impulse_joints, &pose_of(body), &pose_of(axle));
        }
        self.world.integration_parameters.dt = dt as f32;
        self.world.step();
        self.hold_heading();
        self.recentre();
        self.t_s += dt;
        self.refresh(dt);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The heading's test against the arc tangent it stands in for: rotations of every yaw up to
    /// twice the tolerance either way (rolled and pitched by up to 0.1 rad, as the body is),
    /// and the yaw given exactly when `atan2` puts it at or beyond the tolerance.
    #[test]
    fn the_heading_test_answers_as_the_arc_tangent() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let (mut beyond, mut within) = (0, 0);
        for k in 0..20_000 {
            let yaw = (k as f32 / 20_000.0 - 0.5) * 4.0 * HEADING_TOLERANCE_RAD;
            let q = Rotation::from_euler(
                bevy_rapier3d::rapier::math::glamx::EulerRot::ZYX,
                yaw,
                rng.random_range(-0.1..0.1),
                rng.random_range(-0.1..0.1),
            );
            let want = (2.0 * (q.w * q.z + q.x * q.y)).atan2(1.0 - 2.0 * (q.y * q.y + q.z * q.z));
            let want = (want.abs() >= HEADING_TOLERANCE_RAD).then_some(want);
            assert_eq!(yaw_beyond_tolerance(q), want, "yaw {yaw} rad, rotation {q}");
            beyond += want.is_some() as u32;
            within += want.is_none() as u32;
        }
        assert!(beyond > 5_000 && within > 5_000, "{beyond} beyond, {within} within");
    }

    /// The rig post's hit against parry's solid ray cast on the same cuboid (the reference it
    /// stands in for): rays straight down from above, inside and below the post, beside it, on
    /// its edges and a rounding off them, near and past the longest cast. Every time of impact
    /// the same to the bit, every miss a miss.
    #[test]
    fn a_rays_hit_on_a_rig_post_is_parrys() {
        let half = Vector::new(0.4, 0.3, POST_HALF_HEIGHT);
        let shape = SharedShape::cuboid(half.x, half.y, half.z);
        let (mut hits, mut misses) = (0, 0);
        // the edges (x 0.4, y 0.3) and a rounding either side of them
        let offs = [
            0.0,
            0.1,
            0.4f32.next_down(),
            0.4,
            0.4f32.next_up(),
            0.3f32.next_down(),
            0.3,
            0.3f32.next_up(),
            -0.4,
            -0.3,
            -0.41,
            1.0,
        ];
        for k in 0..20_000u32 {
            // a post's centre at a road height, a wheel centre over it at some height
            let c = Vector::new(
                -1.2 + 0.37 * (k % 7) as f32,
                0.8 * ((k % 2) as f32 * 2.0 - 1.0),
                0.05 * ((k as f32) * 0.013).sin() - POST_HALF_HEIGHT,
            );
            let dx = offs[(k % 12) as usize];
            let dy = offs[((k / 12) % 12) as usize];
            let dz = -0.2 + 2.0 * ((k / 144) as f32 / 139.0);
            let origin = c + Vector::new(dx, dy, dz);
            let max_toi = 0.5 + 0.4 + (k % 3) as f32 * 0.4;
            let ray = Ray::new(origin, Vector::new(0.0, 0.0, -1.0));
            let want = shape
                .cast_ray_and_get_normal(&Pose::from_translation(c), &ray, max_toi, true)
                .map(|h| h.time_of_impact);
            let got = post_top_hit(c, half, origin, max_toi);
            assert_eq!(
                got.map(f32::to_bits),
                want.map(f32::to_bits),
                "ray from {origin:?} over a post at {c:?}, longest cast {max_toi}: \
                 post_top_hit {got:?}, parry {want:?}"
            );
            hits += got.is_some() as u32;
            misses += got.is_none() as u32;
        }
        assert!(hits > 2_000 && misses > 2_000, "{hits} hits, {misses} misses");
    }

    /// Wheels over a 15 km field at its far end, on cell edges and corners and just off them:
    /// where parry's ray through the whole field misses, the tyres' rule (`ground_under`: more
    /// rays, then a ball) finds the ground, at the field's own height (its two triangles per
    /// cell, read in f64) to within the f32 coordinates' half a millimetre.
    #[test]
    fn wheels_over_a_long_field_find_the_ground() {
        let n = 300_001;
        let h = |x: f64, phase: f64| 0.05 * (0.7 * x + phase).sin() + 0.02 * (3.1 * x).cos();
        let profile = terrain::Profile {
            dx_m: 0.05,
            x0_m: 0.0,
            track_width_m: 1.6,
            left_m: (0..n).map(|k| h(k as f64 * 0.05, 0.0)).collect(),
            right_m: (0..n).map(|k| h(k as f64 * 0.05, 1.0)).collect(),
        };
        let hf = terrain::HeightField::from_profile(&profile, 4.0, 0.2).unwrap();
        let (shape, pose) = terrain_shape(&hf);
        let (mut parry_misses, mut cells_misses, mut worst) = (0, 0, 0.0f64);
        for k in 0..2000 {
            // on an edge (x a sample), a corner (y a grid line too), or a little off both
            let x = 14_900.0 + 0.05 * k as f64 + if k % 3 == 2 { 1e-4 } else { 0.0 };
            let y = hf.y_of(2 + k % 17) + if k % 3 == 1 { 1e-4 } else { 0.0 };
            let ray = Ray::new(Vector::new(x as f32, y as f32, 1.0), Vector::new(0.0, 0.0, -1.0));
            let want = hf.height(x, y);
            if shape.cast_ray(&pose, &ray, 3.0, true).is_none() {
                parry_misses += 1;
            }
            let view = GroundView::Terrain { shape: &shape, pose: &pose };
            let centre = ray.origin - Vector::Z * mrd::rigid::LOOK_FROM_ABOVE_M;
            match ground_under(&view, centre, Vector::Z, 2.0) {
                Some(((), dist, _)) => {
                    let z = centre.z as f64 - dist as f64;
                    worst = worst.max((z - want).abs());
                }
                None => cells_misses += 1,
            }
        }
        eprintln!("parry missed {parry_misses} of 2000 rays; the tyres' rule {cells_misses}");
        assert_eq!(cells_misses, 0, "the tyres' rule missed");
        // The field's height is bilinear in f64, parry's two triangles per cell planar: on the
        // grid lines (all rays here but the off ones by 0.1 mm) the two agree exactly, so the
        // difference is the f32 coordinates': 15 km out their unit in the last place is 1 mm,
        // and the ball's contact is found there (measured 0.84 mm at worst). A run keeps its
        // world's origin under the vehicle, where the same casts resolve micrometres.
        assert!(worst < 1e-3, "height off by {worst} m");
    }
}
