//! The rapier Honker against the 7-DOF reference model: static equilibrium, free-decay
//! frequencies, the paper case, convergence in dt, a long off-road run.

use std::path::Path;

mod common;

use honker::input::scenario::Scenario;
use honker::input::urdf::HonkerUrdf;
use honker::model::params::VehicleParams;
use honker::model::plant::{Plant, Road};
use honker::model::rapier_model::{RapierHonker, RapierOptions};
use honker::model::reference::ReferenceModel;
use honker::model::sim::MemoryRecorder;

fn rig(dt: f64) -> RapierHonker {
    RapierHonker::new(
        &HonkerUrdf::shipped(),
        Road::Rest,
        dt,
        [0.3, 0.35],
        RapierOptions::default(),
        None,
    )
}

#[test]
fn static_equilibrium_matches_the_computed_sag() {
    let p = VehicleParams::default();
    let mut m = rig(0.0005);
    let (pos0, _) = m.body_pose();
    for _ in 0..2000 {
        m.step(&[0.0; 4], 0.0005);
    }
    let loads = m.tyre_loads_n();
    let sum: f64 = loads.iter().sum();
    assert!(
        (sum - p.q_st_n()).abs() < 0.005 * p.q_st_n(),
        "tyre loads sum {sum:.1} N, Q_st {:.1} N",
        p.q_st_n()
    );
    let front = loads[0] + loads[1];
    let want_front = p.q_st_n() * 0.5; // a1 = a2 and equal axles: half on each axle
    assert!(
        (front - want_front).abs() < 0.005 * want_front,
        "front axle {front:.1} N, expected {want_front:.1} N"
    );
    // The body sits at its computed height: axle at tyre radius minus tyre sag, body at the URDF's
    // offset above it; after 1 s of standing it has not moved by more than 1 mm.
    let (pos1, _) = m.body_pose();
    let u = HonkerUrdf::shipped();
    let expect = u.wheel_radius_m[0] - p.static_tyre_sag_m()[0] - u.axle_z_m[0];
    assert!((pos0[2] - expect).abs() < 1e-4, "start height {} m, computed {expect} m", pos0[2]);
    assert!((pos1[2] - pos0[2]).abs() < 1e-3, "body sank {} m while standing", pos0[2] - pos1[2]);
}

/// Mean period (s) between upward zero crossings of a signal sampled every dt.
fn period(x: &[f64], dt: f64) -> f64 {
    let ups: Vec<usize> = (1..x.len()).filter(|&k| x[k - 1] < 0.0 && x[k] >= 0.0).collect();
    assert!(ups.len() >= 3, "too few crossings: {}", ups.len());
    (ups[ups.len() - 1] - ups[0]) as f64 * dt / (ups.len() - 1) as f64
}

/// Kicked in heave or pitch with no damper force, the rapier body rings at the 7-DOF linear
/// model's frequencies: within 0.1 % in heave, 0.28 % in pitch. The periods are read off zero
/// crossings to a step (0.5 ms over some five periods: 0.01 %); rapier agrees to 0.01 % in
/// heave. In pitch the axles, held along the road by their joints, are swung by the body's
/// pitch and add their mass times their height below its centre of mass squared to its pitch
/// inertia, which the 7-DOF model leaves out: 0.26 % low (the axles locked along the road on
/// themselves: 0.00 %); turning with the body's pitch too they added their pitch inertia,
/// 0.30 % low, which this catches.
#[test]
fn heave_and_pitch_free_decay_frequencies_match_the_linear_model() {
    let dt = 0.0005;
    let p = VehicleParams::default();
    for (label, heave, pitch) in [("heave", 0.2, 0.0), ("pitch", 0.0, 0.1)] {
        let mut r = rig(dt);
        r.kick_body(heave, pitch);
        let mut lin = ReferenceModel::new(p, Road::Rest, [0.3, 0.35]);
        let q0 = lin.q();
        lin.set_state(q0, [heave, 0.0, pitch, 0.0, 0.0, 0.0, 0.0]);
        let (mut xr, mut xl) = (Vec::new(), Vec::new());
        for _ in 0..(6.0 / dt) as usize {
            r.step(&[0.0; 4], dt);
            lin.step(&[0.0; 4], dt);
            let (vz, wy) = r.body_rates();
            xr.push(if heave != 0.0 { vz } else { wy });
            let qd = lin.qd();
            xl.push(if heave != 0.0 { qd[0] } else { qd[2] });
        }
        let (tr, tl) = (period(&xr, dt), period(&xl, dt));
        let err = (tr - tl).abs() / tl;
        let allowed = if heave != 0.0 { 1e-3 } else { 2.8e-3 };
        assert!(
            err < allowed,
            "{label}: rapier {:.4} Hz, linear model {:.4} Hz ({:.3} %)",
            1.0 / tr,
            1.0 / tl,
            err * 100.0
        );
    }
}

fn run(
    s: &Scenario,
    ctrl: &str,
    model: &str,
    mem: Option<&mut MemoryRecorder>,
) -> honker::model::sim::RunSummary {
    honker::app::jobs::run(
        s,
        ctrl,
        model,
        honker::app::jobs::RunOptions { memory: mem, ..Default::default() },
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

/// Held at about three times the measured gaps (passive 0.30 %, wheel-load 0.035 %; 0.15 % at
/// least): rapier's one solver iteration and f32 against the exact step.
#[test]
fn paper_case_agrees_with_the_reference_model() {
    let s = Scenario::paper();
    for (ctrl, tolerance) in [("passive", 0.009), ("wheel-load", 0.0015)] {
        let a = run(&s, ctrl, "reference", None).ride.w_mean;
        let b = run(&s, ctrl, "rapier", None).ride.w_mean;
        common::assert_within(
            b,
            a,
            tolerance,
            &format!("{ctrl}: mean W, rapier against reference"),
        );
    }
}

#[test]
fn halving_the_physics_step_moves_passive_w_less_than_one_percent() {
    let mut s = Scenario::paper();
    s.dt_s = 0.001;
    let a = run(&s, "passive", "rapier", None).ride.w_mean;
    s.dt_s = 0.0005;
    let b = run(&s, "passive", "rapier", None).ride.w_mean;
    common::assert_within(a, b, 0.01, "rapier passive mean W at 1 ms against 0.5 ms");
}

#[test]
fn offroad_section_for_a_minute_stays_finite_and_on_the_ground_where_the_reference_does() {
    let s = Scenario::load(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/offroad-1.toml"),
    )
    .unwrap();
    let mut mem = MemoryRecorder::new(1);
    let r = run(&s, "wheel-load", "rapier", Some(&mut mem));
    let reference = run(&s, "wheel-load", "reference", None);
    assert!(
        mem.rows.iter().all(|row| row.w.is_finite() && row.force_n.iter().all(|f| f.is_finite())),
        "NaN in the rapier run"
    );
    let peak_force = mem.rows.iter().flat_map(|r| r.force_n).fold(0.0f64, |a, f| a.max(f.abs()));
    assert!(peak_force < 20_000.0, "damper force reached {peak_force} N: energy not bounded");
    for i in 0..4 {
        if reference.ride.lift_off_s[i] == 0.0 {
            assert!(
                r.ride.lift_off_s[i] < 0.01,
                "wheel {i} off the ground {} s in rapier, never in the reference",
                r.ride.lift_off_s[i]
            );
        }
    }
    // (measured 0.036 %: held at 0.15 %, as the paper case's wheel-load)
    let (w, w_ref) = (r.ride.w_mean, reference.ride.w_mean);
    common::assert_within(w, w_ref, 0.0015, "offroad-1 mean W, rapier against reference");
}

/// A class D road of `length_m` (m) at 15 km/h for `duration_s` (s): the scenario, its road and
/// its heightfield.
fn class_d(duration_s: f64, length_m: f64) -> (Scenario, Road, Option<terrain::HeightField>) {
    let s = common::scenario_of(&common::road_at_15_kmh(
        duration_s,
        &format!("[[excitation.terrain.section]]\nlength_m = {length_m:?}\nclass = \"D\""),
    ));
    let p = honker::app::jobs::vehicle_params(&s).unwrap();
    let (road, hf) = honker::model::road_and_ground(&s, &p, true).unwrap();
    (s, road, hf)
}

/// The shipped Honker in rapier on `road` and its heightfield, at the scenario's step.
fn on_road(s: &Scenario, road: Road, hf: Option<&terrain::HeightField>) -> RapierHonker {
    RapierHonker::new(
        &HonkerUrdf::shipped(),
        road,
        s.dt_s,
        [0.3, 0.35],
        RapierOptions::default(),
        hf,
    )
}

/// The 7-DOF model has no yaw: its vehicle runs straight down the road. In rapier nothing but
/// the held heading keeps it so (the tyres push vertically only, and roll and pitch oscillating
/// together turn a free body about the vertical: 1.2 rad after 200 s of this road before the
/// heading was held, the axles 1.2 m off the centre line). 200 s of class D at 15 km/h: the
/// body's heading and each axle's within a milliradian (an axle turned with the body at each
/// turn of its heading kept the yaw: 24 mrad here), the axles' centres within a centimetre of
/// the centre line and the wheelbase within a millimetre (the joints' locks are held by
/// impulses, not exactly; an axle locked along the road on itself rather than by its joint ran
/// on by its own f32 steps, the wheelbase 9 mm short after 900 m).
#[test]
fn on_a_long_rough_road_the_vehicle_keeps_its_heading_and_its_line() {
    let (s, road, hf) = class_d(200.0, 900.0);
    let mut m = on_road(&s, road, hf.as_ref());
    let (mut worst_yaw, mut worst_y, mut worst_wb) = (0.0f64, 0.0f64, 0.0f64);
    let wheelbase0 = {
        let p = m.poses();
        (p[1].0[0] - p[2].0[0]) as f64
    };
    for k in 0..200_000 {
        if k % 1000 == 0 {
            // the body's and the two axles' yaw, the axles' places across the road and the
            // wheelbase
            let poses = m.poses();
            let wheelbase = (poses[1].0[0] - poses[2].0[0]) as f64;
            worst_wb = worst_wb.max((wheelbase - wheelbase0).abs());
            for (i, (t, q)) in poses.iter().enumerate() {
                let yaw = (2.0 * (q[3] * q[2] + q[0] * q[1]))
                    .atan2(1.0 - 2.0 * (q[1] * q[1] + q[2] * q[2]))
                    as f64;
                worst_yaw = worst_yaw.max(yaw.abs());
                if i > 0 {
                    worst_y = worst_y.max((t[1] as f64).abs());
                }
            }
        }
        // the stock damper
        let f = m.truth().damper_velocity_mps().map(|v| 6645.0 * v);
        m.step(&f, s.dt_s);
    }
    assert!(
        worst_yaw < 1e-3 && worst_y < 0.01 && worst_wb < 1e-3,
        "heading off by up to {worst_yaw:.2e} rad, an axle {worst_y:.4} m off the centre line, \
         the wheelbase off by {worst_wb:.5} m"
    );
}

/// Far along a road the vehicle still drives at its speed and sees the road the reference model
/// sees. rapier's positions are f32: 9 km from the origin they step by 1 mm, and a 1 ms step's
/// 4.2 mm of travel at 15 km/h rounds to 3.9 mm (the vehicle 6 % slow, the road passing under
/// it as much more slowly); the model keeps its bodies near the world's origin instead. Started
/// 9 km along a class D road, 20 s with the stock damper: the distance driven within 0.1 % of
/// speed times time (the body's pitch moves its centre by millimetres; 6 % slow would be 5 m
/// short), and mean W within 2 % of the reference model's on the same stretch (the hour's
/// five-minute windows agree within 0.5 %).
#[test]
fn far_along_a_road_the_vehicle_drives_at_its_speed() {
    // (The scenario's duration lays the heightfield as far as 9.2 km; 20 s of it are run.)
    let (s, road, hf) = class_d(2200.0, 9200.0);
    let Road::Profile { profile, speed_mps, .. } = road else {
        panic!("a road scenario gives a profile")
    };
    let road = Road::Profile { profile, speed_mps, start_m: 9000.0 };
    let mut m = on_road(&s, road.clone(), hf.as_ref());
    let p = HonkerUrdf::shipped().params;
    let mut r = ReferenceModel::new(p, road, [0.3, 0.35]);
    let q_st = p.q_st_n();
    let w_of = |dn: [f64; 4]| dn.iter().map(|x| x * x).sum::<f64>().sqrt() / q_st;
    let (x0, _) = m.body_pose();
    let steps = (20.0 / s.dt_s).round() as usize;
    let settle = (2.0 / s.dt_s) as usize;
    let (mut w_rapier, mut w_reference) = (0.0, 0.0);
    for k in 0..steps {
        if k >= settle {
            w_rapier += w_of(m.truth().dn_n);
            w_reference += w_of(r.truth().dn_n);
        }
        let f = m.truth().damper_velocity_mps().map(|v| 6645.0 * v);
        m.step(&f, s.dt_s);
        let f = r.truth().damper_velocity_mps().map(|v| 6645.0 * v);
        r.step(&f, s.dt_s);
    }
    let (x1, _) = m.body_pose();
    let driven = x1[0] - x0[0];
    let want = speed_mps * steps as f64 * s.dt_s;
    assert!(
        (driven / want - 1.0).abs() < 1e-3,
        "drove {driven:.3} m in 20 s at {speed_mps} m/s: want {want:.3} m"
    );
    let n = (steps - settle) as f64;
    let (w_rapier, w_reference) = (w_rapier / n, w_reference / n);
    assert!(
        (w_rapier / w_reference - 1.0).abs() < 0.02,
        "9 km along the road: mean W {w_rapier:.5} on rapier, {w_reference:.5} on the reference"
    );
    eprintln!(
        "drove {driven:.3} m (want {want:.3}); mean W {w_rapier:.5} rapier, {w_reference:.5} reference"
    );
}

/// Driven hard near the body's heave and pitch modes (the four posts in phase, 0.12 m at 1.5 Hz)
/// with a light damper (2 000 N s/m at each corner, about a third of the stock dampers'), each
/// axle runs into its joint's stops and no further: the URDF's heave limits, -0.10 m in rebound
/// and +0.08 m in bump. The limits are on the joints only near the stops (the rapier model's
/// `Stops`): this shows they are on when needed. A limit's row acts from the first step that
/// starts past the stop, so an axle meeting it at v goes up to one step's travel, v dt, beyond
/// (here up to 7 m/s, 3.5 mm); 0.5 mm more for the one solver iteration, which shares the body
/// with the other joint's rows and need not stop the axle in that step. Taken off the joints,
/// the axles went 150 mm past.
#[test]
fn driven_into_its_stops_the_axle_stops_at_them() {
    let u = HonkerUrdf::shipped();
    let dt = 0.0005;
    let c = 2000.0;
    let road = Road::sine(0.12, 2.0 * std::f64::consts::PI * 1.5, [0.0; 4], 1.0);
    let mut m = RapierHonker::new(&u, road, dt, [0.3, 0.35], RapierOptions::default(), None);
    // per axle: the furthest past the rebound and the bump stop (m), the fastest crossing of
    // each (m/s)
    let mut past = [[0.0f64; 2]; 2];
    let mut speed = [[0.0f64; 2]; 2];
    let mut prev = m.axle_travel_m();
    for _ in 0..(8.0 / dt) as usize {
        // a linear damper: tension c v for an extending damper
        let v = m.truth().damper_velocity_mps();
        m.step(&v.map(|v| c * v), dt);
        let d = m.axle_travel_m();
        for a in 0..2 {
            let [rebound, bump] = u.travel_limits_m[a];
            let rate = (d[a] - prev[a]) / dt;
            if prev[a] > rebound && d[a] <= rebound {
                speed[a][0] = speed[a][0].max(-rate);
            }
            if prev[a] < bump && d[a] >= bump {
                speed[a][1] = speed[a][1].max(rate);
            }
            past[a][0] = past[a][0].max(rebound - d[a]);
            past[a][1] = past[a][1].max(d[a] - bump);
        }
        prev = d;
    }
    for a in 0..2 {
        for (k, stop) in ["rebound", "bump"].iter().enumerate() {
            let allowed = speed[a][k] * dt + 5e-4;
            eprintln!(
                "axle {a}, {stop} stop: met at up to {:.2} m/s, {:.2} mm past it (allowed {:.2})",
                speed[a][k],
                past[a][k] * 1e3,
                allowed * 1e3
            );
            assert!(
                speed[a][k] > 0.5,
                "axle {a} met its {stop} stop at no more than {} m/s: the case does not test it",
                speed[a][k]
            );
            assert!(
                past[a][k] <= allowed,
                "axle {a} {} mm past its {stop} stop, met at {} m/s (one step's travel {} mm)",
                past[a][k] * 1e3,
                speed[a][k],
                speed[a][k] * dt * 1e3
            );
        }
    }
}
