//! Conversion stages on a real mesh (corpus/meshes/spot.obj): import and
//! validation, the whole conversion at 257², and the paper's PSNR metric.

use criterion::{criterion_group, criterion_main, Criterion};
use gimcodec::convert::{convert, ConvertOptions};
use gimcodec::mesh::{clean, load, validate};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("corpus/meshes/spot.obj");
    assert!(path.exists(), "{} is missing", path.display());
    let mut g = c.benchmark_group("stages");
    g.sample_size(10);
    g.bench_function("spot.import+validate", |b| {
        b.iter(|| {
            let (m, _) = clean(&load(&path).unwrap());
            black_box(validate(&m, false).unwrap())
        })
    });
    let (m, _) = clean(&load(&path).unwrap());
    let v = validate(&m, false).unwrap();
    g.bench_function("spot.convert-257", |b| {
        b.iter(|| black_box(convert(&v, &ConvertOptions::default(), &mut |_, _| {}).unwrap()))
    });
    let conv = convert(&v, &ConvertOptions::default(), &mut |_, _| {}).unwrap();
    let recon = gimcodec::reconstruct::remesh(
        257,
        &conv.image.positions(),
        Some(&conv.sideband.fuse_map()),
    );
    g.bench_function("spot.psnr-100k", |b| {
        b.iter(|| {
            black_box(gimcodec::metric::surface_distance(
                &v.mesh, &recon, 100_000, 1,
            ))
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
