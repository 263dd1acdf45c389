//! `gimcodec rd`: rate-distortion sweeps that people can read — every (mesh, size, parametrization, coder, rate)
//! measured with the paper's metric, dedicated encodes and prefixes of one embedded stream side by side, written as
//! rd.csv, rd.json, rd.svg, rd.png, thumbnails and a report.md. `sweep` measures, `plot` draws, `report` writes.

mod anchors;
mod plot;
mod report;
mod sweep;

use crate::cli::{parse_grid_size, parse_positive, ParamArg};
use crate::commands::stage_bar;
use crate::output::write_atomic;
use anyhow::{bail, Context, Result};
use clap::{Args, ValueEnum};
use gimcodec::convert::{convert, ConvertOptions};
use gimcodec::export::{grid_png, picture_png};
use gimcodec::render::{render, Shading};
use gimcodec::Mesh;
use std::path::PathBuf;
use sweep::{encode_decode, sweep, ConversionStats, Converted, Row};

/// The coefficient coder.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum CoderArg {
    /// Neighbour, parent and channel contexts.
    Context,
    /// Davis-style zeroth-order models per band and plane.
    Plain,
}

impl CoderArg {
    fn name(self) -> &'static str {
        match self {
            CoderArg::Context => "context",
            CoderArg::Plain => "plain",
        }
    }
}

#[derive(Args)]
pub struct RdArgs {
    /// Meshes (.obj, .ply, .off, .stl).
    #[arg(required = true)]
    meshes: Vec<PathBuf>,
    #[arg(long)]
    out: PathBuf,
    /// Geometry image sizes (2^k + 1, 65 to 2049).
    #[arg(long, default_value = "257", value_delimiter = ',', value_parser = parse_grid_size)]
    sizes: Vec<usize>,
    /// Parametrizations.
    #[arg(long, value_enum, default_value = "auto", value_delimiter = ',')]
    params: Vec<ParamArg>,
    /// Coders.
    #[arg(long, value_enum, default_value = "context", value_delimiter = ',')]
    coder: Vec<CoderArg>,
    /// Rates as whole-file byte counts.
    #[arg(long, value_delimiter = ',', conflicts_with = "bpv")]
    bytes: Vec<usize>,
    /// Rates in bits per original vertex (default: 0.25 to 16, doubling).
    #[arg(long, value_delimiter = ',')]
    bpv: Vec<f64>,
    /// Surface samples each way for the PSNR metric.
    #[arg(long, default_value_t = 200_000, value_parser = parse_positive)]
    samples: usize,
    /// Worker threads for the rate points (results do not depend on it).
    #[arg(long, default_value_t = 1, value_parser = parse_positive)]
    jobs: usize,
    /// Also measure OpenJPEG on the same geometry images at the same bytes (and at 0.05, 0.1, 0.25, 0.5, 1 and 2 bits
    /// per sample) and Draco on the original meshes at quantization bits 6–14, with whole-process times; a missing tool
    /// is named in one line and left out.
    #[arg(long)]
    anchors: bool,
}

/// The rates at which OpenJPEG and gimcodec are compared in the report, in bits per grid sample.
pub const ANCHOR_BPS: [f64; 6] = [0.05, 0.1, 0.25, 0.5, 1.0, 2.0];

/// Whole-process decode times of one mesh: gimcodec and OpenJPEG at 1 bit per sample, gimcodec at Draco qp8's PSNR
/// and Draco qp8 (medians of `TIMING_RUNS` runs, each group of processes compared run by run in turn).
pub struct DecodeTimes {
    pub mesh: String,
    pub gim_1bps: Option<f64>,
    pub openjpeg_1bps: Option<f64>,
    pub gim_at_qp8: Option<f64>,
    /// The smallest 129² file that reaches Draco qp8's PSNR (searched and measured, not interpolated): its bytes,
    /// its PSNR and its decode time. A grid of a quarter the samples decodes to a mesh of a quarter the vertices.
    pub gim129_at_qp8: Option<(usize, f64, f64)>,
    pub draco_qp8: Option<f64>,
}

/// Runs of each timed process: the decoders compared in one row run in turn, so that a slow stretch of a shared
/// machine slows all of them, and their medians are compared.
pub const TIMING_RUNS: usize = 15;

/// The grid of the small equal-quality file in the report.
pub const SMALL_SIZE: usize = 129;

/// Bytes of a budget of `bps` bits per sample at n×n.
pub fn bps_bytes(bps: f64, n: usize) -> usize {
    (bps * (n * n) as f64 / 8.0).round() as usize
}

pub fn run(a: RdArgs) -> Result<()> {
    if let Some(b) = a.bpv.iter().find(|b| !(b.is_finite() && **b > 0.0)) {
        bail!("--bpv {b}: rates must be positive");
    }
    if a.bytes.contains(&0) {
        bail!("--bytes 0: rates must be positive");
    }
    std::fs::create_dir_all(a.out.join("thumbs"))
        .with_context(|| format!("cannot create {}", a.out.display()))?;
    let tools = a.anchors.then(anchors::Tools::find);
    let sampling = gimcodec::evaluate::Sampling::new(a.samples, 1);
    let mut times: Vec<DecodeTimes> = Vec::new();
    let params: Vec<(String, ParamArg)> = a
        .params
        .iter()
        .map(|&p| (p.name().to_string(), p))
        .collect();
    let bpv = if a.bpv.is_empty() && a.bytes.is_empty() {
        vec![0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0]
    } else {
        a.bpv.clone()
    };
    let mut rows: Vec<Row> = Vec::new();
    let mut stats: Vec<ConversionStats> = Vec::new();
    let mut mesh_names = Vec::new();
    let bar = stage_bar();
    let total_configs = a.meshes.len() * a.sizes.len() * params.len();
    let mut done_configs = 0;
    for path in &a.meshes {
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_default();
        mesh_names.push(name.clone());
        let raw =
            gimcodec::mesh::load(path).with_context(|| format!("reading {}", path.display()))?;
        let (mesh, _) = gimcodec::mesh::clean(&raw);
        let v = gimcodec::mesh::validate(&mesh, false)
            .with_context(|| format!("checking {}", path.display()))?;
        let thumb = |m: &Mesh| picture_png(&render(m, 160, 160, Shading::Gouraud));
        write_atomic(
            &a.out.join(format!("thumbs/{name}-original.png")),
            &thumb(&v.mesh)?,
        )?;
        let mesh_targets: Vec<usize> = if a.bytes.is_empty() {
            bpv.iter()
                .map(|b| (b * v.vertices as f64 / 8.0).round() as usize)
                .collect()
        } else {
            a.bytes.clone()
        };
        let work = std::env::temp_dir().join(format!("gimcodec-rd-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&work)
            .with_context(|| format!("cannot create {}", work.display()))?;
        let mut draco_rows = Vec::new();
        if tools.is_some_and(|t| t.draco) {
            bar.set_message(format!("{name} Draco"));
            for qp in anchors::DRACO_QP {
                let mut d = anchors::draco(&work, &v.mesh, qp, sampling)?;
                d.row.mesh = name.clone();
                d.row.bpv = d.row.bytes as f64 * 8.0 / v.vertices as f64;
                draco_rows.push(d);
            }
        }
        let mut timing = DecodeTimes {
            mesh: name.clone(),
            gim_1bps: None,
            openjpeg_1bps: None,
            gim_at_qp8: None,
            gim129_at_qp8: None,
            draco_qp8: None,
        };
        // The files whose decodes are timed, once all of this mesh's are made.
        let mut timed = TimedFiles::default();
        for &size in &a.sizes {
            // With the anchors, gimcodec is also coded at the rates the report compares with OpenJPEG.
            let mut targets = mesh_targets.clone();
            if a.anchors {
                targets.extend(ANCHOR_BPS.map(|r| bps_bytes(r, size)));
                targets.sort_unstable();
                targets.dedup();
            }
            for (pname, method) in &params {
                bar.set_message(format!("{name} {size} {pname}"));
                let opts = ConvertOptions::default()
                    .with_size(size)
                    .with_param(method.method())
                    .with_normal_map(64);
                let c = convert(&v, &opts, &mut |_, _| {})?;
                stats.push(ConversionStats {
                    mesh: name.clone(),
                    size,
                    param: pname.clone(),
                    domain: c.domain(),
                    cut_paths: c.cut_paths,
                    stretch_l2: c.stretch.l2,
                    stretch_linf: c.stretch.linf,
                    flipped: c.stretch.flipped,
                    folded_quads: gimcodec::metric::folded_quads(size, &c.image.positions()),
                });
                let conv = Converted {
                    image: c.image,
                    sideband: c.sideband,
                };
                let first = size == a.sizes[0] && pname == &params[0].0;
                if first {
                    // 8 bits are plenty for a picture in a report (the .gim keeps 12).
                    let samples = conv
                        .image
                        .grid
                        .samples()
                        .iter()
                        .map(|v| v.map(|c| c >> 4))
                        .collect();
                    let pic = gimcodec::SampleGrid::new(conv.image.n(), 8, samples)?;
                    write_atomic(
                        &a.out.join(format!("thumbs/{name}-gim.png")),
                        &grid_png(&pic)?,
                    )?;
                    write_atomic(
                        &a.out.join(format!("thumbs/{name}-normals.png")),
                        &grid_png(&c.normal_map)?,
                    )?;
                }
                for &coder in &a.coder {
                    let points = sweep(
                        &a,
                        &v.mesh,
                        v.vertices,
                        &name,
                        size,
                        pname,
                        coder.name(),
                        &conv,
                        &targets,
                    )?;
                    if first && coder == a.coder[0] {
                        for r in points.iter().filter(|r| r.mode != "prefix") {
                            let d = encode_decode(
                                &conv,
                                r.target,
                                r.mode == "lossless",
                                coder == CoderArg::Context,
                            )?;
                            let label = if r.mode == "lossless" {
                                "lossless".to_string()
                            } else {
                                format!("{}B", r.target)
                            };
                            write_atomic(
                                &a.out.join(format!("thumbs/{name}-{label}.png")),
                                &thumb(&d)?,
                            )?;
                        }
                    }
                    rows.extend(points);
                }
                if tools.is_some_and(|t| t.openjpeg) {
                    bar.set_message(format!("{name} {size} {pname} OpenJPEG"));
                    let dir = work.join(format!("{size}-{pname}"));
                    std::fs::create_dir_all(&dir)?;
                    for &target in &targets {
                        if let Some(mut o) =
                            anchors::openjpeg(&dir, &conv.image, &v.mesh, target, sampling)?
                        {
                            o.row.mesh = name.clone();
                            o.row.param = pname.clone();
                            o.row.bpv = o.row.bytes as f64 * 8.0 / v.vertices as f64;
                            if first && target == bps_bytes(1.0, size) {
                                timed.openjpeg_1bps = Some(o.file.clone());
                            }
                            rows.push(o.row);
                        }
                    }
                }
                if first && a.anchors {
                    timed_gimcodec(&work, &conv, &rows, &draco_rows, &name, size, &mut timed)?;
                }
                done_configs += 1;
                bar.set_position((done_configs * 100 / total_configs) as u64);
            }
        }
        if let Some(d) = draco_rows.iter().find(|d| d.row.param == "qp8") {
            bar.set_message(format!("{name} {SMALL_SIZE} at Draco qp8's PSNR"));
            let opts = ConvertOptions::default()
                .with_size(SMALL_SIZE)
                .with_param(params[0].1.method());
            let c = convert(&v, &opts, &mut |_, _| {})?;
            let conv = Converted {
                image: c.image,
                sideband: c.sideband,
            };
            let reached = gimcodec::evaluate::smallest_reaching(
                &v.mesh,
                &conv.input(),
                &gimcodec::EncodeOptions::at(gimcodec::Rate::Full),
                d.row.psnr,
                sampling,
            )?;
            if let Some(r) = reached {
                let path = work.join("timed-small-qp8.gim");
                std::fs::write(&path, &r.file)?;
                timed.gim129_at_qp8 = Some((r.file.len(), r.evaluation.mesh_psnr, path));
            }
            timed.draco_qp8 = Some(d.file.clone());
        }
        if a.anchors {
            bar.set_message(format!("{name} decode times"));
            timed.measure(&work, &mut timing)?;
        }
        rows.extend(draco_rows.into_iter().map(|d| d.row));
        times.push(timing);
        std::fs::remove_dir_all(&work).ok();
    }
    bar.finish_and_clear();
    write_atomic(&a.out.join("rd.csv"), report::csv(&rows).as_bytes())?;
    write_atomic(
        &a.out.join("conversions.csv"),
        report::conversions_csv(&stats).as_bytes(),
    )?;
    write_atomic(&a.out.join("rd.json"), report::json(&rows).as_bytes())?;
    for (figure, stem) in [
        (plot::Figure::Anchors, "rd"),
        (plot::Figure::Ablation, "rd-ablation"),
    ] {
        let svg = plot::plot_svg(&rows, &mesh_names, figure)?;
        write_atomic(&a.out.join(format!("{stem}.svg")), svg.as_bytes())?;
        let png = plot::plot_png(&rows, &mesh_names, figure)?;
        write_atomic(&a.out.join(format!("{stem}.png")), &png)?;
    }
    let report = report::report_md(&a, &rows, &stats, &mesh_names, &times);
    write_atomic(&a.out.join("report.md"), report.as_bytes())?;
    crate::output::stdout_line(format_args!("{}", report));
    eprintln!("wrote {} points to {}", rows.len(), a.out.display());
    Ok(())
}

/// The first configuration's files whose whole-process `gimcodec decode` is timed: at 1 bit per sample, and at the
/// bytes its dedicated curve needs to reach Draco qp8's PSNR (interpolated, then encoded).
fn timed_gimcodec(
    work: &std::path::Path,
    conv: &Converted,
    rows: &[Row],
    draco: &[anchors::Anchor],
    name: &str,
    size: usize,
    timed: &mut TimedFiles,
) -> Result<()> {
    let encode_at = |bytes: usize, label: &str| -> Result<Option<PathBuf>> {
        let file = match gimcodec::encode(
            &conv.input(),
            &gimcodec::EncodeOptions::at(gimcodec::Rate::Bytes(bytes)),
        ) {
            Ok(f) => f,
            Err(gimcodec::Error::BudgetTooSmall { .. }) => return Ok(None),
            Err(e) => return Err(e.into()),
        };
        let path = work.join(format!("timed-{label}.gim"));
        std::fs::write(&path, &file)?;
        Ok(Some(path))
    };
    timed.gim_1bps = encode_at(bps_bytes(1.0, size), "1bps")?;
    let curve = report::dedicated_curve(rows, name, size);
    if let Some(d) = draco.iter().find(|d| d.row.param == "qp8") {
        if let Some(b) = report::bytes_to_reach(&curve, d.row.psnr) {
            timed.gim_at_qp8 = encode_at(b.ceil() as usize, "qp8")?;
        }
    }
    Ok(())
}

/// The files of one mesh whose decodes the report times (see [`DecodeTimes`]).
#[derive(Default)]
struct TimedFiles {
    gim_1bps: Option<PathBuf>,
    openjpeg_1bps: Option<PathBuf>,
    gim_at_qp8: Option<PathBuf>,
    /// Bytes, mesh PSNR and path of the smallest 129² file at Draco qp8's PSNR.
    gim129_at_qp8: Option<(usize, f64, PathBuf)>,
    draco_qp8: Option<PathBuf>,
}

impl TimedFiles {
    /// Times the decodes in two groups, each run in turn: gimcodec and OpenJPEG at 1 bit per sample; gimcodec,
    /// gimcodec 129² and Draco at Draco qp8's PSNR. gimcodec and Draco write a mesh (.ply), OpenJPEG raw samples.
    fn measure(&self, work: &std::path::Path, timing: &mut DecodeTimes) -> Result<()> {
        let exe = std::env::current_exe().context("cannot find the gimcodec executable to time")?;
        let ply = work.join("timed.ply");
        let rawl = work.join("timed.rawl");
        let gim = |file: &PathBuf| {
            let mut c = std::process::Command::new(&exe);
            c.arg("decode").arg(file).arg("-o").arg(&ply);
            c
        };
        let opj = |file: &PathBuf| {
            let mut c = std::process::Command::new("opj_decompress");
            c.arg("-i").arg(file).arg("-o").arg(&rawl);
            c
        };
        let draco = |file: &PathBuf| {
            let mut c = std::process::Command::new("draco_decoder");
            c.arg("-i").arg(file).arg("-o").arg(&ply);
            c
        };
        let group = |cmds: Vec<Option<std::process::Command>>| -> Result<Vec<Option<f64>>> {
            let present: Vec<&std::process::Command> = cmds.iter().flatten().collect();
            let mut medians = anchors::time_in_turn(TIMING_RUNS, &present)?.into_iter();
            Ok(cmds
                .iter()
                .map(|c| c.as_ref().and_then(|_| medians.next()))
                .collect())
        };
        let t = group(vec![
            self.gim_1bps.as_ref().map(gim),
            self.openjpeg_1bps.as_ref().map(opj),
        ])?;
        (timing.gim_1bps, timing.openjpeg_1bps) = (t[0], t[1]);
        let t = group(vec![
            self.gim_at_qp8.as_ref().map(gim),
            self.gim129_at_qp8.as_ref().map(|(_, _, f)| gim(f)),
            self.draco_qp8.as_ref().map(draco),
        ])?;
        timing.gim_at_qp8 = t[0];
        timing.gim129_at_qp8 = self
            .gim129_at_qp8
            .as_ref()
            .zip(t[1])
            .map(|((bytes, db, _), s)| (*bytes, *db, s));
        timing.draco_qp8 = t[2];
        Ok(())
    }
}
