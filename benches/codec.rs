//! Whole files: encode and decode the analytic sphere at n = 257, 513, 1025, at 0.5 bits per sample and lossless.
//! Throughput is in grid samples (n² per file).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use gimcodec::analytic::Surface;
use gimcodec::codec::{decode, encode, DecodeOptions, EncodeInput, EncodeOptions, Rate};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("codec");
    g.sample_size(10);
    for n in [257usize, 513, 1025] {
        let (image, sideband) = Surface::Sphere.geometry_image(n).unwrap();
        let input = EncodeInput {
            sideband: Some(&sideband),
            ..EncodeInput::new(&image)
        };
        g.throughput(Throughput::Elements((n * n) as u64));
        for (name, rate) in [("0.5bpp", Rate::Bpp(0.5)), ("lossless", Rate::Lossless)] {
            let opts = EncodeOptions {
                rate,
                ..Default::default()
            };
            g.bench_with_input(
                BenchmarkId::new(format!("sphere.encode.{name}"), n),
                &n,
                |b, _| b.iter(|| black_box(encode(&input, &opts).unwrap())),
            );
            let file = encode(&input, &opts).unwrap();
            g.bench_with_input(
                BenchmarkId::new(format!("sphere.decode.{name}"), n),
                &n,
                |b, _| b.iter(|| black_box(decode(&file, &DecodeOptions::default()).unwrap())),
            );
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
