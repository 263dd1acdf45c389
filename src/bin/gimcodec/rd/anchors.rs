//! The anchors of `gimcodec rd --anchors`, what a user would pick instead, measured the same way: OpenJPEG coding the
//! same 12-bit geometry image at the same whole-file bytes (`opj_compress -r R -I -n L -mct 0`, decoded with
//! `opj_decompress`, meshed on the grid unfused; the codestream is what is counted), and Draco coding the original
//! mesh (`draco_encoder -qp Q -cl 10`, decoded with `draco_decoder`). Times are whole processes.

use super::sweep::Row;
use anyhow::{bail, Context, Result};
use gimcodec::evaluate::Sampling;
use gimcodec::image::{image_psnr, GeometryImage};
use gimcodec::metric::surface_distance;
use gimcodec::reconstruct::remesh;
use gimcodec::{Mesh, SampleGrid};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// Draco's position quantization bits swept.
pub const DRACO_QP: std::ops::RangeInclusive<u32> = 6..=14;

/// Which anchor tools are on PATH.
#[derive(Clone, Copy)]
pub struct Tools {
    pub openjpeg: bool,
    pub draco: bool,
}

fn on_path(name: &str) -> bool {
    std::env::var_os("PATH").is_some_and(|paths| {
        std::env::split_paths(&paths).any(|dir| {
            let p = dir.join(name);
            p.is_file()
                && std::fs::metadata(&p).is_ok_and(|m| {
                    use std::os::unix::fs::PermissionsExt;
                    m.permissions().mode() & 0o111 != 0
                })
        })
    })
}

impl Tools {
    /// Looks for the four programs; says in one line per missing one what goes without it.
    pub fn find() -> Tools {
        let have = |name: &str, package: &str, anchor: &str| {
            let ok = on_path(name);
            if !ok {
                eprintln!(
                    "gimcodec: note: {name} is not on PATH (Debian package {package}): the report goes on without {anchor}"
                );
            }
            ok
        };
        let openjpeg = have("opj_compress", "libopenjp2-tools", "OpenJPEG")
            & have("opj_decompress", "libopenjp2-tools", "OpenJPEG");
        let draco =
            have("draco_encoder", "draco", "Draco") & have("draco_decoder", "draco", "Draco");
        Tools { openjpeg, draco }
    }
}

/// Runs a command to completion; its wall time.
fn run(cmd: &mut Command) -> Result<f64> {
    let start = Instant::now();
    let out = cmd
        .output()
        .with_context(|| format!("cannot run {:?}", cmd.get_program()))?;
    if !out.status.success() {
        bail!(
            "{:?} failed: {}",
            cmd.get_program(),
            String::from_utf8_lossy(&out.stderr).trim()
        );
    }
    Ok(start.elapsed().as_secs_f64())
}

/// Median wall times of `reps` runs of each command, the commands run in turn (one run of each, then the next
/// round), so that a slow stretch of a shared machine slows each of them alike.
pub fn time_in_turn(reps: usize, cmds: &[&Command]) -> Result<Vec<f64>> {
    let mut t = vec![Vec::with_capacity(reps); cmds.len()];
    for _ in 0..reps {
        for (cmd, t) in cmds.iter().zip(&mut t) {
            t.push(run(&mut rebuilt(cmd))?);
        }
    }
    Ok(t.into_iter()
        .map(|mut t| {
            t.sort_by(f64::total_cmp);
            t[reps / 2]
        })
        .collect())
}

/// A fresh `Command` with `cmd`'s program and arguments (a `Command` runs once per value here).
fn rebuilt(cmd: &Command) -> Command {
    let mut c = Command::new(cmd.get_program());
    c.args(cmd.get_args());
    c
}

/// A measured anchor file, with where it is (for timing its decode again).
pub struct Anchor {
    pub row: Row,
    pub file: PathBuf,
}

/// OpenJPEG's wavelet levels for an n×n image: as many as gimcodec uses (a low band of about 5×5).
fn openjpeg_levels(n: usize) -> usize {
    ((n - 1).ilog2() as usize).saturating_sub(2).clamp(1, 32)
}

/// OpenJPEG on `image` at the largest codestream of at most `budget` bytes its rate control gives (it is told a
/// compression ratio, so a few tries find it), measured against `original`.
pub fn openjpeg(
    work: &Path,
    image: &GeometryImage,
    original: &Mesh,
    budget: usize,
    sampling: Sampling,
) -> Result<Option<Anchor>> {
    let n = image.n();
    let raw = work.join("image.rawl");
    if !raw.exists() {
        std::fs::write(&raw, gimcodec::export::planar_rawl(&image.grid))?;
    }
    let j2k = work.join(format!("openjpeg-{budget}.j2k"));
    let levels = openjpeg_levels(n).to_string();
    let compress = |ratio: f64| -> Result<f64> {
        run(Command::new("opj_compress")
            .arg("-i")
            .arg(&raw)
            .args(["-F", &format!("{n},{n},3,12,u"), "-o"])
            .arg(&j2k)
            .args([
                "-r",
                &format!("{ratio:.6}"),
                "-I",
                "-n",
                &levels,
                "-mct",
                "0",
            ]))
    };
    let raw_bytes = (n * n * 3 * 12) as f64 / 8.0;
    let mut ratio = raw_bytes / budget as f64;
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
    let Some((_, ratio)) = best else {
        return Ok(None); // not even its smallest codestream fits
    };
    let encode_s = compress(ratio)?;
    let bytes = std::fs::metadata(&j2k)?.len() as usize;
    let out = work.join("openjpeg.rawl");
    let decode_s = run(Command::new("opj_decompress")
        .arg("-i")
        .arg(&j2k)
        .arg("-o")
        .arg(&out))?;
    let b = std::fs::read(&out)?;
    if b.len() != n * n * 6 {
        bail!("opj_decompress wrote {} bytes for a {n}×{n} image", b.len());
    }
    let at = |c: usize, k: usize| {
        u16::from_le_bytes([b[2 * (c * n * n + k)], b[2 * (c * n * n + k) + 1]])
    };
    let samples: Vec<[u16; 3]> = (0..n * n).map(|k| [at(0, k), at(1, k), at(2, k)]).collect();
    let decoded = SampleGrid::new(n, 12, samples)?;
    let positions: Vec<[f64; 3]> = decoded
        .samples()
        .iter()
        .map(|&s| image.frame.to_world(s))
        .collect();
    let mesh = remesh(n, &positions, None);
    Ok(Some(Anchor {
        row: Row {
            mesh: String::new(),
            size: n,
            param: String::new(),
            coder: "openjpeg".into(),
            mode: "anchor",
            target: budget,
            bytes,
            bpv: 0.0,
            psnr: surface_distance(original, &mesh, sampling.samples, sampling.seed).psnr(),
            image_psnr: image_psnr(&image.grid, &decoded),
            encode_s,
            decode_s,
        },
        file: j2k,
    }))
}

/// Draco on the original mesh at `qp` position bits.
pub fn draco(work: &Path, original: &Mesh, qp: u32, sampling: Sampling) -> Result<Anchor> {
    let obj = work.join("original.obj");
    if !obj.exists() {
        let mut f = std::io::BufWriter::new(std::fs::File::create(&obj)?);
        gimcodec::export::write_obj(original, &mut f)?;
        std::io::Write::flush(&mut f)?;
    }
    let drc = work.join(format!("draco-qp{qp}.drc"));
    let encode_s = run(Command::new("draco_encoder")
        .arg("-i")
        .arg(&obj)
        .arg("-o")
        .arg(&drc)
        .args(["-qp", &qp.to_string(), "-cl", "10"]))?;
    let out = work.join("draco.ply");
    let decode_s = run(Command::new("draco_decoder")
        .arg("-i")
        .arg(&drc)
        .arg("-o")
        .arg(&out))?;
    let decoded = gimcodec::mesh::clean(&gimcodec::mesh::load(&out)?).0;
    Ok(Anchor {
        row: Row {
            mesh: String::new(),
            size: 0,
            param: format!("qp{qp}"),
            coder: "draco".into(),
            mode: "anchor",
            target: 0,
            bytes: std::fs::metadata(&drc)?.len() as usize,
            bpv: 0.0,
            psnr: surface_distance(original, &decoded, sampling.samples, sampling.seed).psnr(),
            image_psnr: f64::NAN,
            encode_s,
            decode_s,
        },
        file: drc,
    })
}
