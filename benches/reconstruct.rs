//! Decoder-side reconstruction: fusing the cut (averaging and inward diffusion), remeshing, a decoded surface's level
//! 0 (fusing plus triangulation) and refilling engine buffers, at n = 257, 513, 1025.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use gimcodec::analytic::Shape;
use gimcodec::reconstruct::{fuse, remesh};
use gimcodec::{decode, encode, DecodeOptions, EncodeInput, EncodeOptions, MeshBuffers, Rate};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("reconstruct");
    g.sample_size(10);
    for n in [257usize, 513, 1025] {
        let (image, sideband) = Shape::Torus.geometry_image(n).unwrap();
        let pos = image.positions();
        let map = sideband.fuse_map();
        g.throughput(Throughput::Elements((n * n) as u64));
        g.bench_with_input(BenchmarkId::new("torus.fuse", n), &n, |b, &n| {
            b.iter(|| black_box(fuse(n, &pos, &sideband, true)))
        });
        g.bench_with_input(BenchmarkId::new("torus.remesh", n), &n, |b, &n| {
            b.iter(|| black_box(remesh(n, &pos, Some(&map))))
        });
        // What a streaming engine does per stage: the decoded surface's level 0 and its buffers.
        let file = encode(
            &EncodeInput {
                sideband: Some(&sideband),
                ..EncodeInput::new(&image)
            },
            &EncodeOptions::at(Rate::Bpp(0.5)),
        )
        .unwrap();
        let decoded = decode(&file, &DecodeOptions::default()).unwrap();
        g.bench_with_input(BenchmarkId::new("torus.surface_level0", n), &n, |b, _| {
            b.iter(|| black_box(decoded.surface(true).level(0).unwrap()))
        });
        let level = decoded.surface(true).level(0).unwrap();
        let mut buffers = MeshBuffers::default();
        g.bench_with_input(BenchmarkId::new("torus.fill_buffers", n), &n, |b, _| {
            b.iter(|| level.fill(black_box(&mut buffers)))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
