//! One simulated hour on an off-road route: 14.8 km of ISO class D road at 15 km/h ending in 200 m
//! of flat, MR dampers on both axles. Every controller on the reference model, three on rapier,
//! `wheel-load` on bevy: every metric finite and inside what the vehicle can do, memory the same
//! as a minute's run, and in passive mode no energy gained: on the flat after the hour's rough
//! road the vehicle's energy decays.
//!
//! The runs go through the command line (each its own process, so that `peak_rss_mb` is the
//! run's own), at a 1 ms step.

use std::path::PathBuf;

mod common;

/// 14.8 km of class D and 200 m of flat.
const ROUTE: &str = "[[excitation.terrain.section]]
length_m = 14800.0
class = \"D\"
[[excitation.terrain.section]]
length_m = 200.0";

fn dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("honker-hour-{}-{tag}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// One run of the route for `duration_s`: its summary.json.
fn run(tag: &str, duration_s: f64, controller: &str, model: &str) -> serde_json::Value {
    let d = dir(tag);
    let f = d.join("hour.toml");
    std::fs::write(&f, common::road_at_15_kmh(duration_s, ROUTE)).unwrap();
    let out = d.join(format!("{controller}-{model}-{duration_s}"));
    let (ok, err) = common::honker_cli(&[
        "run",
        "--scenario",
        f.to_str().unwrap(),
        "--controller",
        controller,
        "--model",
        model,
        "--out",
        out.to_str().unwrap(),
        "--no-timeseries",
    ]);
    assert!(ok, "{controller} on {model}: {err}");
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

/// Every number of the ride summary finite, mean W below 0.5 (a tyre load change of half the
/// vehicle's weight on average would mean it is bouncing off the road), travel within 0.15 m of
/// static (the URDF's stops are 0.10 m in rebound and 0.08 m in bump at the axle's centre; a seat
/// adds the axle's roll), wheels in the air less than a tenth of the time.
fn check_hour(s: &serde_json::Value, what: &str) {
    let ride = s;
    let num = |k: &str| {
        ride[k].as_f64().unwrap_or_else(|| panic!("{what}: {k} is {} (not finite)", ride[k]))
    };
    let list = |k: &str| -> Vec<f64> {
        ride[k]
            .as_array()
            .unwrap_or_else(|| panic!("{what}: {k} missing"))
            .iter()
            .map(|v| v.as_f64().unwrap_or_else(|| panic!("{what}: {k} holds {v} (not finite)")))
            .collect()
    };
    let w = num("w_mean");
    assert!(w > 0.0 && w < 0.5, "{what}: mean W {w}");
    assert!(num("a_w_mps2").is_finite(), "{what}: a_w");
    for t in list("travel_peak_m") {
        assert!(t <= 0.15, "{what}: peak travel {t} m beyond the stops");
    }
    for x in list("dlc") {
        assert!(x.is_finite() && x >= 0.0, "{what}: DLC {x}");
    }
    let lift: f64 = list("lift_off_s").iter().sum();
    eprintln!(
        "{what}: mean W {w:.4}, a_w {:.3} m/s², peak travel {:.3} m, {lift:.3} s in the air, \
         {:.0}x real time, {:.1} MB",
        num("a_w_mps2"),
        list("travel_peak_m").iter().fold(0.0f64, |a, b| a.max(*b)),
        num("real_time_factor"),
        s["peak_rss_mb"].as_f64().unwrap_or(f64::NAN)
    );
    assert!(lift < 0.1 * 4.0 * 3600.0, "{what}: wheels in the air {lift} s");
}

fn peak_mb(s: &serde_json::Value) -> f64 {
    s["peak_rss_mb"].as_f64().expect("peak_rss_mb (Linux)")
}

#[test]
fn an_hour_off_road_on_the_reference_model_with_every_controller() {
    // (nmpc's hour would take some five minutes at its 11x real time; its plans are the same
    // prediction every 10 ms, held to its minute on roads in tests/controllers_on_roads.rs)
    for c in mrd::control::CONTROLLER_NAMES.iter().filter(|&&c| c != "nmpc") {
        let s = run("reference", 3600.0, c, "reference");
        check_hour(&s, &format!("{c} on reference"));
    }
    // Memory: the hour's process against a minute's of the same route (the road is the same
    // 15 km in both; nothing of the run is kept per step).
    let hour = peak_mb(&run("reference", 3600.0, "wheel-load", "reference"));
    let minute = peak_mb(&run("reference", 60.0, "wheel-load", "reference"));
    assert!(
        hour < minute * 1.1 + 2.0,
        "peak RSS {hour:.1} MB for the hour against {minute:.1} MB for a minute"
    );
}

/// Seconds of the hour some wheel spent off the road.
fn lift_s(s: &serde_json::Value) -> f64 {
    s["lift_off_s"].as_array().expect("lift_off_s").iter().filter_map(|v| v.as_f64()).sum()
}

/// On rapier, against the reference model on the same road: the wheels stay on it (the
/// reference model lifts one for 0.02 s of the hour under `wheel-load`, none otherwise; rapier
/// lost its ground under single steps where parry's heightfield traversal let a ray slip
/// through, 49 s an hour, and its vehicle turned about the vertical by up to 1.2 rad until its
/// heading was held), and the stock and the paper's controllers give the reference model's
/// mean W within 3 % (as on the paper case, tests/rapier_model.rs: rapier steps in f32 and
/// holds its joints by impulses). `clipped-lq`'s observer and gains are the 7-DOF model's, so
/// on rapier it runs on a plant unlike its own: its W is checked for sense only. (The hour's
/// mean hides how far out the vehicle is: with f32 positions rounding its travel it drove 5 %
/// fast 4-8 km out and 6 % slow beyond, and the two halves' W errors nearly cancelled; the
/// distance is checked 9 km out in tests/rapier_model.rs.)
#[test]
fn an_hour_off_road_on_rapier() {
    for c in ["passive", "wheel-load", "clipped-lq"] {
        let s = run("rapier", 3600.0, c, "rapier");
        check_hour(&s, &format!("{c} on rapier"));
        let lift = lift_s(&s);
        assert!(lift < 0.5, "{c} on rapier: wheels off the road {lift} s of the hour");
        if c != "clipped-lq" {
            let r = run("reference", 3600.0, c, "reference");
            let (w, w_ref) = (s["w_mean"].as_f64().unwrap(), r["w_mean"].as_f64().unwrap());
            // (within 0.5 % in every five minutes: held at three times that)
            common::assert_within(
                w,
                w_ref,
                0.015,
                &format!("{c}: mean W, rapier against reference"),
            );
        }
    }
}

#[test]
fn an_hour_off_road_on_bevy_with_flat_memory() {
    let s = run("bevy", 3600.0, "wheel-load", "bevy");
    check_hour(&s, "wheel-load on bevy");
    // The plugin's tyres find the ground as the rapier model's do (a ray cast, and a ball where
    // rays slip through a heightfield's cell edge): the wheels stay on the road.
    let lift = lift_s(&s);
    assert!(lift < 0.5, "bevy: wheels off the road {lift} s of the hour");
    // The reference model's mean W within 0.6 %: measured 0.2 %, and within 0.3 % in every five
    // minutes of the hour. Without the world's origin following the vehicle (f32 positions 9 km
    // out round its travel; `mrd::bevy::FloatingOrigin`) it drove 6 % slow in the hour's second
    // half and its W was 6.5 % low over the hour, 15 % low in its last third.
    let r = run("reference", 3600.0, "wheel-load", "reference");
    let (w, w_ref) = (s["w_mean"].as_f64().unwrap(), r["w_mean"].as_f64().unwrap());
    assert!(
        (w - w_ref).abs() / w_ref < 0.006,
        "wheel-load: mean W {w:.4} on bevy against {w_ref:.4} on the reference model"
    );
    let minute = run("bevy", 60.0, "wheel-load", "bevy");
    let (h, m) = (peak_mb(&s), peak_mb(&minute));
    assert!(
        h < m * 1.1 + 2.0,
        "bevy: peak RSS {h:.1} MB for the hour against {m:.1} MB for a minute"
    );
}

/// Passive dampers cannot add energy: on the last 200 m, flat, the vehicle's mechanical energy
/// (kinetic plus spring and tyre strain, about static equilibrium) at the end of the hour is below
/// what it was as both axles had just reached it, and near rest.
#[test]
fn after_an_hour_passive_dampers_let_the_energy_decay_on_the_flat() {
    let d = dir("energy");
    let f = d.join("hour.toml");
    let energy_at = |t_s: f64| {
        std::fs::write(&f, common::road_at_15_kmh(t_s, ROUTE)).unwrap();
        let s = honker::input::scenario::Scenario::load(&f).unwrap();
        let params = honker::app::jobs::vehicle_params(&s).unwrap();
        let road = honker::model::road_for(&s, &params).unwrap();
        let plant =
            honker::model::reference::ReferenceModel::new(params, road, [s.seat_x_m, s.seat_y_m]);
        let mut ctrl = honker::app::jobs::make_controller("passive", &s, &params).unwrap();
        let (summary, plant) = honker::model::sim::run(
            plant,
            &params,
            &s,
            ctrl.as_mut(),
            "reference",
            None,
            &mut |_| {},
        )
        .unwrap();
        assert!(summary.ride.w_mean.is_finite(), "{t_s} s: {summary:?}");
        plant.energy_j()
    };
    // The flat starts at 20 m of run-in + 14 800 m: the rear axle, starting at x = 0, reaches it
    // at 3 556.8 s.
    let (e1, e2) = (energy_at(3558.0), energy_at(3600.0));
    eprintln!("passive, reference: energy {e1:.4e} J at 3558 s, {e2:.4e} J at 3600 s");
    assert!(
        e2 < e1 && e2 < 1.0,
        "energy {e1:.4} J at 3558 s and {e2:.4} J at 3600 s on the flat: passive dampers gained energy"
    );
}
