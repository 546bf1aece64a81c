//! The command line's run loop steps the core's suspension step: fed the true sensors of each
//! step, a `mrd::suspension::Suspension` stepped by hand gives the run loop's forces and currents
//! bit for bit (sensor noise, a hysteretic damper and the coil lag included).

use std::path::Path;

use honker::input::scenario::Scenario;
use honker::model::reference::ReferenceModel;
use honker::model::sim::Runner;
use mrd::damper::DamperFile;
use mrd::suspension::{corner_laws, Suspension};

#[test]
fn the_run_loop_steps_the_cores_suspension() {
    let mut s =
        Scenario::load(Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/paper.toml"))
            .unwrap();
    let law = DamperFile::named_or_file("spencer-bouc-wen").unwrap().law;
    s.dampers = [law.clone(), law.clone()];
    s.noise.velocity_mps = 0.01;
    s.noise.accel_mps2 = 0.2;
    s.noise.seed = 11;
    let p = honker::app::jobs::vehicle_params(&s).unwrap();
    let road = honker::model::road_for(&s, &p).unwrap();
    let plant = ReferenceModel::new(p, road, [s.seat_x_m, s.seat_y_m]);
    let ctrl = honker::app::jobs::make_controller("wheel-load", &s, &p).unwrap();
    let mut twin = honker::app::jobs::make_controller("wheel-load", &s, &p).unwrap();
    let mut direct = Suspension::new(
        corner_laws(&law, &law, &*twin),
        s.lag_tau_s,
        s.lag,
        s.controller.wheel_load,
    )
    .with_noise(s.noise);
    let mut r = Runner::new(plant, &p, &s, ctrl, "reference");
    let mut moved = false;
    for k in 0..4000 {
        let t = honker::model::plant::Plant::time_s(&r.plant);
        let sensors = honker::model::plant::Plant::truth(&r.plant).sensors_at(s.dt_s);
        let row = r.step();
        let out = direct.step(&mut *twin, t, &sensors);
        for i in 0..4 {
            assert_eq!(
                (row.force_n[i].to_bits(), row.current_a[i].to_bits(), row.dn_hat_n[i].to_bits()),
                (out.force_n[i].to_bits(), out.current_a[i].to_bits(), out.dn_hat_n[i].to_bits()),
                "step {k} corner {i}: run loop {} N {} A, core {} N {} A",
                row.force_n[i],
                row.current_a[i],
                out.force_n[i],
                out.current_a[i]
            );
            moved |= out.current_a[i] > 0.5;
        }
    }
    assert!(moved, "the currents never moved");
}
