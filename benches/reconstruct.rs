//! Decoder-side reconstruction: fusing the cut (averaging and inward diffusion) and remeshing, at n = 257, 513, 1025.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use gimcodec::analytic::Surface;
use gimcodec::{fuse, remesh};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("reconstruct");
    g.sample_size(10);
    for n in [257usize, 513, 1025] {
        let (image, sideband) = Surface::Torus.geometry_image(n).unwrap();
        let pos = image.positions();
        let map = sideband.fuse_map();
        g.throughput(Throughput::Elements((n * n) as u64));
        g.bench_with_input(BenchmarkId::new("torus.fuse", n), &n, |b, &n| {
            b.iter(|| black_box(fuse::fuse(n, &pos, &sideband, true)))
        });
        g.bench_with_input(BenchmarkId::new("torus.remesh", n), &n, |b, &n| {
            b.iter(|| black_box(remesh::remesh(n, &pos, Some(&map))))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
