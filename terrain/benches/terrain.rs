//! Generating roads: a 10 km two-track ISO profile, a 1 km x 20 m heightfield at 5 cm.

use criterion::{criterion_group, criterion_main, Criterion};
use terrain::iso::{IsoProfile, RoadClass};
use terrain::HeightField;

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("terrain");
    g.sample_size(10);
    g.bench_function("two-track ISO class D profile, 10 km at 5 cm", |b| {
        b.iter(|| IsoProfile::class(RoadClass::D, 10_000.0, 0.05, 1).generate().unwrap())
    });
    g.bench_function("ISO class D heightfield, 1 km x 20 m at 5 cm", |b| {
        let iso = IsoProfile::class(RoadClass::D, 1000.0, 0.05, 1);
        b.iter(|| HeightField::iso(&iso, 20.0, 0.05).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
