//! The reference model's two integrators: the exact discretisation against RK4, in flight and
//! where contact changes, both of its forms, the road clock, and the scenario key.
#![allow(clippy::needless_range_loop)]

use std::path::Path;

use honker::input::scenario::Scenario;
use honker::model::params::VehicleParams;
use honker::model::plant::{Plant, Road, RoadClock};
use honker::model::reference::{ExactForm, Integrator, ReferenceModel};

fn scenario(body: &str) -> Result<Scenario, String> {
    let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios");
    Scenario::parse("test.toml", body, &base).map_err(|e| e.to_string())
}

/// Step an exact and an RK4 model at `dt` beside a fine RK4 model (ten substeps a step) under
/// the same damper-force history (a force that follows the fine model's damper velocity, as a
/// damper would). Returns the largest tyre-load error (N) of the exact and of the RK4 model
/// against the fine one, and the largest tyre-load change (N).
fn against_fine(p: VehicleParams, road: Road, steps: usize, dt: f64) -> (f64, f64, f64) {
    let mk = |i| ReferenceModel::new(p, road.clone(), [0.3, 0.35]).with_integrator(i);
    let (mut fine, mut exact, mut rk4) =
        (mk(Integrator::Rk4), mk(Integrator::Exact), mk(Integrator::Rk4));
    let (mut e_exact, mut e_rk4, mut scale) = (0.0f64, 0.0f64, 0.0f64);
    for _ in 0..steps {
        let (tf, te, tr) = (fine.truth(), exact.truth(), rk4.truth());
        for i in 0..4 {
            e_exact = e_exact.max((te.dn_n[i] - tf.dn_n[i]).abs());
            e_rk4 = e_rk4.max((tr.dn_n[i] - tf.dn_n[i]).abs());
            scale = scale.max(tf.dn_n[i].abs());
        }
        let f = tf.damper_velocity_mps().map(|v| 3000.0 * v);
        for _ in 0..10 {
            fine.step(&f, 0.1 * dt);
        }
        exact.step(&f, dt);
        rk4.step(&f, dt);
    }
    (e_exact, e_rk4, scale)
}

#[test]
fn exact_and_rk4_are_close_to_a_fine_solution_on_the_rig_and_on_a_rough_road() {
    let p = VehicleParams::default();
    let rig = Road::sine(0.02, 2.0 * std::f64::consts::PI * 3.0, [0.0, 1.0, 2.0, 3.0], 0.5);
    let s = Scenario::load(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/offroad-1.toml"),
    )
    .unwrap();
    let rough = honker::model::road_for(&s, &p).unwrap();
    // On the smooth rig road RK4 (fourth order, the road exact at its stages) is closer; the
    // exact step's one error is the road taken as straight within a step, second order: at 3 Hz
    // and dt 0.5 ms about 3e-5 of the tyre-load swing.
    let (e_exact, e_rk4, scale) = against_fine(p, rig, 20_000, 0.0005);
    assert!(
        e_exact < 1e-4 * scale,
        "rig: tyre-load error exact {e_exact:.3e} N, RK4 {e_rk4:.3e} N (largest change {scale:.1} N)"
    );
    // On the rough road (a profile straight between samples 5 cm apart) both errors come from
    // the steps in which a sample is passed, and the two are alike.
    let (e_exact, e_rk4, scale) = against_fine(p, rough, 20_000, 0.0005);
    assert!(
        e_exact < 1e-3 * scale && e_exact < 2.0 * e_rk4,
        "offroad-1: tyre-load error exact {e_exact:.3e} N, RK4 {e_rk4:.3e} N (largest change {scale:.1} N)"
    );
}

#[test]
fn exact_step_is_dt_independent_where_rk4_converges() {
    // On a still road the exact step has no error at all: stepping a free decay at 0.5 ms and at
    // 2 ms gives the same state at the same time, to rounding; RK4 at 2 ms is off by more.
    let p = VehicleParams::default();
    let kick = |m: &mut ReferenceModel| {
        let q = m.q();
        m.set_state(q, [0.3, 0.1, -0.2, 0.0, 0.0, 0.0, 0.0]);
    };
    let run = |integrator: Integrator, dt: f64| {
        let mut m = ReferenceModel::new(p, Road::Rest, [0.3, 0.35]).with_integrator(integrator);
        kick(&mut m);
        let n = (0.5 / dt).round() as usize;
        for _ in 0..n {
            m.step(&[0.0; 4], dt);
        }
        m.q()
    };
    let fine = run(Integrator::Exact, 0.0005);
    let coarse = run(Integrator::Exact, 0.002);
    let rk4_coarse = run(Integrator::Rk4, 0.002);
    let diff = |x: &[f64; 7], y: &[f64; 7]| (0..7).map(|k| (x[k] - y[k]).abs()).fold(0.0, f64::max);
    let (de, dr) = (diff(&fine, &coarse), diff(&fine, &rk4_coarse));
    assert!(de < 1e-12, "exact at 0.5 ms vs 2 ms: {de:.3e}");
    assert!(dr > 10.0 * de, "RK4 at 2 ms is off by {dr:.3e}, exact by {de:.3e}");
}

/// A wheel in the air is a linear system too (its tyre gives no force): the exact step carries
/// the flight phases in their own discretisation, and only the steps in which a tyre leaves or
/// meets the road go by RK4.
#[test]
fn a_lift_off_is_stepped_exactly_in_flight_and_by_rk4_where_contact_changes() {
    let p = VehicleParams::default();
    // 0.02 m at 12 Hz, near wheel hop, corners out of phase: the wheels hop one by one.
    let road = Road::sine(0.02, 2.0 * std::f64::consts::PI * 12.0, [0.0, 1.5, 0.5, 2.0], 0.5);
    let mut m = ReferenceModel::new(p, road.clone(), [0.3, 0.35]);
    let n = p.static_tyre_load_n();
    let (mut airborne_steps, mut changes) = (0u64, 0u64);
    let mut before = [false; 4];
    for _ in 0..16_000 {
        let t = m.truth();
        for i in 0..4 {
            assert!(
                n[i] + t.dn_n[i] >= -1e-9,
                "tyre {i} pulls: load {} N at t = {} s",
                n[i] + t.dn_n[i],
                m.time_s()
            );
        }
        airborne_steps += t.airborne.iter().any(|&a| a) as u64;
        changes += (t.airborne != before) as u64;
        before = t.airborne;
        m.step(&[0.0; 4], 0.0005);
    }
    assert_eq!(m.exact_form(), Some(ExactForm::Split));
    // Each change of contact is met by one RK4 step (the step that crosses it), or by two where
    // the exact step's end state and RK4's disagree about it; the steps in the air are exact.
    assert!(
        airborne_steps > 1000 && m.rk4_steps() <= 2 * changes && m.rk4_steps() >= changes / 2,
        "{airborne_steps} steps with a wheel off, {changes} changes of contact, {} steps by RK4",
        m.rk4_steps()
    );
    // Through the hops against RK4 at a tenth of the step (4 s): the exact step's error is the
    // one it has on the road, the road taken straight within a step (second order, 16 times the
    // 3 Hz rig's at 12 Hz: about 5e-4 of the swing), and the kinks at the changes of contact.
    let (e_exact, e_rk4, scale) = against_fine(p, road, 8000, 0.0005);
    assert!(
        e_exact < 5e-3 * scale,
        "hop road: tyre-load error exact {e_exact:.3e} N, RK4 {e_rk4:.3e} N (largest change {scale:.1} N)"
    );
}

/// Thrown clear of the road, the car is a free body under gravity: its springs and dampers are
/// internal, so its vertical momentum falls by M g per second exactly, and every step of the
/// flight is an exact one.
#[test]
fn in_free_flight_the_momentum_falls_by_the_weight() {
    let p = VehicleParams::default();
    let still = Road::sine(0.0, 1.0, [0.0; 4], 0.5);
    let mut m = ReferenceModel::new(p, still, [0.3, 0.35]);
    // 0.3 m above the road, 2 m/s up, the axles rolling and the body pitching: airborne for
    // about 0.5 s (until an axle end, swinging on its leaf spring, meets the road).
    m.set_state([0.3, 0.0, 0.0, 0.3, 0.0, 0.3, 0.0], [2.0, 0.2, -0.1, 2.0, 0.5, 2.0, -0.4]);
    let mass = [p.body_mass_kg, 0.0, 0.0, p.front_axle_mass_kg, 0.0, p.rear_axle_mass_kg, 0.0];
    let total: f64 = mass.iter().sum();
    let momentum = |m: &ReferenceModel| -> f64 { (0..7).map(|k| mass[k] * m.qd()[k]).sum() };
    let (dt, g) = (0.0005, p.q_st_n() / total);
    let mut flight_steps = 0;
    while m.truth().airborne == [true; 4] && flight_steps < 2000 {
        let before = momentum(&m);
        m.step(&[150.0, -80.0, 40.0, 0.0], dt);
        if m.truth().airborne != [true; 4] {
            break;
        }
        let want = before - total * g * dt;
        let got = momentum(&m);
        assert!(
            (got - want).abs() < 1e-9 * total * 3.0,
            "step {flight_steps}: momentum {got} N s, want {want} N s"
        );
        flight_steps += 1;
    }
    assert!(
        flight_steps > 800 && m.rk4_steps() <= 1,
        "{flight_steps} steps in the air, {} by RK4",
        m.rk4_steps()
    );
}

#[test]
fn a_car_unlike_left_and_right_takes_the_dense_form_and_still_agrees_with_rk4() {
    let mut p = VehicleParams::default();
    p.spring_rate_npm[0] *= 1.3; // a stiffer front-left leaf
    p.tyre_damping_nspm[3] *= 2.0;
    let road = Road::sine(0.02, 2.0 * std::f64::consts::PI * 1.7, [0.0, 0.5, 1.0, 1.5], 0.5);
    let mut exact = ReferenceModel::new(p, road.clone(), [0.3, 0.35]);
    exact.step(&[0.0; 4], 0.0005);
    assert_eq!(exact.exact_form(), Some(ExactForm::Dense));
    let (e_exact, e_rk4, scale) = against_fine(p, road, 20_000, 0.0005);
    assert!(
        e_exact < 1e-4 * scale,
        "dense: tyre-load error exact {e_exact:.3e} N, RK4 {e_rk4:.3e} N (largest change {scale:.1} N)"
    );
}

#[test]
fn the_road_clock_follows_the_sine_as_direct_evaluation_does() {
    let p = VehicleParams::default();
    let a = 0.05;
    let road = Road::sine(a, 2.0 * std::f64::consts::PI * 9.5, [0.0, 3.1, -1.6, 1.6], 0.5);
    let mut clock = RoadClock::default();
    let (mut t, dt) = (0.0f64, 0.0005);
    let omega = 2.0 * std::f64::consts::PI * 9.5;
    let mut worst = 0.0f64;
    for _ in 0..400_000 {
        t += dt;
        let (z1, zd1) = road.at_next(&mut clock, t, &p);
        let (z0, zd0) = road.at(t, &p);
        for i in 0..4 {
            worst = worst.max((z1[i] - z0[i]).abs() / a);
            worst = worst.max((zd1[i] - zd0[i]).abs() / (a * omega));
        }
    }
    // The carried phase may drift from the direct one by the step's wobble (up to 4 ulps of t,
    // which the clock accepts as the same step) times omega, for up to ANCHOR_STEPS steps; over
    // 200 s that bound is omega * 4 eps * 200 s * 64 = 1.4e-9 rad. (The running sum t itself
    // carries far more rounding than that: about 1e-9 s after 400 000 additions.)
    let bound = omega * 4.0 * f64::EPSILON * t * RoadClock::ANCHOR_STEPS as f64;
    assert!(
        worst < bound,
        "road clock vs direct: {worst:.3e} of the amplitude (bound {bound:.3e})"
    );
}

#[test]
fn the_scenario_chooses_the_integrator_and_an_unknown_one_is_a_one_line_error() {
    let base = "duration_s = 1.0\nsettle_s = 0.5\ndt_s = 0.0005\n[excitation]\nkind = \"sine\"\namplitude_m = 0.02\nfrequency_hz = 2.0\n";
    let s = scenario(base).unwrap();
    assert_eq!(s.reference_integrator, Integrator::Exact);
    let s = scenario(&format!("{base}[reference]\nintegrator = \"rk4\"\n")).unwrap();
    assert_eq!(s.reference_integrator, Integrator::Rk4);
    let e = scenario(&format!("{base}[reference]\nintegrator = \"euler\"\n")).unwrap_err();
    assert!(
        e.contains("test.toml")
            && e.contains("reference.integrator")
            && e.contains("euler")
            && !e.contains('\n'),
        "error: {e}"
    );
}

#[test]
fn the_shipped_honker_is_alike_left_and_right_and_takes_the_split_form() {
    let p = honker::input::urdf::HonkerUrdf::shipped().params;
    let road = Road::sine(0.02, 2.0 * std::f64::consts::PI * 2.0, [0.0, 1.0, 2.0, 3.0], 0.5);
    let mut m = ReferenceModel::new(p, road, [0.3, 0.35]);
    m.step(&[10.0, -10.0, 5.0, 0.0], 0.0005);
    assert_eq!(m.exact_form(), Some(ExactForm::Split), "assets/honker.urdf's parameters: {p:?}");
}
