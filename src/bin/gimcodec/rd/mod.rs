//! `gimcodec rd`: rate-distortion sweeps that people can read — every (mesh, size, parametrization, coder, rate)
//! measured with the paper's metric, dedicated encodes and prefixes of one embedded stream side by side, written as
//! rd.csv, rd.json, rd.svg, rd.png, thumbnails and a report.md. `sweep` measures, `plot` draws, `report` writes.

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
    #[arg(long, value_enum, default_value = "stretch", value_delimiter = ',')]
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
        let targets: Vec<usize> = if a.bytes.is_empty() {
            bpv.iter()
                .map(|b| (b * v.vertices as f64 / 8.0).round() as usize)
                .collect()
        } else {
            a.bytes.clone()
        };
        for &size in &a.sizes {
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
                done_configs += 1;
                bar.set_position((done_configs * 100 / total_configs) as u64);
            }
        }
    }
    bar.finish_and_clear();
    write_atomic(&a.out.join("rd.csv"), report::csv(&rows).as_bytes())?;
    write_atomic(
        &a.out.join("conversions.csv"),
        report::conversions_csv(&stats).as_bytes(),
    )?;
    write_atomic(&a.out.join("rd.json"), report::json(&rows).as_bytes())?;
    let svg = plot::plot_svg(&rows, &mesh_names);
    write_atomic(&a.out.join("rd.svg"), svg.as_bytes())?;
    write_atomic(
        &a.out.join("rd.png"),
        &picture_png(&plot::plot_png(&rows, &mesh_names))?,
    )?;
    let report = report::report_md(&a, &rows, &stats, &mesh_names);
    write_atomic(&a.out.join("report.md"), report.as_bytes())?;
    crate::output::stdout_line(format_args!("{}", report));
    eprintln!("wrote {} points to {}", rows.len(), a.out.display());
    Ok(())
}
