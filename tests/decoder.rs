//! The incremental decoder: feeding a file in any pieces gives exactly what decoding it at once gives, errors are
//! sticky, the header is readable before coefficients are decoded, and every mip level is crack-free.

use gimcodec::analytic::Shape;
use gimcodec::Limits;
use gimcodec::{decode, encode, DecodeOptions, Decoded, EncodeInput, EncodeOptions, Rate};
use gimcodec::{Decoder, Status, Surface};
use std::path::Path;

mod common;

fn conformance_files() -> Vec<(String, Vec<u8>)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("corpus/conformance");
    let mut out: Vec<(String, Vec<u8>)> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "gim"))
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect();
    out.sort();
    out
}

/// Everything a decode gives, as comparable text (samples by hash).
fn summary(r: &gimcodec::Result<Decoded>) -> String {
    match r {
        Err(e) => format!("error: {e}"),
        Ok(d) => format!(
            "grid {:08x} n {} stats {:?} truncated {} sideband {:?} meta {:?} normal {:?} warnings {:?}",
            d.image.grid.conformance_hash(),
            d.image.n(),
            d.stats,
            d.truncated,
            d.sideband,
            d.metadata,
            d.normal_map.as_ref().map(|m| m.conformance_hash()),
            d.warnings
        ),
    }
}

fn fed_in_pieces(
    bytes: &[u8],
    sizes: &mut dyn FnMut() -> usize,
    opts: DecodeOptions,
) -> gimcodec::Result<Decoded> {
    let mut d = Decoder::new(opts);
    let mut at = 0;
    while at < bytes.len() {
        let k = sizes().clamp(1, bytes.len() - at);
        d.feed(&bytes[at..at + k])?;
        at += k;
    }
    d.decode()
}

#[test]
fn byte_by_byte_equals_all_at_once_for_whole_cut_and_damaged_files() {
    let mut seed = 12345u64;
    let mut rand = move || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 33) as usize
    };
    let mut checked = 0;
    for (name, file) in conformance_files() {
        let mut variants = vec![file.clone()];
        // Cuts at every 97th byte, and a few damaged copies.
        variants.extend((1..file.len()).step_by(97).map(|k| file[..k].to_vec()));
        for _ in 0..4 {
            let mut f = file.clone();
            let at = rand() % f.len();
            f[at] ^= 1 << (rand() % 8);
            variants.push(f);
        }
        for v in &variants {
            for strict in [false, true] {
                let opts = DecodeOptions::default().with_strict(strict);
                let whole = summary(&decode(v, &opts));
                let bytewise = summary(&fed_in_pieces(v, &mut || 1, opts));
                assert_eq!(
                    whole,
                    bytewise,
                    "{name}, {} bytes, strict {strict}",
                    v.len()
                );
                let mut sizes = || 1 + rand() % 700;
                assert_eq!(
                    whole,
                    summary(&fed_in_pieces(v, &mut sizes, opts)),
                    "{name} in random pieces"
                );
                checked += 1;
            }
        }
    }
    assert!(checked > 100, "{checked} files checked");
}

fn torus_file(n: usize, bytes: usize, segment_bytes: usize) -> Vec<u8> {
    let (image, sideband) = Shape::Torus.geometry_image(n).unwrap();
    let normals = Shape::Torus.normal_map(2 * (n - 1), 8).unwrap();
    let input = EncodeInput {
        sideband: Some(&sideband),
        normal_map: Some(&normals),
        ..EncodeInput::new(&image)
    };
    let mut opts = EncodeOptions::at(Rate::Bytes(bytes));
    opts.coder.segment_bytes = segment_bytes;
    encode(&input, &opts).unwrap()
}

#[test]
fn status_reports_header_then_better_images_then_completion() {
    let file = torus_file(129, 6000, 300);
    let whole = decode(&file, &DecodeOptions::default()).unwrap();
    let mut d = Decoder::new(DecodeOptions::default());
    let mut statuses = Vec::new();
    let mut psnr_before = f64::NEG_INFINITY;
    let mut improving = 0;
    for (k, b) in file.iter().enumerate() {
        let s = d.feed(std::slice::from_ref(b)).unwrap();
        if s != Status::NeedMoreData {
            statuses.push(s);
        }
        if d.header().is_none() {
            assert!(
                d.current().unwrap().is_none(),
                "no surface before the header (byte {k})"
            );
        }
        if s == Status::BetterImage && !d.stats().unwrap().complete {
            let now = d.snapshot().unwrap().unwrap();
            let p = gimcodec::image::image_psnr(&now.image.grid, &whole.image.grid);
            if p > psnr_before {
                improving += 1;
            }
            psnr_before = p;
        }
    }
    assert_eq!(statuses.first(), Some(&Status::HeaderReady));
    assert_eq!(statuses.last(), Some(&Status::Complete));
    let better = statuses
        .iter()
        .filter(|&&s| s == Status::BetterImage)
        .count();
    let segments = d
        .chunks()
        .iter()
        .filter(|c| c.ty == "GDAT" || c.ty == "nDAT")
        .count();
    // Every segment but the one completed by the last GEND byte... each data chunk is reported once.
    assert!(
        better + 1 >= segments && better <= segments,
        "{better} better images for {segments} segments"
    );
    assert!(
        improving >= better.saturating_sub(better / 3),
        "PSNR rose at {improving} of {better} stages"
    );
    let end = d.snapshot().unwrap().unwrap();
    assert_eq!(summary(&Ok(end)), summary(&Ok(whole)));
}

#[test]
fn a_partial_segment_already_improves_the_current_image() {
    let file = torus_file(129, 6000, 100_000);
    let whole = decode(&file, &DecodeOptions::default()).unwrap();
    let mut d = Decoder::new(DecodeOptions::default());
    let mut last = f64::NEG_INFINITY;
    let mut rises = 0;
    for piece in file[..file.len() / 2].chunks(500) {
        assert_ne!(
            d.feed(piece).unwrap(),
            Status::BetterImage,
            "one segment: it never completes in the first half"
        );
        if let Some(now) = d.snapshot().unwrap() {
            let p = gimcodec::image::image_psnr(&now.image.grid, &whole.image.grid);
            rises += usize::from(p > last);
            last = p;
        }
    }
    assert!(rises >= 4, "{rises}");
}

#[test]
fn errors_are_sticky() {
    let mut file = torus_file(65, 3000, 500);
    let at = file.len() / 2;
    file[at] ^= 0x10;
    let mut d = Decoder::new(DecodeOptions::default());
    let mut first = None;
    for piece in file.chunks(64) {
        if let Err(e) = d.feed(piece) {
            first = Some(e.to_string());
            break;
        }
    }
    let first = first.expect("a flipped bit inside a data chunk breaks its CRC");
    assert!(first.contains("CRC"), "{first}");
    assert_eq!(d.feed(b"more").unwrap_err().to_string(), first);
    assert_eq!(d.current().unwrap_err().to_string(), first);
    assert_eq!(d.snapshot().unwrap_err().to_string(), first);
    assert_eq!(d.finish().unwrap_err().to_string(), first);
    assert_eq!(d.decode().unwrap_err().to_string(), first);
    // Not sticky: calling feed after finish is the caller's mistake, not the file's.
    let mut d = Decoder::new(DecodeOptions::default());
    d.feed(&file[..100]).unwrap();
    d.finish().unwrap();
    assert!(d
        .feed(&file[100..])
        .unwrap_err()
        .to_string()
        .contains("after finish"));
    assert!(d.current().unwrap().is_some());
}

#[test]
fn header_sideband_chunks_and_levels_are_readable_before_decoding() {
    let file = torus_file(257, 8000, 2000);
    let d = Decoder::from_bytes(&file, DecodeOptions::default()).unwrap();
    assert_eq!(d.header().unwrap().stream.n, 257);
    assert_eq!(
        d.sideband().unwrap(),
        &gimcodec::Sideband::torus(257).unwrap()
    );
    assert_eq!(d.normal_header().unwrap().n, 512);
    assert_eq!(d.stats().unwrap().decisions, 0, "nothing decoded yet");
    assert_eq!(
        d.level_count(),
        Some(7),
        "257 down to 5: the torus's cut-nodes are the corners"
    );
    let types: Vec<&str> = d.chunks().iter().map(|c| c.ty.as_str()).collect();
    assert_eq!(types.first(), Some(&"HEAD"));
    assert_eq!(types.last(), Some(&"END"));
    let from_reader =
        Decoder::from_reader(std::io::Cursor::new(&file), DecodeOptions::default()).unwrap();
    assert_eq!(summary(&from_reader.decode()), summary(&d.decode()));
    // A reader longer than the limit is refused as it is read.
    let small = DecodeOptions::default().with_limits(Limits::default().with_max_alloc(4000));
    let e = Decoder::from_reader(std::io::Cursor::new(&file), small).unwrap_err();
    assert!(matches!(e, gimcodec::Error::LimitsExceeded(_)), "{e}");
}

#[test]
fn huge_headers_are_refused_before_allocation() {
    let file = common::coded(Shape::Torus, 65, Rate::Bytes(1500));
    let opts = DecodeOptions::default().with_limits(Limits::new(33, 1 << 30));
    let mut d = Decoder::new(opts);
    let e = d.feed(&file).unwrap_err();
    assert!(e.to_string().contains("over the limit of 33"), "{e}");
}

fn assert_levels_watertight(name: &str, surface: &Surface, genus: i64, min_levels: usize) {
    let count = surface.level_count();
    assert!(count >= min_levels, "{name}: {count} levels");
    for k in 0..count {
        let level = surface.level(k).unwrap();
        assert_eq!(level.n(), (surface.n() - 1) / (1 << k) + 1);
        let topo = level.mesh().topology();
        assert!(
            topo.is_watertight(),
            "{name} level {k} ({}²): {topo:?}",
            level.n()
        );
        assert_eq!(topo.genus(), Some(genus), "{name} level {k}: {topo:?}");
        assert!(
            level.mesh().signed_volume() > 0.0,
            "{name} level {k} is inside out"
        );
        // Grid-indexed triangles all wind counter-clockwise in the (i, j) plane.
        let nk = level.n() as i64;
        for t in level.triangles() {
            let p = t.map(|v| (i64::from(v) % nk, i64::from(v) / nk));
            let cross =
                (p[1].0 - p[0].0) * (p[2].1 - p[0].1) - (p[1].1 - p[0].1) * (p[2].0 - p[0].0);
            assert!(
                cross > 0,
                "{name} level {k}: triangle {t:?} winds the other way"
            );
        }
    }
    assert!(surface.level(count).is_err());
}

#[test]
fn every_mip_level_of_a_closed_surface_is_watertight() {
    for (s, genus) in [(Shape::Torus, 1), (Shape::Sphere, 0)] {
        let surface = common::coded_surface(s, 257, Rate::Bytes(4000));
        assert_levels_watertight(&format!("{s:?}"), &surface, genus, 6);
    }
}

#[cfg(feature = "glam")]
#[test]
fn glam_buffers_match_the_f32_ones() {
    let level = common::coded_surface(Shape::Tube, 33, Rate::Bytes(1200))
        .level(1)
        .unwrap();
    let flat = level.buffers();
    let mut p = vec![glam::Vec3::ZERO; level.vertex_count()];
    let mut uv = vec![glam::Vec2::ZERO; level.vertex_count()];
    level.write_positions_vec3(&mut p).unwrap();
    level.write_texcoords_vec2(level.n(), &mut uv).unwrap();
    for k in 0..level.vertex_count() {
        assert_eq!(p[k].to_array(), flat.positions[3 * k..3 * k + 3]);
        assert_eq!(uv[k].to_array(), flat.texcoords[2 * k..2 * k + 2]);
    }
}
