//! The model-based controllers against the stock passive damper on roads.
//!
//! The figures asked of `clipped-lq` (at most 0.90 x the stock damper's mean W with the coil lag,
//! 0.80 x without, on offroad-1, offroad-2 and class-c-60kmh with `paper-sim` on all four
//! corners) are the contract; each figure is also pinned at its measured value. Its one tuned weight (`force_weight`) was
//! chosen on the training roads of `assets/tune/`, none of which is tested here, so these are
//! out-of-sample figures. The `paper-sim` damper's allowed set contains the stock damper's force at
//! every velocity: "behave like the stock damper" is admissible, and a controller doing worse
//! would be at fault.

use std::path::Path;

use honker::input::scenario::{parse_set, Scenario};

mod common;

fn scenario(name: &str, sets: &[&str]) -> Scenario {
    let sets: Vec<_> = sets.iter().map(|s| parse_set(s).unwrap()).collect();
    Scenario::load_with(Path::new(env!("CARGO_MANIFEST_DIR")).join("assets").join(name), &sets)
        .unwrap_or_else(|e| panic!("{e}"))
}

fn w_mean(s: &Scenario, controller: &str) -> f64 {
    let r = honker::app::jobs::summary(s, controller, "reference").unwrap();
    assert_eq!(r.faults, 0, "{}: {controller} faulted", s.name);
    assert!(r.ride.w_mean.is_finite());
    r.ride.w_mean
}

/// A controller's ratio to passive within 2 % either way of its pinned measurement: a slide and a
/// gain both show, and a pin is moved on purpose. (Runs are deterministic; 2 % leaves room for
/// another CPU's or compiler's rounding of the same arithmetic, far above it.)
const PIN: f64 = 0.02;

/// Every case's figure against its pin, all printed, failing after the last.
fn check_pins(what: &str, measured: &[(String, f64, f64)]) {
    let mut bad = Vec::new();
    for (tag, ratio, pinned) in measured {
        let ok = (ratio / pinned - 1.0).abs() <= PIN;
        eprintln!(
            "{what}: {tag}: {ratio:.4} x passive, pinned {pinned} {}",
            if ok { "" } else { "OUT" }
        );
        if !ok {
            bad.push(format!("{tag}: {ratio:.4} against {pinned}"));
        }
    }
    assert!(bad.is_empty(), "{what}: outside 2 % of the pins: {bad:?}");
}

#[test]
fn clipped_lq_and_mpc_beat_the_stock_damper_on_the_three_roads() {
    // (road, lag, clipped-lq pinned, mpc pinned), measured
    let pins = [
        ("offroad-1", "true", 0.8166, 0.8189),
        ("offroad-1", "false", 0.7036, 0.7062),
        ("offroad-2", "true", 0.8385, 0.8407),
        ("offroad-2", "false", 0.7218, 0.7244),
        ("class-c-60kmh", "true", 0.8366, 0.8378),
        ("class-c-60kmh", "false", 0.7355, 0.7355),
    ];
    let mut measured = Vec::new();
    for (road, lag, lq_pin, mpc_pin) in pins {
        let file = format!("scenarios/{road}-paper-sim.toml");
        let passive = w_mean(&scenario(&file, &[]), "passive");
        let s = scenario(&file, &[&format!("dampers.lag={lag}")]);
        // the contract: at most 0.90 x passive with the coil lag, 0.80 x without
        let limit = if lag == "true" { 0.90 } else { 0.80 };
        for (controller, pin) in [("clipped-lq", lq_pin), ("mpc", mpc_pin)] {
            let ratio = w_mean(&s, controller) / passive;
            assert!(
                ratio <= limit,
                "{road}, lag {lag}: {controller} {ratio:.3} x passive {passive:.4} (at most {limit})"
            );
            measured.push((format!("{road}, lag {lag}, {controller}"), ratio, pin));
        }
    }
    check_pins("the three roads", &measured);
}

/// Roads the controller was not tuned on: ISO classes C to F, 10 to 60 km/h, new seeds, and an
/// imported CSV profile. Never worse than passive; on rough roads (class D and up) at most 0.95 x;
/// each at its pinned measurement.
#[test]
fn clipped_lq_on_roads_it_was_not_tuned_on() {
    let dir = std::env::temp_dir().join(format!("honker-unseen-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("class-d.csv");
    let (ok, err) = common::honker_cli(&[
        "terrain",
        "--class",
        "D",
        "--length-m",
        "400",
        "--dx-m",
        "0.05",
        "--seed",
        "77",
        "--out",
        csv.to_str().unwrap(),
    ]);
    assert!(ok, "honker terrain: {err}");
    // (class, rough, pinned at 10, 30, 60 km/h), measured
    let pins = [
        ("C", false, [0.8090, 0.8377, 0.8259]),
        ("D", true, [0.8060, 0.8413, 0.8324]),
        ("E", true, [0.8030, 0.8441, 0.8429]),
        ("F", true, [0.8029, 0.8626, 0.8740]),
    ];
    let mut cases: Vec<(String, Vec<String>, bool, f64)> = Vec::new();
    for (class, rough, pinned) in pins {
        for (k, (kmh, seed)) in [(10.0, 41), (30.0, 42), (60.0, 43)].into_iter().enumerate() {
            let v: f64 = kmh / 3.6;
            cases.push((
                format!("class {class} at {kmh} km/h, seed {seed}"),
                vec![
                    format!("excitation.terrain.class=\"{class}\""),
                    format!("excitation.terrain.seed={seed}"),
                    format!("excitation.speed_mps={v}"),
                    "excitation.terrain.length_m=560.0".into(),
                    "duration_s=25.0".into(),
                ],
                rough,
                pinned[k],
            ));
        }
    }
    cases.push((
        "imported CSV, class D at 20 km/h".into(),
        vec![
            format!("excitation.terrain={{ file = \"{}\" }}", csv.display()),
            format!("excitation.speed_mps={}", 20.0 / 3.6),
            "duration_s=25.0".into(),
        ],
        true,
        0.8196,
    ));
    let mut measured = Vec::new();
    for (tag, sets, rough, pinned) in &cases {
        let sets: Vec<&str> = sets.iter().map(|s| s.as_str()).collect();
        let s = scenario("tune/train-d-25kmh.toml", &sets);
        let (p, lq) = (w_mean(&s, "passive"), w_mean(&s, "clipped-lq"));
        let ratio = lq / p;
        let limit = if *rough { 0.95 } else { 1.0 };
        assert!(
            ratio <= limit,
            "{tag}: clipped-lq {lq:.4} = {ratio:.3} x passive {p:.4} (at most {limit})"
        );
        measured.push((tag.clone(), ratio, *pinned));
    }
    check_pins("unseen roads", &measured);
}

/// Error RMS of the estimated tyre-load change over its own RMS, per wheel, after `settle_s`.
fn estimate_error(s: &Scenario) -> [f64; 4] {
    let mut mem = honker::model::sim::MemoryRecorder::new(1);
    honker::app::jobs::run(
        s,
        "clipped-lq",
        "reference",
        honker::app::jobs::RunOptions::default().memory(&mut mem),
    )
    .unwrap();
    let rows: Vec<_> = mem.rows.iter().filter(|r| r.t_s >= s.settle_s).collect();
    [0, 1, 2, 3].map(|i| {
        let e: f64 = rows.iter().map(|r| (r.dn_hat_n[i] - r.dn_n[i]).powi(2)).sum();
        let d: f64 = rows.iter().map(|r| r.dn_n[i].powi(2)).sum();
        (e / d).sqrt()
    })
}

/// The Kalman estimator of `clipped-lq` sees spring deflections, damper velocities, body
/// velocities and seat accelerations with noise (standard deviations 0.5 mm, 0.01 m/s,
/// 0.5 m/s²), not the tyre loads: its estimate of each tyre-load change has an error RMS below
/// 30 % of that change's RMS on offroad-1. A seat accelerometer that fails mid-run drops out of the
/// estimate, which goes on from the other sensors and the model: below 45 % on that wheel.
/// Measured: 0.15-0.20 healthy, 0.28 on the failed wheel; the bounds leave about half as much
/// again for other noise draws. What the estimate cannot see is the road's short-wave roughness
/// acting through the tyre's damping within a step.
#[test]
fn the_estimator_tracks_the_tyre_loads_from_noisy_sensors() {
    let noisy = [
        "sensors.noise_velocity_mps=0.01",
        "sensors.noise_accel_mps2=0.5",
        "sensors.noise_deflection_m=0.0005",
        "duration_s=30.0",
    ];
    let s = scenario("scenarios/offroad-1-paper-sim.toml", &noisy);
    let e = estimate_error(&s);
    for (i, e) in e.iter().enumerate() {
        assert!(*e < 0.30, "wheel {i}: error RMS {e:.3} of the tyre-load change's RMS ({e:?})");
    }
    let mut failed = noisy.to_vec();
    failed.extend(["sensors.fault_corner=\"FL\"", "sensors.fault_from_s=2.0"]);
    let s = scenario("scenarios/offroad-1-paper-sim.toml", &failed);
    let f = estimate_error(&s);
    assert!(f[0] < 0.45, "FL accelerometer failed: error RMS {:.3} ({f:?})", f[0]);
    for i in 1..4 {
        assert!(f[i] < 0.30, "wheel {i} with FL failed: {:.3} ({f:?})", f[i]);
    }
    eprintln!("estimate error RMS / dN RMS: healthy {e:.3?}, FL accelerometer failed {f:.3?}");
}

/// A look-ahead road sensor 1 m ahead of the front axle (noise-free, then 5 mm of noise) lets
/// `clipped-lq` preview the front axle as it previews the rear: lower mean W on offroad-1 than
/// without one, and a noisy sensor still no worse than none by more than its noise costs. On the
/// rig there is no road to look at: a one-line error.
#[test]
fn a_look_ahead_sensor_previews_the_front_axle() {
    let file = "scenarios/offroad-1-paper-sim.toml";
    let none = w_mean(&scenario(file, &["duration_s=30.0"]), "clipped-lq");
    let clean =
        w_mean(&scenario(file, &["duration_s=30.0", "sensors.look_ahead_m=1.0"]), "clipped-lq");
    let noisy = w_mean(
        &scenario(
            file,
            &["duration_s=30.0", "sensors.look_ahead_m=1.0", "sensors.look_ahead_noise_m=0.002"],
        ),
        "clipped-lq",
    );
    assert!(
        clean < 0.97 * none,
        "look-ahead {clean:.4} against none {none:.4} (at least 3 % better)"
    );
    assert!(noisy < none, "2 mm noise: {noisy:.4} against none {none:.4}");
    let sets = [parse_set("sensors.look_ahead_m=1.0").unwrap()];
    let e = Scenario::load_with(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/paper.toml"),
        &sets,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("sensors.look_ahead_m"), "{e}");
}

/// `nmpc` with a look-ahead road sensor 5 m ahead of the front axle (2 mm of noise) on the
/// three judged roads (60 s, paper-sim, the coil lag on): within 10 % of `honker bound`'s best
/// admissible command found with the whole road known (0.0415, 0.0348, 0.0515, measured by
/// `cargo run --release --example preview`), and pinned at its own measured figures (0.638,
/// 0.655, 0.699 x passive) within 2 % either way; always below `clipped-lq` with the same sensor.
#[test]
fn nmpc_with_a_look_ahead_sensor_comes_within_a_tenth_of_the_bound() {
    let sensor = ["sensors.look_ahead_m=5.0", "sensors.look_ahead_noise_m=0.002"];
    for (road, bound, pinned) in [
        ("offroad-1", 0.0415, 0.638),
        ("offroad-2", 0.0348, 0.655),
        ("class-c-60kmh", 0.0515, 0.699),
    ] {
        let file = format!("scenarios/{road}-paper-sim.toml");
        let passive = w_mean(&scenario(&file, &[]), "passive");
        let s = scenario(&file, &sensor);
        let w = w_mean(&s, "nmpc");
        let lq = w_mean(&s, "clipped-lq");
        let ratio = w / passive;
        let msg = format!(
            "{road}: nmpc {w:.5} ({ratio:.4} x passive {passive:.5}), clipped-lq {lq:.5}, bound {bound}"
        );
        assert!(w <= 1.10 * bound, "{msg}: not within 10 % of the bound");
        assert!((ratio / pinned - 1.0).abs() <= 0.02, "{msg}: pinned at {pinned} (2 %)");
        assert!(w < lq, "{msg}");
    }
}
