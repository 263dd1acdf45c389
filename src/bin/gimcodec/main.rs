//! `gimcodec`: encode, decode and inspect `.gim` geometry images, and run the built-in demo.

/// `println!` that ends the program quietly when stdout is closed (`gimcodec info x.gim | head`) instead of
/// panicking.
macro_rules! outln {
    ($($t:tt)*) => { $crate::output::stdout_line(format_args!($($t)*)) };
}

mod demo;
mod info;
mod output;
mod pictures;
mod rd;

use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand};
use gimcodec::analytic::Shape;
use gimcodec::coder::CoderOptions;
use gimcodec::export::Gltf;
use gimcodec::image::GeometryImage;
use gimcodec::Limits;
use gimcodec::{decode, encode, DecodeOptions, Decoded, EncodeInput, EncodeOptions, Encoder, Rate};
use gimcodec::{export, Mesh, SampleGrid, Sideband};
use output::{extension, read_input, refuse_overwriting_input, write_atomic};
use std::path::{Path, PathBuf};

#[derive(Parser)]
#[command(
    name = "gimcodec",
    version,
    about = "Geometry images: embedded wavelet coding with a topological sideband"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Encode a geometry image (.gim or .exr) to a .gim file at a chosen size.
    Encode(EncodeArgs),
    /// Decode a .gim file to a mesh (.obj, .ply), a glTF 2.0 asset with the normal map as its texture (.glb,
    /// .gltf), a float image (.exr) or a picture (.png).
    Decode(DecodeArgs),
    /// Show a .gim file's header, chunks, sideband and sizes.
    Info {
        input: PathBuf,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Encode the built-in analytic surfaces at several sizes and rates, decode them and print a table.
    Demo {
        /// Folder for the .gim files, decoded meshes and pictures.
        #[arg(long, default_value = "demo-out")]
        out: PathBuf,
    },
    /// Convert a triangle mesh (.obj, .ply, .off, .stl) to a lossless geometry image (.gim with normal map, .exr or
    /// .png).
    Convert(ConvertArgs),
    /// The paper's error metric between an original mesh and a reconstruction (mesh or .gim): PSNR from the
    /// symmetric rms surface distance over the original's bounding-box diagonal.
    Psnr {
        original: PathBuf,
        reconstruction: PathBuf,
        /// Area-uniform sample points on each surface.
        #[arg(long, default_value_t = 1_000_000)]
        samples: usize,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        #[arg(long)]
        json: bool,
    },
    /// Render a mesh or a decoded .gim to a PNG thumbnail (software z-buffer, fixed three-quarter view).
    Render {
        input: PathBuf,
        #[arg(short, long)]
        output: PathBuf,
        /// Picture size, WIDTHxHEIGHT.
        #[arg(long, default_value = "512x512")]
        size: String,
        /// Flat shading (default: Gouraud).
        #[arg(long)]
        flat: bool,
    },
    /// Rate-distortion sweep over meshes: bytes, bits per vertex and mesh PSNR per configuration and rate, as CSV,
    /// JSON, SVG and PNG plots, thumbnails and a report.md.
    Rd(rd::RdArgs),
    /// Read a triangle mesh (.obj, .ply, .off, .stl), clean it and check that a geometry image can represent it:
    /// one connected, orientable 2-manifold. Prints faces, genus, boundary loops and what cleaning did.
    Check {
        mesh: PathBuf,
        /// Keep the largest connected component instead of failing on several.
        #[arg(long)]
        largest_component: bool,
        /// Also convert at N×N (e.g. 257) and report the parametrization's stretch, flipped parameter triangles
        /// and folded quads; nothing is written.
        #[arg(long, value_name = "N")]
        convert: Option<usize>,
    },
    /// Write a built-in analytic surface (torus, sphere, tube) as a lossless .gim, an .exr or a .png.
    Generate {
        /// torus, sphere or tube.
        surface: String,
        /// Grid size n (odd, e.g. 257).
        #[arg(long, default_value_t = 257)]
        size: usize,
        #[arg(short, long)]
        output: PathBuf,
        /// Also store an m×m 8-bit normal map (in .gim output).
        #[arg(long)]
        normal_map: Option<usize>,
    },
}

#[derive(Args)]
#[group(id = "rate", multiple = false)]
struct RateArgs {
    /// Whole-file size in bytes (headers and sideband included).
    #[arg(long, group = "rate")]
    bytes: Option<usize>,
    /// Bits per grid sample (n² samples).
    #[arg(long, group = "rate")]
    bpp: Option<f64>,
    /// Reversible 5/3 coding: the decoded 12-bit image equals the input.
    #[arg(long, group = "rate")]
    lossless: bool,
    /// Bits per vertex of the original mesh (mesh input only).
    #[arg(long, group = "rate")]
    bpv: Option<f64>,
    /// The smallest file whose mesh PSNR (the paper's metric against the input mesh) is at least this (mesh input).
    #[arg(long, group = "rate")]
    psnr: Option<f64>,
}

#[derive(Args, Clone)]
struct MeshArgs {
    /// Geometry image size n (2^k + 1, 65 to 2049), or `auto` (mesh input): with --psnr the size that reaches the
    /// target in the fewest bytes (129, 257, 513 or 1025), with --bytes or --bpv the one with the best mesh PSNR at
    /// that budget (129, 257 or 513).
    #[arg(long, default_value = "257")]
    size: String,
    /// Interior parametrization: stretch (geometric-stretch minimizing), stretch-linf (also tries a map that bounds the worst-direction stretch and keeps it where it removes folded quads) or floater (the paper's baseline).
    #[arg(long, default_value = "stretch")]
    param: String,
    /// Keep the largest connected component instead of failing on several.
    #[arg(long)]
    largest_component: bool,
    /// Normal-map resolution.
    #[arg(long, default_value_t = 512)]
    normal_map_size: usize,
}

#[derive(Args)]
struct ConvertArgs {
    mesh: PathBuf,
    #[arg(short, long)]
    output: PathBuf,
    #[command(flatten)]
    mesh_opts: MeshArgs,
}

#[derive(Args)]
struct EncodeArgs {
    /// A geometry image (.gim, .exr) or a mesh (.obj, .ply, .off, .stl), which is converted first.
    input: PathBuf,
    #[arg(short, long)]
    output: PathBuf,
    #[command(flatten)]
    rate: RateArgs,
    /// Wavelet levels (default: the fewest that leave a low band of at most 5×5).
    #[arg(long)]
    levels: Option<usize>,
    /// Davis-style zeroth-order models per band and plane instead of neighbour/parent/channel contexts.
    #[arg(long)]
    no_contexts: bool,
    /// Reconstruction point inside a quantizer bin, 0…1 (0.5 = midpoint).
    #[arg(long, default_value_t = 0.625)]
    recon_offset: f64,
    /// Code detail coefficients as x, y, z instead of in local frames (normal and two tangents).
    #[arg(long)]
    no_frames: bool,
    /// Weight of the tangential components in local frames, a multiple of 1/16 in (0, 1]: lower spends fewer bits
    /// on moving samples along the surface.
    #[arg(long, default_value_t = 0.5)]
    tangent_weight: f64,
    /// Share of a byte budget given to the normal map, if the input has one.
    #[arg(long, default_value_t = 0.25)]
    normal_share: f64,
    /// Keep the metadata (source name, face counts, generator) in a file coded to a budget; without it a budgeted
    /// file spends its bytes on geometry only. Lossless and full-stream files always keep it.
    #[arg(long)]
    meta: bool,
    #[command(flatten)]
    mesh_opts: MeshArgs,
}

impl EncodeArgs {
    /// The coder options the flags ask for, or what is wrong with them.
    fn coder(&self) -> Result<CoderOptions> {
        if !(0.0..1.0).contains(&self.recon_offset) {
            bail!("--recon-offset {} must be in [0, 1)", self.recon_offset);
        }
        let k = self.tangent_weight * 16.0 - 1.0;
        if !(0.0..=15.0).contains(&k) || k.fract() != 0.0 {
            bail!(
                "--tangent-weight {} must be a multiple of 1/16 from 0.0625 to 1",
                self.tangent_weight
            );
        }
        Ok(CoderOptions {
            levels: self.levels,
            contexts: !self.no_contexts,
            recon_offset: (self.recon_offset * 256.0).round() as u8,
            frame_levels: if self.no_frames {
                0
            } else {
                CoderOptions::default().frame_levels
            },
            tangent_weight: k as u8,
            ..CoderOptions::default()
        })
    }
}

#[derive(Args)]
struct DecodeArgs {
    input: PathBuf,
    #[arg(short, long)]
    output: PathBuf,
    /// Leave the cut unfused (the border samples as decoded; the mesh has cracks).
    #[arg(long)]
    no_fuse: bool,
    /// Decode only the first N bytes of the file, as a progressive decoder would.
    #[arg(long)]
    max_bytes: Option<usize>,
    /// Refuse cut files instead of decoding what is there.
    #[arg(long)]
    strict: bool,
    /// Also write the normal map (if the file has one) as a PNG.
    #[arg(long)]
    normal_map: Option<PathBuf>,
    /// Mip level to write: 0 is the full n×n grid, level k the ((n−1)/2^k+1)² subsampled one (`info` lists them).
    #[arg(long, default_value_t = 0)]
    level: usize,
    /// Also check the decoded mesh's topology (edges, boundary loops, Euler characteristic, genus) and print it.
    #[arg(long)]
    topology: bool,
    /// Refuse files whose decode would need more than this many MiB (geometry, normal map, mesh and export
    /// together, counted from the header before anything is allocated). A 1025² file needs about 200.
    #[arg(long, default_value_t = Limits::default().max_alloc >> 20)]
    max_memory: u64,
    /// Refuse geometry images or normal maps larger than N×N.
    #[arg(long, default_value_t = Limits::default().max_n)]
    max_n: usize,
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Encode(a) => cmd_encode(a),
        Command::Decode(a) => cmd_decode(a),
        Command::Info { input, json } => info::run(&input, json),
        Command::Demo { out } => demo::run(&out),
        Command::Generate {
            surface,
            size,
            output,
            normal_map,
        } => cmd_generate(&surface, size, &output, normal_map),
        Command::Check {
            mesh,
            largest_component,
            convert,
        } => cmd_check(&mesh, largest_component, convert),
        Command::Convert(a) => cmd_convert(a),
        Command::Render {
            input,
            output,
            size,
            flat,
        } => cmd_render(&input, &output, &size, flat),
        Command::Rd(a) => rd::run(a),
        Command::Psnr {
            original,
            reconstruction,
            samples,
            seed,
            json,
        } => cmd_psnr(&original, &reconstruction, samples, seed, json),
    };
    if let Err(e) = result {
        let chain: Vec<String> = e.chain().map(|c| c.to_string()).collect();
        eprintln!("gimcodec: error: {}", chain.join(": "));
        std::process::exit(1);
    }
}

/// A geometry image and what travels with it, read from .gim or .exr.
struct Source {
    image: GeometryImage,
    sideband: Option<Sideband>,
    normal_map: Option<SampleGrid>,
    metadata: Vec<(String, String)>,
}

/// Whether a path names a mesh file rather than a geometry image.
fn is_mesh(path: &Path) -> bool {
    gimcodec::mesh::MeshFormat::from_path(path).is_some()
}

impl Source {
    /// Encodes with the generator recorded in the metadata, or with no metadata at all when `meta` is false.
    fn encode_with(&self, opts: &EncodeOptions, meta: bool) -> Result<Vec<u8>> {
        let mut metadata = Vec::new();
        if meta {
            metadata = self.metadata.clone();
            set_meta(
                &mut metadata,
                "generator",
                &format!("gimcodec {}", env!("CARGO_PKG_VERSION")),
            );
        }
        let input = EncodeInput {
            image: &self.image,
            sideband: self.sideband.as_ref(),
            normal_map: self.normal_map.as_ref(),
            metadata: &metadata,
        };
        Ok(Encoder::new(*opts)?.encode(&input)?)
    }

    /// Encodes with full metadata.
    fn encode(&self, opts: &EncodeOptions) -> Result<Vec<u8>> {
        self.encode_with(opts, true)
    }
}

/// Whether a file coded at `rate` carries metadata: always when it is lossless or the full stream, and at a byte
/// budget only when asked (`--meta`), since at a few hundred bytes metadata would be half the file.
fn keeps_metadata(rate: Rate, meta_flag: bool) -> bool {
    meta_flag || matches!(rate, Rate::Lossless | Rate::Full)
}

/// Reads what `encode` codes; a .gim's normal map is decoded only when `normal_map` says it will be coded.
fn read_source(
    path: &Path,
    mesh_opts: &MeshArgs,
    normal_map: bool,
) -> Result<(Source, Option<usize>)> {
    if is_mesh(path) {
        let (src, vertices) = convert_mesh(path, mesh_opts)?;
        return Ok((src, Some(vertices)));
    }
    let ext = extension(path, &["gim", "exr", "obj", "ply", "off", "stl"])?;
    let bytes = read_input(path)?;
    if ext == "exr" {
        let (image, sideband) =
            pictures::read_exr(&bytes).with_context(|| format!("reading {}", path.display()))?;
        let src = Source {
            image,
            sideband,
            normal_map: None,
            metadata: Vec::new(),
        };
        return Ok((src, None));
    }
    let d = decode(
        &bytes,
        &DecodeOptions {
            normal_map,
            ..Default::default()
        },
    )
    .with_context(|| format!("decoding {}", path.display()))?;
    if d.truncated {
        eprintln!(
            "gimcodec: warning: {} is cut short; re-encoding what it holds",
            path.display()
        );
    }
    let vertices = d.meta("source.vertices").and_then(|v| v.parse().ok());
    let src = Source {
        image: d.image,
        sideband: d.sideband,
        normal_map: d.normal_map,
        metadata: d.metadata,
    };
    Ok((src, vertices))
}

fn cmd_encode(a: EncodeArgs) -> Result<()> {
    extension(&a.output, &["gim"])?;
    refuse_overwriting_input(&a.output, &[&a.input])?;
    a.coder()?;
    if let Some(db) = a.rate.psnr {
        return encode_to_psnr(&a, db);
    }
    if a.mesh_opts.size == "auto" {
        return encode_best_size(&a);
    }
    // A budget with no share for the normal map leaves it out, so it need not be decoded.
    let budgeted = a.rate.bytes.is_some() || a.rate.bpp.is_some() || a.rate.bpv.is_some();
    let (src, vertices) =
        read_source(&a.input, &a.mesh_opts, !(budgeted && a.normal_share == 0.0))?;
    let rate = match (a.rate.bytes, a.rate.bpp, a.rate.lossless, a.rate.bpv) {
        (Some(b), ..) => Rate::Bytes(b),
        (_, Some(r), ..) => Rate::Bpp(r),
        (_, _, true, _) => Rate::Lossless,
        (.., Some(bpv)) => {
            let Some(v) = vertices else {
                bail!("--bpv needs the original mesh's vertex count: give a mesh, or a .gim whose metadata has source.vertices");
            };
            if !(bpv.is_finite() && bpv > 0.0) {
                bail!("--bpv {bpv} must be positive");
            }
            Rate::Bytes((bpv * v as f64 / 8.0).floor() as usize)
        }
        _ => Rate::Full,
    };
    let coder = a.coder()?;
    let start = std::time::Instant::now();
    let bytes = src.encode_with(
        &EncodeOptions {
            rate,
            coder,
            normal_share: a.normal_share,
        },
        keeps_metadata(rate, a.meta),
    )?;
    let secs = start.elapsed().as_secs_f64();
    write_atomic(&a.output, &bytes)?;
    let n = src.image.n();
    let check = decode(
        &bytes,
        &DecodeOptions {
            normal_map: false,
            ..Default::default()
        },
    )?;
    let psnr = gimcodec::image::image_psnr(&src.image.grid, &check.image.grid);
    eprintln!(
        "{}: {} bytes, {:.4} bits/sample, {n}×{n}, image PSNR {}, {:.3} s",
        a.output.display(),
        bytes.len(),
        bytes.len() as f64 * 8.0 / (n * n) as f64,
        fmt_db(psnr),
        secs
    );
    Ok(())
}

pub fn fmt_db(v: f64) -> String {
    if v.is_infinite() {
        "∞ (exact)".into()
    } else {
        format!("{v:.2} dB")
    }
}

fn set_meta(meta: &mut Vec<(String, String)>, key: &str, value: &str) {
    meta.retain(|(k, _)| k != key);
    meta.push((key.to_string(), value.to_string()));
}

/// The full-resolution mesh of a decoded file, fused unless asked not to.
pub fn mesh_of(d: &Decoded, fuse_cut: bool) -> Mesh {
    d.surface(fuse_cut)
        .level(0)
        .expect("level 0 always exists")
        .mesh()
}

/// Writes a mesh as .obj or .ply (by `ext`) to `path`, streamed and atomic.
pub fn write_mesh(path: &std::path::Path, mesh: &Mesh, ext: &str) -> Result<()> {
    output::write_atomic_with(path, |w| match ext {
        "obj" => export::write_obj(mesh, w),
        _ => export::write_ply(mesh, w),
    })
}

pub fn mesh_bytes(mesh: &Mesh, ext: &str) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    match ext {
        "obj" => export::write_obj(mesh, &mut out)?,
        _ => export::write_ply(mesh, &mut out)?,
    }
    Ok(out)
}

fn cmd_decode(a: DecodeArgs) -> Result<()> {
    let ext = extension(&a.output, &["obj", "ply", "glb", "gltf", "exr", "png"])?;
    refuse_overwriting_input(&a.output, &[&a.input])?;
    if let Some(p) = &a.normal_map {
        extension(p, &["png"])?;
        refuse_overwriting_input(p, &[&a.input])?;
    }
    let mut bytes = read_input(&a.input)?;
    if let Some(m) = a.max_bytes {
        bytes.truncate(m);
    }
    // Only glTF output and --normal-map use the normal map; a mesh or picture need not pay for decoding it.
    let wants_normal_map = matches!(ext.as_str(), "glb" | "gltf") || a.normal_map.is_some();
    let d = decode(
        &bytes,
        &DecodeOptions {
            strict: a.strict,
            normal_map: wants_normal_map,
            limits: Limits {
                max_n: a.max_n,
                max_alloc: a.max_memory.saturating_mul(1 << 20),
            },
        },
    )
    .with_context(|| format!("decoding {}", a.input.display()))?;
    for w in &d.warnings {
        eprintln!("gimcodec: warning: {w}");
    }
    if d.sideband.is_none() && !a.no_fuse {
        eprintln!("gimcodec: note: the file has no sideband, so the cut cannot be fused");
    }
    let level = d.surface(!a.no_fuse).into_level(a.level)?;
    if a.level > 0 {
        eprintln!("level {}: {}×{} samples", a.level, level.n(), level.n());
    }
    let out = match ext.as_str() {
        "glb" | "gltf" => Some({
            let asset = Gltf::new(&level, d.normal_map.as_ref())?;
            eprintln!(
                "glTF: {} vertices, {} triangles{}",
                level.vertex_count(),
                level.index_count() / 3,
                match &d.normal_map {
                    Some(m) => format!(", {0}×{0} tangent-space normal texture", m.n),
                    None => ", no normal map in the file so no texture".into(),
                }
            );
            if ext == "glb" {
                asset.to_glb()
            } else {
                asset.to_gltf_json().into_bytes()
            }
        }),
        "obj" | "ply" => {
            let mesh = level.into_mesh();
            if a.topology {
                let t = mesh.topology();
                eprintln!(
                    "mesh: {} vertices, {} triangles, {} boundary edges, {} boundary loops, Euler characteristic {}{}",
                    t.vertices,
                    t.faces,
                    t.boundary_edges,
                    t.boundary_loops,
                    t.euler,
                    t.genus().map(|g| format!(", genus {g}")).unwrap_or_default()
                );
            } else {
                eprintln!(
                    "mesh: {} vertices, {} triangles",
                    mesh.positions.len(),
                    mesh.triangles.len()
                );
            }
            write_mesh(&a.output, &mesh, &ext)?;
            None
        }
        "exr" => Some(pictures::write_exr(
            level.n(),
            level.positions(),
            &d.image.frame,
            level.sideband(),
        )?),
        _ => Some(pictures::grid_png(&level.image().grid)?),
    };
    if let Some(out) = out {
        write_atomic(&a.output, &out)?;
    }
    if let Some(p) = &a.normal_map {
        match &d.normal_map {
            Some(nm) => write_atomic(p, &pictures::grid_png(nm)?)?,
            None => eprintln!(
                "gimcodec: note: the file has no normal map; {} not written",
                p.display()
            ),
        }
    }
    eprintln!(
        "{}: decoded {} of {} bytes{}, {} decisions{}",
        a.output.display(),
        bytes.len(),
        std::fs::metadata(&a.input).map(|m| m.len()).unwrap_or(0),
        if d.truncated {
            " (cut file: progressive decode)"
        } else {
            ""
        },
        d.stats.decisions,
        if d.stats.complete {
            ", every bit plane"
        } else {
            ""
        }
    );
    Ok(())
}

fn cmd_generate(surface: &str, n: usize, output: &Path, normal_map: Option<usize>) -> Result<()> {
    let s = Shape::from_name(surface)
        .with_context(|| format!("unknown surface {surface:?}; use torus, sphere or tube"))?;
    let ext = extension(output, &["gim", "exr", "png"])?;
    let (image, sideband) = s.geometry_image(n)?;
    let bytes = match ext.as_str() {
        "exr" => pictures::write_exr(n, &image.positions(), &image.frame, Some(&sideband))?,
        "png" => pictures::grid_png(&image.grid)?,
        _ => {
            let nm = normal_map.map(|m| s.normal_map(m, 8)).transpose()?;
            let meta = demo::surface_metadata(s);
            let input = EncodeInput {
                image: &image,
                sideband: Some(&sideband),
                normal_map: nm.as_ref(),
                metadata: &meta,
            };
            encode(
                &input,
                &EncodeOptions {
                    rate: Rate::Lossless,
                    ..Default::default()
                },
            )?
        }
    };
    write_atomic(output, &bytes)?;
    eprintln!(
        "{}: {} {n}×{n}, sideband {}, {} bytes",
        output.display(),
        s.name(),
        sideband.label_string(),
        bytes.len()
    );
    Ok(())
}

fn cmd_check(path: &Path, largest_component: bool, convert_size: Option<usize>) -> Result<()> {
    if let Some(n) = convert_size {
        check_size("--convert", n)?;
    }
    let start = std::time::Instant::now();
    let raw = gimcodec::mesh::load(path).with_context(|| format!("reading {}", path.display()))?;
    let (mesh, r) = gimcodec::mesh::clean(&raw);
    let v = gimcodec::mesh::validate(&mesh, largest_component)
        .with_context(|| format!("checking {}", path.display()))?;
    outln!(
        "{}: {} faces, {} vertices, {} edges, genus {}, {} boundary loops, Euler characteristic {}",
        path.display(),
        v.faces,
        v.vertices,
        v.edges,
        v.genus,
        v.boundary_loops,
        v.euler
    );
    outln!(
        "  cleaning: {} welded, {} unreferenced and {} degenerate dropped, {} duplicate faces dropped, {} zero-area faces kept",
        r.welded,
        r.unreferenced,
        r.degenerate,
        r.duplicate,
        r.zero_area
    );
    outln!(
        "  orientation: {} faces flipped{}; {:.2} s",
        v.flipped_faces,
        if v.dropped_faces > 0 {
            format!("; {} faces of smaller components dropped", v.dropped_faces)
        } else {
            String::new()
        },
        start.elapsed().as_secs_f64()
    );
    if let Some(size) = convert_size {
        let start = std::time::Instant::now();
        let opts = gimcodec::convert::ConvertOptions {
            size,
            normal_map: 64,
            ..Default::default()
        };
        let c = gimcodec::convert::convert(&v, &opts, &mut |_, _| {})
            .with_context(|| format!("converting {}", path.display()))?;
        outln!(
            "  conversion at {size}×{size}: {} cut-paths, {}; {:.2} s",
            c.cut_paths,
            conversion_quality(&c),
            start.elapsed().as_secs_f64()
        );
    }
    Ok(())
}

/// A conversion size (given with `flag`) must be 2^k + 1 from 65 to 2049.
fn check_size(flag: &str, size: usize) -> Result<()> {
    if !(65..=2049).contains(&size) || !(size - 1).is_power_of_two() {
        bail!("{flag} {size}: use 2^k + 1 between 65 and 2049 (e.g. 257)");
    }
    Ok(())
}

/// Stretch, flipped parameter triangles and folded quads of a conversion, as `convert` and `check` print them.
fn conversion_quality(c: &gimcodec::convert::Conversion) -> String {
    let n = c.image.n();
    let folds = gimcodec::metric::folded_quads(n, &c.image.positions());
    format!(
        "stretch efficiency {:.3} (L2 {:.3}, L∞ {:.1}, {} flipped triangles), {} folded quads ({:.2} %)",
        c.stretch.efficiency,
        c.stretch.l2,
        c.stretch.linf,
        c.stretch.flipped,
        folds,
        100.0 * folds as f64 / ((n - 1) * (n - 1)) as f64
    )
}

pub fn param_method(name: &str) -> Result<gimcodec::convert::ParamMethod> {
    match name {
        "stretch" => Ok(gimcodec::convert::ParamMethod::Stretch),
        "floater" => Ok(gimcodec::convert::ParamMethod::Floater),
        "stretch-linf" => Ok(gimcodec::convert::ParamMethod::StretchLinf),
        _ => bail!("--param {name:?}: use stretch, stretch-linf or floater"),
    }
}

/// A progress bar on stderr (hidden when stderr is not a terminal).
pub fn stage_bar() -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(100);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{msg:>12} {bar:40} {percent}%")
            .expect("valid progress template"),
    );
    bar
}

/// Reads, checks and converts a mesh; returns the geometry image with metadata, and the mesh's vertex count.
fn convert_mesh(path: &Path, o: &MeshArgs) -> Result<(Source, usize)> {
    let start = std::time::Instant::now();
    let method = param_method(&o.param)?;
    let size: usize = match o.size.parse() {
        Ok(v) => v,
        Err(_) => bail!(
            "--size {:?}: use 2^k + 1 between 65 and 2049 (e.g. 257){}",
            o.size,
            if o.size == "auto" {
                "; auto needs a mesh and --psnr, --bytes or --bpv"
            } else {
                ""
            }
        ),
    };
    check_size("--size", size)?;
    let raw = gimcodec::mesh::load(path).with_context(|| format!("reading {}", path.display()))?;
    let (mesh, report) = gimcodec::mesh::clean(&raw);
    let v = gimcodec::mesh::validate(&mesh, o.largest_component)
        .with_context(|| format!("checking {}", path.display()))?;
    let opts = gimcodec::convert::ConvertOptions {
        size,
        param: method,
        normal_map: o.normal_map_size,
        ..Default::default()
    };
    let bar = stage_bar();
    let c = gimcodec::convert::convert(&v, &opts, &mut |stage, f| {
        bar.set_message(stage.to_string());
        bar.set_position((f * 100.0) as u64);
    })?;
    bar.finish_and_clear();
    let n = size;
    let recon =
        gimcodec::reconstruct::remesh(n, &c.image.positions(), Some(&c.sideband.fuse_map()));
    let dist = gimcodec::metric::surface_distance(&v.mesh, &recon, 200_000, 1);
    let folds = gimcodec::metric::folded_quads(n, &c.image.positions());
    let mut metadata = Vec::new();
    let name = path
        .file_name()
        .map(|f| f.to_string_lossy().to_string())
        .unwrap_or_default();
    for (k, val) in [
        ("source", name),
        ("source.faces", v.faces.to_string()),
        ("source.vertices", v.vertices.to_string()),
        ("source.genus", v.genus.to_string()),
        ("source.boundary_loops", v.boundary_loops.to_string()),
        ("source.euler", v.euler.to_string()),
        ("remesh.psnr_db", format!("{:.2}", dist.psnr())),
        (
            "remesh.stretch_efficiency",
            format!("{:.4}", c.stretch.efficiency),
        ),
        ("remesh.folded_quads", folds.to_string()),
        ("param.stretch_l2", format!("{:.4}", c.stretch.l2)),
        ("param.stretch_linf", format!("{:.4}", c.stretch.linf)),
        ("param.flipped_triangles", c.stretch.flipped.to_string()),
    ] {
        metadata.push((k.to_string(), val));
    }
    eprintln!(
        "{}: {} faces, genus {}, {} boundary loops, {} cut-paths ({}), {}, remesh PSNR {:.2} dB, {:.2} s{}",
        path.display(),
        v.faces,
        v.genus,
        v.boundary_loops,
        c.cut_paths,
        c.sideband.label_string(),
        conversion_quality(&c),
        dist.psnr(),
        start.elapsed().as_secs_f64(),
        if report.welded + report.degenerate + report.duplicate + report.unreferenced > 0 {
            format!(
                " (cleaning: {} welded, {} degenerate, {} duplicate faces, {} unreferenced vertices dropped)",
                report.welded, report.degenerate, report.duplicate, report.unreferenced
            )
        } else {
            String::new()
        }
    );
    Ok((
        Source {
            image: c.image,
            sideband: Some(c.sideband),
            normal_map: Some(c.normal_map),
            metadata,
        },
        v.vertices,
    ))
}

fn cmd_convert(a: ConvertArgs) -> Result<()> {
    let ext = extension(&a.output, &["gim", "exr", "png"])?;
    refuse_overwriting_input(&a.output, &[&a.mesh])?;
    let (src, _) = convert_mesh(&a.mesh, &a.mesh_opts)?;
    let n = src.image.n();
    let bytes = match ext.as_str() {
        "exr" => pictures::write_exr(
            n,
            &src.image.positions(),
            &src.image.frame,
            src.sideband.as_ref(),
        )?,
        "png" => pictures::grid_png(&src.image.grid)?,
        _ => src.encode(&EncodeOptions {
            rate: Rate::Lossless,
            ..Default::default()
        })?,
    };
    write_atomic(&a.output, &bytes)?;
    // The normal map also goes out as a picture beside the output (it is inside the .gim as well).
    if let Some(nm) = &src.normal_map {
        let p = a.output.with_extension("normals.png");
        refuse_overwriting_input(&p, &[&a.mesh])?;
        write_atomic(&p, &pictures::grid_png(nm)?)?;
        eprintln!("normal map: {} ({}×{})", p.display(), nm.n, nm.n);
    }
    eprintln!("{}: {} bytes", a.output.display(), bytes.len());
    Ok(())
}

/// A mesh from a mesh file, or the fused reconstruction of a .gim.
pub fn load_any_mesh(path: &Path) -> Result<Mesh> {
    if is_mesh(path) {
        let raw =
            gimcodec::mesh::load(path).with_context(|| format!("reading {}", path.display()))?;
        return Ok(gimcodec::mesh::clean(&raw).0);
    }
    extension(path, &["gim", "obj", "ply", "off", "stl"])?;
    let d = decode(&read_input(path)?, &DecodeOptions::default())
        .with_context(|| format!("decoding {}", path.display()))?;
    Ok(mesh_of(&d, true))
}

fn cmd_psnr(original: &Path, recon: &Path, samples: usize, seed: u64, json: bool) -> Result<()> {
    if samples == 0 {
        bail!("--samples must be positive");
    }
    let a = load_any_mesh(original)?;
    let b = load_any_mesh(recon)?;
    if a.triangles.is_empty() || b.triangles.is_empty() {
        bail!("both surfaces need triangles");
    }
    let d = gimcodec::metric::surface_distance(&a, &b, samples, seed);
    if json {
        outln!(
            "{{\"psnr_db\": {}, \"rms\": {}, \"rms_original_to_recon\": {}, \"rms_recon_to_original\": {}, \"hausdorff\": {}, \"diagonal\": {}, \"samples\": {}}}",
            if d.psnr().is_finite() { format!("{}", d.psnr()) } else { "null".into() },
            d.rms(),
            d.rms_ab,
            d.rms_ba,
            d.hausdorff,
            d.diagonal,
            d.samples
        );
    } else {
        outln!(
            "PSNR {} (symmetric rms {:.6e} over diagonal {:.6})",
            fmt_db(d.psnr()),
            d.rms(),
            d.diagonal
        );
        outln!(
            "  rms original→reconstruction {:.6e}, reconstruction→original {:.6e}",
            d.rms_ab,
            d.rms_ba
        );
        outln!(
            "  sampled Hausdorff {:.6e}; {} samples each way, seed {seed}",
            d.hausdorff,
            d.samples
        );
    }
    Ok(())
}

pub fn parse_size(s: &str) -> Result<(usize, usize)> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .with_context(|| format!("--size {s:?}: use WIDTHxHEIGHT, e.g. 512x512"))?;
    let (w, h): (usize, usize) = (w.trim().parse()?, h.trim().parse()?);
    if !(8..=8192).contains(&w) || !(8..=8192).contains(&h) {
        bail!("--size {s}: width and height must be 8 to 8192");
    }
    Ok((w, h))
}

fn cmd_render(input: &Path, output: &Path, size: &str, flat: bool) -> Result<()> {
    extension(output, &["png"])?;
    refuse_overwriting_input(output, &[input])?;
    let (w, h) = parse_size(size)?;
    let mesh = load_any_mesh(input)?;
    let shading = if flat {
        gimcodec::render::Shading::Flat
    } else {
        gimcodec::render::Shading::Gouraud
    };
    let pic = gimcodec::render::render(&mesh, w, h, shading);
    write_atomic(output, &pictures::picture_png(&pic)?)?;
    eprintln!(
        "{}: {} triangles rendered at {w}×{h}",
        output.display(),
        mesh.triangles.len()
    );
    Ok(())
}

/// The cleaned input mesh (what every size is measured against) and the coder options of `encode`'s flags.
fn original_and_coder(a: &EncodeArgs) -> Result<(Mesh, CoderOptions)> {
    let raw =
        gimcodec::mesh::load(&a.input).with_context(|| format!("reading {}", a.input.display()))?;
    Ok((gimcodec::mesh::clean(&raw).0, a.coder()?))
}

/// `encode MESH --bytes N|--bpv R --size auto`: converts at 129², 257² and 513², encodes each at the budget and
/// keeps the one with the best mesh PSNR against the input (small budgets favour small grids).
fn encode_best_size(a: &EncodeArgs) -> Result<()> {
    if !is_mesh(&a.input) {
        bail!("--size auto needs the original mesh as input, to measure each size against it");
    }
    if a.rate.bytes.is_none() && a.rate.bpv.is_none() {
        bail!("--size auto needs a budget: --bytes N, --bpv R or --psnr DB");
    }
    let (original, coder) = original_and_coder(a)?;
    let mut best: Option<(usize, f64, Vec<u8>)> = None;
    for n in [129usize, 257, 513] {
        let mut opts = a.mesh_opts.clone();
        opts.size = n.to_string();
        let (src, vertices) = convert_mesh(&a.input, &opts)?;
        let budget = match (a.rate.bytes, a.rate.bpv) {
            (Some(b), _) => b,
            (_, Some(bpv)) if bpv.is_finite() && bpv > 0.0 => {
                (bpv * vertices as f64 / 8.0) as usize
            }
            (_, Some(bpv)) => bail!("--bpv {bpv} must be positive"),
            _ => bail!("--size auto needs a budget: --bytes N, --bpv R or --psnr DB"),
        };
        let bytes = src.encode_with(
            &EncodeOptions {
                rate: Rate::Bytes(budget),
                coder,
                normal_share: a.normal_share,
            },
            a.meta,
        )?;
        let d = decode(&bytes, &DecodeOptions::default())?;
        let db =
            gimcodec::metric::surface_distance(&original, &mesh_of(&d, true), 100_000, 1).psnr();
        eprintln!("size {n}: {} bytes, mesh PSNR {db:.2} dB", bytes.len());
        if best.as_ref().is_none_or(|b| db > b.1) {
            best = Some((n, db, bytes));
        }
    }
    let (n, db, bytes) = best.expect("three sizes were tried");
    write_atomic(&a.output, &bytes)?;
    eprintln!(
        "{}: {} bytes at {n}×{n}, mesh PSNR {db:.2} dB (the best of 129, 257 and 513)",
        a.output.display(),
        bytes.len()
    );
    Ok(())
}

/// `encode MESH --psnr DB [--size auto]`: searches the truncation points of the embedded stream for the smallest file
/// that reaches DB by the paper's metric, at one size or at each of 129, 257, 513 and 1025.
fn encode_to_psnr(a: &EncodeArgs, db: f64) -> Result<()> {
    if !is_mesh(&a.input) {
        bail!("--psnr needs the original mesh as input, to measure against it");
    }
    if !db.is_finite() {
        bail!("--psnr {db} must be a number of dB");
    }
    let sizes: Vec<usize> = if a.mesh_opts.size == "auto" {
        vec![129, 257, 513, 1025]
    } else {
        vec![a
            .mesh_opts
            .size
            .parse()
            .with_context(|| format!("--size {:?}", a.mesh_opts.size))?]
    };
    let (original, coder) = original_and_coder(a)?;
    let mut best: Option<(usize, f64, Vec<u8>)> = None;
    for &n in &sizes {
        let mut opts = a.mesh_opts.clone();
        opts.size = n.to_string();
        let (src, _) = convert_mesh(&a.input, &opts)?;
        let measure = |bytes: &[u8]| -> Result<f64> {
            let d = decode(bytes, &DecodeOptions::default())?;
            Ok(
                gimcodec::metric::surface_distance(&original, &mesh_of(&d, true), 100_000, 1)
                    .psnr(),
            )
        };
        let at = |budget: usize| -> Result<Option<Vec<u8>>> {
            match src.encode_with(
                &EncodeOptions {
                    rate: Rate::Bytes(budget),
                    coder,
                    normal_share: a.normal_share,
                },
                a.meta,
            ) {
                Ok(b) => Ok(Some(b)),
                Err(e)
                    if matches!(
                        e.downcast_ref::<gimcodec::Error>(),
                        Some(gimcodec::Error::BudgetTooSmall { .. })
                    ) =>
                {
                    Ok(None)
                }
                Err(e) => Err(e),
            }
        };
        // The ceiling: the lossless file of this size.
        let lossless = src.encode(&EncodeOptions {
            rate: Rate::Lossless,
            coder,
            normal_share: a.normal_share,
        })?;
        let ceiling = measure(&lossless)?;
        if ceiling < db {
            eprintln!("size {n}: the lossless {n}×{n} image reaches only {ceiling:.2} dB");
            continue;
        }
        // Binary search on the byte budget; quality rises with bytes along the embedded stream.
        let (mut lo, mut hi) = (64usize, lossless.len());
        let mut found = lossless.clone();
        let mut found_db = ceiling;
        while hi > lo + hi / 100 {
            let mid = (lo + hi) / 2;
            match at(mid)? {
                Some(f) => {
                    let q = measure(&f)?;
                    if q >= db {
                        hi = mid;
                        if f.len() < found.len() {
                            found = f;
                            found_db = q;
                        }
                    } else {
                        lo = mid + 1;
                    }
                }
                None => lo = mid + 1,
            }
        }
        eprintln!("size {n}: {} bytes reach {:.2} dB", found.len(), found_db);
        if best.as_ref().is_none_or(|b| found.len() < b.2.len()) {
            best = Some((n, found_db, found));
        }
    }
    let Some((n, reached, bytes)) = best else {
        bail!("no size reaches {db} dB even losslessly; try --size auto or a lower target");
    };
    extension(&a.output, &["gim"])?;
    refuse_overwriting_input(&a.output, &[&a.input])?;
    write_atomic(&a.output, &bytes)?;
    eprintln!(
        "{}: {} bytes at {n}×{n}, mesh PSNR {reached:.2} dB (target {db} dB)",
        a.output.display(),
        bytes.len()
    );
    Ok(())
}
