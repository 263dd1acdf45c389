//! Files of several charts (`spec/gim.md` §2.1, §9): one geometry image per part of a mesh, one shared frame, one
//! byte budget. Built here from two analytic surfaces side by side (a torus and an ellipsoid), and from the corpus
//! assets with several parts.

mod common;

use gimcodec::analytic::Shape;
use gimcodec::container::chunk::{split_chunks, write_chunk, GDAT, NHDR, SIGNATURE};
use gimcodec::image::{image_psnr, GeometryImage};
use gimcodec::{
    decode, encode, ChartInput, DecodeOptions, Decoder, EncodeInput, EncodeOptions, Frame, Rate,
    SampleGrid, Sideband,
};

/// A torus at 65² and an ellipsoid at 33² beside it, both in the frame of the two together.
fn two_parts() -> [(GeometryImage, Sideband); 2] {
    let (torus, ts) = Shape::Torus.geometry_image(65).unwrap();
    let (sphere, ss) = Shape::Sphere.geometry_image(33).unwrap();
    let tp = torus.positions();
    let sp: Vec<[f64; 3]> = sphere
        .positions()
        .iter()
        .map(|p| [p[0] + 3.0, p[1], p[2]])
        .collect();
    let all: Vec<[f64; 3]> = tp.iter().chain(&sp).copied().collect();
    let frame = Frame::fit(&all, 12).unwrap();
    [
        (GeometryImage::in_frame(65, &tp, frame, 12).unwrap(), ts),
        (GeometryImage::in_frame(33, &sp, frame, 12).unwrap(), ss),
    ]
}

fn encode_parts(parts: &[(GeometryImage, Sideband); 2], rate: Rate) -> Vec<u8> {
    let extra = [ChartInput {
        image: &parts[1].0,
        sideband: Some(&parts[1].1),
    }];
    let input = EncodeInput {
        sideband: Some(&parts[0].1),
        extra_charts: &extra,
        ..EncodeInput::new(&parts[0].0)
    };
    encode(&input, &EncodeOptions::at(rate)).unwrap()
}

fn grids(d: &gimcodec::Decoded) -> Vec<SampleGrid> {
    std::iter::once(d.image.grid.clone())
        .chain(d.extra_charts.iter().map(|c| c.image.grid.clone()))
        .collect()
}

#[test]
fn two_charts_round_trip_losslessly_and_fuse_each_part() {
    let parts = two_parts();
    let file = encode_parts(&parts, Rate::Lossless);
    let d = decode(&file, &DecodeOptions::default()).unwrap();
    assert_eq!(d.chart_count(), 2);
    assert_eq!(d.header.chart_stream(1).n, 33);
    assert_eq!(
        grids(&d),
        vec![parts[0].0.grid.clone(), parts[1].0.grid.clone()]
    );
    assert_eq!(d.extra_charts[0].sideband.as_ref(), Some(&parts[1].1));
    assert!(d.stats.complete);
    // Every mip level: a closed torus and a closed ellipsoid, watertight, χ = 0 + 2; the 33² chart stops at its
    // coarsest level while the 65² one goes on.
    assert!(d.level_count() >= 3);
    for k in 0..d.level_count() {
        let t = d.mesh(true, k).unwrap().topology();
        assert!(t.is_watertight(), "level {k}: {t:?}");
        assert_eq!((t.euler, t.boundary_loops), (2, 0), "level {k}");
    }
    assert!(d.mesh(true, d.level_count()).is_err());
}

#[test]
fn one_budget_is_shared_by_every_chart() {
    let parts = two_parts();
    let mut last = [0.0f64; 2];
    for budget in [250usize, 700, 2000, 4000] {
        let file = encode_parts(&parts, Rate::Bytes(budget));
        assert!(file.len() <= budget, "{} > {budget}", file.len());
        assert!(
            file.len() + 40 >= budget,
            "{} bytes of {budget}",
            file.len()
        );
        let d = decode(&file, &DecodeOptions::default()).unwrap();
        assert!(d.extra_charts[0].stats.decisions > 0, "at {budget} B");
        let psnr = [
            image_psnr(&parts[0].0.grid, &d.image.grid),
            image_psnr(&parts[1].0.grid, &d.extra_charts[0].image.grid),
        ];
        for c in 0..2 {
            assert!(
                psnr[c] > last[c],
                "chart {c} at {budget} B: {psnr:?} after {last:?}"
            );
        }
        // Equal step, equal planes: the charts end up near the same quality rather than one starving.
        assert!((psnr[0] - psnr[1]).abs() < 12.0, "{psnr:?} at {budget} B");
        last = psnr;
    }
}

#[test]
fn cut_and_streamed_multi_chart_files_decode_like_whole_ones() {
    let parts = two_parts();
    let file = encode_parts(&parts, Rate::Bytes(6000));
    let whole = decode(&file, &DecodeOptions::default()).unwrap();
    let mut d = Decoder::new(DecodeOptions::default());
    for piece in file.chunks(37) {
        d.feed(piece).unwrap();
    }
    let streamed = d.decode().unwrap();
    assert_eq!(grids(&streamed), grids(&whole));
    assert_eq!(streamed.stats, whole.stats);
    // Every prefix past the header decodes, and a longer prefix is never worse in total.
    let mut last = f64::NEG_INFINITY;
    for cut in (80..file.len()).step_by(211) {
        let p = decode(&file[..cut], &DecodeOptions::default()).unwrap();
        assert!(p.truncated);
        let g = grids(&p);
        let err: f64 = [
            image_psnr(&parts[0].0.grid, &g[0]),
            image_psnr(&parts[1].0.grid, &g[1]),
        ]
        .iter()
        .sum();
        assert!(err >= last - 1e-9, "cut at {cut}");
        last = err;
    }
}

/// Rebuilds `file` with `f` applied to each chunk's (type, data); `None` drops the chunk.
fn rewrite(file: &[u8], f: impl Fn(u8, &[u8]) -> Option<Vec<u8>>) -> Vec<u8> {
    let mut out = SIGNATURE.to_vec();
    for c in split_chunks(file).unwrap() {
        if c.ty == gimcodec::container::chunk::END {
            out.push(c.ty);
            continue;
        }
        if let Some(d) = f(c.ty, c.data) {
            write_chunk(&mut out, c.ty, &d);
        }
    }
    out
}

#[test]
fn hostile_chart_indices_and_attribute_groups() {
    let parts = two_parts();
    let file = encode_parts(&parts, Rate::Bytes(2000));
    // A GDAT for a chart the header does not declare.
    let bad = rewrite(&file, |ty, d| {
        let mut d = d.to_vec();
        if ty == GDAT {
            d[0] = 7;
        }
        Some(d)
    });
    let e = decode(&bad, &DecodeOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("chart 7") && e.contains("2 charts"), "{e}");
    // An attribute group in a multi-chart file is skipped with a warning, and the geometry decodes as before.
    let mut with_group = file[..file.len() - 1].to_vec();
    write_chunk(&mut with_group, NHDR, &[1, 0x80, 0x00]);
    with_group.push(gimcodec::container::chunk::END);
    let d = decode(&with_group, &DecodeOptions::default()).unwrap();
    assert!(d.normal_map.is_none());
    assert!(
        d.warnings.iter().any(|w| w.contains("multi-chart")),
        "{:?}",
        d.warnings
    );
    let plain = decode(&file, &DecodeOptions::default()).unwrap();
    assert_eq!(grids(&d), grids(&plain));
    // A file whose chart indices stop short still decodes: a chart without segments is all zero, not an error.
    let first_only = rewrite(&file, |ty, d| (ty != GDAT || d[0] == 0).then(|| d.to_vec()));
    let d = decode(&first_only, &DecodeOptions::default()).unwrap();
    assert_eq!(d.extra_charts[0].stats.decisions, 0);
}

#[test]
fn encoder_refuses_charts_that_do_not_fit_together() {
    let parts = two_parts();
    let (other, os) = Shape::Sphere.geometry_image(33).unwrap();
    let extra = [ChartInput {
        image: &other,
        sideband: Some(&os),
    }];
    let input = EncodeInput {
        sideband: Some(&parts[0].1),
        extra_charts: &extra,
        ..EncodeInput::new(&parts[0].0)
    };
    let e = encode(&input, &EncodeOptions::at(Rate::Full))
        .unwrap_err()
        .to_string();
    assert!(e.contains("chart 1") && e.contains("frame"), "{e}");
    let extra = [ChartInput {
        image: &parts[1].0,
        sideband: Some(&parts[0].1),
    }];
    let input = EncodeInput {
        extra_charts: &extra,
        ..input
    };
    let e = encode(&input, &EncodeOptions::at(Rate::Full))
        .unwrap_err()
        .to_string();
    assert!(e.contains("chart 1") && e.contains("sideband"), "{e}");
}

/// The corpus assets of several parts convert with default options but the size (65², to keep the test quick),
/// every part becomes a chart, and the decoded mesh has each part's genus and boundary loops.
#[cfg(feature = "convert")]
#[test]
fn assets_of_several_parts_keep_every_part() {
    use gimcodec::convert::{convert_file, ConvertOptions};
    for (name, charts) in [("suzanne.obj", 4), ("teapot.obj", 4), ("ogre.obj", 44)] {
        let path = common::corpus_mesh_path(name);
        let c = convert_file(
            &path,
            &ConvertOptions::default().with_size(65),
            &mut |_, _| {},
        )
        .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(c.chart_count(), charts, "{name}");
        let mut extra = Vec::new();
        for p in &c.extra_parts {
            extra.push(ChartInput {
                image: &p.conversion.image,
                sideband: Some(&p.conversion.sideband),
            });
        }
        let input = EncodeInput {
            sideband: Some(&c.conversion.sideband),
            extra_charts: &extra,
            ..EncodeInput::new(&c.conversion.image)
        };
        let file = encode(&input, &EncodeOptions::at(Rate::Lossless)).unwrap();
        let d = decode(&file, &DecodeOptions::default()).unwrap();
        let originals: Vec<&gimcodec::mesh::Validated> = std::iter::once(&c.original)
            .chain(c.extra_parts.iter().map(|p| &p.original))
            .collect();
        for (k, (s, o)) in d
            .chart_surfaces(true)
            .into_iter()
            .zip(&originals)
            .enumerate()
        {
            let t = s.into_level(0).unwrap().into_mesh().topology();
            assert_eq!(
                (t.genus(), t.boundary_loops),
                (Some(o.genus), o.boundary_loops),
                "{name} chart {k}"
            );
        }
        assert!(c.remesh_psnr > 50.0, "{name}: {:.2} dB", c.remesh_psnr);
    }
}
