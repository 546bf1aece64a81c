//! The reference-model step (exact and RK4, with and without the sensors' read-out), the rapier
//! Honker step, and whole runs of the paper case on both models.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use honker::input::scenario::Scenario;
use honker::model::params::VehicleParams;
use honker::model::plant::Plant;
use honker::model::reference::{Integrator, ReferenceModel};

/// The system's allocator, with mimalloc for over-aligned blocks ([`honker::allocator`]).
#[global_allocator]
static ALLOCATOR: honker::allocator::Allocator = honker::allocator::Allocator;

fn bench(c: &mut Criterion) {
    let s = Scenario::paper();
    let p = VehicleParams::default();
    let road = honker::model::road_for(&s, &p).unwrap();
    for integrator in [Integrator::Exact, Integrator::Rk4] {
        let mut m = ReferenceModel::new(p, road.clone(), [0.3, 0.35]).with_integrator(integrator);
        c.bench_function(
            &format!("reference model step and read-out ({integrator:?}, dt 0.5 ms)"),
            |b| {
                b.iter(|| {
                    m.step(black_box(&[100.0, -50.0, 20.0, 0.0]), 0.0005);
                    black_box(m.truth())
                })
            },
        );
        eprintln!("{integrator:?}: {} of the steps by RK4", m.rk4_steps());
    }
    let mut unlike = p;
    unlike.spring_rate_npm[0] *= 1.3;
    let mut m = ReferenceModel::new(unlike, road.clone(), [0.3, 0.35]);
    c.bench_function(
        "reference model step and read-out, car unlike left and right (Exact, dense form)",
        |b| {
            b.iter(|| {
                m.step(black_box(&[100.0, -50.0, 20.0, 0.0]), 0.0005);
                black_box(m.truth())
            })
        },
    );
    let mut m = ReferenceModel::new(p, road.clone(), [0.3, 0.35]);
    c.bench_function("reference model step (Exact, dt 0.5 ms)", |b| {
        b.iter(|| m.step(black_box(&[100.0, -50.0, 20.0, 0.0]), 0.0005))
    });
    // The whole loop's step beside the bare one: sensors, the suspension step (wheel-load,
    // coil lag, damper law and inverse, wheel-load estimate), metrics, the plant.
    let plant = ReferenceModel::new(p, road.clone(), [0.3, 0.35]);
    let ctrl = honker::app::jobs::make_controller("wheel-load", &s, &p).unwrap();
    let mut runner = honker::model::sim::Runner::new(plant, &p, &s, ctrl, "reference");
    c.bench_function("whole loop step: reference model, wheel-load, metrics (dt 0.5 ms)", |b| {
        b.iter(|| black_box(runner.step()))
    });
    let u = honker::input::urdf::HonkerUrdf::shipped();
    let road = honker::model::road_for(&s, &p).unwrap();
    let mut r = honker::model::rapier_model::RapierHonker::new(
        &u,
        road,
        0.001,
        [0.3, 0.35],
        Default::default(),
        None,
    );
    c.bench_function("rapier Honker step (rig, 1 kHz, 1 solver iteration)", |b| {
        b.iter(|| {
            r.step(black_box(&[100.0, -50.0, 20.0, 0.0]), 0.001);
            black_box(r.truth())
        })
    });
    let mut g = c.benchmark_group("paper case, 12 s simulated");
    g.sample_size(10);
    for ctrl in ["passive", "wheel-load"] {
        g.bench_function(ctrl, |b| {
            b.iter(|| honker::app::jobs::w_mean(&s, ctrl, "reference").unwrap())
        });
    }
    g.finish();
    let mut s1k = s.clone();
    s1k.dt_s = 0.001;
    let mut g = c.benchmark_group("rapier paper case at 1 kHz, 12 s simulated");
    g.sample_size(10);
    g.bench_function("wheel-load", |b| {
        b.iter(|| honker::app::jobs::w_mean(&s1k, "wheel-load", "rapier").unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
