//! The 7-DOF reference model against theory: quarter-car response, convergence in dt, rest,
//! free decay, lift-off, and the paper's case.
#![allow(clippy::needless_range_loop)]

use std::f64::consts::PI;
use std::path::Path;

mod common;

use honker::input::scenario::Scenario;
use honker::model::params::VehicleParams;
use honker::model::plant::{Plant, PlantTruth, Road};
use honker::model::reference::ReferenceModel;
use honker::model::sim::{self, MemoryRecorder};
use mrd::control::{controller_by_name, CONTROLLER_NAMES};

fn scenario(body: &str) -> Scenario {
    let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios");
    Scenario::parse("test.toml", body, &base).unwrap_or_else(|e| panic!("{e}"))
}

fn sine(
    amplitude: f64,
    f: f64,
    phases: [f64; 4],
    duration: f64,
    settle: f64,
    dt: f64,
    dampers: &str,
) -> Scenario {
    scenario(&format!(
        "duration_s = {duration}\nsettle_s = {settle}\ndt_s = {dt}\n[excitation]\nkind = \"sine\"\namplitude_m = {amplitude}\nfrequency_hz = {f}\nphase_rad = {phases:?}\nramp_s = 0.5\n[dampers]\nfront = \"{dampers}\"\nrear = \"{dampers}\"\n"
    ))
}

fn run(s: &Scenario, controller: &str, mem: Option<&mut MemoryRecorder>) -> sim::RunSummary {
    honker::app::jobs::run(
        s,
        controller,
        "reference",
        honker::app::jobs::RunOptions { memory: mem, ..Default::default() },
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

/// Steady-state tyre-load amplitude |dN / zeta| * A of the 2-DOF quarter car (N).
fn quarter_car_dn(p: &VehicleParams, c: f64, f: f64, a: f64) -> f64 {
    // Complex arithmetic by hand: (re, im).
    type C = (f64, f64);
    let mul = |x: C, y: C| (x.0 * y.0 - x.1 * y.1, x.0 * y.1 + x.1 * y.0);
    let div = |x: C, y: C| {
        let d = y.0 * y.0 + y.1 * y.1;
        ((x.0 * y.0 + x.1 * y.1) / d, (x.1 * y.0 - x.0 * y.1) / d)
    };
    let w = 2.0 * PI * f;
    let (ms, mu) = (p.body_mass_kg / 4.0, p.front_axle_mass_kg / 2.0);
    let (ks, kt, ct) = (p.spring_rate_npm[0], p.tyre_rate_npm[0], p.tyre_damping_nspm[0]);
    let s: C = (ks, w * c); // suspension impedance
    let t: C = (kt, w * ct); // tyre impedance
                             // zs = s zu / (s - ms w²); mu(-w²) zu = -s (zu - zs) - t (zu - zeta)
    let den_s = (s.0 - ms * w * w, s.1);
    let g = div(s, den_s); // zs / zu
                           // (-mu w² + s + t - s g) zu = t zeta
    let sg = mul(s, g);
    let lhs = (-mu * w * w + s.0 + t.0 - sg.0, s.1 + t.1 - sg.1);
    let zu = div(t, lhs); // per unit zeta
                          // dN = -t (zu - zeta)
    let rel = (zu.0 - 1.0, zu.1);
    let dn = mul(t, rel);
    a * (dn.0 * dn.0 + dn.1 * dn.1).sqrt()
}

#[test]
fn in_phase_excitation_matches_the_quarter_car_frequency_response() {
    let p = VehicleParams::default();
    for (f, a) in [(0.5, 0.01), (1.5, 0.01), (4.0, 0.005), (8.0, 0.003), (12.0, 0.002)] {
        let s = sine(a, f, [0.0; 4], 10.0, 6.0, 0.0005, "stock");
        let got = run(&s, "passive", None).ride.w_peak;
        let want = 4.0f64.sqrt() * quarter_car_dn(&p, 6645.0, f, a) / p.q_st_n();
        common::assert_within(
            got,
            want,
            0.01,
            &format!("{f} Hz: model peak W against quarter car"),
        );
    }
}

#[test]
fn halving_dt_moves_mean_w_little() {
    let base = Scenario::paper();
    let mut fine = base.clone();
    fine.dt_s = base.dt_s / 2.0;
    for (ctrl, tol) in [("passive", 0.005), ("wheel-load", 0.02)] {
        let a = run(&base, ctrl, None).ride.w_mean;
        let b = run(&fine, ctrl, None).ride.w_mean;
        common::assert_within(a, b, tol, &format!("{ctrl}: mean W at dt against dt/2"));
    }
}

#[test]
fn at_rest_the_model_stays_at_rest_and_static_loads_sum_to_q_st() {
    let p = VehicleParams::default();
    let n = p.static_tyre_load_n();
    let sum: f64 = n.iter().sum();
    assert!(
        (sum - p.q_st_n()).abs() < 1e-9 * p.q_st_n(),
        "static loads {sum} N, Q_st {} N",
        p.q_st_n()
    );
    assert!((p.q_st_n() - 25_016.0).abs() < 1.0, "Q_st = {} N", p.q_st_n());
    let s = sine(0.0, 1.0, [0.0; 4], 3.0, 0.0, 0.0005, "paper-sim");
    for ctrl in CONTROLLER_NAMES {
        let r = run(&s, ctrl, None);
        assert!(r.ride.w_peak < 1e-12, "{ctrl}: W peak {} at rest", r.ride.w_peak);
        assert!(
            r.ride.travel_peak_m.iter().all(|t| *t < 1e-12),
            "{ctrl}: travel {:?}",
            r.ride.travel_peak_m
        );
    }
}

/// A plant wrapper that records the model's energy after every step.
struct Watched {
    m: ReferenceModel,
    energy: Vec<f64>,
}

impl Plant for Watched {
    fn time_s(&self) -> f64 {
        self.m.time_s()
    }
    fn truth(&self) -> PlantTruth {
        self.m.truth()
    }
    fn step(&mut self, f: &[f64; 4], dt: f64) {
        self.m.step(f, dt);
        self.energy.push(self.m.energy_j());
    }
    fn prepare(&mut self, dt: f64) {
        self.m.prepare(dt)
    }
}

#[test]
fn free_decay_loses_energy_every_cycle_and_no_controller_adds_any() {
    let p = VehicleParams::default();
    let s = sine(0.0, 1.0, [0.0; 4], 4.0, 0.0, 0.0005, "paper-sim");
    for ctrl in CONTROLLER_NAMES {
        let mut m = ReferenceModel::new(p, Road::Rest, [0.3, 0.35]);
        // 4 cm heave and a little roll
        m.set_state([0.04, 0.01, 0.0, 0.0, 0.0, 0.0, 0.0], [0.0; 7]);
        let e0 = m.energy_j();
        let mut w = Watched { m, energy: vec![] };
        let mut c = controller_by_name(ctrl, &s.controller).unwrap();
        sim::run(&mut w, &p, &s, c.as_mut(), "reference", None, &mut |_| {}).unwrap();
        // Per body cycle (~1.5 Hz, 0.66 s): strictly less energy each cycle.
        let per = (0.66 / s.dt_s) as usize;
        let cycles: Vec<f64> = w.energy.iter().step_by(per).copied().collect();
        for k in 1..cycles.len() {
            assert!(
                cycles[k] < cycles[k - 1] || cycles[k - 1] < 1e-6 * e0,
                "{ctrl}: energy rose from {} J to {} J in cycle {k}",
                cycles[k - 1],
                cycles[k]
            );
        }
        // Step by step: any rise is numerical (the held damper force across a velocity
        // reversal) and stays below a millionth of the initial energy.
        let worst = w.energy.windows(2).map(|x| x[1] - x[0]).fold(f64::NEG_INFINITY, f64::max);
        assert!(worst < 1e-6 * e0, "{ctrl}: largest one-step energy gain {worst} J of {e0} J");
        assert!(
            w.energy.last().unwrap() < &(0.05 * e0),
            "{ctrl}: {} J of {e0} J left",
            w.energy.last().unwrap()
        );
    }
}

#[test]
fn in_phase_paper_amplitude_lifts_wheels_off_and_loads_stay_non_negative() {
    let s = sine(0.05, 2.25, [0.0; 4], 8.0, 3.0, 0.0005, "paper-sim");
    let n = VehicleParams::default().static_tyre_load_n();
    let mut lifted = Vec::new();
    for ctrl in ["passive", "soft", "wheel-load"] {
        let mut mem = MemoryRecorder::new(1);
        let r = run(&s, ctrl, Some(&mut mem));
        let total: f64 = r.ride.lift_off_s.iter().sum();
        lifted.push(total);
        for row in &mem.rows {
            for i in 0..4 {
                let load = n[i] + row.dn_n[i];
                assert!(load >= -1e-9, "{ctrl}: tyre {i} load {load} N at t = {} s", row.t_s);
            }
        }
    }
    // The stock dampers let the wheels leave the road (the soft MRD, which transmits less force
    // above the body's resonance, does not); the wheel-load controller keeps them on it longer.
    assert!(lifted[0] > 0.1, "lift-off passive {} s (soft {} s)", lifted[0], lifted[1]);
    assert!(
        lifted[2] < lifted[0],
        "lift-off wheel-load {} s vs passive {} s",
        lifted[2],
        lifted[0]
    );
}

#[test]
fn wheel_load_control_lowers_mean_w_in_the_paper_case() {
    let s = Scenario::paper();
    let p = run(&s, "passive", None);
    let c = run(&s, "wheel-load", None);
    assert!(
        c.ride.w_mean < 0.8 * p.ride.w_mean,
        "wheel-load mean W {:.4} vs passive {:.4}",
        c.ride.w_mean,
        p.ride.w_mean
    );
    assert!(
        c.ride.w_peak < p.ride.w_peak,
        "wheel-load peak W {:.4} vs passive {:.4}",
        c.ride.w_peak,
        p.ride.w_peak
    );
    // The paper's shape: W(t) almost flat under quadrature excitation (peak/mean 1.14).
    let ratio = p.ride.w_peak / p.ride.w_mean;
    assert!((1.05..1.25).contains(&ratio), "passive peak/mean {ratio:.3}");
}

#[test]
fn a_failed_accelerometer_falls_back_on_its_corner_only() {
    let mut s = Scenario::paper();
    s.noise.fault_corner = Some(1);
    s.noise.fault_from_s = 6.0;
    let r = run(&s, "wheel-load", None);
    let expected = ((s.duration_s - 6.0) / s.dt_s).round() as u64;
    assert!(
        r.faults_per_corner[1].abs_diff(expected) <= 1,
        "faults {:?}, expected {expected} on FR",
        r.faults_per_corner
    );
    assert_eq!(
        r.faults_per_corner[0] + r.faults_per_corner[2] + r.faults_per_corner[3],
        0,
        "{:?}",
        r.faults_per_corner
    );
    assert!(r.ride.w_mean.is_finite());
}

/// The run loop prepares a model it is handed by reference (`&mut`, as the command line hands
/// its boxed model): the exact step of the starting contact is there before the first step,
/// outside the run's clock, not built in that step.
#[test]
fn the_run_loop_prepares_a_model_handed_to_it_by_reference() {
    let s =
        Scenario::load(Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/paper.toml"))
            .unwrap();
    let p = honker::app::jobs::vehicle_params(&s).unwrap();
    let road = honker::model::road_for(&s, &p).unwrap();
    let mut boxed = Box::new(ReferenceModel::new(p, road, [s.seat_x_m, s.seat_y_m]));
    assert_eq!(boxed.exact_form(), None, "a new model has no exact step yet");
    let ctrl = honker::app::jobs::make_controller("wheel-load", &s, &p).unwrap();
    let r = honker::model::sim::Runner::new(boxed.as_mut(), &p, &s, ctrl, "reference");
    assert_eq!(
        r.plant.exact_form(),
        Some(honker::model::reference::ExactForm::Split),
        "the run loop's model before its first step: no exact step built"
    );
}

/// The exact step built before the run (`Plant::prepare`, outside the run's clock) is the one
/// the first step would build: a prepared model, one prepared for another step size, and one
/// that builds its step in its first step take the same steps to the bit, on a rig that lifts
/// a wheel (other contact configurations built as they are met).
#[test]
fn a_model_prepared_before_its_run_steps_as_one_that_is_not() {
    let p = VehicleParams::default();
    let dt = 0.0005;
    let road = || Road::sine(0.08, 2.0 * PI * 9.0, [0.0, PI, PI / 2.0, 1.5 * PI], 0.2);
    let mut lazy = ReferenceModel::new(p, road(), [0.3, 0.35]);
    let mut prepared = ReferenceModel::new(p, road(), [0.3, 0.35]);
    prepared.prepare(dt);
    let mut stale = ReferenceModel::new(p, road(), [0.3, 0.35]);
    stale.prepare(2.0 * dt);
    let mut airborne_steps = 0;
    for k in 0..4000 {
        let f = [300.0 * (k as f64 * 0.01).sin(), -150.0, 80.0, 0.0];
        for m in [&mut lazy, &mut prepared, &mut stale] {
            m.step(&f, dt);
        }
        let bits = |m: &ReferenceModel| {
            let (q, qd) = (m.q(), m.qd());
            q.iter().chain(&qd).map(|x| x.to_bits()).collect::<Vec<_>>()
        };
        assert_eq!(bits(&prepared), bits(&lazy), "prepared, step {k}");
        assert_eq!(bits(&stale), bits(&lazy), "prepared for 2 dt, step {k}");
        airborne_steps += lazy.truth().airborne.iter().any(|&a| a) as usize;
    }
    assert!(airborne_steps > 0, "the rig lifted no wheel: the test needs one");
}
