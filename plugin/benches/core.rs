//! The core's hot paths: one four-corner controller step, the damper law, its inverse.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use mrd::control::{controller_by_name, Command, ControllerConfig, CornerSensors, Sensors};
use mrd::damper::{DamperFile, DamperLaw};

fn law(name: &str) -> mrd::damper::AnyDamper {
    DamperFile::load(format!("{}/../assets/dampers/{name}.toml", env!("CARGO_MANIFEST_DIR")))
        .unwrap()
        .law
}

fn sensors(k: u64) -> Sensors {
    let x = k as f64 * 1e-3;
    let c = |p: f64| CornerSensors {
        damper_velocity_mps: 0.3 * (x * 7.0 + p).sin(),
        spring_deflection_m: 0.02 * (x + p).cos(),
        spring_force_n: 1040.0 * (x + p).cos(),
        seat_accel_mps2: 4.0 * (x * 13.0 + p).sin(),
        body_velocity_mps: 0.1 * (x * 3.0 + p).sin(),
        axle_velocity_mps: 0.2 * (x * 11.0 + p).cos(),
    };
    Sensors { dt_s: 0.0005, corners: [c(0.0), c(1.0), c(2.0), c(3.0)], road_ahead_m: None }
}

fn bench(c: &mut Criterion) {
    let cfg = ControllerConfig::default();
    for damper in ["paper-sim", "hardware-like"] {
        let d = law(damper);
        let corners = [d.clone(), d.clone(), d.clone(), d.clone()];
        for name in ["wheel-load", "clipped-lq", "skyhook", "passive"] {
            let mut ctrl = controller_by_name(name, &cfg).unwrap();
            let mut out = Command::default();
            let table: Vec<Sensors> = (0..1024).map(sensors).collect();
            let mut k = 0usize;
            c.bench_function(&format!("controller step, 4 corners: {name} on {damper}"), |b| {
                b.iter(|| {
                    k = (k + 1) & 1023;
                    ctrl.step(black_box(&table[k]), &corners, &mut out);
                    black_box(&out);
                })
            });
        }
        // clipped-lq as a road scenario builds it: rear preview at 15 km/h over 0.25 s.
        let mut road = cfg;
        road.lq.rear_preview = true;
        let mut ctrl = controller_by_name("clipped-lq", &road).unwrap();
        let mut out = Command::default();
        let table: Vec<Sensors> = (0..1024).map(sensors).collect();
        let mut k = 0usize;
        c.bench_function(
            &format!("controller step, 4 corners: clipped-lq with rear preview on {damper}"),
            |b| {
                b.iter(|| {
                    k = (k + 1) & 1023;
                    ctrl.step(black_box(&table[k]), &corners, &mut out);
                    black_box(&out);
                })
            },
        );
        let mut ctrl = controller_by_name("mpc", &road).unwrap();
        c.bench_function(
            &format!("controller step, 4 corners: mpc with rear preview on {damper}"),
            |b| {
                b.iter(|| {
                    k = (k + 1) & 1023;
                    ctrl.step(black_box(&table[k]), &corners, &mut out);
                    black_box(&out);
                })
            },
        );
        c.bench_function(&format!("damper force: {damper}"), |b| {
            let mut v = -0.5;
            b.iter(|| {
                v = if v > 0.5 { -0.5 } else { v + 0.001 };
                black_box(d.force(black_box(v), black_box(1.3)))
            })
        });
        c.bench_function(&format!("inverse characteristic: {damper}"), |b| {
            let mut v = -0.5;
            b.iter(|| {
                v = if v > 0.5 { -0.5 } else { v + 0.001 };
                let o = d.allowed(v);
                black_box(d.current_for(black_box(v), 0.5 * (o.min_n + o.max_n), 1.0))
            })
        });
    }
}

/// The `mpc` design (estimator, condensed problem, solver set-up) at the default horizon and at
/// a long one: the free blocks' elimination is a recursion, so the set-up grows with the horizon.
/// `nmpc` as a road scenario with a 5 m look-ahead sensor builds it (15 km/h: a plan of 1.2 s
/// every 10 ms), on paper-sim: the time a step on average over whole plans.
fn nmpc(c: &mut Criterion) {
    let mut cfg = ControllerConfig::default();
    cfg.lq.rear_preview = true;
    cfg.lq.look_ahead_m = 5.0;
    let d = law("paper-sim");
    let corners = [d.clone(), d.clone(), d.clone(), d.clone()];
    let mut ctrl = controller_by_name("nmpc", &cfg).unwrap();
    let mut out = Command::default();
    let table: Vec<Sensors> = (0..1024)
        .map(|k| Sensors { road_ahead_m: Some([0.01 * (k as f64 * 0.01).sin(); 2]), ..sensors(k) })
        .collect();
    let mut k = 0usize;
    let mut g = c.benchmark_group("nmpc");
    g.sample_size(20);
    g.bench_function("controller step, 4 corners: nmpc, 5 m look-ahead, on paper-sim", |b| {
        b.iter(|| {
            k = (k + 1) & 1023;
            ctrl.step(black_box(&table[k]), &corners, &mut out);
            black_box(&out);
        })
    });
    g.finish();
}

fn design(c: &mut Criterion) {
    let mut g = c.benchmark_group("mpc design");
    g.sample_size(10);
    for horizon in [10, 100, 1000] {
        let cfg = ControllerConfig { mpc_horizon: horizon, ..Default::default() };
        g.bench_function(format!("{horizon} blocks"), |b| {
            b.iter(|| black_box(controller_by_name("mpc", black_box(&cfg)).unwrap()))
        });
    }
    g.finish();
}

criterion_group!(benches, bench, design, nmpc);
criterion_main!(benches);
