//! The plugin's systems, in [`super::MrdSet`] order: sense (bodies, springs, tyres), control (the
//! shared [`Suspension`] step), apply (the forces into `ExternalForce`).

use std::collections::{BTreeMap, BTreeSet};

use bevy::ecs::system::SystemChangeTick;
use bevy::prelude::*;
use bevy_rapier3d::prelude::{
    ExternalForce, QueryFilter, ReadMassProperties, ReadRapierContext, TimestepMode, Velocity,
};

use super::components::*;
use super::drive::{self, GroundFriction, TyreGripState, WheelDrive};
use super::MrdSettings;
use crate::control::{try_controller_by_name, ControllerConfig, CornerSensors, Sensors, CORNERS};
use crate::damper::{AnyDamper, DamperFile};
use crate::metrics::wheel_load_variation;
use crate::rigid::{
    closing_rate_mps, ground_under, BodyKin, GroundCast, GroundHit, TyreSpring, Wrench,
};
use crate::suspension::{corner_laws, Suspension};

/// The bodies' kinematics query: a top-level rigid body's `Transform` is its pose as bevy_rapier's
/// writeback left it (its `GlobalTransform` is only propagated at the next sync), a child's is
/// its `GlobalTransform`.
pub(crate) type BodyQuery<'w, 's> = Query<
    'w,
    's,
    (
        &'static Transform,
        &'static GlobalTransform,
        Option<&'static ChildOf>,
        &'static Velocity,
        Option<&'static ReadMassProperties>,
    ),
>;

pub(crate) fn kin(bodies: &BodyQuery, e: Entity) -> Option<BodyKin> {
    let (t, gt, parent, v, mass) = bodies.get(e).ok()?;
    let (translation, rotation) = match parent {
        None => (t.translation, t.rotation),
        Some(_) => {
            let (_, r, tr) = gt.to_scale_rotation_translation();
            (tr, r)
        }
    };
    let local_com = mass.map(|m| m.get().local_center_of_mass).unwrap_or(Vec3::ZERO);
    Some(BodyKin {
        translation,
        rotation,
        com: translation + rotation * local_com,
        linear: v.linear,
        angular: v.angular,
    })
}

/// Load an [`MrDamper`]'s law when the component is added (not inside the fixed-step systems).
pub fn load_damper(
    add: On<Add, MrDamper>,
    settings: Res<MrdSettings>,
    mut dampers: Query<&mut MrDamper>,
) {
    let Ok(mut damper) = dampers.get_mut(add.entity) else {
        return;
    };
    if damper.law.is_some() {
        return;
    }
    let spec = if damper.damper.is_empty() {
        settings.default_damper.clone()
    } else {
        damper.damper.clone()
    };
    damper.law = Some(match DamperFile::named_or_file(&spec) {
        Ok(f) => f.law,
        Err(e) => {
            log::error!("mrd: MrDamper {:?}: {e}; the stock damper is used", add.entity);
            AnyDamper::stock()
        }
    });
}

/// Warn once when bevy_rapier's step and the plugin's tick differ (the damper force would be held
/// over several physics steps, or physics would step less often than the controller).
pub fn check_timestep(time: Res<Time>, mode: Option<Res<TimestepMode>>, mut done: Local<bool>) {
    if *done {
        return;
    }
    let tick = time.delta_secs();
    if tick <= 0.0 {
        return;
    }
    *done = true;
    if let Some(TimestepMode::Fixed { dt, substeps }) = mode.as_deref().copied() {
        if (dt - tick).abs() > 1e-6 * tick || substeps != 1 {
            log::warn!(
                "mrd: the plugin ticks every {tick} s but bevy_rapier steps {dt} s in {substeps} \
                 substep(s); set `Time<Fixed>` and `TimestepMode::Fixed {{ dt, substeps: 1 }}` to \
                 the same step for a damper force per physics step"
            );
        }
    }
}

/// [`super::MrdSet::Sense`]: every corner's sensors from its bodies, its spring's force and its
/// tyre's load.
#[allow(clippy::type_complexity, clippy::too_many_arguments)]
pub fn sense(
    time: Res<Time>,
    vehicles: Query<&MrdVehicle>,
    mut corners: Query<(
        &SuspensionCorner,
        &MrDamper,
        &mut CornerState,
        Option<&SuspensionSpring>,
        Option<&Tyre>,
        Option<&mut TyreLoad>,
        Option<&WheelDrive>,
        Option<&mut TyreGripState>,
    )>,
    bodies: BodyQuery,
    parents: Query<&ChildOf>,
    masses: Query<&ReadMassProperties>,
    frictions: Query<&GroundFriction>,
    rapier: ReadRapierContext,
) {
    let dt = time.delta_secs();
    let context = rapier.single().ok();
    for v in &vehicles {
        let up = v.up.normalize_or(Vec3::Y);
        let own: BTreeSet<Entity> = v
            .corners
            .iter()
            .filter_map(|c| corners.get(*c).ok())
            .flat_map(|(c, _, _, _, t, ..)| [Some(c.sprung), Some(c.unsprung), t.map(|t| t.wheel)])
            .flatten()
            .collect();
        for &c in &v.corners {
            let Ok((corner, damper, mut st, spring, tyre, load, ask, grip)) = corners.get_mut(c)
            else {
                continue;
            };
            let (Some(ks), Some(ku)) = (kin(&bodies, corner.sprung), kin(&bodies, corner.unsprung))
            else {
                st.sensors = CornerSensors { damper_velocity_mps: f64::NAN, ..Default::default() };
                continue;
            };
            let ps = ks.point(corner.sprung_seat);
            let pu = ku.point(corner.unsprung_seat);
            let gap = (ps - pu).dot(up);
            let rest =
                *st.rest_gap.get_or_insert(spring.and_then(|s| s.static_gap_m).unwrap_or(gap));
            let ms = ks.point(damper.sprung_mount);
            let mu = ku.point(damper.unsprung_mount);
            let v_damper = (ks.velocity_at(ms) - ku.velocity_at(mu)).dot(up);
            let v_body = ks.velocity_at(ps).dot(up);
            let v_axle = ku.velocity_at(pu).dot(up);
            let accel = match st.prev_seat_v {
                Some(p) if dt > 0.0 => (v_axle - p) / dt,
                _ => 0.0,
            };
            st.prev_seat_v = Some(v_axle);
            let u = gap - rest;
            st.sensors = CornerSensors {
                damper_velocity_mps: v_damper as f64,
                spring_deflection_m: u as f64,
                spring_force_n: (corner.spring_rate_npm * u) as f64,
                seat_accel_mps2: accel as f64,
                body_velocity_mps: v_body as f64,
                axle_velocity_mps: v_axle as f64,
            };
            st.spring_n = spring.map(|s| s.rate_npm * u - s.preload_n).unwrap_or(0.0);
            st.tyre = None;
            st.traction = None;
            if let (Some(tyre), Some(ctx)) = (tyre, context.as_ref()) {
                let Some(kw) = kin(&bodies, tyre.wheel) else {
                    continue;
                };
                let exclude = |e: Entity| {
                    own.contains(&e) || parents.get(e).is_ok_and(|p| own.contains(&p.parent()))
                };
                let contact = tyre_contact(ctx, &bodies, &parents, tyre, &kw, up, &exclude);
                st.tyre = Some((contact.load, contact.point));
                if let Some(mut l) = load {
                    l.0 = contact.load;
                }
                if let (Some(_), Some(mut grip)) = (tyre.grip, grip) {
                    let mu = contact
                        .hit
                        .and_then(|h| {
                            frictions.get(h).ok().or_else(|| {
                                parents.get(h).ok().and_then(|p| frictions.get(p.parent()).ok())
                            })
                        })
                        .map_or(f32::NAN, |f| f.0);
                    let ground = (contact.load, contact.normal, contact.v_ground, contact.dist, mu);
                    st.traction = Some(drive::traction(
                        tyre,
                        &kw,
                        kin(&bodies, tyre.axle).as_ref(),
                        masses.get(tyre.wheel).ok(),
                        ask.copied().unwrap_or_default(),
                        &mut grip,
                        ground,
                        dt,
                    ));
                }
            }
        }
    }
}

/// The world's colliders as the tyres see them: bevy_rapier's casts, the vehicle's own left out.
struct World<'a, F: Fn(Entity) -> bool> {
    ctx: &'a bevy_rapier3d::plugin::context::systemparams::RapierContext<'a>,
    keep: F,
}

impl<F: Fn(Entity) -> bool> GroundCast for World<'_, F> {
    type Hit = Entity;
    fn ray(&self, origin: Vec3, dir: Vec3, max_toi: f32) -> Option<GroundHit<Entity>> {
        let filter = QueryFilter::default().predicate(&self.keep);
        let (hit, x) = self.ctx.cast_ray_and_get_normal(origin, dir, max_toi, true, filter)?;
        Some((hit, x.time_of_impact, x.normal))
    }
    fn ball(
        &self,
        origin: Vec3,
        dir: Vec3,
        radius_m: f32,
        reach: f32,
    ) -> Option<GroundHit<Entity>> {
        let filter = QueryFilter::default().predicate(&self.keep);
        let ball = bevy_rapier3d::rapier::parry::shape::Ball::new(radius_m);
        let options = bevy_rapier3d::prelude::ShapeCastOptions {
            compute_impact_geometry_on_penetration: true,
            ..bevy_rapier3d::prelude::ShapeCastOptions::with_max_time_of_impact(reach)
        };
        let (hit, x) = self.ctx.cast_shape(origin, Quat::IDENTITY, dir, &ball, options, filter)?;
        Some((hit, x.time_of_impact, x.details?.normal1))
    }
}

/// Where a tyre meets the ground.
struct Contact {
    /// Radial force, N.
    load: f32,
    /// Contact point, m (the wheel centre when off the ground).
    point: Vec3,
    /// The ground's unit normal.
    normal: Vec3,
    /// The ground's velocity at the contact, m/s.
    v_ground: Vec3,
    /// The ground's distance below the wheel centre, m.
    dist: f32,
    /// The collider hit.
    hit: Option<Entity>,
}

/// One tyre's contact, the ground found by [`ground_under`] among the world's colliders.
fn tyre_contact(
    ctx: &bevy_rapier3d::plugin::context::systemparams::RapierContext,
    bodies: &BodyQuery,
    parents: &Query<&ChildOf>,
    tyre: &Tyre,
    wheel: &BodyKin,
    up: Vec3,
    exclude: &impl Fn(Entity) -> bool,
) -> Contact {
    let (centre, v_centre) = wheel.point_and_velocity(tyre.centre);
    // (the predicate keeps the colliders it returns true for)
    let world = World { ctx, keep: |e: Entity| !exclude(e) };
    let Some((hit, dist, n)) = ground_under(&world, centre, up, tyre.radius_m + 1.0) else {
        let (normal, v_ground, dist, hit) = (up, Vec3::ZERO, f32::INFINITY, None);
        return Contact { load: 0.0, point: centre, normal, v_ground, dist, hit };
    };
    let point = centre - up * dist;
    // The ground's velocity at the contact: the hit body's, if it moves.
    let body = parents.get(hit).map(|p| p.parent()).unwrap_or(hit);
    let v_ground = kin(bodies, body)
        .or_else(|| kin(bodies, hit))
        .map(|k| k.velocity_at(point))
        .unwrap_or(Vec3::ZERO);
    let spring = TyreSpring {
        radius_m: tyre.radius_m,
        rate_npm: tyre.rate_npm,
        damping_nspm: tyre.damping_nspm,
    };
    let load = spring.load_n(dist, closing_rate_mps(v_centre, v_ground, n, up));
    Contact { load, point, normal: n, v_ground, dist, hit: Some(hit) }
}

/// The controller the plugin builds for a vehicle from its name and options.
fn build_controller(
    v: &MrdVehicle,
    options: Option<&ControllerOptions>,
    model: Option<&VehicleModel>,
    unsprung_kg: [f32; CORNERS],
    lag_tau_s: f64,
    dt: f64,
) -> Result<Box<dyn crate::control::Controller>, crate::Error> {
    let mut cfg = match options {
        Some(o) => o.0,
        None => {
            let mut c = ControllerConfig::default();
            c.wheel_load.front_axle_mass_kg = (unsprung_kg[0] + unsprung_kg[1]) as f64;
            c.wheel_load.rear_axle_mass_kg = (unsprung_kg[2] + unsprung_kg[3]) as f64;
            c
        }
    };
    if let Some(m) = model {
        cfg.lq.vehicle = m.0;
    }
    if dt > 0.0 {
        cfg.lq.dt_s = dt;
    }
    cfg.lq.lag_tau_s = lag_tau_s.max(0.0);
    try_controller_by_name(&v.controller, &cfg)
}

/// What the suspension step needs from a vehicle's corners: their sensors, damper laws and
/// unsprung masses (kg), and the coil lag (s); `None` while a corner entity is missing.
struct CornerInputs {
    sensors: Sensors,
    laws: [AnyDamper; CORNERS],
    unsprung: [f32; CORNERS],
    tau: f64,
    /// The leaf springs' interleaf friction, `[N, m]` per corner.
    friction: [Option<(f64, f64)>; CORNERS],
}

type CornerQuery<'w, 's> = Query<
    'w,
    's,
    (
        &'static SuspensionCorner,
        &'static MrDamper,
        &'static mut CornerState,
        Option<&'static TyreLoad>,
        Option<&'static SuspensionSpring>,
    ),
>;

fn corner_inputs(v: &MrdVehicle, dt: f64, corners: &CornerQuery) -> Option<CornerInputs> {
    let mut inputs = CornerInputs {
        sensors: Sensors {
            dt_s: dt,
            corners: [CornerSensors::default(); CORNERS],
            road_ahead_m: None,
        },
        laws: [0; CORNERS].map(|_| AnyDamper::stock()),
        unsprung: [0.0; CORNERS],
        tau: 0.0,
        friction: [None; CORNERS],
    };
    for (i, &c) in v.corners.iter().enumerate() {
        let (corner, damper, st, _, spring) = corners.get(c).ok()?;
        inputs.friction[i] = spring
            .filter(|s| s.friction_n > 0.0 && s.friction_decay_m > 0.0)
            .map(|s| (s.friction_n as f64, s.friction_decay_m as f64));
        inputs.sensors.corners[i] = st.sensors;
        inputs.unsprung[i] = corner.unsprung_mass_kg;
        if let Some(l) = &damper.law {
            inputs.laws[i] = l.clone();
        }
        if i == 0 {
            inputs.tau = damper.lag_tau_s as f64;
        }
    }
    Some(inputs)
}

/// The vehicle's suspension step, built on its first tick: the wheel-load estimator from the
/// controller options (or the corners' unsprung masses), the coil lag, the sensor noise.
fn new_suspension(
    options: Option<&ControllerOptions>,
    noise: Option<&VehicleSensorNoise>,
    unsprung: [f32; CORNERS],
    laws: &[AnyDamper; CORNERS],
    tau: f64,
    ctrl: &dyn crate::control::Controller,
) -> Suspension {
    let wl = match options {
        Some(o) => o.0.wheel_load,
        None => {
            let mut w = ControllerConfig::default().wheel_load;
            w.front_axle_mass_kg = (unsprung[0] + unsprung[1]) as f64;
            w.rear_axle_mass_kg = (unsprung[2] + unsprung[3]) as f64;
            w
        }
    };
    let [f, _, r, _] = laws;
    let mut s = Suspension::new(corner_laws(f, r, ctrl), tau, tau > 0.0, wl);
    if let Some(n) = noise {
        s = s.with_noise(n.0);
    }
    s
}

/// The step's forces and currents to the corners, and the telemetry: per-corner values, W from
/// the tyre loads (NaN while a corner has none) and W_hat from the estimate.
fn write_outputs(
    v: &MrdVehicle,
    out: &crate::suspension::StepOutput,
    sensors: &Sensors,
    corners: &mut CornerQuery,
    tele: &mut VehicleTelemetry,
) {
    let mut all_loads = true;
    for (i, &c) in v.corners.iter().enumerate() {
        let Ok((corner, _, mut st, load, _)) = corners.get_mut(c) else {
            continue;
        };
        st.force_n = out.force_n[i] as f32;
        st.friction_n = out.friction_n[i] as f32;
        st.current_a = out.current_a[i] as f32;
        tele.fault[i] = out.fault[i];
        if out.fault[i] {
            tele.faults[i] += 1;
        }
        match load {
            Some(l) => {
                tele.dn_n[i] = l.0 as f64 - corner.static_load_n as f64;
                tele.airborne[i] = l.0 <= 0.0;
            }
            None => {
                tele.dn_n[i] = f64::NAN;
                all_loads = false;
            }
        }
        tele.dn_hat_n[i] = out.dn_hat_n[i];
        tele.damper_failure[i] = out.damper_failure[i];
        tele.damper_velocity_mps[i] = sensors.corners[i].damper_velocity_mps;
        tele.travel_m[i] = sensors.corners[i].spring_deflection_m;
        tele.currents_a[i] = out.current_a[i];
        tele.forces_n[i] = out.force_n[i];
    }
    let q = v.q_st_n as f64;
    tele.w_hat = wheel_load_variation(&out.dn_hat_n, q);
    tele.w = if all_loads { wheel_load_variation(&tele.dn_n, q) } else { f64::NAN };
}

/// [`super::MrdSet::Control`]: the shared suspension step per vehicle (controller, coil lag,
/// damper law, wheel-load estimate), and the telemetry.
#[allow(clippy::type_complexity)]
pub fn control(
    settings: Res<MrdSettings>,
    time: Res<Time>,
    mut vehicles: Query<(
        Entity,
        &MrdVehicle,
        &mut VehicleRuntime,
        Option<&mut VehicleController>,
        &mut VehicleTelemetry,
        Option<&VehicleModel>,
        Option<&ControllerOptions>,
        Option<&VehicleSensorNoise>,
        Has<DamperMonitoring>,
    )>,
    mut corners: CornerQuery,
    mut messages: MessageWriter<super::TelemetryMessage>,
) {
    let dt = time.delta_secs_f64();
    for (entity, v, mut rt, mut user_ctrl, mut tele, model, options, noise, monitored) in
        &mut vehicles
    {
        if rt.failed {
            continue;
        }
        let Some(CornerInputs { sensors, laws, unsprung, tau, friction }) =
            corner_inputs(v, dt, &corners)
        else {
            continue;
        };
        let rt = &mut *rt;
        if user_ctrl.is_none() && rt.controller.is_none() {
            match build_controller(v, options, model, unsprung, tau, dt) {
                Ok(c) => rt.controller = Some(c),
                Err(e) => {
                    log::error!("mrd: MrdVehicle {entity:?}: {e}; its dampers stay at rest");
                    rt.failed = true;
                    continue;
                }
            }
        }
        let ctrl: &mut dyn crate::control::Controller = match user_ctrl.as_deref_mut() {
            Some(c) => &mut *c.0,
            None => rt.controller.as_deref_mut().expect("built above"),
        };
        let suspension = rt.suspension.get_or_insert_with(|| {
            let s = new_suspension(options, noise, unsprung, &laws, tau, &*ctrl)
                .with_leaf_friction(friction);
            match (monitored, model) {
                (true, Some(m)) => s.with_monitor(&m.0, dt),
                (true, None) => {
                    log::warn!(
                        "mrd: MrdVehicle {entity:?}: DamperMonitoring needs a VehicleModel; \
                         no monitor"
                    );
                    s
                }
                _ => s,
            }
        });
        let t = tele.ticks as f64 * dt;
        let out = suspension.step(ctrl, t, &sensors);
        write_outputs(v, out, &sensors, &mut corners, &mut tele);
        tele.ticks += 1;
        if settings.telemetry {
            messages.write(super::TelemetryMessage { vehicle: entity, telemetry: tele.clone() });
        }
    }
}

/// What the plugin added to a body's `ExternalForce` at its last write, and when.
#[derive(Component, Default, Clone, Copy, Debug)]
pub struct MrdForceShare {
    force: Vec3,
    torque: Vec3,
    written: Option<bevy::ecs::change_detection::Tick>,
}

impl MrdForceShare {
    /// The force this plugin adds to the body, N.
    pub fn force(&self) -> Vec3 {
        self.force
    }
    /// The torque this plugin adds to the body, N m.
    pub fn torque(&self) -> Vec3 {
        self.torque
    }
}

/// [`super::MrdSet::Apply`]: add the damper, spring and tyre forces to the bodies'
/// `ExternalForce`.
#[allow(clippy::type_complexity)]
pub fn apply(
    mut commands: Commands,
    ticks: SystemChangeTick,
    vehicles: Query<&MrdVehicle>,
    corners: Query<(
        &SuspensionCorner,
        &MrDamper,
        &CornerState,
        Option<&SuspensionSpring>,
        Option<&Tyre>,
    )>,
    kinematics: BodyQuery,
    mut bodies: Query<(&mut ExternalForce, &mut MrdForceShare)>,
    mut shares: Local<BTreeMap<Entity, Wrench>>,
) {
    shares.clear();
    for v in &vehicles {
        let up = v.up.normalize_or(Vec3::Y);
        for &c in &v.corners {
            let Ok((corner, damper, st, spring, tyre)) = corners.get(c) else {
                continue;
            };
            let (Some(ks), Some(ku)) =
                (kin(&kinematics, corner.sprung), kin(&kinematics, corner.unsprung))
            else {
                continue;
            };
            // Tension pulls the sprung mount down and the unsprung mount up.
            let mut pair = |tension: f32, on_sprung: Vec3, on_unsprung: Vec3| {
                let f = up * tension;
                shares.entry(corner.sprung).or_default().add_at(-f, ks.point(on_sprung), ks.com);
                shares.entry(corner.unsprung).or_default().add_at(f, ku.point(on_unsprung), ku.com);
            };
            // The leaf spring's friction acts with the spring, at its seats (or with the damper
            // where the plugin applies no spring).
            if spring.is_some() {
                pair(st.force_n, damper.sprung_mount, damper.unsprung_mount);
                pair(st.spring_n + st.friction_n, corner.sprung_seat, corner.unsprung_seat);
            } else {
                pair(st.force_n + st.friction_n, damper.sprung_mount, damper.unsprung_mount);
            }
            if let (Some(tyre), Some((force, point))) = (tyre, st.tyre) {
                if let Some(kw) = kin(&kinematics, tyre.wheel) {
                    let wheel = shares.entry(tyre.wheel).or_default();
                    wheel.add_at(up * force, point, kw.com);
                    if let Some(t) = st.traction {
                        wheel.add_at(t.force, point, kw.com);
                        wheel.torque += t.wheel_torque;
                        shares.entry(tyre.axle).or_default().torque += t.axle_torque;
                    }
                }
            }
        }
    }
    for (entity, w) in shares.iter() {
        match bodies.get_mut(*entity) {
            Ok((mut ef, mut share)) => {
                let user_wrote = share.written != Some(ef.last_changed());
                let (bf, bt) = if user_wrote {
                    (ef.force, ef.torque)
                } else {
                    (ef.force - share.force, ef.torque - share.torque)
                };
                ef.force = bf + w.force;
                ef.torque = bt + w.torque;
                share.force = w.force;
                share.torque = w.torque;
                share.written = Some(ticks.this_run());
            }
            Err(_) => {
                // First tick for this body: insert the components; the force starts next tick.
                commands.entity(*entity).insert((MrdForceShare::default(),));
                commands.entity(*entity).entry::<ExternalForce>().or_default();
            }
        }
    }
}

/// Remove this plugin's force share from bodies whose dampers went away.
pub fn release_orphan_shares(
    ticks: SystemChangeTick,
    corners: Query<(&SuspensionCorner, Option<&Tyre>), With<MrDamper>>,
    mut bodies: Query<(Entity, &mut ExternalForce, &mut MrdForceShare)>,
) {
    let used: BTreeSet<Entity> = corners
        .iter()
        .flat_map(|(c, t)| [Some(c.sprung), Some(c.unsprung), t.map(|t| t.wheel)])
        .flatten()
        .collect();
    for (e, mut ef, mut share) in &mut bodies {
        if !used.contains(&e) && (share.force != Vec3::ZERO || share.torque != Vec3::ZERO) {
            if share.written == Some(ef.last_changed()) {
                ef.force -= share.force;
                ef.torque -= share.torque;
            }
            share.force = Vec3::ZERO;
            share.torque = Vec3::ZERO;
            share.written = Some(ticks.this_run());
        }
    }
}
