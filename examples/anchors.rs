//! gimcodec against the anchors users would pick instead, measured in one run with the paper's metric: OpenJPEG
//! coding the same 12-bit geometry image at the same whole-file bytes (`opj_compress -r R -I -n 6 -mct 0`, meshed on
//! the grid, unfused) and Draco coding the original mesh (`draco_encoder -qp Q -cl 10`).
//!
//! `cargo run --release --example anchors -- [--size N] [--samples S] MESH...` (needs `opj_compress`,
//! `opj_decompress`, `draco_encoder` and `draco_decoder` on PATH, and `cargo build --release` for the gimcodec
//! binary whose whole-process decode is timed). Prints one table per mesh: PSNR at 0.05…2 bits per sample, the bytes
//! gimcodec needs to reach Draco's qp8/qp10 PSNR, and whole-process decode times as ratios.

use gimcodec::image::GeometryImage;
use gimcodec::metric::surface_distance;
use gimcodec::reconstruct::remesh;
use gimcodec::Mesh;
use gimcodec::Sideband;
use gimcodec::{decode, encode, DecodeOptions, EncodeInput, EncodeOptions, Rate};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

type Res<T> = Result<T, Box<dyn std::error::Error>>;

const RATES_BPS: [f64; 6] = [0.05, 0.1, 0.25, 0.5, 1.0, 2.0];

struct Ctx {
    dir: PathBuf,
    samples: usize,
    original: Mesh,
}

impl Ctx {
    fn psnr(&self, m: &Mesh) -> f64 {
        surface_distance(&self.original, m, self.samples, 7).psnr()
    }
}

fn run(cmd: &mut Command) -> Res<()> {
    let out = cmd.output()?;
    if !out.status.success() {
        return Err(format!("{:?} failed: {}", cmd, String::from_utf8_lossy(&out.stderr)).into());
    }
    Ok(())
}

/// Median wall time of a whole process over `reps` runs.
fn time_process(reps: usize, mut make: impl FnMut() -> Command) -> Res<f64> {
    let mut t = Vec::new();
    for _ in 0..reps {
        let start = Instant::now();
        run(&mut make())?;
        t.push(start.elapsed().as_secs_f64());
    }
    t.sort_by(f64::total_cmp);
    Ok(t[reps / 2])
}

struct Gim {
    bytes: usize,
    fused: f64,
    unfused: f64,
    file: PathBuf,
}

fn gim_at(ctx: &Ctx, image: &GeometryImage, sb: &Sideband, budget: usize) -> Res<Gim> {
    let input = EncodeInput {
        sideband: Some(sb),
        ..EncodeInput::new(image)
    };
    let bytes = encode(&input, &EncodeOptions::at(Rate::Bytes(budget)))?;
    let d = decode(&bytes, &DecodeOptions::default())?;
    let fused = d.surface(true).level(0)?.mesh();
    let unfused = d.surface(false).level(0)?.mesh();
    let file = ctx.dir.join(format!("g{budget}.gim"));
    std::fs::write(&file, &bytes)?;
    Ok(Gim {
        bytes: bytes.len(),
        fused: ctx.psnr(&fused),
        unfused: ctx.psnr(&unfused),
        file,
    })
}

/// OpenJPEG at the largest codestream of at most `budget` bytes that its rate control gives.
fn opj_at(ctx: &Ctx, image: &GeometryImage, budget: usize) -> Res<(usize, f64, PathBuf)> {
    let n = image.n();
    let raw = ctx.dir.join("img.rawl");
    if !raw.exists() {
        let mut b = Vec::with_capacity(n * n * 6);
        for c in 0..3 {
            for s in image.grid.samples() {
                b.extend_from_slice(&s[c].to_le_bytes());
            }
        }
        std::fs::write(&raw, b)?;
    }
    let raw_bytes = (n * n * 3 * 12) as f64 / 8.0;
    let j2k = ctx.dir.join(format!("o{budget}.j2k"));
    let mut ratio = raw_bytes / budget as f64;
    let compress = |ratio: f64| {
        run(Command::new("opj_compress")
            .arg("-i")
            .arg(&raw)
            .args(["-F", &format!("{n},{n},3,12,u"), "-o"])
            .arg(&j2k)
            .args(["-r", &format!("{ratio:.6}"), "-I", "-n", "6", "-mct", "0"]))
    };
    let mut best: Option<(usize, f64)> = None;
    for _ in 0..8 {
        compress(ratio)?;
        let len = std::fs::metadata(&j2k)?.len() as usize;
        if len <= budget && best.is_none_or(|(l, _)| len > l) {
            best = Some((len, ratio));
        }
        if len <= budget && len * 100 >= budget * 99 {
            break;
        }
        ratio *= len as f64 / budget as f64 * if len > budget { 1.01 } else { 0.995 };
    }
    let (len, ratio) = best.ok_or("OpenJPEG never fit the budget")?;
    compress(ratio)?;
    let out = ctx.dir.join("o.rawl");
    run(Command::new("opj_decompress")
        .arg("-i")
        .arg(&j2k)
        .arg("-o")
        .arg(&out))?;
    let b = std::fs::read(&out)?;
    if b.len() != n * n * 6 {
        return Err(format!("opj_decompress wrote {} bytes", b.len()).into());
    }
    let at = |c: usize, k: usize| {
        u16::from_le_bytes([b[2 * (c * n * n + k)], b[2 * (c * n * n + k) + 1]])
    };
    let pos: Vec<[f64; 3]> = (0..n * n)
        .map(|k| image.frame.to_world([at(0, k), at(1, k), at(2, k)]))
        .collect();
    Ok((len, ctx.psnr(&remesh(n, &pos, None)), j2k))
}

fn draco_at(ctx: &Ctx, qp: u32) -> Res<(usize, f64, PathBuf)> {
    let ply = ctx.dir.join("orig.obj");
    if !ply.exists() {
        let mut f = std::fs::File::create(&ply)?;
        gimcodec::export::write_obj(&ctx.original, &mut f)?;
    }
    let drc = ctx.dir.join(format!("d{qp}.drc"));
    run(Command::new("draco_encoder")
        .arg("-i")
        .arg(&ply)
        .arg("-o")
        .arg(&drc)
        .args(["-qp", &qp.to_string(), "-cl", "10"]))?;
    let out = ctx.dir.join(format!("d{qp}.ply"));
    run(Command::new("draco_decoder")
        .arg("-i")
        .arg(&drc)
        .arg("-o")
        .arg(&out))?;
    let m = gimcodec::mesh::clean(&gimcodec::mesh::load(&out)?).0;
    Ok((std::fs::metadata(&drc)?.len() as usize, ctx.psnr(&m), drc))
}

/// Fewest whole-file bytes at which gimcodec's fused mesh reaches `target` dB (bisection over budgets).
fn gim_bytes_for(
    ctx: &Ctx,
    image: &GeometryImage,
    sb: &Sideband,
    target: f64,
    hi: usize,
) -> Res<Option<usize>> {
    let (mut lo, mut hi) = (64usize, hi);
    if gim_at(ctx, image, sb, hi)?.fused < target {
        return Ok(None);
    }
    while hi - lo > hi / 100 + 1 {
        let mid = (lo + hi) / 2;
        if gim_at(ctx, image, sb, mid)?.fused >= target {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Ok(Some(hi))
}

fn main() -> Res<()> {
    let mut size = 257usize;
    let mut samples = 300_000usize;
    let mut meshes = Vec::new();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--size" => size = args.next().ok_or("--size N")?.parse()?,
            "--samples" => samples = args.next().ok_or("--samples S")?.parse()?,
            _ => meshes.push(PathBuf::from(a)),
        }
    }
    let gimcodec_bin = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/release/gimcodec");
    for path in &meshes {
        let name = path
            .file_stem()
            .unwrap_or_default()
            .to_string_lossy()
            .to_string();
        let dir =
            std::env::temp_dir().join(format!("gim-anchors-{}-{name}-{size}", std::process::id()));
        std::fs::create_dir_all(&dir)?;
        let (raw_mesh, _) = gimcodec::mesh::clean(&gimcodec::mesh::load(path)?);
        let v = gimcodec::mesh::validate(&raw_mesh, false)?;
        let t = Instant::now();
        let c = gimcodec::convert::convert(
            &v,
            &gimcodec::convert::ConvertOptions::default().with_size(size),
            &mut |_, _| {},
        )?;
        let ctx = Ctx {
            dir,
            samples,
            original: v.mesh.clone(),
        };
        println!(
            "\n## {name} ({} faces, {size}², converted in {:.1} s)\n",
            v.faces,
            t.elapsed().as_secs_f64()
        );
        println!("| bits/sample | bytes | gimcodec fused | gimcodec unfused | OpenJPEG (bytes) | fused − OpenJPEG |");
        println!("|---:|---:|---:|---:|---:|---:|");
        let mut at_1bps = None;
        for bps in RATES_BPS {
            let budget = (bps * (size * size) as f64 / 8.0) as usize;
            let g = gim_at(&ctx, &c.image, &c.sideband, budget)?;
            let (ob, o, j2k) = opj_at(&ctx, &c.image, g.bytes)?;
            println!(
                "| {bps} | {} | {:.2} | {:.2} | {:.2} ({ob}) | {:+.2} |",
                g.bytes,
                g.fused,
                g.unfused,
                o,
                g.fused - o
            );
            if bps == 1.0 {
                at_1bps = Some((g.file.clone(), j2k));
            }
        }
        println!();
        let mut draco_files = Vec::new();
        for qp in [8, 10] {
            let (db, dq, drc) = draco_at(&ctx, qp)?;
            let need = gim_bytes_for(&ctx, &c.image, &c.sideband, dq, db.max(20_000))?;
            let g = gim_at(&ctx, &c.image, &c.sideband, db)?;
            println!(
                "Draco qp{qp}: {db} bytes, {dq:.2} dB; gimcodec at {db} bytes: {:.2} dB; gimcodec reaches {dq:.2} dB at {}",
                g.fused,
                match need {
                    Some(b) => format!("{b} bytes ({:.2} of Draco's)", b as f64 / db as f64),
                    None => "no budget up to 20 KB".into(),
                }
            );
            draco_files.push((need, drc));
        }
        if gimcodec_bin.exists() {
            if let Some((gim, j2k)) = at_1bps {
                let out = ctx.dir.join("t.ply");
                let tg = time_process(5, || {
                    let mut c = Command::new(&gimcodec_bin);
                    c.arg("decode").arg(&gim).arg("-o").arg(&out);
                    c
                })?;
                let to = time_process(5, || {
                    let mut c = Command::new("opj_decompress");
                    c.arg("-i").arg(&j2k).arg("-o").arg(ctx.dir.join("t.rawl"));
                    c
                })?;
                println!(
                    "\ndecode at 1 bit/sample, whole process: gimcodec → .ply {:.1} ms, opj_decompress → raw {:.1} ms (gimcodec/OpenJPEG {:.2})",
                    tg * 1e3,
                    to * 1e3,
                    tg / to
                );
            }
            if let Some((Some(need), drc)) = draco_files.first() {
                let g = gim_at(&ctx, &c.image, &c.sideband, *need)?;
                let out = ctx.dir.join("t.ply");
                let tg = time_process(5, || {
                    let mut c = Command::new(&gimcodec_bin);
                    c.arg("decode").arg(&g.file).arg("-o").arg(&out);
                    c
                })?;
                let td = time_process(5, || {
                    let mut c = Command::new("draco_decoder");
                    c.arg("-i").arg(drc).arg("-o").arg(ctx.dir.join("td.ply"));
                    c
                })?;
                println!(
                    "decode at Draco qp8's PSNR, whole process: gimcodec {:.1} ms, draco_decoder {:.1} ms (gimcodec/Draco {:.2})",
                    tg * 1e3,
                    td * 1e3,
                    tg / td
                );
            }
        }
        std::fs::remove_dir_all(&ctx.dir)?;
    }
    Ok(())
}
