//! URDF vehicles spawned into bevy_rapier, with their suspension, in one call.
//!
//! ```no_run
//! use bevy::prelude::*;
//! use mrd::bevy::{SpawnUrdfVehicle, UrdfVehicle};
//!
//! fn setup(mut commands: Commands) {
//!     let honker = UrdfVehicle::honker().with_controller("wheel-load");
//!     let pose = Transform::from_xyz(0.0, honker.static_ride_height_m(), 0.0);
//!     commands.spawn_urdf_vehicle(&honker, pose).expect("the shipped URDF spawns");
//! }
//! ```
//!
//! What a spawn creates, from the URDF (through [`crate::urdf::HonkerUrdf`], the loader the
//! command line uses too):
//!
//! - every link with an inertial becomes a dynamic rigid body with that mass, centre of mass and
//!   principal inertia (`AdditionalMassProperties`), a `Velocity`, and its collision shapes
//!   (without mass) unless the link carries a tyre;
//! - every joint becomes an `ImpulseJoint` on its child body: a `GenericJoint` whose free axes are
//!   the joint's (prismatic: a translation, revolute and continuous: a rotation, fixed: none),
//!   with the URDF's limits; a chain of joints through links without inertial (the Honker's
//!   heave-then-roll carriers) becomes one joint with the chain's free axes;
//! - per corner of the `honker:` extension, an entity with [`SuspensionCorner`],
//!   [`SuspensionSpring`] (the leaf spring, preloaded for the URDF's ride height), [`MrDamper`]
//!   (the URDF's damper file, or the laws given) and [`Tyre`];
//! - the vehicle entity with [`MrdVehicle`] and [`VehicleModel`] (its 7-DOF parameters).
//!
//! Frames: the URDF's z-up frame (x forward, y left) is turned to bevy's y-up one by
//! [`URDF_TO_BEVY`] (URDF x -> bevy x, y -> -z, z -> y); the pose given places that frame (the
//! root link's origin) in the world. Joint positions start at zero: the URDF's joint origins are
//! the static ride height.

use std::collections::BTreeMap;
use std::f32::consts::FRAC_PI_2;
use std::path::Path;

use bevy::prelude::*;
use bevy_rapier3d::prelude::{
    AdditionalMassProperties, Collider, ColliderMassProperties, ExternalForce, GenericJoint,
    GenericJointBuilder, ImpulseJoint, JointAxesMask, JointAxis, MassProperties,
    ReadMassProperties, RigidBody, Sleeping, TypedJoint, Velocity,
};

use super::components::*;
use super::drive::{TyreGripState, VehicleDrive, WheelDrive};
use super::systems::MrdForceShare;
use crate::damper::AnyDamper;
use crate::urdf::{HonkerUrdf, UrdfError};

/// The rotation from a URDF's z-up frame to bevy's y-up world.
pub const URDF_TO_BEVY: Quat = Quat::from_xyzw(-0.707_106_77, 0.0, 0.0, 0.707_106_77);

/// A URDF vehicle with the `honker:` extension, and how to spawn it.
#[derive(Clone, Debug)]
pub struct UrdfVehicle {
    /// The checked URDF.
    pub urdf: HonkerUrdf,
    /// Controller name (see [`crate::control::CONTROLLER_NAMES`]).
    pub controller: String,
    /// Damper laws FL FR RL RR; `None`: the URDF's damper files.
    pub dampers: Option<[AnyDamper; 4]>,
    /// Coil field lag time constant, s (0: none).
    pub lag_tau_s: f32,
    /// Initial velocity of every body, m/s, in the world (the wheels roll at it).
    pub velocity: Vec3,
    /// Whether the tyres grip the ground (the URDF's grip and drive; else vertical load only).
    pub grip: bool,
}

impl UrdfVehicle {
    /// A checked URDF, with the `wheel-load` controller.
    pub fn new(urdf: HonkerUrdf) -> Self {
        Self {
            urdf,
            controller: "wheel-load".into(),
            dampers: None,
            lag_tau_s: 0.0075,
            velocity: Vec3::ZERO,
            grip: true,
        }
    }

    /// The shipped Honker 2000 (`assets/honker.urdf`).
    pub fn honker() -> Self {
        Self::new(HonkerUrdf::shipped())
    }

    /// A URDF file (its damper files must load); errors name the file and element.
    pub fn load(path: &Path) -> Result<Self, UrdfError> {
        Ok(Self::new(HonkerUrdf::load(path)?))
    }

    /// With this controller.
    pub fn with_controller(mut self, name: impl Into<String>) -> Self {
        self.controller = name.into();
        self
    }

    /// With these damper laws (FL FR RL RR) instead of the URDF's files.
    pub fn with_dampers(mut self, laws: [AnyDamper; 4]) -> Self {
        self.dampers = Some(laws);
        self
    }

    /// With this coil lag time constant, s.
    pub fn with_lag_tau_s(mut self, tau_s: f32) -> Self {
        self.lag_tau_s = tau_s;
        self
    }

    /// With every body moving at this world velocity, m/s.
    pub fn with_velocity(mut self, v: Vec3) -> Self {
        self.velocity = v;
        self
    }

    /// With tyres that grip and drive (the default), or that carry the vertical load only
    /// (`false`: the 7-DOF model's tyres, which neither drive nor steer).
    pub fn with_grip(mut self, grip: bool) -> Self {
        self.grip = grip;
        self
    }

    /// Height of the root link's origin above flat ground with the tyres at their static sag, m:
    /// the pose's height for a spawn at static equilibrium.
    pub fn static_ride_height_m(&self) -> f32 {
        let u = &self.urdf;
        let sag = u.params.static_tyre_sag_m();
        let poses = link_poses(&u.robot);
        let mut h = 0.0;
        for i in 0..4 {
            let wheel = joint_child(&u.robot, &u.tyre_joint[i]);
            let z = poses.get(wheel).map(|p| p.0.z).unwrap_or(0.0);
            h += (u.wheel_radius_m[i] - sag[i]) as f32 - z;
        }
        h / 4.0
    }
}

/// What a spawn created.
#[derive(Clone, Debug)]
pub struct SpawnedVehicle {
    /// The vehicle entity ([`MrdVehicle`], [`VehicleModel`]).
    pub vehicle: Entity,
    /// The corner entities, FL FR RL RR.
    pub corners: [Entity; 4],
    /// Each rigid body by its URDF link name.
    pub links: BTreeMap<String, Entity>,
}

/// Spawning URDF vehicles, on `Commands` (in a system) and on `World` (in a test or a tool).
pub trait SpawnUrdfVehicle {
    /// Spawn `v` at `pose` (the URDF root's origin and orientation in the world, applied after
    /// [`URDF_TO_BEVY`]).
    fn spawn_urdf_vehicle(
        &mut self,
        v: &UrdfVehicle,
        pose: Transform,
    ) -> Result<SpawnedVehicle, UrdfError>;
}

impl SpawnUrdfVehicle for Commands<'_, '_> {
    fn spawn_urdf_vehicle(
        &mut self,
        v: &UrdfVehicle,
        pose: Transform,
    ) -> Result<SpawnedVehicle, UrdfError> {
        let plan = plan(v)?;
        Ok(spawn_plan(self, v, &plan, pose))
    }
}

impl SpawnUrdfVehicle for World {
    fn spawn_urdf_vehicle(
        &mut self,
        v: &UrdfVehicle,
        pose: Transform,
    ) -> Result<SpawnedVehicle, UrdfError> {
        let out = self.commands().spawn_urdf_vehicle(v, pose)?;
        self.flush();
        Ok(out)
    }
}

/// A pose: translation (m) and rotation.
type Pose = (Vec3, Quat);

fn compose(a: Pose, b: Pose) -> Pose {
    (a.0 + a.1 * b.0, a.1 * b.1)
}

fn inverse(a: Pose) -> Pose {
    let r = a.1.inverse();
    (-(r * a.0), r)
}

fn origin_pose(o: &urdf_rs::Pose) -> Pose {
    let [x, y, z] = o.xyz.0;
    let [r, p, yaw] = o.rpy.0;
    (
        Vec3::new(x as f32, y as f32, z as f32),
        Quat::from_euler(EulerRot::ZYX, yaw as f32, p as f32, r as f32),
    )
}

fn joint_child<'a>(robot: &'a urdf_rs::Robot, joint: &str) -> &'a str {
    robot.joints.iter().find(|j| j.name == joint).map(|j| j.child.link.as_str()).unwrap_or("")
}

/// Every link's pose in the root link's frame at zero joint positions.
fn link_poses(robot: &urdf_rs::Robot) -> BTreeMap<&str, Pose> {
    let mut poses = BTreeMap::new();
    let root = robot.links.iter().find(|l| !robot.joints.iter().any(|j| j.child.link == l.name));
    let Some(root) = root else {
        return poses;
    };
    poses.insert(root.name.as_str(), (Vec3::ZERO, Quat::IDENTITY));
    // Joints in any order: repeat until no new link is placed (a tree has at most `links` levels).
    for _ in 0..robot.links.len() {
        let mut placed = false;
        for j in &robot.joints {
            if poses.contains_key(j.child.link.as_str()) {
                continue;
            }
            if let Some(&p) = poses.get(j.parent.link.as_str()) {
                poses.insert(j.child.link.as_str(), compose(p, origin_pose(&j.origin)));
                placed = true;
            }
        }
        if !placed {
            break;
        }
    }
    poses
}

struct BodyPlan {
    link: String,
    pose: Pose,
    mass: MassProperties,
    colliders: Vec<(Collider, Pose)>,
}

struct JointPlan {
    parent: usize,
    child: usize,
    joint: GenericJoint,
}

struct Plan {
    bodies: Vec<BodyPlan>,
    joints: Vec<JointPlan>,
}

fn is_massive(l: &urdf_rs::Link) -> bool {
    l.inertial.mass.value > 0.0
}

fn shape(g: &urdf_rs::Geometry) -> Option<Collider> {
    match g {
        urdf_rs::Geometry::Box { size } => Some(Collider::cuboid(
            0.5 * size.0[0] as f32,
            0.5 * size.0[1] as f32,
            0.5 * size.0[2] as f32,
        )),
        // parry's cylinders are along y, URDF's along z.
        urdf_rs::Geometry::Cylinder { radius, length } => Some(Collider::compound(vec![(
            Vec3::ZERO,
            Quat::from_rotation_x(FRAC_PI_2),
            Collider::cylinder(0.5 * *length as f32, *radius as f32),
        )])),
        urdf_rs::Geometry::Sphere { radius } => Some(Collider::ball(*radius as f32)),
        _ => None,
    }
}

/// A joint axis left free, with its limits (m or rad) if it has any.
type FreeAxis = (JointAxis, Option<[f32; 2]>);

/// The free axes a URDF joint leaves, and their limits.
fn free_axes(file: &str, j: &urdf_rs::Joint) -> Result<Vec<FreeAxis>, UrdfError> {
    use urdf_rs::JointType;
    let err = |m: String| UrdfError {
        file: file.into(),
        element: format!("<joint name=\"{}\">", j.name),
        message: m,
    };
    let a = j.axis.xyz.0;
    let k = a
        .iter()
        .position(|c| c.abs() > 0.5)
        .filter(|&k| (0..3).all(|m| m == k || a[m].abs() < 1e-9))
        .ok_or_else(|| err(format!("axis {a:?} is not along x, y or z of the joint frame")))?;
    let sign = a[k].signum() as f32;
    let lim = |lo: f64, hi: f64| {
        let (lo, hi) = (lo as f32 * sign, hi as f32 * sign);
        Some([lo.min(hi), lo.max(hi)])
    };
    let lin = [JointAxis::LinX, JointAxis::LinY, JointAxis::LinZ][k];
    let ang = [JointAxis::AngX, JointAxis::AngY, JointAxis::AngZ][k];
    Ok(match j.joint_type {
        JointType::Fixed => vec![],
        JointType::Prismatic => vec![(lin, lim(j.limit.lower, j.limit.upper))],
        JointType::Revolute => vec![(ang, lim(j.limit.lower, j.limit.upper))],
        JointType::Continuous => vec![(ang, None)],
        ref other => {
            return Err(err(format!(
                "type {other:?} is not spawned (fixed, prismatic, revolute, continuous are)"
            )))
        }
    })
}

fn mask(axis: JointAxis) -> JointAxesMask {
    match axis {
        JointAxis::LinX => JointAxesMask::LIN_X,
        JointAxis::LinY => JointAxesMask::LIN_Y,
        JointAxis::LinZ => JointAxesMask::LIN_Z,
        JointAxis::AngX => JointAxesMask::ANG_X,
        JointAxis::AngY => JointAxesMask::ANG_Y,
        JointAxis::AngZ => JointAxesMask::ANG_Z,
    }
}

/// The rigid bodies and joints of a URDF.
fn plan(v: &UrdfVehicle) -> Result<Plan, UrdfError> {
    let robot = &v.urdf.robot;
    let file = v.urdf.file.as_str();
    let poses = link_poses(robot);
    let tyre_links: Vec<&str> = v.urdf.tyre_joint.iter().map(|j| joint_child(robot, j)).collect();
    let mut bodies = Vec::new();
    let mut index = BTreeMap::new();
    for l in robot.links.iter().filter(|l| is_massive(l)) {
        let pose = *poses.get(l.name.as_str()).ok_or_else(|| {
            urdf_err(file, format!("<link name=\"{}\">", l.name), "not connected to the root link")
        })?;
        index.insert(l.name.as_str(), bodies.len());
        bodies.push(body_plan(file, l, pose, tyre_links.contains(&l.name.as_str()))?);
    }
    let mut joints = Vec::new();
    for j0 in &robot.joints {
        if let Some(j) = joint_plan(file, robot, j0, &index)? {
            joints.push(j);
        }
    }
    Ok(Plan { bodies, joints })
}

fn urdf_err(file: &str, element: String, message: impl Into<String>) -> UrdfError {
    UrdfError { file: file.into(), element, message: message.into() }
}

/// A massive link as a rigid body: its inertial (in its principal frame) and, unless it is a
/// tyre's wheel (the tyre is a ray cast), its collision shapes.
fn body_plan(
    file: &str,
    l: &urdf_rs::Link,
    pose: Pose,
    is_wheel: bool,
) -> Result<BodyPlan, UrdfError> {
    let i = &l.inertial;
    let (com, rot) = origin_pose(&i.origin);
    let m = &i.inertia;
    if [m.ixy, m.ixz, m.iyz].iter().any(|x| x.abs() > 1e-9) {
        return Err(urdf_err(
            file,
            format!("<link name=\"{}\"> <inertia>", l.name),
            "give the inertia in its principal frame (ixy = ixz = iyz = 0; turn the \
             inertial's origin instead)",
        ));
    }
    let mass = MassProperties {
        local_center_of_mass: com,
        mass: i.mass.value as f32,
        principal_inertia_local_frame: rot,
        principal_inertia: Vec3::new(m.ixx as f32, m.iyy as f32, m.izz as f32),
    };
    let colliders = if is_wheel {
        vec![]
    } else {
        l.collision
            .iter()
            .filter_map(|c| shape(&c.geometry).map(|s| (s, origin_pose(&c.origin))))
            .collect()
    };
    Ok(BodyPlan { link: l.name.clone(), pose, mass, colliders })
}

/// The joint from the massive link `j0` leaves to the next massive link, through massless
/// carriers (each with a zero origin): one generic joint free in every axis of the chain, with
/// its limits. `None` when `j0` does not start at a massive link or ends at a massless leaf.
fn joint_plan(
    file: &str,
    robot: &urdf_rs::Robot,
    j0: &urdf_rs::Joint,
    index: &BTreeMap<&str, usize>,
) -> Result<Option<JointPlan>, UrdfError> {
    let Some(&parent) = index.get(j0.parent.link.as_str()) else {
        return Ok(None);
    };
    let mut chain = vec![j0];
    let mut link = j0.child.link.as_str();
    while !index.contains_key(link) {
        let next: Vec<&urdf_rs::Joint> =
            robot.joints.iter().filter(|j| j.parent.link == link).collect();
        match next.as_slice() {
            [] => break, // a massless leaf frame: nothing to simulate
            [j] => {
                let (t, r) = origin_pose(&j.origin);
                if t.length() > 1e-6 || r.angle_between(Quat::IDENTITY) > 1e-6 {
                    return Err(urdf_err(
                        file,
                        format!("<joint name=\"{}\">", j.name),
                        format!(
                            "follows the link `{link}`, which has no inertial: give it a zero \
                             origin (it is combined with `{}` into one joint) or give \
                             `{link}` an inertial",
                            chain[0].name
                        ),
                    ));
                }
                chain.push(j);
                link = j.child.link.as_str();
            }
            _ => {
                return Err(urdf_err(
                    file,
                    format!("<link name=\"{link}\">"),
                    "has no inertial and several child joints: give it an inertial",
                ))
            }
        }
    }
    let Some(&child) = index.get(link) else {
        return Ok(None);
    };
    let mut locked = JointAxesMask::LOCKED_FIXED_AXES;
    let mut limits = Vec::new();
    for j in &chain {
        for (axis, lim) in free_axes(file, j)? {
            locked &= !mask(axis);
            if let Some(l) = lim {
                limits.push((axis, l));
            }
        }
    }
    let (t, r) = origin_pose(&j0.origin);
    let mut b = GenericJointBuilder::new(locked)
        .local_anchor1(t)
        .local_basis1(r)
        .local_anchor2(Vec3::ZERO)
        .local_basis2(Quat::IDENTITY);
    for (axis, l) in limits {
        b = b.limits(axis, l);
    }
    Ok(Some(JointPlan { parent, child, joint: b.build() }))
}

/// The plan's bodies, colliders and joints as entities at `world`; the entities in plan order
/// and by link name.
fn spawn_bodies(
    commands: &mut Commands,
    v: &UrdfVehicle,
    plan: &Plan,
    world: Pose,
) -> (Vec<Entity>, BTreeMap<String, Entity>) {
    let mut entities = Vec::with_capacity(plan.bodies.len());
    let mut links = BTreeMap::new();
    let up = world.1 * Vec3::Z;
    for b in &plan.bodies {
        let (t, r) = compose(world, b.pose);
        // Wheels that grip start rolling at the vehicle's speed.
        let spin =
            match v.urdf.tyre_joint.iter().position(|j| joint_child(&v.urdf.robot, j) == b.link) {
                Some(i) if v.grip => up.cross(v.velocity) / v.urdf.wheel_radius_m[i] as f32,
                _ => Vec3::ZERO,
            };
        let e = commands
            .spawn((
                Name::new(b.link.clone()),
                RigidBody::Dynamic,
                Transform::from_translation(t).with_rotation(r),
                AdditionalMassProperties::MassProperties(b.mass),
                Velocity { linear: v.velocity, angular: spin },
                ReadMassProperties::default(),
                ExternalForce::default(),
                MrdForceShare::default(),
                Sleeping::disabled(),
            ))
            .id();
        for (shape, (ct, cr)) in &b.colliders {
            commands.spawn((
                shape.clone(),
                ColliderMassProperties::Density(0.0),
                Transform::from_translation(*ct).with_rotation(*cr),
                ChildOf(e),
            ));
        }
        links.insert(b.link.clone(), e);
        entities.push(e);
    }
    for j in &plan.joints {
        commands
            .entity(entities[j.child])
            .insert(ImpulseJoint::new(entities[j.parent], TypedJoint::GenericJoint(j.joint)));
    }
    (entities, links)
}

/// A joint's parent (or child) massive link and its pose in the URDF frame, walking through
/// massless carriers.
fn massive_link(plan: &Plan, robot: &urdf_rs::Robot, joint: &str, parent: bool) -> (String, Pose) {
    let pose_of = |link: &str| plan.bodies.iter().find(|b| b.link == link).map(|b| b.pose);
    let mut link = robot
        .joints
        .iter()
        .find(|j| j.name == joint)
        .map(|j| if parent { j.parent.link.clone() } else { j.child.link.clone() })
        .unwrap_or_default();
    for _ in 0..robot.joints.len() {
        if pose_of(&link).is_some() {
            break;
        }
        let next = robot.joints.iter().find(|j| {
            if parent {
                j.child.link == link
            } else {
                j.parent.link == link
            }
        });
        match next {
            Some(j) if parent => link = j.parent.link.clone(),
            Some(j) => link = j.child.link.clone(),
            None => break,
        }
    }
    let pose = pose_of(&link).unwrap_or((Vec3::ZERO, Quat::IDENTITY));
    (link, pose)
}

fn spawn_plan(
    commands: &mut Commands,
    v: &UrdfVehicle,
    plan: &Plan,
    pose: Transform,
) -> SpawnedVehicle {
    let u = &v.urdf;
    let p = u.params;
    let (_, links) =
        spawn_bodies(commands, v, plan, (pose.translation, pose.rotation * URDF_TO_BEVY));
    let mut corners = [Entity::PLACEHOLDER; 4];
    for (i, corner) in corners.iter_mut().enumerate() {
        *corner = commands.spawn(corner_bundle(v, plan, &links, i)).id();
    }
    let up = (pose.rotation * URDF_TO_BEVY) * Vec3::Z;
    let vehicle = commands
        .spawn((
            Name::new(u.robot.name.clone()),
            MrdVehicle { corners, q_st_n: p.q_st_n() as f32, controller: v.controller.clone(), up },
            VehicleModel(p),
        ))
        .id();
    if v.grip {
        commands.entity(vehicle).insert(VehicleDrive {
            train: u.drive,
            wheelbase_m: p.wheelbase_m() as f32,
            track_m: 2.0 * p.half_track_m as f32,
        });
        for c in corners {
            commands.entity(c).insert((WheelDrive::default(), TyreGripState::default()));
        }
    }
    SpawnedVehicle { vehicle, corners, links }
}

/// Corner `i` of the extension: the suspension corner, its leaf spring preloaded for the URDF's
/// ride height, its MR damper and its tyre.
fn corner_bundle(
    v: &UrdfVehicle,
    plan: &Plan,
    links: &BTreeMap<String, Entity>,
    i: usize,
) -> impl Bundle {
    let u = &v.urdf;
    let p = u.params;
    let (sprung, sp) = massive_link(plan, &u.robot, &u.suspension_joint[i], true);
    let (unsprung, up) = massive_link(plan, &u.robot, &u.suspension_joint[i], false);
    let (wheel, _) = massive_link(plan, &u.robot, &u.tyre_joint[i], false);
    let (axle, _) = massive_link(plan, &u.robot, &u.tyre_joint[i], true);
    let spin_axis = u
        .robot
        .joints
        .iter()
        .find(|j| j.name == u.tyre_joint[i])
        .map(|j| Vec3::new(j.axis.xyz.0[0] as f32, j.axis.xyz.0[1] as f32, j.axis.xyz.0[2] as f32))
        .unwrap_or(Vec3::Y);
    // The spring seats: on the axle at y = seat_y; on the body above it at the body's
    // centre-of-mass height (the 7-DOF model's attachment).
    let unsprung_seat = Vec3::new(0.0, u.seat_y_m[i] as f32, 0.0);
    let seat_world = compose(up, (unsprung_seat, Quat::IDENTITY)).0;
    let mut sprung_seat = compose(inverse(sp), (seat_world, Quat::IDENTITY)).0;
    let body_com = plan
        .bodies
        .iter()
        .find(|b| b.link == sprung)
        .map(|b| b.mass.local_center_of_mass)
        .unwrap_or(Vec3::ZERO);
    sprung_seat.z = body_com.z;
    let gap = (compose(sp, (sprung_seat, Quat::IDENTITY)).0 - seat_world).z;
    let axle_mass = [p.front_axle_mass_kg, p.rear_axle_mass_kg];
    (
        Name::new(format!("corner {}", crate::control::CORNER_NAMES[i])),
        SuspensionCorner {
            sprung: links[&sprung],
            unsprung: links[&unsprung],
            sprung_seat,
            unsprung_seat,
            spring_rate_npm: p.spring_rate_npm[i] as f32,
            unsprung_mass_kg: 0.5 * axle_mass[i / 2] as f32,
            static_load_n: p.static_tyre_load_n()[i] as f32,
        },
        SuspensionSpring {
            rate_npm: p.spring_rate_npm[i] as f32,
            preload_n: p.static_spring_load_n()[i] as f32,
            static_gap_m: Some(gap),
            friction_n: u.leaf_friction[i].map_or(0.0, |f| f.0 as f32),
            friction_decay_m: u.leaf_friction[i].map_or(0.0, |f| f.1 as f32),
        },
        MrDamper {
            sprung_mount: vec3(u.body_mount_m[i]),
            unsprung_mount: vec3(u.axle_mount_m[i]),
            damper: u.damper_spec(i),
            lag_tau_s: v.lag_tau_s,
            law: v.dampers.as_ref().map(|d| d[i].clone()),
        },
        Tyre {
            wheel: links[&wheel],
            centre: Vec3::ZERO,
            radius_m: u.wheel_radius_m[i] as f32,
            rate_npm: p.tyre_rate_npm[i] as f32,
            damping_nspm: p.tyre_damping_nspm[i] as f32,
            grip: v.grip.then_some(u.grip[i]),
            axle: links[&axle],
            spin_axis,
        },
    )
}

fn vec3(a: [f64; 3]) -> Vec3 {
    Vec3::new(a[0] as f32, a[1] as f32, a[2] as f32)
}
