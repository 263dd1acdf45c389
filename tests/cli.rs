//! The command-line tool as a user drives it: a full session on a generated surface, and bad input that must
//! give a one-line error, a non-zero exit and no output file.

#![cfg(feature = "cli")]

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn gim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gimcodec"))
        .args(args)
        .output()
        .expect("run gimcodec")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gimcodec-cli-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn ok(o: &Output) {
    assert!(
        o.status.success(),
        "failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// Exit status 1 (the input or the work failed) or 2 (the command line is wrong), one line naming the problem.
fn fails_cleanly(o: &Output) -> String {
    assert!(
        matches!(o.status.code(), Some(1 | 2)),
        "status {:?}, stderr: {}",
        o.status.code(),
        String::from_utf8_lossy(&o.stderr)
    );
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "one line expected: {err}"
    );
    assert!(err.starts_with("gimcodec: error: "), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    err
}

#[test]
fn session_generate_encode_decode_info() {
    let src = tmp("torus.gim");
    ok(&gim(&["generate", "torus", "--size", "65", "-o", s(&src)]));
    let small = tmp("small.gim");
    ok(&gim(&[
        "encode",
        s(&src),
        "-o",
        s(&small),
        "--bytes",
        "900",
    ]));
    let len = std::fs::metadata(&small).unwrap().len();
    assert!((891..=900).contains(&len), "{len} bytes for --bytes 900");
    // A budgeted file spends its bytes on geometry; --meta keeps the metadata.
    let has_generator = |p: &Path| {
        let b = std::fs::read(p).unwrap();
        b.windows(9).any(|w| w == b"generator")
    };
    assert!(!has_generator(&small));
    let with_meta = tmp("meta.gim");
    ok(&gim(&[
        "encode",
        s(&src),
        "-o",
        s(&with_meta),
        "--bytes",
        "900",
        "--meta",
    ]));
    assert!(has_generator(&with_meta));
    assert!(has_generator(&src), "generate keeps the metadata");
    // Local frames by default, tangents at 0.375 from 0.75 bit per sample up (900 B of 65² is 1.7) and 0.5 below;
    // --no-frames codes x, y, z; --tangent-weight sets the weight.
    let info_json = |p: &Path| {
        let o = gim(&["info", s(p), "--json"]);
        ok(&o);
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let j = info_json(&small);
    assert!(
        j.contains("\"frame_levels\": 4") && j.contains("\"tangent_weight\": 0.375"),
        "{j}"
    );
    let low = tmp("low.gim");
    ok(&gim(&["encode", s(&src), "-o", s(&low), "--bytes", "400"]));
    assert!(info_json(&low).contains("\"tangent_weight\": 0.5"));
    let xyz = tmp("xyz.gim");
    ok(&gim(&[
        "encode",
        s(&src),
        "-o",
        s(&xyz),
        "--bytes",
        "900",
        "--no-frames",
    ]));
    assert!(info_json(&xyz).contains("\"frame_levels\": 0"));
    let tw = tmp("tw.gim");
    ok(&gim(&[
        "encode",
        s(&src),
        "-o",
        s(&tw),
        "--bytes",
        "900",
        "--tangent-weight",
        "0.25",
    ]));
    assert!(info_json(&tw).contains("\"tangent_weight\": 0.25"));
    let e = fails_cleanly(&gim(&[
        "encode",
        s(&src),
        "-o",
        s(&tmp("tw2.gim")),
        "--bytes",
        "900",
        "--tangent-weight",
        "0.3",
    ]));
    assert!(e.contains("--tangent-weight 0.3"), "{e}");
    assert!(!tmp("tw2.gim").exists());
    ok(&gim(&[
        "encode",
        s(&src),
        "-o",
        s(&tmp("bpp.gim")),
        "--bpp",
        "1.0",
    ]));
    assert!(std::fs::metadata(tmp("bpp.gim")).unwrap().len() <= 65 * 65 / 8);

    let obj = tmp("small.obj");
    let out = gim(&["decode", s(&small), "-o", s(&obj)]);
    ok(&out);
    let log = String::from_utf8_lossy(&out.stderr);
    assert!(log.contains("mesh: 4096 vertices, 8192 triangles"), "{log}");
    assert!(
        !log.contains("genus"),
        "no topology pass unless asked: {log}"
    );
    let out = gim(&["decode", s(&small), "-o", s(&obj), "--topology"]);
    ok(&out);
    let log = String::from_utf8_lossy(&out.stderr);
    assert!(
        log.contains("0 boundary edges") && log.contains("genus 1"),
        "{log}"
    );
    let text = std::fs::read_to_string(&obj).unwrap();
    assert_eq!(
        text.lines().filter(|l| l.starts_with("v ")).count(),
        64 * 64
    );
    let unfused = gim(&[
        "decode",
        s(&small),
        "-o",
        s(&tmp("cracked.ply")),
        "--no-fuse",
    ]);
    ok(&unfused);
    assert!(!String::from_utf8_lossy(&unfused.stderr).contains(" 0 boundary edges"));
    let part = gim(&[
        "decode",
        s(&small),
        "-o",
        s(&tmp("part.ply")),
        "--max-bytes",
        "400",
    ]);
    ok(&part);
    assert!(String::from_utf8_lossy(&part.stderr).contains("cut file"));
    ok(&gim(&["decode", s(&small), "-o", s(&tmp("small.png"))]));
    assert!(std::fs::read(tmp("small.png"))
        .unwrap()
        .starts_with(b"\x89PNG"));

    // .exr carries the sideband and frame, so lossless → exr → lossless gives back the same samples.
    let exr = tmp("torus.exr");
    ok(&gim(&["decode", s(&src), "-o", s(&exr)]));
    let back = tmp("back.gim");
    ok(&gim(&["encode", s(&exr), "-o", s(&back), "--lossless"]));
    let a = gimcodec::decode(&std::fs::read(&src).unwrap(), &Default::default()).unwrap();
    let b = gimcodec::decode(&std::fs::read(&back).unwrap(), &Default::default()).unwrap();
    assert_eq!(a.image.grid, b.image.grid);
    // .rawl: the samples planar, x then y then z, as 16-bit little-endian words.
    let rawl = tmp("torus.rawl");
    ok(&gim(&["decode", s(&src), "-o", s(&rawl), "--no-fuse"]));
    let words: Vec<u16> = std::fs::read(&rawl)
        .unwrap()
        .chunks_exact(2)
        .map(|b| u16::from_le_bytes([b[0], b[1]]))
        .collect();
    let samples = a.image.grid.samples();
    assert_eq!(words.len(), 3 * samples.len());
    for c in 0..3 {
        let plane: Vec<u16> = samples.iter().map(|s| s[c]).collect();
        assert_eq!(
            &words[c * samples.len()..(c + 1) * samples.len()],
            &plane[..]
        );
    }
    assert_eq!(a.sideband, b.sideband);

    let info = gim(&["info", s(&small), "--json"]);
    ok(&info);
    let j = String::from_utf8_lossy(&info.stdout);
    assert!(
        j.contains("\"n\": 65")
            && j.contains("\"labels\": \"a b")
            && j.contains("\"truncated\": false"),
        "{j}"
    );
    let text = gim(&["info", s(&src)]);
    ok(&text);
    assert!(String::from_utf8_lossy(&text.stdout).contains("sideband"));
}

#[test]
fn bad_input_fails_cleanly_without_output() {
    let garbage = tmp("garbage.gim");
    std::fs::write(&garbage, b"this is not a geometry image").unwrap();
    let out = tmp("never.obj");
    let e = fails_cleanly(&gim(&["decode", s(&garbage), "-o", s(&out)]));
    assert!(e.contains("signature"), "{e}");
    assert!(!out.exists());
    fails_cleanly(&gim(&["decode", s(&tmp("missing.gim")), "-o", s(&out)]));
    fails_cleanly(&gim(&["decode", s(&garbage), "-o", s(&tmp("x.docx"))]));

    let src = tmp("sphere.gim");
    ok(&gim(&["generate", "sphere", "--size", "33", "-o", s(&src)]));
    let before = std::fs::read(&src).unwrap();
    let e = fails_cleanly(&gim(&["encode", s(&src), "-o", s(&src), "--bytes", "500"]));
    assert!(e.contains("input"), "{e}");
    assert_eq!(
        std::fs::read(&src).unwrap(),
        before,
        "the input was touched"
    );
    let e = fails_cleanly(&gim(&[
        "encode",
        s(&src),
        "-o",
        s(&tmp("tiny.gim")),
        "--bytes",
        "20",
    ]));
    assert!(e.contains("budget"), "{e}");
    assert!(!tmp("tiny.gim").exists());
    fails_cleanly(&gim(&["generate", "klein-bottle", "-o", s(&tmp("k.gim"))]));
    // A corrupted file: CRC error, named.
    let mut bad = before.clone();
    bad[8] ^= 0xFF; // inside the HEAD data
    std::fs::write(tmp("corrupt.gim"), &bad).unwrap();
    let e = fails_cleanly(&gim(&["info", s(&tmp("corrupt.gim"))]));
    assert!(e.contains("CRC"), "{e}");
    let leftovers: Vec<_> = std::fs::read_dir(tmp("").parent().unwrap())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp-"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left behind");
}

#[test]
fn check_reports_topology_and_refuses_non_manifold_meshes() {
    let off = tmp("tetra.off");
    std::fs::write(
        &off,
        "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n",
    )
    .unwrap();
    let o = gim(&["check", s(&off)]);
    ok(&o);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("4 faces") && text.contains("genus 0") && text.contains("0 boundary loops"),
        "{text}"
    );
    let spot = common::corpus_mesh_path("spot.obj");
    let o = gim(&["check", s(&spot), "--convert", "65"]);
    ok(&o);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("conversion at 65×65")
            && text.contains("folded quads")
            && text.contains("L∞"),
        "{text}"
    );
    let e = fails_cleanly(&gim(&["check", s(&spot), "--convert", "100"]));
    assert!(e.contains("2^k + 1"), "{e}");
    // The pinched cow: repaired by default (and said so), refused with --strict.
    let cow = common::corpus_mesh_path("bad/cow.obj");
    let o = gim(&["check", s(&cow)]);
    ok(&o);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("repair: 1 vertex copies") && text.contains("genus 0"),
        "{text}"
    );
    let e = fails_cleanly(&gim(&["check", s(&cow), "--strict"]));
    assert!(
        e.contains("vertex-manifold") && e.contains("first: vertex"),
        "{e}"
    );
    let broken = tmp("broken.ply");
    std::fs::write(
        &broken,
        "ply\nformat ascii 1.0\nelement vertex 99999999\nend_header\n",
    )
    .unwrap();
    fails_cleanly(&gim(&["check", s(&broken)]));
}

#[test]
fn mesh_session_convert_encode_psnr() {
    let g = tmp("t33.gim");
    ok(&gim(&["generate", "torus", "--size", "33", "-o", s(&g)]));
    let obj = tmp("t33.obj");
    ok(&gim(&["decode", s(&g), "-o", s(&obj)]));
    let conv = tmp("t33-65.gim");
    let o = gim(&[
        "convert",
        s(&obj),
        "-o",
        s(&conv),
        "--size",
        "65",
        "--normal-map-size",
        "64",
    ]);
    ok(&o);
    let log = String::from_utf8_lossy(&o.stderr);
    assert!(
        log.contains("genus 1") && log.contains("cut-paths") && log.contains("stretch efficiency"),
        "{log}"
    );
    // The fold metric and the parametrization's stretch, in the log and in the lossless file's metadata.
    assert!(
        log.contains("folded quads") && log.contains("L∞") && log.contains("0 flipped triangles"),
        "{log}"
    );
    let info = gim(&["info", s(&conv)]);
    ok(&info);
    let text = String::from_utf8_lossy(&info.stdout);
    assert!(
        text.contains("remesh.folded_quads = ") && text.contains("param.stretch_linf = "),
        "{text}"
    );
    assert!(tmp("t33-65.normals.png").exists());
    let p = gim(&["psnr", s(&obj), s(&conv), "--samples", "20000", "--json"]);
    ok(&p);
    let j = String::from_utf8_lossy(&p.stdout);
    let db: f64 = j
        .split("\"psnr_db\": ")
        .nth(1)
        .and_then(|r| r.split(',').next())
        .and_then(|v| v.parse().ok())
        .unwrap();
    assert!(db > 60.0, "lossless remesh PSNR {db}");
    // --size auto at a byte budget: the best of three sizes by mesh PSNR.
    let auto = tmp("t33-auto.gim");
    let o = gim(&[
        "encode",
        s(&obj),
        "-o",
        s(&auto),
        "--bytes",
        "900",
        "--size",
        "auto",
    ]);
    ok(&o);
    let log = String::from_utf8_lossy(&o.stderr);
    assert!(log.contains("the best of 129, 257 and 513"), "{log}");
    assert!(std::fs::metadata(&auto).unwrap().len() <= 900);
    let e = fails_cleanly(&gim(&[
        "encode",
        s(&obj),
        "-o",
        s(&tmp("t33-auto-bpp.gim")),
        "--bpp",
        "1",
        "--size",
        "auto",
    ]));
    assert!(e.contains("--size auto needs a budget"), "{e}");
    let small = tmp("t33-bpv.gim");
    ok(&gim(&[
        "encode",
        s(&obj),
        "-o",
        s(&small),
        "--size",
        "65",
        "--bpv",
        "8",
    ]));
    // 32×32 = 1024 vertices at 8 bits each: at most 1024 bytes.
    assert!(std::fs::metadata(&small).unwrap().len() <= 1024);
    let e = fails_cleanly(&gim(&[
        "convert",
        s(&obj),
        "-o",
        s(&tmp("bad.gim")),
        "--size",
        "100",
    ]));
    assert!(e.contains("--size"), "{e}");
}

#[test]
fn rd_render_and_target_quality() {
    let g = tmp("rd-t33.gim");
    ok(&gim(&["generate", "torus", "--size", "33", "-o", s(&g)]));
    let obj = tmp("rd-t33.obj");
    ok(&gim(&["decode", s(&g), "-o", s(&obj)]));
    let out = tmp("rd-out");
    let o = gim(&[
        "rd",
        s(&obj),
        "--out",
        s(&out),
        "--sizes",
        "65",
        "--params",
        "stretch,floater",
        "--coder",
        "context,plain",
        "--bytes",
        "400,800,1600",
        "--samples",
        "5000",
        "--jobs",
        "2",
    ]);
    ok(&o);
    let csv = std::fs::read_to_string(out.join("rd.csv")).unwrap();
    // 2 params × 2 coders × (3 dedicated + 3 prefix + 1 lossless) rows + header.
    assert_eq!(csv.lines().count(), 1 + 2 * 2 * 7, "{csv}");
    let json = std::fs::read_to_string(out.join("rd.json")).unwrap();
    assert!(
        json.contains("\"schema_version\": 1") && json.matches("\"mesh_psnr_db\"").count() == 28
    );
    // One conversion per parametrization, with its fold count and stretch.
    let conv = std::fs::read_to_string(out.join("conversions.csv")).unwrap();
    let lines: Vec<&str> = conv.lines().collect();
    assert!(
        lines[0].contains("folded_quads") && lines[0].contains("stretch_linf"),
        "{conv}"
    );
    assert_eq!(lines.len(), 1 + 2, "{conv}");
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains("| 400 |")
            && report.contains("65 stretch context")
            && report.contains("Prefix of one long encode")
            && report.contains("folded quads")
    );
    for f in [
        "rd.svg",
        "rd.png",
        "rd-ablation.svg",
        "rd-ablation.png",
        "thumbs/rd-t33-original.png",
        "thumbs/rd-t33-400B.png",
        "thumbs/rd-t33-lossless.png",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    // A whole .gim and the mesh render; --psnr finds a file that reaches its target.
    let png = tmp("rd-render.png");
    ok(&gim(&["render", s(&g), "-o", s(&png), "--size", "96x64"]));
    assert!(std::fs::read(&png).unwrap().starts_with(b"\x89PNG"));
    fails_cleanly(&gim(&["render", s(&g), "-o", s(&png), "--size", "huge"]));
    let target = tmp("rd-target.gim");
    let o = gim(&[
        "encode",
        s(&obj),
        "-o",
        s(&target),
        "--size",
        "65",
        "--psnr",
        "55",
        "--normal-share",
        "0",
    ]);
    ok(&o);
    let log = String::from_utf8_lossy(&o.stderr);
    let reached: f64 = log
        .rsplit("mesh PSNR ")
        .next()
        .and_then(|r| r.split(' ').next())
        .and_then(|v| v.parse().ok())
        .unwrap();
    assert!(reached >= 55.0, "{log}");
    let e = fails_cleanly(&gim(&[
        "encode",
        s(&g),
        "-o",
        s(&tmp("x.gim")),
        "--psnr",
        "60",
    ]));
    assert!(e.contains("mesh"), "{e}");
}

/// Every `x_` conformance file and a spread of cut and damaged copies of a real one, through every command that
/// reads a `.gim`: either success or one line and exit status 1, never a panic, never an output file on failure.
#[test]
fn damaged_files_never_panic_or_leave_output() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("corpus/conformance");
    let mut inputs: Vec<(String, Vec<u8>)> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.file_name().unwrap().to_string_lossy().starts_with("x_"))
        .map(|p| (p.display().to_string(), std::fs::read(&p).unwrap()))
        .collect();
    let good = std::fs::read(dir.join("torus-33-normals.gim")).unwrap();
    for k in (0..good.len()).step_by(good.len() / 12) {
        inputs.push((format!("cut at {k}"), good[..k].to_vec()));
        let mut flipped = good.clone();
        flipped[k] ^= 0x5A;
        inputs.push((format!("flipped at {k}"), flipped));
    }
    let (mut succeeded, mut failed) = (0, 0);
    for (i, (what, bytes)) in inputs.iter().enumerate() {
        let input = tmp(&format!("damaged-{i}.gim"));
        std::fs::write(&input, bytes).unwrap();
        for (out, extra) in [
            ("glb", vec!["decode", "--level", "1"]),
            ("ply", vec!["decode", "--strict"]),
            ("gim", vec!["encode", "--bytes", "400"]),
            ("png", vec!["render"]),
        ] {
            let output = tmp(&format!("damaged-{i}-out.{out}"));
            let mut args = vec![extra[0], s(&input), "-o", s(&output)];
            args.extend(&extra[1..]);
            let o = gim(&args);
            match o.status.code() {
                Some(0) => {
                    assert!(output.exists(), "{what}: {args:?} succeeded without output");
                    succeeded += 1;
                }
                _ => {
                    let e = fails_cleanly(&o);
                    assert!(
                        !output.exists(),
                        "{what}: {args:?} failed ({e}) but left {}",
                        output.display()
                    );
                    failed += 1;
                }
            }
        }
        let o = gim(&["info", s(&input)]);
        if !o.status.success() {
            fails_cleanly(&o);
        }
        assert_eq!(
            &std::fs::read(&input).unwrap(),
            bytes,
            "{what}: the input was touched"
        );
    }
    eprintln!(
        "{} damaged inputs: {succeeded} commands succeeded, {failed} failed cleanly",
        inputs.len()
    );
    assert!(succeeded > 0 && failed > 0);
    let e = fails_cleanly(&gim(&[
        "decode",
        s(&dir.join("torus-33-normals.gim")),
        "-o",
        s(&tmp("l.glb")),
        "--level",
        "9",
    ]));
    assert!(e.contains("level 9 does not exist"), "{e}");
}

/// Garbage and cut mesh files: `check`, `convert` and `encode` give one line and exit status 1, no output.
#[test]
fn damaged_meshes_fail_cleanly() {
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\nf 1 4 2\nf 2 4 3\n";
    let cases: Vec<(&str, Vec<u8>)> = vec![
        ("obj", b"v 1 2\nf 1 2 3\n".to_vec()),
        ("obj", obj.as_bytes()[..obj.len() / 2].to_vec()),
        ("obj", obj.replace("f 2 4 3", "f 2 4 9").into_bytes()),
        (
            "ply",
            b"ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nend_header\n"
                .to_vec(),
        ),
        (
            "ply",
            b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\n1\n".to_vec(),
        ),
        ("off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n".to_vec()),
        ("off", b"OFF\n-3 99999999999 0\n".to_vec()),
        ("stl", vec![0u8; 84 + 10]),
        (
            "stl",
            b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 nan\n".to_vec(),
        ),
    ];
    for (i, (ext, bytes)) in cases.iter().enumerate() {
        let input = tmp(&format!("badmesh-{i}.{ext}"));
        std::fs::write(&input, bytes).unwrap();
        fails_cleanly(&gim(&["check", s(&input)]));
        for (cmd, out) in [("convert", "gim"), ("encode", "gim")] {
            let output = tmp(&format!("badmesh-{i}-{cmd}.{out}"));
            fails_cleanly(&gim(&[cmd, s(&input), "-o", s(&output), "--size", "65"]));
            assert!(!output.exists(), "{cmd} left {}", output.display());
        }
    }
}

#[test]
fn decode_limits_refuse_big_grids_in_one_line() {
    let file =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("corpus/conformance/torus-33-normals.gim");
    let out = tmp("limits.ply");
    // A 33² file needs about 200 KB: one MiB passes, a 17-sample grid limit does not.
    ok(&gim(&[
        "decode",
        s(&file),
        "-o",
        s(&out),
        "--max-memory",
        "1",
    ]));
    assert!(out.exists());
    std::fs::remove_file(&out).unwrap();
    let e = fails_cleanly(&gim(&["decode", s(&file), "-o", s(&out), "--max-n", "17"]));
    assert!(e.contains("over the limit of 17"), "{e}");
    let e = fails_cleanly(&gim(&[
        "decode",
        s(&file),
        "-o",
        s(&out),
        "--max-memory",
        "0",
    ]));
    assert!(e.contains("max_alloc"), "{e}");
    assert!(!out.exists(), "a refused decode left {}", out.display());
}

/// `rd --anchors`: with OpenJPEG and Draco on PATH (CI installs them), their rows and the report's comparison; with
/// neither, one line per missing program and the gimcodec-only report.
#[test]
fn rd_anchors_with_and_without_the_tools() {
    let g = tmp("anch-t33.gim");
    ok(&gim(&["generate", "torus", "--size", "33", "-o", s(&g)]));
    let obj = tmp("anch-t33.obj");
    ok(&gim(&["decode", s(&g), "-o", s(&obj)]));
    let rd = |out: &Path, path: Option<&Path>| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_gimcodec"));
        c.args(["rd", s(&obj), "--out", s(out), "--anchors", "--sizes", "65"])
            .args(["--bytes", "600,1200", "--samples", "3000"]);
        if let Some(p) = path {
            c.env("PATH", p);
        }
        c.output().expect("run gimcodec")
    };
    // Without the tools: an empty PATH.
    let empty = tmp("anch-empty-path");
    std::fs::create_dir_all(&empty).unwrap();
    let out = tmp("anch-without");
    let o = rd(&out, Some(&empty));
    ok(&o);
    let err = String::from_utf8_lossy(&o.stderr);
    for tool in [
        "opj_compress",
        "opj_decompress",
        "draco_encoder",
        "draco_decoder",
    ] {
        assert_eq!(
            err.lines()
                .filter(|l| l.contains(tool) && l.contains("not on PATH"))
                .count(),
            1,
            "{tool}: {err}"
        );
    }
    let csv = std::fs::read_to_string(out.join("rd.csv")).unwrap();
    assert!(
        !csv.contains(",openjpeg,") && !csv.contains(",draco,"),
        "{csv}"
    );
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("65 auto context") && !report.contains("Against the anchors"));
    // With them.
    let out = tmp("anch-with");
    let o = rd(&out, None);
    ok(&o);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !err.contains("not on PATH"),
        "the anchor tools must be installed for this test (Debian: apt-get install libopenjp2-tools draco): {err}"
    );
    let csv = std::fs::read_to_string(out.join("rd.csv")).unwrap();
    let rows = |coder: &str| {
        csv.lines()
            .filter(|l| l.contains(&format!(",{coder},anchor,")))
            .count()
    };
    // OpenJPEG at both budgets (and at those of 0.05 to 2 bits per sample that its smallest codestream
    // fits); Draco at qp 6 to 14.
    for target in ["600", "1200"] {
        assert!(
            csv.lines()
                .any(|l| l.contains(",openjpeg,anchor,") && l.split(',').nth(5) == Some(target)),
            "{csv}"
        );
    }
    assert!(rows("openjpeg") >= 2);
    assert_eq!(rows("draco"), 9, "{csv}");
    for line in csv.lines().filter(|l| l.contains(",anchor,")) {
        let f: Vec<&str> = line.split(',').collect();
        let psnr: f64 = f[8].parse().unwrap();
        assert!(psnr > 20.0, "an anchor decoded to garbage: {line}");
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains("Against the anchors")
            && report.contains("Draco on the original mesh")
            && report.contains("OpenJPEG on the same 65² auto image"),
        "{report}"
    );
    // The summary's 129² file at Draco qp8's PSNR was measured, and reaches it.
    let row: Vec<&str> = report
        .lines()
        .find(|l| l.starts_with("| anch-t33 |"))
        .expect("the summary has the mesh's row")
        .split(" | ")
        .collect();
    let db = |cell: &str| -> f64 {
        cell.rsplit(", ")
            .next()
            .and_then(|d| d.strip_suffix(" dB"))
            .unwrap_or_else(|| panic!("no PSNR in {cell:?}"))
            .parse()
            .unwrap()
    };
    assert!(db(row[3]) >= db(row[1]), "{row:?}");
    assert_eq!(row[8].matches(" ms").count(), 3, "{row:?}");
    for f in ["rd.png", "rd.svg", "rd-ablation.png", "rd-ablation.svg"] {
        assert!(out.join(f).exists(), "{f} missing");
    }
}

/// `decode --hash` prints the CRC-32s of the level's render buffers as the library (and so the WASM decoder) builds
/// them; "none" for the arrays a file without a normal map does not have.
#[test]
fn decode_hash_prints_the_render_buffers_crcs() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("corpus/conformance");
    for (name, level, with_map) in [
        ("torus-33-normals.gim", 0, true),
        ("torus-33-normals.gim", 1, true),
        ("sphere-65-cut.gim", 0, false),
    ] {
        let file = dir.join(name);
        let out = tmp(&format!("hash-{level}-{name}.ply"));
        let o = gim(&[
            "decode",
            s(&file),
            "-o",
            s(&out),
            "--hash",
            "--level",
            &level.to_string(),
        ]);
        ok(&o);
        let line = String::from_utf8_lossy(&o.stdout).trim().to_string();
        let d = gimcodec::decode(&std::fs::read(&file).unwrap(), &Default::default()).unwrap();
        let map = d.normal_map.clone();
        assert_eq!(map.is_some(), with_map);
        let buffers = d
            .into_surface(true)
            .into_level(level)
            .unwrap()
            .render_buffers(map.as_ref())
            .unwrap();
        assert_eq!(line, buffers.hash_line(), "{name} level {level}");
        let names: Vec<&str> = line.split(' ').step_by(2).collect();
        assert_eq!(
            names,
            [
                "positions",
                "normals",
                "uvs",
                "tangents",
                "indices",
                "normalMap"
            ]
        );
        assert_eq!(line.contains("normalMap none"), !with_map, "{line}");
        assert_eq!(line.contains("tangents none"), !with_map, "{line}");
    }
}

/// glTF input: a .glb and a .gltf (buffer as a data URI) that `decode` wrote are read back by `check` and `convert`
/// (mates along the cut welded again: the torus comes back closed, genus 1); a .gltf naming a buffer outside its
/// folder is refused in one line.
#[test]
fn gltf_and_glb_meshes_convert() {
    let file =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("corpus/conformance/torus-65-lossless.gim");
    for ext in ["glb", "gltf"] {
        let mesh = tmp(&format!("torus-in.{ext}"));
        ok(&gim(&["decode", s(&file), "-o", s(&mesh), "--level", "1"]));
        let o = gim(&["check", s(&mesh)]);
        ok(&o);
        let report =
            String::from_utf8_lossy(&o.stdout).to_string() + &String::from_utf8_lossy(&o.stderr);
        assert!(
            report.contains("genus 1") && report.contains("0 boundary loops"),
            "{report}"
        );
        let out = tmp(&format!("torus-from-{ext}.gim"));
        ok(&gim(&["convert", s(&mesh), "-o", s(&out), "--size", "65"]));
        assert!(out.exists());
    }
    let evil = tmp("evil.gltf");
    std::fs::write(
        &evil,
        r#"{"asset":{"version":"2.0"},"buffers":[{"byteLength":4,"uri":"../../etc/passwd"}]}"#,
    )
    .unwrap();
    let e = fails_cleanly(&gim(&["check", s(&evil)]));
    assert!(e.contains("inside the .gltf's folder"), "{e}");
}

/// A textured asset as a user has it: spot.obj's texture coordinates with `--texture`, an OBJ whose material names
/// its texture, and the colour coming back as a glTF base colour texture and PLY vertex colours.
#[test]
fn textured_meshes_keep_their_colour() {
    // A quick 129² conversion that must succeed; its stderr.
    let small_conversion = |input: &str, output: &str| -> String {
        let o = gim(&[
            "convert",
            input,
            "-o",
            output,
            "--size",
            "129",
            "--normal-map-size",
            "64",
        ]);
        ok(&o);
        String::from_utf8_lossy(&o.stderr).to_string()
    };
    let corpus = Path::new(env!("CARGO_MANIFEST_DIR")).join("corpus/meshes");
    let (obj, png) = (corpus.join("spot.obj"), corpus.join("spot_texture.png"));
    assert!(
        obj.exists() && png.exists(),
        "corpus/meshes/spot.obj and spot_texture.png are missing"
    );
    let lossless = tmp("spot-textured.gim");
    let o = gim(&[
        "convert",
        s(&obj),
        "--texture",
        s(&png),
        "-o",
        s(&lossless),
        "--normal-map-size",
        "256",
    ]);
    ok(&o);
    assert!(String::from_utf8_lossy(&o.stderr).contains("base colour: "));
    let info = gim(&["info", s(&lossless)]);
    ok(&info);
    assert!(String::from_utf8_lossy(&info.stdout)
        .contains("base colour   256×256, 8-bit sRGB coded as YCoCg-R"));
    // At a budget the colour gets its share and says how close it stays to the texture looked up on the surface.
    let small = tmp("spot-textured-16k.gim");
    let o = gim(&["encode", s(&lossless), "-o", s(&small), "--bytes", "16000"]);
    ok(&o);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    let psnr: f64 = err
        .split("base colour PSNR ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no base colour PSNR in: {err}"));
    assert!(psnr > 30.0, "{psnr} dB");
    let glb = tmp("spot-textured.glb");
    ok(&gim(&["decode", s(&small), "-o", s(&glb)]));
    let bytes = std::fs::read(&glb).unwrap();
    let json = String::from_utf8_lossy(
        &bytes[20..20 + u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize],
    )
    .to_string();
    assert!(
        json.contains(r#""baseColorTexture":{"index":1,"texCoord":0}"#),
        "{json}"
    );
    let ply = tmp("spot-textured.ply");
    ok(&gim(&["decode", s(&small), "-o", s(&ply)]));
    let head = std::fs::read(&ply).unwrap();
    assert!(String::from_utf8_lossy(&head[..400]).contains("property uchar red"));
    // So does the glb's base colour texture when the glb is converted.
    let from_glb = tmp("spot-from-glb.gim");
    assert!(small_conversion(s(&glb), s(&from_glb)).contains("base colour: "));
    // Those vertex colours come back in when the PLY is converted.
    let again = tmp("spot-vertex-colours.gim");
    assert!(small_conversion(s(&ply), s(&again)).contains("base colour: "));
    // And an OFF with vertex colours (COFF, 0–255 after x y z).
    let spot = gimcodec::mesh::load(&obj).unwrap();
    let mut off = format!(
        "COFF\n{} {} 0\n",
        spot.positions.len(),
        spot.triangles.len()
    );
    for p in &spot.positions {
        let c = p.map(|x| ((x + 1.0) * 100.0).clamp(0.0, 255.0) as u8);
        off += &format!(
            "{} {} {} {} {} {} 255\n",
            p[0], p[1], p[2], c[0], c[1], c[2]
        );
    }
    for t in &spot.triangles {
        off += &format!("3 {} {} {}\n", t[0], t[1], t[2]);
    }
    let coff = tmp("spot-coloured.off");
    std::fs::write(&coff, off).unwrap();
    let from_off = tmp("spot-from-off.gim");
    assert!(small_conversion(s(&coff), s(&from_off)).contains("base colour: "));
    // And an OBJ with vertex colours (`v x y z r g b`) and no texture.
    let mut vc = String::new();
    for p in &spot.positions {
        let c = p.map(|x| ((x + 1.0) / 2.0).clamp(0.0, 1.0));
        vc += &format!("v {} {} {} {} {} {}\n", p[0], p[1], p[2], c[0], c[1], c[2]);
    }
    for t in &spot.triangles {
        vc += &format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    let vc_obj = tmp("spot-vertex-coloured.obj");
    std::fs::write(&vc_obj, vc).unwrap();
    let from_obj = tmp("spot-from-vertex-colours.gim");
    assert!(small_conversion(s(&vc_obj), s(&from_obj)).contains("base colour: "));
    // An OBJ whose material names its texture: no flag needed. One naming a file outside its folder: no colour.
    let dir = tmp("textured-obj");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(&png, dir.join("cow.png")).unwrap();
    let body = std::fs::read_to_string(&obj).unwrap();
    std::fs::write(dir.join("cow.mtl"), "newmtl cow\nmap_Kd cow.png\n").unwrap();
    std::fs::write(
        dir.join("cow.obj"),
        format!("mtllib cow.mtl\nusemtl cow\n{body}"),
    )
    .unwrap();
    std::fs::write(dir.join("away.mtl"), "newmtl cow\nmap_Kd ../cow.png\n").unwrap();
    std::fs::write(
        dir.join("away.obj"),
        format!("mtllib away.mtl\nusemtl cow\n{body}"),
    )
    .unwrap();
    let out = dir.join("cow.gim");
    assert!(small_conversion(s(&dir.join("cow.obj")), s(&out)).contains("base colour: "));
    let err = small_conversion(s(&dir.join("away.obj")), s(&dir.join("away.gim")));
    assert!(
        err.contains("outside its folder") && !err.contains("base colour: "),
        "{err}"
    );
    // --texture on a mesh without texture coordinates is refused in one line, with no output.
    let plain = tmp("no-uv.gim");
    let horse = corpus.join("horse.ply");
    let e = fails_cleanly(&gim(&[
        "convert",
        s(&horse),
        "--texture",
        s(&png),
        "-o",
        s(&plain),
    ]));
    assert!(e.contains("no texture coordinates"), "{e}");
    assert!(!plain.exists());
}

/// A mesh of several parts (Suzanne: head, two eyes and a loose triangle) through every command: one chart per
/// part, every part decoded, formats that hold one image refused with a clear message.
#[test]
fn meshes_of_several_parts_become_charts() {
    let suzanne = common::corpus_mesh_path("suzanne.obj");
    let o = gim(&["check", s(&suzanne)]);
    ok(&o);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("in 4 parts") && text.contains("part 3: 1 faces"),
        "{text}"
    );
    let g = tmp("suzanne-parts.gim");
    let o = gim(&["convert", s(&suzanne), "-o", s(&g), "--size", "65"]);
    ok(&o);
    let log = String::from_utf8_lossy(&o.stderr);
    assert!(
        log.contains("in 4 parts, one chart each") && log.contains("chart 3: 17×17"),
        "{log}"
    );
    // Each chart's parametrization: stretch, flipped parameter triangles and folded quads.
    for line in log.lines().filter(|l| l.trim_start().starts_with("chart ")) {
        assert!(
            line.contains("L2 stretch ")
                && line.contains("L∞ ")
                && line.contains("0 flipped triangles")
                && line.contains("folded quads ("),
            "{line}"
        );
    }
    let o = gim(&["info", s(&g)]);
    ok(&o);
    let info = String::from_utf8_lossy(&o.stdout);
    assert!(info.contains("charts        4"), "{info}");
    // The parametrization's quality per chart, in chart order.
    for key in [
        "remesh.folded_quads",
        "param.stretch_l2",
        "param.stretch_linf",
        "param.domain",
    ] {
        let line = info
            .lines()
            .find(|l| l.contains(&format!("{key} = ")))
            .unwrap_or_else(|| panic!("no {key} in {info}"));
        assert_eq!(line.split(',').count(), 4, "{line}");
    }
    let ply = tmp("suzanne-parts.ply");
    let o = gim(&["decode", s(&g), "-o", s(&ply), "--topology"]);
    ok(&o);
    let log = String::from_utf8_lossy(&o.stderr);
    // Head (two boundary loops: the eye sockets) and three open parts of one loop each.
    assert!(
        log.contains("in 4 charts") && log.contains("5 boundary loops"),
        "{log}"
    );
    let glb = tmp("suzanne-parts.glb");
    ok(&gim(&["decode", s(&g), "-o", s(&glb), "--level", "1"]));
    assert!(std::fs::metadata(&glb).unwrap().len() > 1000);
    let e = fails_cleanly(&gim(&["decode", s(&g), "-o", s(&tmp("x.exr"))]));
    assert!(e.contains("4 charts") && e.contains(".ply"), "{e}");
    let e = fails_cleanly(&gim(&[
        "convert",
        s(&suzanne),
        "-o",
        s(&tmp("x.png")),
        "--size",
        "65",
    ]));
    assert!(
        e.contains("4 parts") && e.contains("--largest-component"),
        "{e}"
    );
    let o = gim(&["psnr", s(&suzanne), s(&g), "--samples", "100000"]);
    ok(&o);
    let out = String::from_utf8_lossy(&o.stdout);
    let db: f64 = out.split_whitespace().nth(1).unwrap().parse().unwrap();
    assert!(db > 50.0, "{out}");
    // At a budget every chart still gets its share.
    let small = tmp("suzanne-parts-2k.gim");
    ok(&gim(&["encode", s(&g), "-o", s(&small), "--bytes", "2000"]));
    assert!(std::fs::metadata(&small).unwrap().len() <= 2000);
    ok(&gim(&[
        "decode",
        s(&small),
        "-o",
        s(&tmp("suzanne-parts-2k.obj")),
    ]));
    let one = tmp("suzanne-largest.gim");
    let o = gim(&[
        "convert",
        s(&suzanne),
        "-o",
        s(&one),
        "--size",
        "65",
        "--largest-component",
    ]);
    ok(&o);
    assert!(!String::from_utf8_lossy(&o.stderr).contains("chart 1"));
}
