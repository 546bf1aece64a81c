//! Controllers: the paper's wheel-load projection, the baselines' sign tables, fault handling.

use mrd::control::{
    controller_by_name, Command, Controller, ControllerConfig, CornerSensors, SeatMass, Sensors,
    Skyhook, SkyhookMode, WheelLoad, WheelLoadConfig, CONTROLLER_NAMES,
};
use mrd::damper::{AnyDamper, DamperFile, DamperLaw};

fn law(name: &str) -> AnyDamper {
    DamperFile::load(format!("{}/../assets/dampers/{name}.toml", env!("CARGO_MANIFEST_DIR")))
        .unwrap_or_else(|e| panic!("{e}"))
        .law
}

fn sensors(v: f64, spring_n: f64, accel: f64) -> Sensors {
    let c = CornerSensors {
        damper_velocity_mps: v,
        spring_deflection_m: spring_n / 52_000.0,
        spring_force_n: spring_n,
        seat_accel_mps2: accel,
        body_velocity_mps: v,
        axle_velocity_mps: 0.0,
    };
    Sensors { dt_s: 0.0005, corners: [c; 4], road_ahead_m: None }
}

fn run(ctrl: &mut dyn Controller, s: &Sensors, d: &AnyDamper) -> Command {
    let mut out = Command::default();
    ctrl.step(s, &[d.clone(), d.clone(), d.clone(), d.clone()], &mut out);
    out
}

#[test]
fn wheel_load_gives_the_zeroing_force_inside_omega_and_the_nearer_bound_outside() {
    let d = law("paper-sim");
    let v = 0.3;
    let omega = d.allowed(v);
    let mut wl = WheelLoad::new(WheelLoadConfig::default());
    // Inside: T_w = -S + (m01/2) a = 5000 + 50 * 20 = 6000 N.
    let out = run(&mut wl, &sensors(v, -5000.0, 20.0), &d);
    for c in out.corners {
        assert!((c.wanted_n - 6000.0).abs() < 1e-9, "wanted {} N, expected 6000 N", c.wanted_n);
        assert!(
            (c.force_n - 6000.0).abs() < 6000.0 * 1e-6,
            "force {} N, expected 6000 N",
            c.force_n
        );
        assert!(c.current_a > 0.0 && c.current_a < 2.0, "current {} A", c.current_a);
        assert!(!c.fault);
    }
    // Above Omega: the largest force, 2 A; below it: the smallest force, 0 A.
    for (reading, edge, force, current) in
        [(-30_000.0, "max", omega.max_n, 2.0), (2_000.0, "min", omega.min_n, 0.0)]
    {
        let out = run(&mut wl, &sensors(v, reading, 0.0), &d);
        for c in out.corners {
            assert!((c.force_n - force).abs() < 1e-9, "force {} N, {edge} {force} N", c.force_n,);
            assert_eq!(c.current_a, current);
        }
    }
}

#[test]
fn exact_seat_mass_maps_axle_heave_and_roll_onto_the_seats() {
    let cfg = WheelLoadConfig { seat_mass: SeatMass::Exact, ..Default::default() };
    let wl = WheelLoad::new(cfg);
    // Pure heave: each seat carries half the axle.
    let f = wl.seat_inertial_forces(&[2.0, 2.0, 0.0, 0.0], &[true; 4]);
    assert!((f[0] - 100.0).abs() < 1e-9 && (f[1] - 100.0).abs() < 1e-9, "heave: {f:?}");
    // Pure roll a = ±b phi'': the seat pair is the roll moment J phi'' over the lever 2b.
    let b = cfg.seat_half_spacing_m;
    let phi_dd = 3.0;
    let f = wl.seat_inertial_forces(&[b * phi_dd, -b * phi_dd, 0.0, 0.0], &[true; 4]);
    let moment = (f[0] - f[1]) * b;
    assert!(
        (moment - 64.0 * phi_dd).abs() < 1e-9,
        "roll moment {moment} N m, J phi'' = {}",
        64.0 * phi_dd
    );
    assert!((f[0] + f[1]).abs() < 1e-9, "roll gives net heave force {}", f[0] + f[1]);
}

#[test]
fn skyhook_and_groundhook_follow_their_sign_tables() {
    let d = law("hardware-like");
    let cfg = ControllerConfig::default();
    for (vb, va) in [(0.4, 0.1), (0.4, 0.6), (-0.4, -0.1), (-0.4, -0.6), (0.2, -0.3), (-0.2, 0.3)] {
        let c = CornerSensors {
            damper_velocity_mps: vb - va,
            body_velocity_mps: vb,
            axle_velocity_mps: va,
            ..Default::default()
        };
        let s = Sensors { dt_s: 0.0005, corners: [c; 4], road_ahead_m: None };
        let vrel: f64 = vb - va;
        let mut sky = Skyhook::new(cfg.skyhook_c_nspm, SkyhookMode::OnOff);
        let sky_i = run(&mut sky, &s, &d).corners[0].current_a;
        let expect_sky = if vb * vrel > 0.0 { 2.0 } else { 0.0 };
        assert_eq!(sky_i, expect_sky, "skyhook at v_body {vb}, v_axle {va}: {sky_i} A");
        let mut gh = controller_by_name("groundhook", &cfg).unwrap();
        let gh_i = run(gh.as_mut(), &s, &d).corners[0].current_a;
        let expect_gh = if -va * vrel > 0.0 { 2.0 } else { 0.0 };
        assert_eq!(gh_i, expect_gh, "groundhook at v_body {vb}, v_axle {va}: {gh_i} A");
        // Continuous skyhook: c v_body when on, projected; the least force when off.
        let mut cont = Skyhook::new(cfg.skyhook_c_nspm, SkyhookMode::Continuous);
        let out = run(&mut cont, &s, &d).corners[0];
        let omega = d.allowed(vrel);
        let expect = if vb * vrel > 0.0 {
            omega.project(cfg.skyhook_c_nspm * vb)
        } else {
            omega.project(0.0)
        };
        assert!(
            (out.force_n - expect).abs() < 1e-3 * expect.abs().max(1.0),
            "continuous skyhook {} N vs {expect} N",
            out.force_n
        );
    }
}

#[test]
fn nan_in_any_sensor_field_gives_fail_safe_current_and_a_fault_on_that_corner_only() {
    let d = law("hardware-like");
    let cfg = ControllerConfig::default();
    for name in CONTROLLER_NAMES {
        for field in 0..6 {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let mut ctrl = controller_by_name(name, &cfg).unwrap();
                let mut s = sensors(0.3, -4000.0, 5.0);
                let c = &mut s.corners[1];
                match field {
                    0 => c.damper_velocity_mps = bad,
                    1 => c.spring_deflection_m = bad,
                    2 => c.spring_force_n = bad,
                    3 => c.seat_accel_mps2 = bad,
                    4 => c.body_velocity_mps = bad,
                    _ => c.axle_velocity_mps = bad,
                }
                let mut out = Command::default();
                out.corners[1].current_a = 1.5;
                ctrl.step(&s, &[d.clone(), d.clone(), d.clone(), d.clone()], &mut out);
                let c1 = out.corners[1];
                assert!(c1.fault, "{name}: field {field} = {bad} not flagged");
                assert_eq!(
                    c1.current_a, 0.0,
                    "{name}: field {field} = {bad} gives {} A",
                    c1.current_a
                );
                assert!(c1.force_n.is_finite(), "{name}: force {} N", c1.force_n);
                assert_eq!(out.faults, 1, "{name}: {} faults", out.faults);
                for i in [0, 2, 3] {
                    assert!(
                        !out.corners[i].fault,
                        "{name}: corner {i} faulted by corner 1's sensor"
                    );
                    assert!(out.corners[i].force_n.is_finite());
                }
            }
        }
    }
}

/// Finite readings however large or small are readings, not faults: only NaN and the infinities
/// are (`f64::MAX - f64::MAX` is 0, the test the sensors' check rests on).
#[test]
fn extreme_finite_sensor_values_are_not_faults() {
    use mrd::control::CornerSensors;
    for x in [f64::MAX, -f64::MAX, f64::MIN_POSITIVE, 5e-324, -0.0, 1e300] {
        for field in 0..6 {
            let mut c = CornerSensors::default();
            let f = match field {
                0 => &mut c.damper_velocity_mps,
                1 => &mut c.spring_deflection_m,
                2 => &mut c.spring_force_n,
                3 => &mut c.seat_accel_mps2,
                4 => &mut c.body_velocity_mps,
                _ => &mut c.axle_velocity_mps,
            };
            *f = x;
            assert!(c.is_finite(), "field {field} = {x:e} taken for a fault");
        }
    }
    let all_max = CornerSensors {
        damper_velocity_mps: f64::MAX,
        spring_deflection_m: f64::MAX,
        spring_force_n: f64::MAX,
        seat_accel_mps2: f64::MAX,
        body_velocity_mps: f64::MAX,
        axle_velocity_mps: f64::MAX,
    };
    assert!(all_max.is_finite(), "six f64::MAX readings taken for a fault");
}

#[test]
fn passive_is_the_stock_linear_damper() {
    let cfg = ControllerConfig::default();
    let mut p = controller_by_name("passive", &cfg).unwrap();
    assert_eq!(p.passive_coefficient_nspm(), Some(6645.0));
    let stock = AnyDamper::stock();
    let out = run(p.as_mut(), &sensors(0.2, 0.0, 0.0), &stock);
    assert!((out.corners[0].force_n - 6645.0 * 0.2).abs() < 1e-9, "{}", out.corners[0].force_n);
    for name in CONTROLLER_NAMES {
        assert!(controller_by_name(name, &cfg).is_some(), "{name} unknown");
    }
    assert!(controller_by_name("clairvoyant", &cfg).is_none());
}

#[test]
fn soft_and_firm_hold_their_currents() {
    let d = law("hardware-like");
    let cfg = ControllerConfig::default();
    for (name, i) in [("soft", 0.0), ("firm", 2.0)] {
        let mut c = controller_by_name(name, &cfg).unwrap();
        let out = run(c.as_mut(), &sensors(-0.4, 100.0, 1.0), &d);
        assert!(out.corners.iter().all(|c| c.current_a == i), "{name}: {:?}", out.corners);
    }
}
