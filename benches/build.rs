//! Build time of the SAH tree over the Sierpinski tetrahedron, sizes 6 to 10
//! (4096 to 1,048,576 triangles): the builder is O(N log N), so the time over
//! N log2 N should stay flat.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use ropebsp::build::sah;
use ropebsp::scene::spd;
use std::time::Duration;

fn build(c: &mut Criterion) {
    let mut group = c.benchmark_group("sah_build_tetra");
    group.sample_size(10).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(8));
    for size in 6..=10 {
        let scene = spd::generate("tetra", size).expect("the tetra generator takes sizes 6 to 10");
        let g = scene.geometry.view();
        group.throughput(Throughput::Elements(g.len() as u64));
        group.bench_with_input(BenchmarkId::from_parameter(g.len()), &g, |b, g| {
            b.iter(|| sah::build(g, &sah::SahOptions::default()))
        });
    }
    group.finish();
}

criterion_group!(benches, build);
criterion_main!(benches);
