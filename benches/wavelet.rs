//! Forward and inverse 2-D transforms of one channel at n = 257, 513, 1025.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use gimcodec::wavelet;
use std::hint::black_box;

fn plane(n: usize) -> Vec<f64> {
    (0..n * n)
        .map(|k| ((k % n) as f64 * 0.01).sin() * 1000.0 + (k / n) as f64)
        .collect()
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("wavelet");
    g.sample_size(10);
    for n in [257usize, 513, 1025] {
        let levels = wavelet::default_levels(n);
        g.throughput(Throughput::Elements((n * n) as u64));
        let p = plane(n);
        g.bench_with_input(BenchmarkId::new("cdf97-forward", n), &n, |b, &n| {
            b.iter(|| {
                let mut x = p.clone();
                wavelet::forward_97(&mut x, n, levels);
                black_box(x)
            })
        });
        let mut coefs = p.clone();
        wavelet::forward_97(&mut coefs, n, levels);
        g.bench_with_input(BenchmarkId::new("cdf97-inverse", n), &n, |b, &n| {
            b.iter(|| {
                let mut x = coefs.clone();
                wavelet::inverse_97(&mut x, n, levels);
                black_box(x)
            })
        });
        let pi: Vec<i32> = p.iter().map(|&v| v as i32).collect();
        g.bench_with_input(BenchmarkId::new("legall53-forward", n), &n, |b, &n| {
            b.iter(|| {
                let mut x = pi.clone();
                wavelet::forward_53(&mut x, n, levels);
                black_box(x)
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
