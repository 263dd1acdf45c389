//! The conformance set: `corpus/conformance/*.gim` decode to the samples whose CRC-32 the manifest lists (any change
//! to the decoder's output shows up here), and `x_*.gim` files fail with the error the manifest names. The analytic
//! corpus files decode to exactly what the generator makes.
//!
//! The encoder is held separately to `encoder-lock.txt` (CRC-32 of what it writes for each case): an encoder change
//! updates that list (`-- --ignored lock_encoder`) and leaves the decoder's goldens alone. Regenerate everything
//! (after a deliberate format change) with `cargo test --release --test conformance -- --ignored regenerate`.

use gimcodec::analytic::Shape;
use gimcodec::container::chunk::{
    split_chunks, type_name, write_chunk, END, GDAT, HEAD, META, NDAT, NHDR, SIGNATURE,
    SIGNATURE_V1,
};
use gimcodec::container::GeometryHeader;
use gimcodec::CoderOptions;
use gimcodec::{decode, encode, DecodeOptions, EncodeInput, EncodeOptions, Rate};
use gimcodec::{Error, FormatError};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

fn dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("corpus/conformance")
}

struct Case {
    name: &'static str,
    surface: Shape,
    n: usize,
    rate: Rate,
    contexts: bool,
    normal_map: Option<usize>,
    cut: Option<usize>,
    /// A second chart: this surface at this size, beside the first, in the frame of both (§2.1).
    second: Option<(Shape, usize)>,
    /// A sideband instead of the surface's own (its paths in boundary order, as (kind, length)).
    sideband: Option<fn(usize) -> gimcodec::Sideband>,
    /// The version byte written instead of this crate's (a file of an older version that reads the same).
    version: Option<u8>,
    what: &'static str,
}

/// Sixteen boundary paths of different short lengths on a 65² image: written with Exp-Golomb lengths (§5).
fn short_boundary_paths(n: usize) -> gimcodec::Sideband {
    use gimcodec::sideband::{CutPath, PathKind};
    let lens = [4, 8, 4, 12, 4, 20, 4, 8, 64, 4, 4, 8, 4, 12, 4, 92];
    let paths = lens
        .iter()
        .map(|&len| CutPath {
            kind: PathKind::Boundary,
            len,
        })
        .collect();
    gimcodec::Sideband::new(n, 0, paths).unwrap()
}

fn cases() -> Vec<Case> {
    let c = |name, surface, n, rate, contexts, normal_map, cut, what| Case {
        name,
        surface,
        n,
        rate,
        contexts,
        normal_map,
        cut,
        second: None,
        sideband: None,
        version: None,
        what,
    };
    let mut v = vec![
        c(
            "sphere-9-lossless.gim",
            Shape::Sphere,
            9,
            Rate::Lossless,
            true,
            None,
            None,
            "smallest sphere, 5/3 lossless (the spec's hex-dump example)",
        ),
        c(
            "torus-65-lossless.gim",
            Shape::Torus,
            65,
            Rate::Lossless,
            true,
            None,
            None,
            "torus, 5/3 lossless",
        ),
        c(
            "torus-65-600B.gim",
            Shape::Torus,
            65,
            Rate::Bytes(600),
            true,
            None,
            None,
            "torus, 9/7 at 600 bytes, contexts",
        ),
        c(
            "sphere-65-800B-plain.gim",
            Shape::Sphere,
            65,
            Rate::Bytes(800),
            false,
            None,
            None,
            "sphere, 9/7 at 800 bytes, plain models",
        ),
        c(
            "tube-33-lossless.gim",
            Shape::Tube,
            33,
            Rate::Lossless,
            true,
            None,
            None,
            "open tube with two boundary loops, lossless",
        ),
        c(
            "sphere-129-0.3bpp.gim",
            Shape::Sphere,
            129,
            Rate::Bpp(0.3),
            true,
            None,
            None,
            "sphere, 9/7 at 0.3 bits/sample",
        ),
        c(
            "torus-33-normals.gim",
            Shape::Torus,
            33,
            Rate::Bytes(3000),
            true,
            Some(64),
            None,
            "torus with a 64×64 normal map",
        ),
        c(
            "sphere-65-cut.gim",
            Shape::Sphere,
            65,
            Rate::Bytes(2000),
            true,
            None,
            Some(1234),
            "a 2000-byte file cut at byte 1234 inside its GDAT",
        ),
    ];
    v.push(Case {
        version: Some(3),
        ..c(
            "torus-65-600B-v3.gim",
            Shape::Torus,
            65,
            Rate::Bytes(600),
            true,
            None,
            None,
            "torus-65-600B.gim as format version 3 writes it (its sideband has B₁-bit lengths): read as it is",
        )
    });
    v.push(Case {
        sideband: Some(short_boundary_paths),
        ..c(
            "sphere-65-600B-golomb.gim",
            Shape::Sphere,
            65,
            Rate::Bytes(600),
            true,
            None,
            None,
            "sphere with a sideband of 16 short boundary paths, written with Exp-Golomb lengths (§5)",
        )
    });
    v.push(Case {
        second: Some((Shape::Sphere, 17)),
        ..c(
            "parts-2-1500B.gim",
            Shape::Torus,
            33,
            Rate::Bytes(1500),
            true,
            None,
            None,
            "two charts, a torus (33×33) and an ellipsoid beside it (17×17), sharing 1500 bytes",
        )
    });
    v
}

fn build(case: &Case) -> Vec<u8> {
    let (mut image, sideband) = case.surface.geometry_image(case.n).unwrap();
    let sideband = case.sideband.map_or(sideband, |f| f(case.n));
    let second = case.second.map(|(shape, n)| {
        let (other, sb) = shape.geometry_image(n).unwrap();
        let first = image.positions();
        let moved: Vec<[f64; 3]> = other
            .positions()
            .iter()
            .map(|p| [p[0] + 3.0, p[1], p[2]])
            .collect();
        let all: Vec<[f64; 3]> = first.iter().chain(&moved).copied().collect();
        let frame = gimcodec::Frame::fit(&all, 12).unwrap();
        image = gimcodec::GeometryImage::in_frame(case.n, &first, frame, 12).unwrap();
        (
            gimcodec::GeometryImage::in_frame(n, &moved, frame, 12).unwrap(),
            sb,
        )
    });
    let extra: Vec<gimcodec::ChartInput<'_>> = second
        .iter()
        .map(|(image, sideband)| gimcodec::ChartInput {
            image,
            sideband: Some(sideband),
        })
        .collect();
    let nm = case
        .normal_map
        .map(|m| case.surface.normal_map(m, 8).unwrap());
    let meta = vec![(
        "source".to_string(),
        format!("analytic {}", case.surface.name()),
    )];
    let input = EncodeInput {
        image: &image,
        sideband: Some(&sideband),
        normal_map: nm.as_ref(),
        colour_map: None,
        metadata: &meta,
        extra_charts: &extra,
    };
    let opts = EncodeOptions::at(case.rate)
        .with_coder(CoderOptions::default().with_contexts(case.contexts));
    let mut bytes = encode(&input, &opts).unwrap();
    if let Some(cut) = case.cut {
        bytes.truncate(cut);
    }
    if let Some(v) = case.version {
        // The signature is outside every chunk's CRC.
        bytes[3] = v;
    }
    bytes
}

/// The file rebuilt from its signature, a replacement `HEAD` data and the chunks after `HEAD`, with `extra`
/// inserted right after `HEAD`.
fn rebuild(good: &[u8], head: &[u8], extra: &[u8]) -> Vec<u8> {
    let chunks = split_chunks(good).unwrap();
    assert_eq!(chunks[0].ty, HEAD);
    let mut out = SIGNATURE.to_vec();
    write_chunk(&mut out, HEAD, head);
    out.extend_from_slice(extra);
    out.extend_from_slice(&good[chunks[0].offset + chunks[0].size..]);
    out
}

/// Files that must fail, with the error they must fail with.
fn failures() -> Vec<(&'static str, Vec<u8>, &'static str)> {
    let good = build(&cases()[0]);
    let head = split_chunks(&good).unwrap()[0].data.to_vec();
    let mut out = Vec::new();
    let mut sig = good.clone();
    sig[1] = b'X';
    out.push(("x_bad_signature.gim", sig, "Signature"));
    let mut v1 = SIGNATURE_V1.to_vec();
    v1.extend_from_slice(&good[SIGNATURE.len()..]);
    out.push(("x_version_1.gim", v1, "Version"));
    // Version 2: the same layout, decoded with one pass per plane; this decoder refuses it rather than misread it.
    let mut v2 = good.clone();
    v2[3] = 2;
    out.push(("x_version_2.gim", v2, "Version"));
    let mut crcbad = good.clone();
    crcbad[SIGNATURE.len() + 3] ^= 0x01; // inside the HEAD data
    out.push(("x_head_crc.gim", crcbad, "Crc"));
    // A critical chunk type nobody knows, right after HEAD.
    let mut unk = Vec::new();
    write_chunk(&mut unk, 0x7E, b"future");
    out.push((
        "x_unknown_critical.gim",
        rebuild(&good, &head, &unk),
        "UnknownCritical",
    ));
    // A HEAD whose sideband bits parse to an impossible sideband: the first single-bit change, from the end of the
    // HEAD backwards, that the sideband check rejects.
    let bad_side = (0..head.len() * 8)
        .rev()
        .map(|bit| {
            let mut h = head.clone();
            h[bit / 8] ^= 0x80 >> (bit % 8);
            h
        })
        .find(|h| matches!(GeometryHeader::parse(h), Err(FormatError::Sideband(_))))
        .expect("some bit flip breaks the sideband");
    out.push((
        "x_bad_sideband.gim",
        rebuild(&good, &bad_side, &[]),
        "Sideband",
    ));
    let mut trailing = good.clone();
    trailing.extend_from_slice(b"junk");
    out.push(("x_trailing_data.gim", trailing, "TrailingData"));
    // A header claiming n = 65537: refused by the default limit before anything is allocated.
    let mut h = GeometryHeader::parse(&head).unwrap();
    h.stream.n = 65537;
    h.sideband = None;
    out.push((
        "x_huge_n.gim",
        rebuild(&good, &h.to_bytes(), &[]),
        "LimitsExceeded",
    ));
    let mut order = SIGNATURE.to_vec();
    order.push(END);
    out.push(("x_no_header.gim", order, "ChunkOrder"));
    out
}

/// Files with damaged or misplaced ancillary chunks (§2.1 "Order and damage"): they decode, with warnings, to what the
/// manifest lists — the geometry untouched, the normal map kept or dropped whole, never decoded from damaged data.
fn damaged() -> Vec<(&'static str, Vec<u8>, &'static str)> {
    let (image, sideband) = Shape::Torus.geometry_image(33).unwrap();
    let nm = Shape::Torus.normal_map(64, 8).unwrap();
    let input = EncodeInput {
        sideband: Some(&sideband),
        normal_map: Some(&nm),
        ..EncodeInput::new(&image)
    };
    let opts = EncodeOptions::at(Rate::Bytes(3000))
        .with_coder(CoderOptions::default().with_segment_bytes(256));
    let good = encode(&input, &opts).unwrap();
    let chunks = split_chunks(&good).unwrap();
    let first = |ty: u8| chunks.iter().position(|c| c.ty == ty).unwrap();
    let (gdat, nhdr) = (first(GDAT), first(NHDR));
    assert!(
        chunks[gdat + 1].ty == GDAT && chunks[nhdr + 2].ty == NDAT,
        "several segments each"
    );
    // The file with `extra` inserted after chunk `k`.
    let insert_after = |k: usize, extra: &[u8]| {
        let at = chunks[k].offset + chunks[k].size;
        let mut out = good[..at].to_vec();
        out.extend_from_slice(extra);
        out.extend_from_slice(&good[at..]);
        out
    };
    let mut meta = Vec::new();
    write_chunk(&mut meta, META, b"late\0after the geometry data");
    let mut unknown = Vec::new();
    write_chunk(&mut unknown, 0xC5, b"a future ancillary chunk");
    let mut both = insert_after(nhdr + 1, &unknown);
    let at = chunks[gdat].offset + chunks[gdat].size;
    both.splice(at..at, unknown.iter().copied());
    let mut bad_crc = good.clone();
    let second = &chunks[nhdr + 2];
    bad_crc[second.offset + second.size - 1] ^= 0x01;
    // The normal-map group again, before END.
    let group = &good[chunks[nhdr].offset..chunks[chunks.len() - 1].offset];
    let second_group = insert_after(chunks.len() - 2, group);
    vec![
        (
            "w_meta_after_gdat.gim",
            insert_after(gdat, &meta),
            "an mETA after the first GDAT: skipped",
        ),
        (
            "w_unknown_ancillary_in_runs.gim",
            both,
            "unknown ancillary chunks between GDATs and between nDATs: skipped, the runs go on",
        ),
        (
            "w_ndat_bad_crc.gim",
            bad_crc,
            "the second nDAT's CRC is wrong: the normal map is dropped whole, the geometry decodes",
        ),
        (
            "w_second_normal_map.gim",
            second_group,
            "a second normal-map group: skipped with its nDATs",
        ),
    ]
}

/// The manifest's hash field of a decoded file: the geometry's conformance hash, then the normal map's or `none`.
fn hashes(d: &gimcodec::Decoded) -> String {
    let nm = d.normal_map.as_ref().map_or("none".to_string(), |m| {
        format!("{:08x}", m.conformance_hash())
    });
    format!("{:08x}/{nm}", d.conformance_hash())
}

fn error_kind(e: &Error) -> String {
    match e {
        Error::Format(f) => match f {
            FormatError::Signature => "Signature",
            FormatError::Version { .. } => "Version",
            FormatError::Truncated { .. } => "Truncated",
            FormatError::Crc { .. } => "Crc",
            FormatError::UnknownCritical { .. } => "UnknownCritical",
            FormatError::ChunkOrder(_) => "ChunkOrder",
            FormatError::ChunkLength { .. } => "ChunkLength",
            FormatError::Header(_) => "Header",
            FormatError::Sideband(_) => "Sideband",
            FormatError::Stream(_) => "Stream",
            FormatError::TrailingData => "TrailingData",
            _ => "Format",
        }
        .to_string(),
        Error::LimitsExceeded(_) => "LimitsExceeded".into(),
        Error::Parameter(_) => "Parameter".into(),
        Error::Io(_) => "Io".into(),
        _ => "Other".into(),
    }
}

fn manifest() -> Vec<(String, String, String)> {
    let text = std::fs::read_to_string(dir().join("manifest.txt"))
        .expect("corpus/conformance/manifest.txt");
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let mut p = l.splitn(3, ' ');
            (
                p.next().unwrap().to_string(),
                p.next().unwrap().to_string(),
                p.next().unwrap_or("").to_string(),
            )
        })
        .collect()
}

#[test]
fn conformance_files_decode_to_their_hashes() {
    let m = manifest();
    assert_eq!(m.len(), cases().len() + damaged().len() + failures().len());
    for (name, expect, _) in m {
        let bytes = std::fs::read(dir().join(&name)).unwrap();
        let r = decode(&bytes, &DecodeOptions::default());
        if name.starts_with("x_") {
            let e = r
                .err()
                .unwrap_or_else(|| panic!("{name} decoded but must fail"));
            assert_eq!(error_kind(&e), expect, "{name}: {e}");
        } else {
            let d = r.unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(hashes(&d), expect, "{name}: decoded samples changed");
            // Damaged files say what was skipped; sound ones have nothing to say.
            assert_eq!(
                !d.warnings.is_empty(),
                name.starts_with("w_"),
                "{name}: {:?}",
                d.warnings
            );
        }
    }
}

/// The encoder's lock: CRC-32 of the bytes it writes for each conformance case. Separate from the decoder's
/// golden files, so an encoder change (a better rate control, say) updates this list and leaves the conformance
/// files, and what decoders are held to, as they are.
const ENCODER_LOCK: &str = "encoder-lock.txt";

fn encoder_lock() -> Vec<(String, String)> {
    let text = std::fs::read_to_string(dir().join(ENCODER_LOCK))
        .unwrap_or_else(|e| panic!("corpus/conformance/{ENCODER_LOCK}: {e}"));
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let (name, crc) = l.split_once(' ').expect("name crc");
            (name.to_string(), crc.trim().to_string())
        })
        .collect()
}

fn encoder_lock_text() -> String {
    let mut o = String::from(
        "# CRC-32 of the encoder's output for each conformance case (tests/conformance.rs). Update after a deliberate\n\
         # encoder change: cargo test --release --test conformance -- --ignored lock_encoder\n",
    );
    for case in cases() {
        let _ = writeln!(o, "{} {:08x}", case.name, crc32fast::hash(&build(&case)));
    }
    o
}

#[test]
fn the_encoder_still_writes_what_it_is_locked_to() {
    let lock = encoder_lock();
    assert_eq!(lock.len(), cases().len(), "{ENCODER_LOCK} lists every case");
    for (case, (name, crc)) in cases().iter().zip(&lock) {
        assert_eq!(case.name, name);
        let got = format!("{:08x}", crc32fast::hash(&build(case)));
        assert_eq!(
            &got, crc,
            "{name}: the encoder's output changed; if deliberate, run \
             `cargo test --release --test conformance -- --ignored lock_encoder`"
        );
    }
}

#[test]
#[ignore = "writes corpus/conformance/encoder-lock.txt; run deliberately"]
fn lock_encoder() {
    std::fs::write(dir().join(ENCODER_LOCK), encoder_lock_text()).unwrap();
}

#[test]
fn analytic_corpus_files_decode_to_the_generator_output() {
    for s in Shape::ALL {
        let path =
            Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("corpus/{}-257.gim", s.name()));
        let d = decode(
            &std::fs::read(&path).unwrap(),
            &DecodeOptions::default().with_strict(true),
        )
        .unwrap();
        let (image, sideband) = s.geometry_image(257).unwrap();
        assert_eq!(d.image, image, "{}", path.display());
        assert_eq!(d.sideband.as_ref(), Some(&sideband));
        assert!(d.normal_map.is_some());
    }
}

#[test]
#[ignore = "writes corpus/ and spec/example.md; run deliberately"]
fn regenerate() {
    let mut manifest = String::from(
        "# gimcodec conformance set, format version 4. Regenerate: cargo test --release --test conformance -- --ignored\n\
         # name  crc32-of-decoded-geometry/normal-map-samples (spec/gim.md §6.5; none: no normal map) | expected error  description\n",
    );
    for case in cases() {
        let bytes = build(&case);
        std::fs::write(dir().join(case.name), &bytes).unwrap();
        let d = decode(&bytes, &DecodeOptions::default()).unwrap();
        let _ = writeln!(manifest, "{} {} {}", case.name, hashes(&d), case.what);
    }
    for (name, bytes, what) in damaged() {
        std::fs::write(dir().join(name), &bytes).unwrap();
        let d = decode(&bytes, &DecodeOptions::default()).unwrap();
        let _ = writeln!(
            manifest,
            "{name} {} {what}: {}",
            hashes(&d),
            d.warnings.join("; ")
        );
    }
    for (name, bytes, kind) in failures() {
        std::fs::write(dir().join(name), &bytes).unwrap();
        let e = decode(&bytes, &DecodeOptions::default()).unwrap_err();
        assert_eq!(error_kind(&e), kind, "{name}: {e}");
        let _ = writeln!(manifest, "{name} {kind} must fail: {e}");
    }
    std::fs::write(dir().join("manifest.txt"), manifest).unwrap();
    std::fs::write(dir().join(ENCODER_LOCK), encoder_lock_text()).unwrap();
    for s in Shape::ALL {
        let (image, sideband) = s.geometry_image(257).unwrap();
        let nm = s.normal_map(512, 8).unwrap();
        let (g, b) = s.topology();
        let meta = vec![
            (
                "generator".to_string(),
                format!("gimcodec {}", env!("CARGO_PKG_VERSION")),
            ),
            ("source".to_string(), format!("analytic {}", s.name())),
            ("source.genus".to_string(), g.to_string()),
            ("source.boundary_loops".to_string(), b.to_string()),
        ];
        let input = EncodeInput {
            image: &image,
            sideband: Some(&sideband),
            normal_map: Some(&nm),
            colour_map: None,
            metadata: &meta,
            extra_charts: &[],
        };
        let bytes = encode(&input, &EncodeOptions::at(Rate::Lossless)).unwrap();
        let path =
            Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("corpus/{}-257.gim", s.name()));
        std::fs::write(path, bytes).unwrap();
    }
    let example = build(&cases()[0]);
    std::fs::write(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("spec/example.md"),
        hex_example(&example),
    )
    .unwrap();
}

fn hex_line(bytes: &[u8], offset: usize, note: &str) -> String {
    let hex: Vec<String> = bytes.iter().map(|b| format!("{b:02x}")).collect();
    format!("{offset:06x}  {:<48} {note}\n", hex.join(" "))
}

fn hex_example(f: &[u8]) -> String {
    let mut o = String::from(
        "# Annotated example: `corpus/conformance/sphere-9-lossless.gim`\n\n\
         Generated by `cargo test --release --test conformance -- --ignored` (do not edit by hand). A 9×9 octahedral\n\
         sphere coded losslessly (LeGall 5/3). Offsets are hexadecimal; multi-byte numbers are little-endian, bit\n\
         fields most significant bit first.\n\n```\n",
    );
    o += &hex_line(&f[..4], 0, "signature G I M, format version 4");
    for c in split_chunks(f).unwrap() {
        let ty = type_name(c.ty);
        if c.ty == END {
            o += &hex_line(&f[c.offset..c.offset + 1], c.offset, "END");
            break;
        }
        let d = c.offset + c.size - 4 - c.data.len();
        o += &hex_line(
            &f[c.offset..d],
            c.offset,
            &format!("chunk type {ty}, data length {} (varint)", c.length),
        );
        match ty.as_str() {
            "HEAD" => {
                o += &hex_line(c.data, d, "HEAD bit fields:");
                for line in head_fields(c.data) {
                    o += &format!("{:56}   {line}\n", "");
                }
            }
            "mETA" => o += &hex_line(c.data, d, "key \"source\", 0, value \"analytic sphere\""),
            "GDAT" => {
                let k = c.data.iter().position(|&b| b & 0x80 == 0).unwrap() + 1;
                o += &hex_line(&c.data[..k], d, "decisions in this segment (varint)");
                for (i, chunk) in c.data[k..].chunks(16).enumerate() {
                    o += &hex_line(
                        chunk,
                        d + k + 16 * i,
                        if i == 0 { "range-coded payload" } else { "" },
                    );
                }
            }
            _ => {}
        }
        let at = d + c.data.len();
        o += &hex_line(
            &f[at..at + 4],
            at,
            &format!("CRC-32 of the {ty} chunk's type, length and data"),
        );
    }
    o += "```\n";
    o
}

/// The HEAD's bit fields one per line, read in the order of spec §3.
fn head_fields(data: &[u8]) -> Vec<String> {
    let bits: String = data.iter().map(|b| format!("{b:08b}")).collect();
    let mut at = 0usize;
    let mut out = Vec::new();
    let mut take = |k: usize, what: &str, out: &mut Vec<String>| -> u64 {
        let k = k.min(bits.len() - at);
        let s = &bits[at..at + k];
        at += k;
        out.push(format!("{s:<34}  {what}"));
        u64::from_str_radix(if s.is_empty() { "0" } else { s }, 2).unwrap()
    };
    take(1, "charts C = 1 (Elias-γ)", &mut out);
    take(4, "bit depth − 1 = 11", &mut out);
    take(1, "frame: 0 = compact", &mut out);
    take(24, "scale: top 24 bits of an f32", &mut out);
    for axis in ["x", "y", "z"] {
        let len = take(6, &format!("origin {axis}: magnitude bits L"), &mut out) as usize;
        if len > 0 {
            take(len, "  magnitude", &mut out);
            take(1, "  sign", &mut out);
        }
    }
    take(1, "n = 2^k + 1", &mut out);
    take(5, "k = 3: n = 9", &mut out);
    take(2, "filter 1 = LeGall 5/3 (no step field)", &mut out);
    take(1, "contexts on", &mut out);
    take(5, "wavelet levels", &mut out);
    take(6, "bit planes", &mut out);
    take(8, "reconstruction offset ×256", &mut out);
    take(1, "sideband present", &mut out);
    let q = take(7, "paths q = 8 (Elias-γ)", &mut out);
    assert_eq!(q, 8);
    take(
        4,
        "granularity g: start and lengths in units of 2^g border steps",
        &mut out,
    );
    take(
        usize::MAX,
        "start, 8 path records (0 + length = open, 10 + index = mate), zero padding",
        &mut out,
    );
    out
}
