//! The property each fuzz target checks, shared by the cargo-fuzz targets (`fuzz_targets/*.rs`) and by the main
//! crate's `tests/fuzz_replay.rs`, which replays every corpus and finding on stable Rust without the fuzzer.
//! A check returns normally or panics; any panic is a finding.
#![allow(dead_code)] // each fuzz target uses one check

use gimcodec::container::parse as parse_file;
use gimcodec::image::{Frame, GeometryImage, SampleGrid};
use gimcodec::mesh::{
    clean, read_mesh, read_obj_colours, read_obj_texcoords, read_off_colours, read_ply_colours,
    repair, validate, validate_parts, MeshError, MeshFormat,
};
use gimcodec::Sideband;
use gimcodec::{
    decode as decode_file, encode, ChartInput, DecodeOptions, EncodeInput, EncodeOptions, Rate,
};
use gimcodec::{Decoder, Limits};

/// Small limits keep every input fast (decode time grows with n²) and refuse huge allocations.
fn opts(strict: bool) -> DecodeOptions {
    DecodeOptions::default()
        .with_strict(strict)
        .with_limits(Limits::new(65, 8 << 20))
}

/// Container parse: chunks, order, CRCs, header and sideband, without coefficients; agrees with the decoder's
/// reading of the same bytes.
pub fn parse(data: &[u8]) {
    let strict = data.len().is_multiple_of(2);
    let parsed = parse_file(data, strict, &opts(strict).limits);
    let decoder = Decoder::from_bytes(data, opts(strict));
    if let (Ok(p), Ok(d)) = (&parsed, &decoder) {
        assert_eq!(Some(&p.header), d.header());
        assert_eq!(p.sideband.as_ref(), d.sideband());
        assert_eq!(p.metadata, d.metadata());
        assert!(d.level_count().is_some_and(|l| l >= 1));
    }
}

/// Full decode of any bytes, then fusing, every mip level and its buffers.
pub fn decode(data: &[u8]) {
    let Ok(d) = decode_file(data, &opts(false)) else {
        return;
    };
    // Fusing and remeshing cost O(n²) each: keep the fuzzer fast on small grids, where hostile sidebands are as
    // varied as on large ones.
    if d.image.n() > 65 {
        return;
    }
    if d.chart_count() > 1 {
        // Every chart's mesh at every level of the file, if the charts are few and small.
        if d.chart_count() <= 8 && d.extra_charts.iter().all(|c| c.image.n() <= 65) {
            for k in 0..d.level_count() {
                let m = d.mesh(true, k).expect("level below level_count");
                assert!(m
                    .triangles
                    .iter()
                    .flatten()
                    .all(|&i| (i as usize) < m.positions.len()));
            }
            assert!(d.mesh(true, d.level_count()).is_err());
        }
        return;
    }
    let surface = d.surface(true);
    let levels = surface.level_count();
    for k in 0..levels {
        let level = surface.level(k).expect("level below level_count");
        if let Some(cm) = &d.colour_map {
            assert_eq!(level.vertex_colours(cm).len(), level.n() * level.n());
        }
        let b = level.buffers();
        assert_eq!(b.positions.len(), 3 * level.vertex_count());
        assert!(b
            .indices
            .iter()
            .all(|&i| (i as usize) < level.vertex_count()));
        // The welded mesh at every level; its topology (hash maps, most of the time per input) at the coarsest.
        let mesh = level.mesh();
        if k + 1 == levels {
            let _ = mesh.topology();
        }
    }
}

/// Incremental decode: the bytes fed in pieces (sizes from the first two bytes), with `current()` asked for along
/// the way, give exactly what decoding them at once gives — result or error.
pub fn chunked_decode(data: &[u8]) {
    let Some((&[a, b], rest)) = data.split_first_chunk::<2>() else {
        return;
    };
    let strict = a & 0x80 != 0;
    let whole = decode_file(rest, &opts(strict));
    let mut d = Decoder::new(opts(strict));
    let mut at = 0;
    let mut k = 0usize;
    let mut fed = Ok(());
    while at < rest.len() {
        let size = 1 + (usize::from(a & 0x7f) * (k + 1) + usize::from(b)) % 257;
        let piece = &rest[at..(at + size).min(rest.len())];
        at += piece.len();
        k += 1;
        if let Err(e) = d.feed(piece) {
            fed = Err(e);
            break;
        }
        // Snapshots at pieces 1, 2, 4, 8, … shifted by b: each one reconstructs the whole image, and one per
        // piece made small pieces of big files cost seconds (280 inputs a second); a logarithmic number still
        // checks that asking in the middle of a segment changes nothing.
        if (k + usize::from(b % 4)).is_power_of_two() {
            if let Ok(Some(s)) = d.snapshot() {
                assert!(s.image.n() >= 2);
            }
        }
    }
    let pieces = fed.and_then(|()| d.decode());
    match (&whole, &pieces) {
        (Ok(x), Ok(y)) => {
            assert_eq!(x.image.grid, y.image.grid);
            assert_eq!(x.extra_charts.len(), y.extra_charts.len());
            for (a, b) in x.extra_charts.iter().zip(&y.extra_charts) {
                assert_eq!(a.image.grid, b.image.grid);
                assert_eq!(a.stats, b.stats);
            }
            assert_eq!(x.stats, y.stats);
            assert_eq!(x.truncated, y.truncated);
            assert_eq!(x.normal_map, y.normal_map);
            assert_eq!(x.colour_map, y.colour_map);
            assert_eq!(x.warnings, y.warnings);
        }
        (Err(x), Err(y)) => assert_eq!(x.to_string(), y.to_string()),
        _ => panic!(
            "whole {:?} vs pieces {:?}",
            whole.as_ref().map(|_| ()),
            pieces.as_ref().map(|_| ())
        ),
    }
}

/// Any bytes as a sideband for a small grid: unpack validates or errors; a valid one packs, in the shorter of
/// the two length codes (§5), to no more bytes, which unpack to the same sideband.
pub fn sideband(data: &[u8]) {
    let Some((&first, rest)) = data.split_first() else {
        return;
    };
    let n = 2 + usize::from(first) * 4;
    if let Ok(s) = Sideband::unpack(rest, n) {
        let packed = s.pack();
        assert!(packed.len() <= rest.len());
        assert_eq!(Sideband::unpack(&packed, n).as_ref(), Ok(&s));
        let _ = s.classes();
        let _ = s.fuse_map();
    }
}

/// Arbitrary small geometry images: lossless encoding decodes to the same samples, and a byte budget is never
/// exceeded.
pub fn roundtrip(data: &[u8]) {
    if data.len() < 4 {
        return;
    }
    let n = 2 + usize::from(data[0] % 31);
    let bits = 1 + data[1] % 12;
    let max = (1u32 << bits) - 1;
    let body = &data[4..];
    let samples: Vec<[u16; 3]> = (0..n * n)
        .map(|k| {
            [0, 1, 2].map(|c| u16::from(*body.get(3 * k + c).unwrap_or(&0)) % (max as u16 + 1))
        })
        .collect();
    let image = GeometryImage {
        grid: SampleGrid::new(n, bits, samples).unwrap(),
        frame: Frame {
            origin: [0.0; 3],
            scale: 1.0,
        },
        fine: None,
    };
    // An odd third byte adds a second chart (a file of two parts) from the bytes after the first image's.
    let second = (data[2] & 1 == 1).then(|| {
        let m = 2 + usize::from(data[2] >> 1) % 17;
        let rest = body.get(3 * n * n..).unwrap_or(&[]);
        let samples = (0..m * m)
            .map(|k| {
                [0, 1, 2].map(|c| u16::from(*rest.get(3 * k + c).unwrap_or(&7)) % (max as u16 + 1))
            })
            .collect();
        GeometryImage {
            grid: SampleGrid::new(m, bits, samples).unwrap(),
            frame: image.frame,
            fine: None,
        }
    });
    let extra: Vec<ChartInput<'_>> = second
        .iter()
        .map(|image| ChartInput {
            image,
            sideband: None,
        })
        .collect();
    let input = EncodeInput {
        extra_charts: &extra,
        ..EncodeInput::new(&image)
    };
    let lossless = encode(&input, &EncodeOptions::at(Rate::Lossless)).unwrap();
    let d = decode_file(&lossless, &DecodeOptions::default()).unwrap();
    assert_eq!(d.image.grid, image.grid);
    assert_eq!(
        d.extra_charts.first().map(|c| &c.image.grid),
        second.as_ref().map(|i| &i.grid)
    );
    let budget = 120 + usize::from(u16::from_le_bytes([data[2], data[3]]) % 4000);
    if let Ok(f) = encode(&input, &EncodeOptions::at(Rate::Bytes(budget))) {
        assert!(f.len() <= budget);
        decode_file(&f, &DecodeOptions::default()).unwrap();
    }
}

/// Any bytes as an OBJ, PLY, OFF or STL file (the first byte picks the format): parsing, cleaning and validation
/// return a mesh or an error, never a panic.
pub fn mesh_import(data: &[u8]) {
    let Some((&pick, rest)) = data.split_first() else {
        return;
    };
    let format = [
        MeshFormat::Obj,
        MeshFormat::Ply,
        MeshFormat::Off,
        MeshFormat::Stl,
        MeshFormat::Gltf,
    ][usize::from(pick % 5)];
    if let Ok(mesh) = read_mesh(rest, format) {
        if mesh.positions.len() > 100_000 || mesh.triangles.len() > 100_000 {
            return;
        }
        // An OBJ's texture coordinates are read corner by corner beside its triangles: one set per triangle, every
        // index in range (what the colour lookup relies on).
        if format == MeshFormat::Obj {
            if let Ok(Some(tc)) = read_obj_texcoords(rest, &|_| None) {
                assert_eq!(tc.uv_triangles.len(), mesh.triangles.len());
                assert!(tc
                    .uv_triangles
                    .iter()
                    .flatten()
                    .all(|&i| (i as usize) < tc.uvs.len()));
            }
        }
        // Vertex colours (PLY, OFF, OBJ) are one per vertex read, in the same order (what the colour lookup relies on).
        let colours = match format {
            MeshFormat::Ply => read_ply_colours(rest),
            MeshFormat::Off => read_off_colours(rest),
            MeshFormat::Obj => read_obj_colours(rest),
            _ => Ok(None),
        };
        if let Ok(Some(c)) = colours {
            assert_eq!(c.len(), mesh.positions.len());
        }
        let (m, _) = clean(&mesh);
        let _ = validate(&m, pick & 0x80 != 0);
        // Repair leaves no edge with more than two triangles and no pinch vertex: what validation then refuses is
        // only what repair cannot fix (components, orientation, non-finite coordinates).
        let (fixed, _) = repair(&m);
        if let Err(e @ (MeshError::NonManifoldEdge { .. } | MeshError::NonManifoldVertex { .. })) =
            validate(&fixed, pick & 0x80 != 0)
        {
            panic!("repair left {e}")
        }
        // Split into parts (one chart each), every part is one valid component and no face is lost.
        if let Ok(parts) = validate_parts(&fixed) {
            assert_eq!(
                parts.iter().map(|p| p.faces).sum::<usize>(),
                fixed.triangles.len()
            );
            assert!(parts.windows(2).all(|w| w[0].faces >= w[1].faces));
        }
    }
}
