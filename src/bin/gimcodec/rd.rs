//! `gimcodec rd`: rate-distortion sweeps that people can read — every (mesh, size, parametrization, coder, rate)
//! measured with the paper's metric, dedicated encodes and prefixes of one embedded stream side by side, written as
//! rd.csv, rd.json, rd.svg, rd.png, thumbnails and a report.md.

use crate::output::write_atomic;
use crate::{mesh_of, pictures};
use anyhow::{bail, Context, Result};
use clap::Args;
use gimcodec::coder::CoderOptions;
use gimcodec::convert::{convert, ConvertOptions, ParamMethod};
use gimcodec::image::{image_psnr, GeometryImage};
use gimcodec::render::{render, Shading};
use gimcodec::Mesh;
use gimcodec::Sideband;
use gimcodec::{decode, encode, DecodeOptions, EncodeInput, EncodeOptions, Rate};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Args)]
pub struct RdArgs {
    /// Meshes (.obj, .ply, .off, .stl).
    #[arg(required = true)]
    meshes: Vec<PathBuf>,
    #[arg(long)]
    out: PathBuf,
    /// Geometry image sizes.
    #[arg(long, default_value = "257", value_delimiter = ',')]
    sizes: Vec<usize>,
    /// Parametrizations: stretch, stretch-linf, floater.
    #[arg(long, default_value = "stretch", value_delimiter = ',')]
    params: Vec<String>,
    /// Coders: context, plain.
    #[arg(long, default_value = "context", value_delimiter = ',')]
    coder: Vec<String>,
    /// Rates as whole-file byte counts.
    #[arg(long, value_delimiter = ',', conflicts_with = "bpv")]
    bytes: Vec<usize>,
    /// Rates in bits per original vertex (default: 0.25 to 16, doubling).
    #[arg(long, value_delimiter = ',')]
    bpv: Vec<f64>,
    /// Surface samples each way for the PSNR metric.
    #[arg(long, default_value_t = 200_000)]
    samples: usize,
    /// Worker threads for the rate points (results do not depend on it).
    #[arg(long, default_value_t = 1)]
    jobs: usize,
}

/// One measured point.
#[derive(Clone, Debug)]
struct Row {
    mesh: String,
    size: usize,
    param: String,
    coder: String,
    /// "dedicated" (an encode at this rate), "prefix" (a cut of one long encode) or "lossless".
    mode: &'static str,
    target: usize,
    bytes: usize,
    bpv: f64,
    psnr: f64,
    image_psnr: f64,
    encode_s: f64,
    decode_s: f64,
}

struct Converted {
    image: GeometryImage,
    sideband: Sideband,
}

/// How well one conversion samples its mesh (issue 10's fold metric).
#[derive(Clone, Debug)]
struct ConversionStats {
    mesh: String,
    size: usize,
    param: String,
    cut_paths: usize,
    stretch_l2: f64,
    stretch_linf: f64,
    flipped: usize,
    folded_quads: usize,
}

impl ConversionStats {
    fn fold_percent(&self) -> f64 {
        100.0 * self.folded_quads as f64 / ((self.size - 1) * (self.size - 1)) as f64
    }
}

fn conversions_csv(stats: &[ConversionStats]) -> String {
    let mut o = String::from(
        "mesh,size,param,cut_paths,stretch_l2,stretch_linf,flipped_triangles,folded_quads,folded_percent\n",
    );
    for c in stats {
        let _ = writeln!(
            o,
            "{},{},{},{},{},{},{},{},{:.4}",
            c.mesh,
            c.size,
            c.param,
            c.cut_paths,
            fmt_num(c.stretch_l2),
            fmt_num(c.stretch_linf),
            c.flipped,
            c.folded_quads,
            c.fold_percent()
        );
    }
    o
}

fn config_name(size: usize, param: &str, coder: &str) -> String {
    format!("{size} {param} {coder}")
}

pub fn run(a: RdArgs) -> Result<()> {
    std::fs::create_dir_all(a.out.join("thumbs"))
        .with_context(|| format!("cannot create {}", a.out.display()))?;
    for s in &a.sizes {
        if !(65..=2049).contains(s) || !(s - 1).is_power_of_two() {
            bail!("--sizes: {s} is not 2^k + 1 between 65 and 2049");
        }
    }
    let params: Vec<(String, ParamMethod)> = a
        .params
        .iter()
        .map(|p| crate::param_method(p).map(|m| (p.clone(), m)))
        .collect::<Result<_>>()?;
    for c in &a.coder {
        if c != "context" && c != "plain" {
            bail!("--coder {c:?}: use context or plain");
        }
    }
    if a.samples == 0 || a.jobs == 0 {
        bail!("--samples and --jobs must be positive");
    }
    let bpv = if a.bpv.is_empty() && a.bytes.is_empty() {
        vec![0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0]
    } else {
        a.bpv.clone()
    };
    let mut rows: Vec<Row> = Vec::new();
    let mut stats: Vec<ConversionStats> = Vec::new();
    let mut mesh_names = Vec::new();
    let bar = crate::stage_bar();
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
        let thumb = |m: &Mesh| pictures::picture_png(&render(m, 160, 160, Shading::Gouraud));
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
                let opts = ConvertOptions {
                    size,
                    param: *method,
                    normal_map: 64,
                    ..Default::default()
                };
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
                        .samples
                        .iter()
                        .map(|v| v.map(|c| c >> 4))
                        .collect();
                    let pic = gimcodec::SampleGrid::new(conv.image.n(), 8, samples)?;
                    write_atomic(
                        &a.out.join(format!("thumbs/{name}-gim.png")),
                        &pictures::grid_png(&pic)?,
                    )?;
                    write_atomic(
                        &a.out.join(format!("thumbs/{name}-normals.png")),
                        &pictures::grid_png(&c.normal_map)?,
                    )?;
                }
                for coder in &a.coder {
                    let points = sweep(
                        &a, &v.mesh, v.vertices, &name, size, pname, coder, &conv, &targets,
                    )?;
                    if first && coder == &a.coder[0] {
                        for r in points.iter().filter(|r| r.mode != "prefix") {
                            let d = encode_decode(
                                &conv,
                                r.target,
                                r.mode == "lossless",
                                coder == "context",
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
    write_atomic(&a.out.join("rd.csv"), csv(&rows).as_bytes())?;
    write_atomic(
        &a.out.join("conversions.csv"),
        conversions_csv(&stats).as_bytes(),
    )?;
    write_atomic(&a.out.join("rd.json"), json(&rows).as_bytes())?;
    let svg = plot_svg(&rows, &mesh_names);
    write_atomic(&a.out.join("rd.svg"), svg.as_bytes())?;
    write_atomic(
        &a.out.join("rd.png"),
        &pictures::picture_png(&plot_png(&rows, &mesh_names))?,
    )?;
    let report = report_md(&a, &rows, &stats, &mesh_names);
    write_atomic(&a.out.join("report.md"), report.as_bytes())?;
    crate::output::stdout_line(format_args!("{}", report));
    eprintln!("wrote {} points to {}", rows.len(), a.out.display());
    Ok(())
}

fn encode_decode(conv: &Converted, bytes: usize, lossless: bool, contexts: bool) -> Result<Mesh> {
    let input = EncodeInput {
        sideband: Some(&conv.sideband),
        ..EncodeInput::new(&conv.image)
    };
    let rate = if lossless {
        Rate::Lossless
    } else {
        Rate::Bytes(bytes)
    };
    let file = encode(
        &input,
        &EncodeOptions {
            rate,
            coder: CoderOptions {
                contexts,
                ..Default::default()
            },
            ..Default::default()
        },
    )?;
    Ok(mesh_of(&decode(&file, &DecodeOptions::default())?, true))
}

/// Dedicated encodes at each target, prefixes of one long encode at the same sizes, and the lossless point.
#[allow(clippy::too_many_arguments)]
fn sweep(
    a: &RdArgs,
    original: &Mesh,
    vertices: usize,
    name: &str,
    size: usize,
    param: &str,
    coder: &str,
    conv: &Converted,
    targets: &[usize],
) -> Result<Vec<Row>> {
    let contexts = coder == "context";
    // Geometry only: the normal map would take part of every budget and blur the comparison.
    let input = EncodeInput {
        sideband: Some(&conv.sideband),
        ..EncodeInput::new(&conv.image)
    };
    let opts = |rate| EncodeOptions {
        rate,
        coder: CoderOptions {
            contexts,
            ..Default::default()
        },
        ..Default::default()
    };
    let max_target = targets.iter().copied().max().unwrap_or(0);
    let long = encode(&input, &opts(Rate::Bytes(max_target.max(1024))))?;
    let mut jobs: Vec<(&'static str, usize)> = targets
        .iter()
        .flat_map(|&t| [("dedicated", t), ("prefix", t)])
        .collect();
    jobs.push(("lossless", 0));
    let measure = |(mode, target): (&'static str, usize)| -> Result<Option<Row>> {
        let t0 = Instant::now();
        let file = match mode {
            "prefix" => long[..target.min(long.len())].to_vec(),
            "lossless" => encode(&input, &opts(Rate::Lossless))?,
            _ => match encode(&input, &opts(Rate::Bytes(target))) {
                Ok(f) => f,
                Err(gimcodec::Error::BudgetTooSmall { .. }) => return Ok(None), // below the fixed overhead
                Err(e) => return Err(e.into()),
            },
        };
        let encode_s = t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        let d = match decode(&file, &DecodeOptions::default()) {
            Ok(d) => d,
            Err(_) if mode == "prefix" => return Ok(None), // a cut inside the header
            Err(e) => return Err(e.into()),
        };
        let decode_s = t1.elapsed().as_secs_f64();
        let m = mesh_of(&d, true);
        let psnr = gimcodec::metric::surface_distance(original, &m, a.samples, 1).psnr();
        Ok(Some(Row {
            mesh: name.to_string(),
            size,
            param: param.to_string(),
            coder: coder.to_string(),
            mode,
            target,
            bytes: file.len(),
            bpv: file.len() as f64 * 8.0 / vertices as f64,
            psnr,
            image_psnr: image_psnr(&conv.image.grid, &d.image.grid),
            encode_s,
            decode_s,
        }))
    };
    let results: Vec<Result<Option<Row>>> = if a.jobs <= 1 {
        jobs.iter().map(|&j| measure(j)).collect()
    } else {
        let next = std::sync::atomic::AtomicUsize::new(0);
        let slots: Vec<std::sync::Mutex<Option<Result<Option<Row>>>>> =
            jobs.iter().map(|_| std::sync::Mutex::new(None)).collect();
        std::thread::scope(|s| {
            for _ in 0..a.jobs {
                s.spawn(|| loop {
                    let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    if k >= jobs.len() {
                        break;
                    }
                    let r = measure(jobs[k]);
                    *slots[k].lock().expect("result slot") = Some(r);
                });
            }
        });
        slots
            .into_iter()
            .map(|m| m.into_inner().expect("result slot").expect("every job ran"))
            .collect()
    };
    let mut rows = Vec::new();
    for r in results {
        if let Some(row) = r? {
            rows.push(row);
        }
    }
    // A prefix only means something next to a dedicated encode of the same size (below the fixed overhead there is
    // none).
    let dedicated: Vec<usize> = rows
        .iter()
        .filter(|r| r.mode == "dedicated")
        .map(|r| r.target)
        .collect();
    rows.retain(|r| r.mode != "prefix" || dedicated.contains(&r.target));
    Ok(rows)
}

fn fmt_num(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.4}")
    } else {
        "inf".into()
    }
}

fn csv(rows: &[Row]) -> String {
    let mut o = String::from("mesh,size,param,coder,mode,target_bytes,bytes,bits_per_vertex,mesh_psnr_db,image_psnr_db,encode_s,decode_s\n");
    for r in rows {
        let _ = writeln!(
            o,
            "{},{},{},{},{},{},{},{:.4},{},{},{:.5},{:.5}",
            r.mesh,
            r.size,
            r.param,
            r.coder,
            r.mode,
            r.target,
            r.bytes,
            r.bpv,
            fmt_num(r.psnr),
            fmt_num(r.image_psnr),
            r.encode_s,
            r.decode_s
        );
    }
    o
}

fn json(rows: &[Row]) -> String {
    let num = |v: f64| {
        if v.is_finite() {
            format!("{v:.4}")
        } else {
            "null".into()
        }
    };
    let mut o = String::from("{\n  \"schema_version\": 1,\n  \"metric\": \"PSNR = 20 log10(bbox diagonal / symmetric rms surface distance)\",\n  \"points\": [\n");
    for (k, r) in rows.iter().enumerate() {
        let _ = writeln!(
            o,
            "    {{\"mesh\": \"{}\", \"size\": {}, \"param\": \"{}\", \"coder\": \"{}\", \"mode\": \"{}\", \"target_bytes\": {}, \"bytes\": {}, \"bits_per_vertex\": {:.4}, \"mesh_psnr_db\": {}, \"image_psnr_db\": {}, \"encode_s\": {:.5}, \"decode_s\": {:.5}}}{}",
            r.mesh, r.size, r.param, r.coder, r.mode, r.target, r.bytes, r.bpv, num(r.psnr), num(r.image_psnr), r.encode_s, r.decode_s,
            if k + 1 < rows.len() { "," } else { "" }
        );
    }
    o.push_str("  ]\n}\n");
    o
}

/// Curves per mesh: (config name, dashed, points sorted by bytes).
/// A plotted curve: its label, whether it is dashed, and its (KB, dB) points.
type Curve = (String, bool, Vec<(f64, f64)>);

fn curves(rows: &[Row], mesh: &str) -> Vec<Curve> {
    let mut names: Vec<(String, &'static str)> = Vec::new();
    for r in rows
        .iter()
        .filter(|r| r.mesh == mesh && r.mode != "lossless")
    {
        let key = (config_name(r.size, &r.param, &r.coder), r.mode);
        if !names.contains(&key) {
            names.push(key);
        }
    }
    names
        .into_iter()
        .map(|(cfg, mode)| {
            let mut pts: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| {
                    r.mesh == mesh
                        && r.mode == mode
                        && config_name(r.size, &r.param, &r.coder) == cfg
                        && r.psnr.is_finite()
                })
                .map(|r| (r.bytes as f64 / 1000.0, r.psnr))
                .collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            let label = if mode == "prefix" {
                format!("{cfg} (prefix)")
            } else {
                cfg
            };
            (label, mode == "prefix", pts)
        })
        .collect()
}

const COLORS: [&str; 8] = [
    "#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf",
];
const RGB: [[u8; 3]; 8] = [
    [31, 119, 180],
    [214, 39, 40],
    [44, 160, 44],
    [255, 127, 14],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
    [23, 190, 207],
];
const PANEL: (f64, f64) = (420.0, 300.0);

/// Panel geometry shared by the SVG and PNG plots: x = log10(KB), y = dB.
struct Axes {
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
}

fn axes(rows: &[Row], mesh: &str) -> Axes {
    let pts: Vec<(f64, f64)> = curves(rows, mesh).into_iter().flat_map(|c| c.2).collect();
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for (x, y) in pts {
        x0 = x0.min(x.log10());
        x1 = x1.max(x.log10());
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if !x0.is_finite() {
        return Axes {
            x0: -1.0,
            x1: 2.0,
            y0: 30.0,
            y1: 90.0,
        };
    }
    Axes {
        x0: x0.floor(),
        x1: x1.ceil().max(x0.floor() + 1.0),
        y0: (y0 / 5.0).floor() * 5.0,
        y1: (y1 / 5.0).ceil() * 5.0,
    }
}

fn to_px(ax: &Axes, ox: f64, oy: f64, x: f64, y: f64) -> (f64, f64) {
    let (l, r, t, b) = (50.0, 10.0, 25.0, 35.0);
    let px = ox + l + (x.log10() - ax.x0) / (ax.x1 - ax.x0) * (PANEL.0 - l - r);
    let py = oy + t + (ax.y1 - y) / (ax.y1 - ax.y0).max(1e-9) * (PANEL.1 - t - b);
    (px, py)
}

fn plot_svg(rows: &[Row], meshes: &[String]) -> String {
    let cols = 2.min(meshes.len().max(1));
    let nrows = meshes.len().div_ceil(cols);
    let (w, h) = (PANEL.0 * cols as f64, PANEL.1 * nrows as f64);
    let mut o = format!("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"11\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n");
    for (k, mesh) in meshes.iter().enumerate() {
        let (ox, oy) = ((k % cols) as f64 * PANEL.0, (k / cols) as f64 * PANEL.1);
        let ax = axes(rows, mesh);
        let _ = writeln!(
            o,
            "<text x=\"{}\" y=\"{}\" font-size=\"13\" font-weight=\"bold\">{mesh}</text>",
            ox + 50.0,
            oy + 16.0
        );
        // Grid and ticks.
        let mut e = ax.x0;
        while e <= ax.x1 + 1e-9 {
            let (px, _) = to_px(&ax, ox, oy, 10f64.powf(e), ax.y0);
            let (_, top) = to_px(&ax, ox, oy, 1.0, ax.y1);
            let (_, bot) = to_px(&ax, ox, oy, 1.0, ax.y0);
            let _ = writeln!(o, "<line x1=\"{px:.1}\" y1=\"{top:.1}\" x2=\"{px:.1}\" y2=\"{bot:.1}\" stroke=\"#ddd\"/><text x=\"{px:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{}</text>", bot + 14.0, 10f64.powf(e));
            e += 1.0;
        }
        let mut y = ax.y0;
        while y <= ax.y1 + 1e-9 {
            let (left, py) = to_px(&ax, ox, oy, 10f64.powf(ax.x0), y);
            let (right, _) = to_px(&ax, ox, oy, 10f64.powf(ax.x1), y);
            let _ = writeln!(o, "<line x1=\"{left:.1}\" y1=\"{py:.1}\" x2=\"{right:.1}\" y2=\"{py:.1}\" stroke=\"#ddd\"/><text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\">{y}</text>", left - 4.0, py + 4.0);
            y += 5.0;
        }
        let _ = writeln!(
            o,
            "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">KB (log)</text>",
            ox + PANEL.0 / 2.0,
            oy + PANEL.1 - 4.0
        );
        let _ = writeln!(o, "<text x=\"{}\" y=\"{}\" transform=\"rotate(-90 {} {})\" text-anchor=\"middle\">PSNR dB</text>", ox + 12.0, oy + PANEL.1 / 2.0, ox + 12.0, oy + PANEL.1 / 2.0);
        for (ci, (label, dashed, pts)) in curves(rows, mesh).iter().enumerate() {
            let color = COLORS[ci % COLORS.len()];
            let path: Vec<String> = pts
                .iter()
                .map(|&(x, y)| {
                    let (px, py) = to_px(&ax, ox, oy, x, y);
                    format!("{px:.1},{py:.1}")
                })
                .collect();
            let _ = writeln!(
                o,
                "<polyline fill=\"none\" stroke=\"{color}\" stroke-width=\"1.6\"{} points=\"{}\"/>",
                if *dashed {
                    " stroke-dasharray=\"4 3\""
                } else {
                    ""
                },
                path.join(" ")
            );
            let _ = writeln!(
                o,
                "<text x=\"{}\" y=\"{}\" fill=\"{color}\">{label}</text>",
                ox + 60.0,
                oy + 38.0 + 13.0 * ci as f64
            );
        }
    }
    o.push_str("</svg>\n");
    o
}

/// The same plot as a PNG: curves, grid and axes (labels are in the SVG and the report).
fn plot_png(rows: &[Row], meshes: &[String]) -> gimcodec::render::Picture {
    let cols = 2.min(meshes.len().max(1));
    let nrows = meshes.len().div_ceil(cols);
    let (w, h) = (
        (PANEL.0 * cols as f64) as usize,
        (PANEL.1 * nrows as f64) as usize,
    );
    let mut pic = gimcodec::render::Picture {
        width: w,
        height: h,
        rgb: vec![255; w * h * 3],
    };
    let line = |pic: &mut gimcodec::render::Picture,
                (x0, y0): (f64, f64),
                (x1, y1): (f64, f64),
                c: [u8; 3],
                dashed: bool| {
        let steps = ((x1 - x0).abs().max((y1 - y0).abs()) * 2.0).ceil().max(1.0) as usize;
        for s in 0..=steps {
            if dashed && (s / 8) % 2 == 1 {
                continue;
            }
            let t = s as f64 / steps as f64;
            let (x, y) = (
                (x0 + t * (x1 - x0)).round() as i64,
                (y0 + t * (y1 - y0)).round() as i64,
            );
            for (dx, dy) in [(0, 0), (1, 0), (0, 1)] {
                let (px, py) = (x + dx, y + dy);
                if px >= 0 && py >= 0 && (px as usize) < pic.width && (py as usize) < pic.height {
                    let k = 3 * (py as usize * pic.width + px as usize);
                    pic.rgb[k..k + 3].copy_from_slice(&c);
                }
            }
        }
    };
    for (k, mesh) in meshes.iter().enumerate() {
        let (ox, oy) = ((k % cols) as f64 * PANEL.0, (k / cols) as f64 * PANEL.1);
        let ax = axes(rows, mesh);
        let grey = [215, 215, 215];
        let mut e = ax.x0;
        while e <= ax.x1 + 1e-9 {
            let a = to_px(&ax, ox, oy, 10f64.powf(e), ax.y0);
            let b = to_px(&ax, ox, oy, 10f64.powf(e), ax.y1);
            line(&mut pic, a, b, grey, false);
            e += 1.0;
        }
        let mut y = ax.y0;
        while y <= ax.y1 + 1e-9 {
            let a = to_px(&ax, ox, oy, 10f64.powf(ax.x0), y);
            let b = to_px(&ax, ox, oy, 10f64.powf(ax.x1), y);
            line(&mut pic, a, b, grey, false);
            y += 5.0;
        }
        for (ci, (_, dashed, pts)) in curves(rows, mesh).iter().enumerate() {
            for w2 in pts.windows(2) {
                let a = to_px(&ax, ox, oy, w2[0].0, w2[0].1);
                let b = to_px(&ax, ox, oy, w2[1].0, w2[1].1);
                line(&mut pic, a, b, RGB[ci % RGB.len()], *dashed);
            }
        }
    }
    pic
}

/// Bytes at which a curve reaches `db`, interpolated in log(bytes) between measured points; `≤ N` when even the
/// first measured point is above it, `—` when no point reaches it.
fn bytes_at(pts: &[(f64, f64)], db: f64) -> String {
    if let Some(w) = pts.windows(2).find(|w| w[0].1 < db && w[1].1 >= db) {
        let t = (db - w[0].1) / (w[1].1 - w[0].1);
        return format!(
            "{:.0}",
            1000.0 * 10f64.powf(w[0].0.log10() + t * (w[1].0.log10() - w[0].0.log10()))
        );
    }
    match pts.first() {
        Some(p) if p.1 >= db => format!("≤ {:.0}", p.0 * 1000.0),
        _ => "—".into(),
    }
}

fn report_md(a: &RdArgs, rows: &[Row], stats: &[ConversionStats], meshes: &[String]) -> String {
    let mut o = String::from("# Rate-distortion report\n\n");
    let cmd: Vec<String> = std::env::args().collect();
    let _ = writeln!(o, "Generated by `{}` (gimcodec {}). Every number below was measured by that run; nothing is typed by hand.\n", cmd.join(" "), env!("CARGO_PKG_VERSION"));
    let _ = writeln!(o, "PSNR = 20·log10(bbox diagonal / d), d = symmetric rms surface distance ({} area-uniform samples each way). File bytes include headers and sideband; geometry only (no normal map). *prefix* = the first N bytes of one long embedded encode.\n", a.samples);
    o.push_str("![rate-distortion](rd.svg)\n\n");
    o.push_str("Conversions (`conversions.csv`): stretch of the parametrization (normalized; L∞ is the worst triangle), triangles flipped in the parameter domain, and folded quads of the lossless image, unfused (cells where both diagonal splits face opposite ways).\n\n| mesh | size | param | cut-paths | L2 stretch | L∞ stretch | flipped | folded quads |\n|---|---:|---|---:|---:|---:|---:|---:|\n");
    for c in stats {
        let _ = writeln!(
            o,
            "| {} | {} | {} | {} | {:.3} | {:.1} | {} | {} ({:.2} %) |",
            c.mesh,
            c.size,
            c.param,
            c.cut_paths,
            c.stretch_l2,
            c.stretch_linf,
            c.flipped,
            c.folded_quads,
            c.fold_percent()
        );
    }
    o.push('\n');
    for mesh in meshes {
        let _ = writeln!(o, "## {mesh}\n");
        let _ = writeln!(o, "| original | geometry image | normal map |\n|---|---|---|\n| ![](thumbs/{mesh}-original.png) | ![](thumbs/{mesh}-gim.png) | ![](thumbs/{mesh}-normals.png) |\n");
        let configs: Vec<String> = {
            let mut c: Vec<String> = Vec::new();
            for r in rows.iter().filter(|r| &r.mesh == mesh) {
                let n = config_name(r.size, &r.param, &r.coder);
                if !c.contains(&n) {
                    c.push(n);
                }
            }
            c
        };
        let mut targets: Vec<usize> = rows
            .iter()
            .filter(|r| &r.mesh == mesh && r.mode == "dedicated")
            .map(|r| r.target)
            .collect();
        targets.sort_unstable();
        targets.dedup();
        let _ = writeln!(o, "| bytes | bits/vertex | {} |", configs.join(" | "));
        let _ = writeln!(
            o,
            "|---:|---:|{}|",
            configs.iter().map(|_| "---:").collect::<Vec<_>>().join("|")
        );
        let find = |cfg: &str, mode: &str, t: usize| {
            rows.iter().find(|r| {
                &r.mesh == mesh
                    && r.mode == mode
                    && config_name(r.size, &r.param, &r.coder) == cfg
                    && (mode == "lossless" || r.target == t)
            })
        };
        for &t in &targets {
            let bpv = find(&configs[0], "dedicated", t).map_or(f64::NAN, |r| r.bpv);
            let cells: Vec<String> = configs
                .iter()
                .map(|c| {
                    find(c, "dedicated", t).map_or("—".into(), |r| format!("{:.2} dB", r.psnr))
                })
                .collect();
            let _ = writeln!(o, "| {t} | {bpv:.2} | {} |", cells.join(" | "));
        }
        let cells: Vec<String> = configs
            .iter()
            .map(|c| {
                find(c, "lossless", 0).map_or("—".into(), |r| {
                    format!("{:.2} dB ({} B)", r.psnr, r.bytes)
                })
            })
            .collect();
        let _ = writeln!(o, "| lossless | | {} |\n", cells.join(" | "));
        // Bytes to reach quality levels, per configuration.
        let _ = writeln!(o, "| bytes to reach | {} |", configs.join(" | "));
        let _ = writeln!(
            o,
            "|---|{}|",
            configs.iter().map(|_| "---:").collect::<Vec<_>>().join("|")
        );
        for db in [60.0, 65.0, 70.0, 75.0] {
            let cells: Vec<String> = configs
                .iter()
                .map(|c| {
                    let pts = curves(rows, mesh)
                        .into_iter()
                        .find(|x| &x.0 == c)
                        .map(|x| x.2)
                        .unwrap_or_default();
                    bytes_at(&pts, db)
                })
                .collect();
            let _ = writeln!(o, "| {db} dB | {} |", cells.join(" | "));
        }
        // The embedded stream: prefix minus dedicated PSNR at equal bytes, its range per configuration.
        let gaps: Vec<String> = configs
            .iter()
            .map(|c| {
                let d: Vec<f64> = targets
                    .iter()
                    .filter_map(|&t| {
                        Some(find(c, "prefix", t)?.psnr - find(c, "dedicated", t)?.psnr)
                    })
                    .filter(|g| g.is_finite())
                    .collect();
                let (lo, hi) = d
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                        (a.min(x), b.max(x))
                    });
                format!("{c}: {lo:+.2} to {hi:+.2} dB")
            })
            .collect();
        let _ = writeln!(
            o,
            "\nPrefix of one long encode minus a dedicated encode of the same size (positive: the prefix is better; it has no END byte, so 1 more byte of data): {}.\n",
            gaps.join("; ")
        );
        // Penalties at equal bytes: what the Floater map and the plain (Davis-style) models cost against stretch with
        // contexts, per size: mean and worst over the rates both have.
        let mut penalties = Vec::new();
        let sizes: Vec<usize> = {
            let mut v: Vec<usize> = rows
                .iter()
                .filter(|r| &r.mesh == mesh)
                .map(|r| r.size)
                .collect();
            v.sort_unstable();
            v.dedup();
            v
        };
        for size in sizes {
            let base = config_name(size, "stretch", "context");
            for (what, other) in [
                ("Floater", config_name(size, "floater", "context")),
                ("contexts off", config_name(size, "stretch", "plain")),
            ] {
                let d: Vec<f64> = targets
                    .iter()
                    .filter_map(|&t| {
                        Some(find(&base, "dedicated", t)?.psnr - find(&other, "dedicated", t)?.psnr)
                    })
                    .filter(|x| x.is_finite())
                    .collect();
                if !d.is_empty() {
                    let mean = d.iter().sum::<f64>() / d.len() as f64;
                    let worst = d.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                    penalties.push(format!(
                        "{size}² {what}: {mean:.2} dB on average, {worst:.2} dB at most"
                    ));
                }
            }
        }
        if !penalties.is_empty() {
            let _ = writeln!(
                o,
                "Penalty at equal bytes against stretch with contexts: {}.\n",
                penalties.join("; ")
            );
        }
        let thumbs: Vec<String> = targets
            .iter()
            .map(|t| format!("![{t} B](thumbs/{mesh}-{t}B.png)"))
            .chain([format!("![lossless](thumbs/{mesh}-lossless.png)")])
            .collect();
        let _ = writeln!(
            o,
            "Reconstructions ({}, {} → lossless):\n\n{}\n",
            configs[0],
            targets
                .iter()
                .map(|t| format!("{t} B"))
                .collect::<Vec<_>>()
                .join(", "),
            thumbs.join(" ")
        );
    }
    o
}
