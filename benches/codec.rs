//! Whole files: encode and decode the analytic sphere at n = 257, 513, 1025, at 0.5 bits per sample and lossless.
//! Throughput is in grid samples (n² per file). `decode_in_pieces` feeds the file to the incremental decoder 1 KB at a
//! time, as a streaming client does.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use gimcodec::analytic::Shape;
use gimcodec::{decode, encode, DecodeOptions, EncodeInput, EncodeOptions, Rate};
use gimcodec::{Decoder, MeshBuffers, Surface};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("codec");
    g.sample_size(10);
    for n in [257usize, 513, 1025] {
        let (image, sideband) = Shape::Sphere.geometry_image(n).unwrap();
        let input = EncodeInput {
            sideband: Some(&sideband),
            ..EncodeInput::new(&image)
        };
        g.throughput(Throughput::Elements((n * n) as u64));
        for (name, rate) in [("0.5bpp", Rate::Bpp(0.5)), ("lossless", Rate::Lossless)] {
            let opts = EncodeOptions::at(rate);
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
            // The same file fed in 1 KB pieces to the incremental decoder (segments of 8 KB, the default).
            g.bench_with_input(
                BenchmarkId::new(format!("sphere.decode_in_pieces.{name}"), n),
                &n,
                |b, _| {
                    b.iter(|| {
                        let mut d = Decoder::new(DecodeOptions::default());
                        for p in file.chunks(1024) {
                            d.feed(p).unwrap();
                        }
                        black_box(d.decode().unwrap())
                    })
                },
            );
        }
    }
    g.finish();
}

/// What an engine does with a downloaded file: decode, fuse and fill the level-0 buffers, at 257² and three rates.
fn pipeline(c: &mut Criterion) {
    let mut g = c.benchmark_group("pipeline");
    g.sample_size(20);
    let n = 257;
    let (image, sideband) = Shape::Sphere.geometry_image(n).unwrap();
    let input = EncodeInput {
        sideband: Some(&sideband),
        ..EncodeInput::new(&image)
    };
    for bps in [0.25, 1.0, 4.0] {
        let file = encode(&input, &EncodeOptions::at(Rate::Bpp(bps))).unwrap();
        decode_fuse_level0(
            &mut g,
            &format!("sphere257.decode_fuse_level0.{bps}bps"),
            &file,
        );
    }
    #[cfg(feature = "convert")]
    bunny_pipeline(&mut g);
    // What the WASM decoder's one-shot `decode` does (bindings/npm/bench.mjs times it in Node on the same file):
    // decode, fuse, level 0 and its render buffers (positions, normals, texture coordinates, indices).
    let file = encode(&input, &EncodeOptions::at(Rate::Bpp(1.0))).unwrap();
    g.bench_function("sphere257.decode_render_buffers.1bps", |b| {
        b.iter(|| {
            let d = decode(&file, &DecodeOptions::default()).unwrap();
            let level = Surface::from(d).into_level(0).unwrap();
            black_box(level.render_buffers(None).unwrap().indices.len())
        })
    });
    g.finish();
}

/// A real surface: the bunny's 257² conversion (its long cut, 23 paths) at 1 bit per sample, geometry only.
#[cfg(feature = "convert")]
fn bunny_pipeline(g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>) {
    use gimcodec::convert::{convert, ConvertOptions};
    use gimcodec::mesh::{clean, load, validate};
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("corpus/meshes/stanford-bunny.obj");
    let (mesh, _) = clean(&load(&path).unwrap());
    let c = convert(
        &validate(&mesh, false).unwrap(),
        &ConvertOptions::default().with_normal_map(64),
        &mut |_, _| {},
    )
    .unwrap();
    let bunny = EncodeInput {
        sideband: Some(&c.sideband),
        ..EncodeInput::new(&c.image)
    };
    let file = encode(
        &bunny,
        &EncodeOptions::at(Rate::Bpp(1.0)).with_normal_share(0.0),
    )
    .unwrap();
    decode_fuse_level0(g, "bunny257.decode_fuse_level0.1bps", &file);
}

/// Decode, fuse and fill the level-0 buffers of `file`, the buffers reused from one run to the next as an engine's
/// are.
fn decode_fuse_level0(
    g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: &str,
    file: &[u8],
) {
    let mut buffers = MeshBuffers::default();
    g.bench_function(name, |b| {
        b.iter(|| {
            let d = decode(file, &DecodeOptions::default()).unwrap();
            Surface::from(d).into_level(0).unwrap().fill(&mut buffers);
            black_box(buffers.indices.len())
        })
    });
}

criterion_group!(benches, bench, pipeline);
criterion_main!(benches);
