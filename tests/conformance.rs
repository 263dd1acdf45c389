//! The conformance set: `corpus/conformance/*.gim` decode to the samples whose CRC-32 the manifest lists (any change
//! to the decoder's output shows up here), and `x_*.gim` files fail with the error the manifest names. The analytic
//! corpus files decode to exactly what the generator makes.
//!
//! Regenerate everything (after a deliberate format change) with
//! `cargo test --release --test conformance -- --ignored --nocapture`.

use gimcodec::analytic::Surface;
use gimcodec::codec::{decode, encode, DecodeOptions, EncodeInput, EncodeOptions, Rate};
use gimcodec::coder::CoderOptions;
use gimcodec::container::chunk::{crc, write_chunk, SIGNATURE};
use gimcodec::{Error, FormatError};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

fn dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("corpus/conformance")
}

struct Case {
    name: &'static str,
    surface: Surface,
    n: usize,
    rate: Rate,
    contexts: bool,
    normal_map: Option<usize>,
    cut: Option<usize>,
    what: &'static str,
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
        what,
    };
    vec![
        c(
            "sphere-9-lossless.gim",
            Surface::Sphere,
            9,
            Rate::Lossless,
            true,
            None,
            None,
            "smallest sphere, 5/3 lossless (the spec's hex-dump example)",
        ),
        c(
            "torus-65-lossless.gim",
            Surface::Torus,
            65,
            Rate::Lossless,
            true,
            None,
            None,
            "torus, 5/3 lossless",
        ),
        c(
            "torus-65-600B.gim",
            Surface::Torus,
            65,
            Rate::Bytes(600),
            true,
            None,
            None,
            "torus, 9/7 at 600 bytes, contexts",
        ),
        c(
            "sphere-65-800B-plain.gim",
            Surface::Sphere,
            65,
            Rate::Bytes(800),
            false,
            None,
            None,
            "sphere, 9/7 at 800 bytes, plain models",
        ),
        c(
            "tube-33-lossless.gim",
            Surface::Tube,
            33,
            Rate::Lossless,
            true,
            None,
            None,
            "open tube with two boundary loops, lossless",
        ),
        c(
            "sphere-129-0.3bpp.gim",
            Surface::Sphere,
            129,
            Rate::Bpp(0.3),
            true,
            None,
            None,
            "sphere, 9/7 at 0.3 bits/sample",
        ),
        c(
            "torus-33-normals.gim",
            Surface::Torus,
            33,
            Rate::Bytes(3000),
            true,
            Some(64),
            None,
            "torus with a 64×64 normal map",
        ),
        c(
            "sphere-65-cut.gim",
            Surface::Sphere,
            65,
            Rate::Bytes(2000),
            true,
            None,
            Some(1234),
            "a 2000-byte file cut at byte 1234 inside its GDAT",
        ),
    ]
}

fn build(case: &Case) -> Vec<u8> {
    let (image, sideband) = case.surface.geometry_image(case.n).unwrap();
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
        metadata: &meta,
    };
    let opts = EncodeOptions {
        rate: case.rate,
        coder: CoderOptions {
            contexts: case.contexts,
            ..Default::default()
        },
        ..Default::default()
    };
    let mut bytes = encode(&input, &opts).unwrap();
    if let Some(cut) = case.cut {
        bytes.truncate(cut);
    }
    bytes
}

/// Files that must fail, with the error they must fail with.
fn failures() -> Vec<(&'static str, Vec<u8>, &'static str)> {
    let good = build(&cases()[0]);
    let mut out = Vec::new();
    let mut sig = good.clone();
    sig[1] = b'X';
    out.push(("x_bad_signature.gim", sig, "Signature"));
    let mut crcbad = good.clone();
    crcbad[30] ^= 0x01; // inside GHDR data
    out.push(("x_ghdr_crc.gim", crcbad, "Crc"));
    // A critical chunk type nobody knows, right after GHDR.
    let ghdr_end = 8 + 12 + 56;
    let mut unk = good[..ghdr_end].to_vec();
    write_chunk(&mut unk, *b"ZZZZ", b"future");
    unk.extend_from_slice(&good[ghdr_end..]);
    out.push(("x_unknown_critical.gim", unk, "UnknownCritical"));
    // A SIDE chunk whose bits parse to an impossible sideband (a path longer than the whole border).
    let mut side = good[..ghdr_end].to_vec();
    write_chunk(
        &mut side,
        *b"SIDE",
        &[0b0010_0000, 0b0001_1100, 0x0e, 0x43, 0x80],
    );
    let side_start = ghdr_end;
    let side_len =
        u32::from_le_bytes(good[side_start..side_start + 4].try_into().unwrap()) as usize;
    side.extend_from_slice(&good[side_start + 12 + side_len..]);
    out.push(("x_bad_sideband.gim", side, "Sideband"));
    let mut trailing = good.clone();
    trailing.extend_from_slice(b"junk");
    out.push(("x_trailing_data.gim", trailing, "TrailingData"));
    // A header claiming n = 65537: refused by the default limit before anything is allocated.
    let mut huge = good.clone();
    huge[8 + 8 + 4..8 + 8 + 8].copy_from_slice(&65537u32.to_le_bytes());
    let c = crc(*b"GHDR", &huge[16..16 + 56]);
    huge[16 + 56..16 + 60].copy_from_slice(&c.to_le_bytes());
    out.push(("x_huge_n.gim", huge, "LimitsExceeded"));
    let mut order = SIGNATURE.to_vec();
    write_chunk(&mut order, *b"GEND", &[]);
    out.push(("x_no_header.gim", order, "ChunkOrder"));
    out
}

fn error_kind(e: &Error) -> String {
    match e {
        Error::Format(f) => match f {
            FormatError::Signature => "Signature",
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
    assert!(m.len() >= cases().len() + failures().len());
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
            let hash = format!("{:08x}", d.image.grid.conformance_hash());
            assert_eq!(hash, expect, "{name}: decoded samples changed");
        }
    }
}

#[test]
fn the_encoder_still_writes_the_conformance_files() {
    for case in cases() {
        let on_disk = std::fs::read(dir().join(case.name)).unwrap();
        assert!(
            build(&case) == on_disk,
            "{}: the encoder's output changed; regenerate deliberately",
            case.name
        );
    }
}

#[test]
fn analytic_corpus_files_decode_to_the_generator_output() {
    for s in Surface::ALL {
        let path =
            Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("corpus/{}-257.gim", s.name()));
        let d = decode(
            &std::fs::read(&path).unwrap(),
            &DecodeOptions {
                strict: true,
                ..Default::default()
            },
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
        "# gimcodec conformance set, format version 1. Regenerate: cargo test --release --test conformance -- --ignored\n\
         # name  crc32-of-decoded-samples (spec/gim.md §6.5) | expected error  description\n",
    );
    for case in cases() {
        let bytes = build(&case);
        std::fs::write(dir().join(case.name), &bytes).unwrap();
        let d = decode(&bytes, &DecodeOptions::default()).unwrap();
        let _ = writeln!(
            manifest,
            "{} {:08x} {}",
            case.name,
            d.image.grid.conformance_hash(),
            case.what
        );
    }
    for (name, bytes, kind) in failures() {
        std::fs::write(dir().join(name), &bytes).unwrap();
        let e = decode(&bytes, &DecodeOptions::default()).unwrap_err();
        assert_eq!(error_kind(&e), kind, "{name}: {e}");
        let _ = writeln!(manifest, "{name} {kind} must fail: {e}");
    }
    std::fs::write(dir().join("manifest.txt"), manifest).unwrap();
    for s in Surface::ALL {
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
            metadata: &meta,
        };
        let bytes = encode(
            &input,
            &EncodeOptions {
                rate: Rate::Lossless,
                ..Default::default()
            },
        )
        .unwrap();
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
         sphere coded losslessly (LeGall 5/3). Offsets are hexadecimal; numbers are little-endian.\n\n```\n",
    );
    let mut at = 0;
    o += &hex_line(&f[..8], 0, "signature \\x89 G I M \\r \\n \\x1a \\n");
    at += 8;
    while at + 8 <= f.len() {
        let len = u32::from_le_bytes(f[at..at + 4].try_into().unwrap()) as usize;
        let ty = String::from_utf8_lossy(&f[at + 4..at + 8]).to_string();
        o += &hex_line(
            &f[at..at + 8],
            at,
            &format!("chunk length {len}, type {ty}"),
        );
        let d = at + 8;
        match ty.as_str() {
            "GHDR" => {
                let fields: [(usize, usize, &str); 15] = [
                    (0, 2, "version 1"),
                    (2, 1, "filter 1 = LeGall 5/3"),
                    (3, 1, "levels"),
                    (4, 4, "n = 9"),
                    (8, 1, "bit depth 12"),
                    (9, 1, "3 channels"),
                    (10, 1, "layout 0 = x y z"),
                    (11, 1, "coder flags: bit 0 = contexts on"),
                    (12, 1, "bit planes"),
                    (13, 1, "reconstruction offset x/256"),
                    (14, 2, "reserved"),
                    (16, 8, "step (f64) = 1.0"),
                    (24, 8, "origin x (f64)"),
                    (32, 16, "origin y, origin z (f64)"),
                    (48, 8, "scale (f64): world units per sample step"),
                ];
                for (off, n, what) in fields {
                    o += &hex_line(&f[d + off..d + off + n], d + off, what);
                }
            }
            "SIDE" => {
                o += &hex_line(
                    &f[d..d + len],
                    d,
                    "sideband bits: q=8 (Elias-γ 0001000), start (5 bits), then 4×(0 + 6-bit length 4, 10 = close open label 0)",
                );
            }
            "mETA" => {
                o += &hex_line(
                    &f[d..d + len],
                    d,
                    "key \"source\", 0, value \"analytic sphere\"",
                )
            }
            "GDAT" => {
                o += &hex_line(&f[d..d + 4], d, "decisions in this segment (u32)");
                for (k, chunk) in f[d + 4..d + len].chunks(16).enumerate() {
                    o += &hex_line(
                        chunk,
                        d + 4 + 16 * k,
                        if k == 0 { "range-coded payload" } else { "" },
                    );
                }
            }
            _ => {}
        }
        at = d + len;
        o += &hex_line(
            &f[at..at + 4],
            at,
            &format!("CRC-32 of \"{ty}\" and its data"),
        );
        at += 4;
    }
    o += "```\n";
    o
}
