//! Round trips on the analytic surfaces: lossless is bit-exact, quality rises with rate, budgets are hit, every
//! cut of a stream decodes, fused meshes are watertight with the right genus.

use gimcodec::analytic::Surface;
use gimcodec::codec::{decode, encode, DecodeOptions, EncodeInput, EncodeOptions, Rate};
use gimcodec::coder::CoderOptions;
use gimcodec::image::image_psnr;
use gimcodec::{fuse, remesh};

fn encode_surface(s: Surface, n: usize, rate: Rate, contexts: bool) -> Vec<u8> {
    let (image, sideband) = s.geometry_image(n).unwrap();
    let input = EncodeInput {
        sideband: Some(&sideband),
        ..EncodeInput::new(&image)
    };
    let opts = EncodeOptions {
        rate,
        coder: CoderOptions {
            contexts,
            ..Default::default()
        },
        ..Default::default()
    };
    encode(&input, &opts).unwrap()
}

#[test]
fn lossless_is_bit_exact() {
    for s in Surface::ALL {
        for n in [17, 65, 129] {
            let (image, _) = s.geometry_image(n).unwrap();
            let bytes = encode_surface(s, n, Rate::Lossless, true);
            let d = decode(
                &bytes,
                &DecodeOptions {
                    strict: true,
                    ..Default::default()
                },
            )
            .unwrap();
            assert_eq!(d.image.grid, image.grid, "{} n={n}", s.name());
            assert!(d.stats.complete);
            assert_eq!(d.image.frame, image.frame);
        }
    }
}

#[test]
fn psnr_rises_with_rate_and_budget_is_hit() {
    for s in Surface::ALL {
        let (image, _) = s.geometry_image(129).unwrap();
        let lossless = encode_surface(s, 129, Rate::Lossless, true).len();
        let mut last = 0.0;
        for bytes in [400usize, 800, 1600, 3200, 6400, 12800] {
            let file = encode_surface(s, 129, Rate::Bytes(bytes), true);
            assert!(
                file.len() <= bytes,
                "{} bytes over budget {bytes}",
                file.len()
            );
            if bytes < lossless {
                assert!(
                    file.len() as f64 >= 0.99 * bytes as f64,
                    "{} bytes for budget {bytes}",
                    file.len()
                );
            }
            let d = decode(&file, &DecodeOptions::default()).unwrap();
            let psnr = image_psnr(&image.grid, &d.image.grid);
            eprintln!("{} 129 {bytes} B: {psnr:.2} dB", s.name());
            assert!(
                psnr > last,
                "{}: {psnr} dB at {bytes} B is not above {last}",
                s.name()
            );
            last = psnr;
        }
    }
}

#[test]
fn contexts_beat_plain_models() {
    for s in [Surface::Torus, Surface::Sphere] {
        let (image, _) = s.geometry_image(129).unwrap();
        for bytes in [600usize, 2400] {
            let psnr = |contexts| {
                let d = decode(
                    &encode_surface(s, 129, Rate::Bytes(bytes), contexts),
                    &DecodeOptions::default(),
                )
                .unwrap();
                image_psnr(&image.grid, &d.image.grid)
            };
            let (on, off) = (psnr(true), psnr(false));
            eprintln!(
                "{} {bytes}: contexts {on:.2} dB, plain {off:.2} dB",
                s.name()
            );
            assert!(on > off + 0.3, "{}: contexts {on} vs plain {off}", s.name());
        }
    }
}

#[test]
fn every_cut_of_a_file_decodes() {
    let file = encode_surface(Surface::Sphere, 33, Rate::Bytes(1500), true);
    let (image, _) = Surface::Sphere.geometry_image(33).unwrap();
    let mut last_decisions = 0;
    let header_end = 8 + 12 + 56;
    for cut in 0..=file.len() {
        let r = decode(&file[..cut], &DecodeOptions::default());
        if cut < header_end {
            assert!(r.is_err(), "cut at {cut} inside the header must fail");
            continue;
        }
        let d = r.unwrap_or_else(|e| panic!("cut at {cut}: {e}"));
        assert!(
            d.stats.decisions >= last_decisions,
            "cut {cut}: fewer decisions than a shorter cut"
        );
        last_decisions = d.stats.decisions;
        assert_eq!(d.truncated, cut < file.len());
        let _ = image_psnr(&image.grid, &d.image.grid);
    }
    assert!(decode(
        &file[..file.len() - 1],
        &DecodeOptions {
            strict: true,
            ..Default::default()
        }
    )
    .is_err());
}

#[test]
fn fused_meshes_are_watertight_with_the_right_topology() {
    for s in Surface::ALL {
        let (g, b) = s.topology();
        for rate in [Rate::Bytes(700), Rate::Lossless] {
            let file = encode_surface(s, 65, rate, true);
            let d = decode(&file, &DecodeOptions::default()).unwrap();
            let sb = d.sideband.as_ref().unwrap();
            let pos = d.image.positions();
            let fused = fuse::fuse(65, &pos, sb, true);
            for class in sb.classes() {
                let (i0, j0) = sb.border_point(class[0]);
                for &t in &class[1..] {
                    let (i, j) = sb.border_point(t);
                    assert_eq!(fused[j * 65 + i], fused[j0 * 65 + i0], "mates differ");
                }
            }
            let mesh = remesh::remesh(65, &fused, Some(&sb.fuse_map()));
            let topo = mesh.topology();
            assert_eq!(topo.bad_edges, 0, "{}: {topo:?}", s.name());
            assert_eq!(topo.boundary_loops as u32, b, "{}: {topo:?}", s.name());
            assert_eq!(topo.genus(), Some(i64::from(g)), "{}: {topo:?}", s.name());
            if b == 0 {
                assert!(topo.is_watertight());
                assert!(mesh.signed_volume() > 0.0, "{} winds inward", s.name());
            }
        }
    }
}
