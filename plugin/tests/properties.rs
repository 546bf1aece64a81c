//! Property tests (proptest, a fixed seed so that CI is repeatable): the damper laws and the
//! controllers for any finite input, and the fail-safe for any non-finite one.
//!
//! Longer runs for developers: `PROPTEST_CASES=100000 cargo test --release -p mrd --test
//! properties` (the seed is fixed by `PROPTEST_RNG_SEED`, default 0 here).

use mrd::control::{
    controller_by_name, Command, ControllerConfig, CornerSensors, Sensors, CONTROLLER_NAMES,
};
use mrd::damper::{AnyDamper, DamperFile, DamperLaw};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

/// The memoryless shipped laws (Bouc-Wen's force depends on its history: its dissipation is
/// checked per cycle in `damper_laws.rs`).
const LAWS: [&str; 5] = ["paper-sim", "hardware-like", "bingham", "stock", PAPER_SIM_MAP];

/// `paper-sim` as a force map (`type = "map"`).
const PAPER_SIM_MAP: &str =
    concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/dampers/paper-sim-map.toml");

fn law(name: &str) -> AnyDamper {
    DamperFile::named_or_file(name).unwrap().law
}

fn runner() -> TestRunner {
    let cases = std::env::var("PROPTEST_CASES").ok().and_then(|c| c.parse().ok()).unwrap_or(2000);
    let seed: u64 =
        std::env::var("PROPTEST_RNG_SEED").ok().and_then(|c| c.parse().ok()).unwrap_or(0);
    let mut bytes = [0u8; 32];
    bytes[..8].copy_from_slice(&seed.to_le_bytes());
    TestRunner::new_with_rng(
        Config { cases, failure_persistence: None, ..Config::default() },
        TestRng::from_seed(RngAlgorithm::ChaCha, &bytes),
    )
}

/// F v >= 0 (a semi-active damper only dissipates), F inside Omega(v), and the inverse gives a
/// current in range whose force is the wanted one's projection onto Omega(v).
#[test]
fn damper_laws_dissipate_stay_in_omega_and_invert_to_the_projection() {
    for name in LAWS {
        let l = law(name);
        let [lo, hi] = l.current_range();
        let mut r = runner();
        r.run(&(-3.0f64..3.0, 0.0f64..1.0, -2e5f64..2e5), |(v, frac, wanted)| {
            let i = lo + frac * (hi - lo);
            let f = l.force(v, i);
            prop_assert!(f.is_finite() && f * v >= -1e-9, "{name}: F {f} N at v {v} m/s, {i} A");
            let omega = l.allowed(v);
            prop_assert!(omega.contains(f), "{name}: F {f} N outside Omega {omega:?} at v {v}");
            let c = l.current_for(v, wanted, lo);
            prop_assert!((lo..=hi).contains(&c), "{name}: inverse gave {c} A");
            if v.abs() > 1e-3 {
                let got = l.force(v, c);
                let want = omega.project(wanted);
                // The inverse interpolates the tabulated currents: 1 N or 1e-6 of the force.
                prop_assert!(
                    (got - want).abs() <= 1.0 + 1e-6 * want.abs(),
                    "{name}: v {v}, wanted {wanted} N: inverse gives {got} N, projection {want} N"
                );
            }
            Ok(())
        })
        .unwrap();
    }
}

fn corner() -> impl Strategy<Value = CornerSensors> {
    (-3.0f64..3.0, -0.2f64..0.2, -2e4f64..2e4, -200.0f64..200.0, -3.0f64..3.0, -3.0f64..3.0)
        .prop_map(|(v, u, s, a, b, x)| CornerSensors {
            damper_velocity_mps: v,
            spring_deflection_m: u,
            spring_force_n: s,
            seat_accel_mps2: a,
            body_velocity_mps: b,
            axle_velocity_mps: x,
        })
}

/// For any finite sensors every controller's force is inside Omega(v) with its current in range;
/// a corner with a NaN or infinite reading goes to its fail-safe current and counts a fault, the
/// others keep control.
#[test]
fn controllers_stay_in_omega_and_fail_safe_on_bad_readings() {
    let cfg = ControllerConfig::default();
    // the paper's law at the front, the same as a force map at the rear
    let (l, m) = (law("paper-sim"), law(PAPER_SIM_MAP));
    let dampers = [l.clone(), l.clone(), m.clone(), m];
    for name in CONTROLLER_NAMES {
        if name == "mpc" {
            continue; // a quadratic program per step: covered by its own tests, too slow here
        }
        // The controller keeps its state (filters, estimators) from case to case: any sequence of
        // readings must keep it inside Omega.
        let ctrl = std::cell::RefCell::new(controller_by_name(name, &cfg).unwrap());
        let out = std::cell::RefCell::new(Command::default());
        let mut r = runner();
        let bad = prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY)];
        r.run(
            &([corner(), corner(), corner(), corner()], 0usize..5, 0usize..6, bad),
            |(corners, broken, field, value)| {
                let mut s = Sensors { dt_s: 5e-4, corners, road_ahead_m: None };
                if broken < 4 {
                    let c = &mut s.corners[broken];
                    *[
                        &mut c.damper_velocity_mps,
                        &mut c.spring_deflection_m,
                        &mut c.spring_force_n,
                        &mut c.seat_accel_mps2,
                        &mut c.body_velocity_mps,
                        &mut c.axle_velocity_mps,
                    ][field] = value;
                }
                let mut out = out.borrow_mut();
                ctrl.borrow_mut().step(&s, &dampers, &mut out);
                for (i, law) in dampers.iter().enumerate() {
                    let c = out.corners[i];
                    let [lo, hi] = law.current_range();
                    prop_assert!((lo..=hi).contains(&c.current_a), "{name}: {c:?}");
                    if i == broken {
                        prop_assert!(
                            c.fault && c.current_a == law.fail_safe_current(),
                            "{name}: corner {i} with a bad reading: {c:?}"
                        );
                    } else {
                        prop_assert!(!c.fault, "{name}: healthy corner {i} faulted: {c:?}");
                        let v = s.corners[i].damper_velocity_mps;
                        prop_assert!(
                            law.allowed(v).contains(c.force_n),
                            "{name}: corner {i} force {} N outside Omega at v {v}",
                            c.force_n
                        );
                    }
                }
                Ok(())
            },
        )
        .unwrap();
    }
}
