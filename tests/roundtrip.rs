//! Round trips on the analytic surfaces: lossless is bit-exact, quality rises with rate, budgets are hit, every
//! cut of a stream decodes, fused meshes are watertight with the right genus.

mod common;

use gimcodec::analytic::Shape;
use gimcodec::image::image_psnr;
use gimcodec::reconstruct::{fuse, remesh};
use gimcodec::CoderOptions;
use gimcodec::{decode, encode, DecodeOptions, EncodeInput, EncodeOptions, Rate};

fn encode_surface(s: Shape, n: usize, rate: Rate, contexts: bool) -> Vec<u8> {
    common::coded_with(s, n, rate, CoderOptions::default().with_contexts(contexts))
}

#[test]
fn lossless_is_bit_exact() {
    for s in Shape::ALL {
        for n in [17, 65, 129] {
            let (image, _) = s.geometry_image(n).unwrap();
            let bytes = encode_surface(s, n, Rate::Lossless, true);
            let d = decode(&bytes, &DecodeOptions::default().with_strict(true)).unwrap();
            assert_eq!(d.image.grid, image.grid, "{} n={n}", s.name());
            assert!(d.stats.complete);
            assert_eq!(d.image.frame, image.frame);
        }
    }
}

#[test]
fn psnr_rises_with_rate_and_budget_is_hit() {
    for s in Shape::ALL {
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
    for s in [Shape::Torus, Shape::Sphere] {
        let (image, _) = s.geometry_image(129).unwrap();
        for bytes in [600usize, 2400] {
            // Sample PSNR weighs tangential error like normal error, which local frames trade away on purpose: x,
            // y, z coding isolates what the contexts do.
            let psnr = |contexts| {
                let coder = CoderOptions::default()
                    .with_contexts(contexts)
                    .with_frame_levels(0);
                let d = decode(
                    &common::coded_with(s, 129, Rate::Bytes(bytes), coder),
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
    let file = encode_surface(Shape::Sphere, 33, Rate::Bytes(1500), true);
    let (image, _) = Shape::Sphere.geometry_image(33).unwrap();
    let mut last_decisions = 0;
    let mut worst_psnr = f64::INFINITY;
    let full_psnr = image_psnr(
        &image.grid,
        &decode(&file, &DecodeOptions::default()).unwrap().image.grid,
    );
    let head = gimcodec::container::chunk::split_chunks(&file).unwrap()[0];
    let header_end = head.offset + head.size;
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
        // Every prefix is an image of the surface (nothing decodes to garbage) and none beats the whole file by more
        // than a hair: one decision can raise the image error a little (a newly significant coefficient is
        // reconstructed at 1.625·2^p, tangents are weighted), so the image PSNR is not monotone decision by decision.
        let psnr = image_psnr(&image.grid, &d.image.grid);
        assert!(
            psnr <= full_psnr + 0.05,
            "cut {cut}: {psnr} dB over the whole file's {full_psnr}"
        );
        worst_psnr = worst_psnr.min(psnr);
    }
    assert!(worst_psnr > 10.0, "a prefix decoded to {worst_psnr} dB");
    assert!(full_psnr > worst_psnr + 20.0, "{full_psnr} vs {worst_psnr}");
    assert!(decode(
        &file[..file.len() - 1],
        &DecodeOptions::default().with_strict(true)
    )
    .is_err());
}

#[test]
fn fused_meshes_are_watertight_with_the_right_topology() {
    for s in Shape::ALL {
        let (g, b) = s.topology();
        for rate in [Rate::Bytes(700), Rate::Lossless] {
            let file = encode_surface(s, 65, rate, true);
            let d = decode(&file, &DecodeOptions::default()).unwrap();
            let sb = d.sideband.as_ref().unwrap();
            let pos = d.image.positions();
            let fused = fuse(65, &pos, sb, true);
            for class in sb.classes() {
                let (i0, j0) = sb.border_point(class[0]);
                for &t in &class[1..] {
                    let (i, j) = sb.border_point(t);
                    assert_eq!(fused[j * 65 + i], fused[j0 * 65 + i0], "mates differ");
                }
            }
            let mesh = remesh(65, &fused, Some(&sb.fuse_map()));
            let mut keys = std::collections::HashSet::new();
            for t in &mesh.triangles {
                assert!(
                    t[0] != t[1] && t[1] != t[2] && t[0] != t[2],
                    "degenerate triangle {t:?}"
                );
                let mut k = *t;
                k.sort_unstable();
                assert!(keys.insert(k), "duplicate triangle {t:?}");
            }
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

/// The largest jump of the correction that fusing applies (fused − decoded) between the border and the first
/// interior row or column: averaging alone moves the border and not its neighbours, a step of the full
/// displacement; diffusion spreads the displacement inward.
fn border_step(n: usize, fused: &[[f64; 3]], decoded: &[[f64; 3]]) -> f64 {
    let e = |k: usize| [0, 1, 2].map(|a| fused[k][a] - decoded[k][a]);
    let jump = |a: usize, b: usize| {
        (0..3)
            .map(|c| (e(a)[c] - e(b)[c]).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    let mut worst = 0.0f64;
    for t in 1..n - 1 {
        worst = worst.max(jump(t, n + t)); // top row
        worst = worst.max(jump(t * n, t * n + 1)); // left column
        worst = worst.max(jump((n - 1) * n + t, (n - 2) * n + t)); // bottom row
        worst = worst.max(jump(t * n + n - 1, t * n + n - 2)); // right column
    }
    worst
}

#[test]
fn fusing_never_costs_quality() {
    use gimcodec::metric::surface_distance;
    for s in [Shape::Torus, Shape::Sphere] {
        let n = 129;
        let (image, sideband) = s.geometry_image(n).unwrap();
        let reference = remesh(n, &image.positions(), Some(&sideband.fuse_map()));
        for bytes in [400, 1000, 3000] {
            let d = decode(
                &encode_surface(s, n, Rate::Bytes(bytes), true),
                &DecodeOptions::default(),
            )
            .unwrap();
            let psnr = |fuse_cut| {
                let m = d.surface(fuse_cut).level(0).unwrap().mesh();
                surface_distance(&reference, &m, 50_000, 5).psnr()
            };
            let (fused, unfused) = (psnr(true), psnr(false));
            eprintln!(
                "{} {bytes} B: fused {fused:.2} dB, unfused {unfused:.2} dB",
                s.name()
            );
            assert!(
                fused >= unfused - 0.01,
                "{} {bytes} B: {fused} < {unfused}",
                s.name()
            );
        }
    }
}

#[test]
fn local_frames_lower_the_surface_distance() {
    use gimcodec::metric::surface_distance;
    let n = 129;
    // Not the torus at 600 B: there the frames lose 3.5 dB, because the axis-aligned analytic torus has whole
    // channels of zero detail in x, y, z (z depends on one parameter only) that a rotation mixes away. Measured
    // here: sphere 600 B +2.5 dB, sphere 2400 B +2.8 dB, torus 2400 B +3.5 dB.
    for (s, bytes) in [
        (Shape::Sphere, 600usize),
        (Shape::Sphere, 2400),
        (Shape::Torus, 2400),
    ] {
        let (image, sideband) = s.geometry_image(n).unwrap();
        let reference = remesh(n, &image.positions(), Some(&sideband.fuse_map()));
        let psnr = |frame_levels| {
            let coder = CoderOptions::default().with_frame_levels(frame_levels);
            let d = decode(
                &common::coded_with(s, n, Rate::Bytes(bytes), coder),
                &DecodeOptions::default(),
            )
            .unwrap();
            let m = d.surface(true).level(0).unwrap().mesh();
            surface_distance(&reference, &m, 50_000, 5).psnr()
        };
        let (framed, xyz) = (psnr(CoderOptions::default().frame_levels), psnr(0));
        eprintln!(
            "{} {bytes} B: local frames {framed:.2} dB, x y z {xyz:.2} dB",
            s.name()
        );
        assert!(
            framed > xyz + 1.0,
            "{} {bytes} B: frames {framed} vs x y z {xyz}",
            s.name()
        );
    }
}

#[test]
fn diffusion_removes_the_step_next_to_the_cut() {
    let n = 129;
    let file = encode_surface(Shape::Torus, n, Rate::Bytes(500), true);
    let d = decode(&file, &DecodeOptions::default()).unwrap();
    let sb = d.sideband.as_ref().unwrap();
    let pos = d.image.positions();
    let stepped = border_step(n, &fuse(n, &pos, sb, false), &pos);
    let diffused = border_step(n, &fuse(n, &pos, sb, true), &pos);
    assert!(stepped > 0.0, "lossy decoding must leave mates apart");
    eprintln!("largest correction step at the border: averaged only {stepped:.3e}, diffused {diffused:.3e}");
    // About 0.5 with x, y, z coding and with local frames.
    assert!(
        diffused < 0.6 * stepped,
        "diffusion must smooth the border: {diffused} vs {stepped}"
    );
}

#[test]
fn normal_maps_travel_with_the_geometry() {
    let s = Shape::Sphere;
    let (image, sideband) = s.geometry_image(65).unwrap();
    let nm = s.normal_map(128, 8).unwrap();
    let input = EncodeInput {
        sideband: Some(&sideband),
        normal_map: Some(&nm),
        ..EncodeInput::new(&image)
    };
    let lossless = encode(&input, &EncodeOptions::at(Rate::Lossless)).unwrap();
    let d = decode(&lossless, &DecodeOptions::default()).unwrap();
    assert_eq!(d.normal_map.as_ref(), Some(&nm));
    assert_eq!(d.image.grid, image.grid);
    let lossy = encode(&input, &EncodeOptions::at(Rate::Bytes(4000))).unwrap();
    assert!(lossy.len() <= 4000 && lossy.len() >= 3960);
    let d = decode(&lossy, &DecodeOptions::default()).unwrap();
    let npsnr = image_psnr(&nm, d.normal_map.as_ref().unwrap());
    assert!(npsnr > 30.0, "normal map PSNR {npsnr}");
    // No share, or a share too small for a segment: the normal map is left out and the budget still holds.
    for (bytes, share) in [(4000, 0.0), (300, 0.02)] {
        let f = encode(
            &input,
            &EncodeOptions::at(Rate::Bytes(bytes)).with_normal_share(share),
        )
        .unwrap();
        assert!(
            f.len() <= bytes && f.len() >= bytes * 99 / 100,
            "{} bytes for {bytes}",
            f.len()
        );
        assert!(decode(&f, &DecodeOptions::default())
            .unwrap()
            .normal_map
            .is_none());
    }
    // A cut inside the normal map leaves the geometry whole.
    let geo_only = decode(&lossy[..lossy.len() - 200], &DecodeOptions::default()).unwrap();
    assert_eq!(geo_only.image.grid, d.image.grid);
}

/// Bytes of a file that are not range-coded payload: signature, chunk framing, HEAD with frame and sideband, segment
/// decision counts and END.
fn fixed_cost(file: &[u8]) -> usize {
    use gimcodec::container::chunk::{split_chunks, GDAT};
    let payload: usize = split_chunks(file)
        .unwrap()
        .iter()
        .filter(|c| c.ty == GDAT)
        .map(|c| c.data.len() - c.data.iter().position(|&b| b & 0x80 == 0).unwrap() - 1)
        .sum();
    file.len() - payload
}

#[test]
fn a_lossy_file_with_its_sideband_costs_at_most_40_bytes_besides_its_payload() {
    for s in Shape::ALL {
        for n in [65, 257, 513] {
            let file = encode_surface(s, n, Rate::Bytes(3000), true);
            let cost = fixed_cost(&file);
            eprintln!("{} {n}: {cost} bytes of {}", s.name(), file.len());
            assert!(cost <= 40, "{} at {n}: {cost} bytes", s.name());
        }
    }
    // The smallest budget that still holds a segment.
    let tiny = encode_surface(Shape::Torus, 257, Rate::Bytes(64), true);
    assert!(tiny.len() <= 64 && tiny.len() > 40, "{} bytes", tiny.len());
}

/// A lossy 9/7 decode places each sample by its value before rounding (spec §9, positions): within half a sample
/// of the sample, and, where rounding is much of the error, closer to the true surface than the rounded samples.
/// A lossless decode has no fine values: its positions are its samples'.
#[test]
fn lossy_positions_come_from_the_values_before_rounding() {
    use gimcodec::metric::surface_distance;
    use gimcodec::GeometryImage;
    let shape = Shape::Sphere;
    // The true ellipsoid, densely: what a 12-bit 257² image approximates.
    let m = 1025;
    let (_, dense_sideband) = shape.geometry_image(m).unwrap();
    let dense: Vec<[f64; 3]> = (0..m * m)
        .map(|k| {
            let d = (m - 1) as f64;
            shape.eval((k % m) as f64 / d, (k / m) as f64 / d).0
        })
        .collect();
    let truth = remesh(m, &dense, Some(&dense_sideband.fuse_map()));
    let n = 257;
    let (image, sideband) = shape.geometry_image(n).unwrap();
    let fuse_map = sideband.fuse_map();
    let rms = |img: &GeometryImage| {
        let p = fuse(n, &img.positions(), &sideband, false);
        surface_distance(&truth, &remesh(n, &p, Some(&fuse_map)), 20_000, 1).rms()
    };
    let file = encode_surface(shape, n, Rate::Bpp(2.0), true);
    let d = decode(&file, &DecodeOptions::default()).unwrap();
    let fine = d
        .image
        .fine
        .as_ref()
        .expect("a lossy 9/7 decode has fine values");
    for (f, s) in fine.iter().zip(d.image.grid.samples()) {
        for c in 0..3 {
            assert!(
                (i32::from(f[c]) - 16 * i32::from(s[c])).abs() <= 8,
                "{f:?} {s:?}"
            );
        }
    }
    let rounded = GeometryImage {
        fine: None,
        ..d.image.clone()
    };
    let (with_fine, without) = (rms(&d.image), rms(&rounded));
    assert!(
        with_fine < without * 0.95,
        "fine {with_fine:e}, rounded {without:e}"
    );
    let lossless = decode(
        &encode_surface(shape, n, Rate::Lossless, true),
        &DecodeOptions::default(),
    )
    .unwrap();
    assert!(lossless.image.fine.is_none());
    assert_eq!(lossless.image.positions(), image.positions());
}

/// On a real-sized image with its sideband and a normal map, what `encode_and_reconstruct` says the geometry
/// decodes to is the decoder's grid at every rate, and a file of several charts says nothing.
#[test]
fn the_encoder_knows_what_its_file_decodes_to() {
    let s = Shape::Torus;
    let (image, sideband) = s.geometry_image(129).unwrap();
    let nm = s.normal_map(128, 8).unwrap();
    let input = EncodeInput {
        sideband: Some(&sideband),
        normal_map: Some(&nm),
        ..EncodeInput::new(&image)
    };
    for rate in [
        Rate::Bytes(300),
        Rate::Bytes(2_000),
        Rate::Bpp(1.0),
        Rate::Bpp(4.0),
        Rate::Lossless,
    ] {
        let file = gimcodec::encode_and_reconstruct(&input, &EncodeOptions::at(rate)).unwrap();
        let d = decode(&file.bytes, &DecodeOptions::default().with_strict(true)).unwrap();
        assert_eq!(file.decoded.as_ref(), Some(&d.image.grid), "{rate:?}");
    }
    let charts = [gimcodec::ChartInput {
        image: &image,
        sideband: Some(&sideband),
    }];
    let two = EncodeInput {
        extra_charts: &charts,
        ..EncodeInput::new(&image)
    };
    let file =
        gimcodec::encode_and_reconstruct(&two, &EncodeOptions::at(Rate::Bytes(3_000))).unwrap();
    assert!(file.decoded.is_none());
}
