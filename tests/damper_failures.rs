//! Damper-failure detection (`mrd::monitor`): a coil that fails (the damper stays at its
//! zero-current force) or a damper that loses its oil (no force), injected 20 s into a run on the
//! class C road at 60 km/h with the paper-sim MR dampers on both axles, is found at the right
//! corner and of the right kind within [`LATEST_S`] with exact sensors; the corner goes to its
//! fail-safe current while the others keep control, so that W stays below the all-fail-safe
//! car's. With noisy sensors (0.01 m/s on every velocity) the monitor's floor rises with the
//! noise: a lost oil is still found within twice [`LATEST_S`], a failed coil (a smaller change of force)
//! at the right corner within [`LATEST_NOISY_S`], its kind not always told from a lost oil. With
//! the monitor on and nothing injected, nothing is declared: every controller, with and without
//! sensor noise, on the road and the paper's sine rig.

use std::path::Path;

use honker::input::scenario::Scenario;
use mrd::monitor::{DamperFailure, PERSISTENT_WINDOWS, WINDOW_S};

/// The latest a failure may be declared after it starts, s: the windows a hypothesis must explain
/// in a row, plus the window it started in.
const LATEST_S: f64 = (PERSISTENT_WINDOWS as f64 + 1.0) * WINDOW_S;
/// The latest a failed coil is found with noisy sensors, s (measured: 0.6 to 8.2 s over the four
/// corners with wheel-load and clipped-lq).
const LATEST_NOISY_S: f64 = 10.0;
const NOISE: &str =
    "[sensors]\nnoise_velocity_mps = 0.01\nnoise_force_n = 50.0\nnoise_accel_mps2 = 0.3\n";

fn scenario(extra: &str) -> Scenario {
    let base = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/class-c-60kmh-paper-sim.toml"),
    )
    .unwrap();
    let text = format!("{base}\n{extra}");
    Scenario::parse(
        "damper-failure.toml",
        &text,
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios"),
    )
    .unwrap()
}

fn injected(corner: &str, kind: &str) -> String {
    format!(
        "[damper_faults]\nmonitor = true\ninject_corner = \"{corner}\"\ninject_kind = \"{kind}\"\ninject_from_s = 20.0\n"
    )
}

#[test]
fn every_corner_s_coil_and_oil_failures_are_found_in_time_and_w_stays_below_fail_safe() {
    let soft = honker::app::jobs::w_mean(&scenario(""), "soft", "reference").unwrap();
    for (i, corner) in mrd::control::CORNER_NAMES.iter().enumerate() {
        for (kind, want) in [("coil", DamperFailure::Coil), ("oil", DamperFailure::Oil)] {
            let s = scenario(&injected(corner, kind));
            for model in ["reference", "rapier"] {
                if model == "rapier" && i != 0 && i != 3 {
                    continue; // rapier: the front left and the rear right corners
                }
                let r = honker::app::jobs::summary(&s, "wheel-load", model).unwrap();
                let what = format!("{kind} failure at {corner} on {model}");
                let mut others = r.damper_failures;
                others[i] = None;
                assert_eq!(others, [None; 4], "{what}: another corner declared: {r:?}");
                assert_eq!(r.damper_failures[i], Some(want), "{what}: {r:?}");
                let t = r.damper_failure_detected_s[i].expect("a detection time");
                eprintln!(
                    "{what}: declared after {:.1} s, mean W {:.4} (all fail-safe {soft:.4})",
                    t - 20.0,
                    r.ride.w_mean
                );
                assert!(
                    t > 20.0 && t <= 20.0 + LATEST_S + 1e-9,
                    "{what}: declared at {t} s (injected at 20 s, latest {LATEST_S} s after)"
                );
                assert!(
                    r.faults_per_corner[i] > 0
                        && r.faults_per_corner.iter().sum::<u64>() == r.faults_per_corner[i],
                    "{what}: only the failed corner goes to its fail-safe: {:?}",
                    r.faults_per_corner
                );
                assert!(
                    r.ride.w_mean < soft,
                    "{what}: mean W {} not below the all-fail-safe car's {soft}",
                    r.ride.w_mean
                );
            }
        }
    }
}

#[test]
fn with_noisy_sensors_failures_are_found_at_the_right_corner() {
    for (i, corner) in mrd::control::CORNER_NAMES.iter().enumerate() {
        for (kind, latest) in [("oil", 2.0 * LATEST_S), ("coil", LATEST_NOISY_S)] {
            let s = scenario(&format!("{NOISE}{}", injected(corner, kind)));
            let r = honker::app::jobs::summary(&s, "wheel-load", "reference").unwrap();
            let what = format!("{kind} failure at {corner}, noisy sensors");
            let mut others = r.damper_failures;
            others[i] = None;
            assert_eq!(others, [None; 4], "{what}: another corner declared: {r:?}");
            assert!(r.damper_failures[i].is_some(), "{what}: not found: {r:?}");
            if kind == "oil" {
                assert_eq!(r.damper_failures[i], Some(DamperFailure::Oil), "{what}");
            }
            let t = r.damper_failure_detected_s[i].expect("a detection time");
            eprintln!("{what}: declared {:?} after {:.1} s", r.damper_failures[i], t - 20.0);
            assert!(
                t > 20.0 && t <= 20.0 + latest + 1e-9,
                "{what}: declared at {t} s (injected at 20 s, latest {latest} s after)"
            );
        }
    }
}

#[test]
fn with_nothing_injected_the_monitor_declares_nothing() {
    let noise = NOISE;
    let paper = {
        let mut s = Scenario::paper();
        s.damper_monitor = true;
        s
    };
    for (tag, s) in [
        ("class C road", scenario("[damper_faults]\nmonitor = true\n")),
        (
            "class C road, noisy sensors",
            scenario(&format!("{noise}[damper_faults]\nmonitor = true\n")),
        ),
        ("paper sine rig", paper),
    ] {
        for c in ["passive", "wheel-load", "clipped-lq", "skyhook", "groundhook", "soft", "firm"] {
            for model in ["reference", "rapier", "bevy"] {
                if model != "reference" && c != "wheel-load" {
                    continue;
                }
                let r = honker::app::jobs::summary(&s, c, model).unwrap();
                assert_eq!(
                    r.damper_failures, [None; 4],
                    "{tag}, {c} on {model}: a healthy vehicle was declared failed at {:?}",
                    r.damper_failure_detected_s
                );
            }
        }
    }
}

#[test]
fn an_incomplete_injection_or_the_bevy_model_is_a_one_line_error() {
    let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios");
    let text = std::fs::read_to_string(base.join("class-c-60kmh-paper-sim.toml")).unwrap();
    let e = Scenario::parse(
        "f.toml",
        &format!("{text}\n[damper_faults]\ninject_corner = \"FL\"\n"),
        &base,
    )
    .unwrap_err();
    assert!(e.to_string().contains("damper_faults.inject_corner"), "{e}");
    let e = Scenario::parse("f.toml", &format!("{text}\n{}", injected("FL", "rust")), &base)
        .unwrap_err();
    assert!(e.to_string().contains("damper_faults.inject_kind"), "{e}");
    let s = scenario(&injected("FL", "coil"));
    let e = honker::app::jobs::summary(&s, "wheel-load", "bevy").unwrap_err();
    assert!(e.to_string().contains("damper_faults.inject_corner"), "{e}");
    assert_eq!(e.exit_code(), 2, "{e}");
}
