//! The range coder with adaptive models: encode and decode one million decisions from 64 skewed contexts.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use gimcodec::entropy::{BitModel, RangeDecoder, RangeEncoder};
use std::hint::black_box;

const N: usize = 1_000_000;

fn decisions() -> Vec<(usize, bool)> {
    let mut s = 1u64;
    (0..N)
        .map(|i| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let ctx = i % 64;
            (ctx, ((s >> 33) % 100) < (ctx as u64 + 1))
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let d = decisions();
    let mut g = c.benchmark_group("entropy");
    g.sample_size(10);
    g.throughput(Throughput::Elements(N as u64));
    g.bench_function("encode-1M", |b| {
        b.iter(|| {
            let mut m = vec![BitModel::default(); 64];
            let mut e = RangeEncoder::new();
            for &(c, bit) in &d {
                e.encode(bit, m[c].p1());
                m[c].update(bit);
            }
            black_box(e.finish())
        })
    });
    let bytes = {
        let mut m = vec![BitModel::default(); 64];
        let mut e = RangeEncoder::new();
        for &(c, bit) in &d {
            e.encode(bit, m[c].p1());
            m[c].update(bit);
        }
        e.finish()
    };
    g.bench_function("decode-1M", |b| {
        b.iter(|| {
            let mut m = vec![BitModel::default(); 64];
            let mut dec = RangeDecoder::new(&bytes);
            let mut ones = 0u32;
            for &(c, _) in &d {
                let bit = dec.decode(m[c].p1());
                m[c].update(bit);
                ones += u32::from(bit);
            }
            black_box(ones)
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
