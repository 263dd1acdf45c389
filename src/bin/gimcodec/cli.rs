//! The command line: every subcommand's flags, checked by clap before any work (sizes, parametrizations, coders and
//! surfaces are typed values, so a bad one is refused in one line before a mesh is read).

use crate::rd::RdArgs;
use anyhow::{bail, Result};
use clap::{Args, Parser, Subcommand, ValueEnum};
use gimcodec::analytic::Shape;
use gimcodec::convert::ParamMethod;
use gimcodec::encode::CoderOptions;
use gimcodec::{EncodeOptions, Limits, Rate};
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "gimcodec",
    version,
    about = "Geometry images: embedded wavelet coding with a topological sideband"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand)]
pub enum Command {
    /// Encode a geometry image (.gim or .exr) or a mesh to a .gim file at a chosen size.
    Encode(EncodeArgs),
    /// Decode a .gim file to a mesh (.obj, .ply), a glTF 2.0 asset with the normal map as its texture (.glb,
    /// .gltf), a float image (.exr), a picture (.png) or the raw samples (.rawl: planar 16-bit little-endian, what
    /// `opj_compress -F n,n,3,12,u` reads).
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
    /// Convert a triangle mesh (.obj, .ply, .off, .stl, .gltf, .glb) to a lossless geometry image (.gim with normal map, .exr or
    /// .png).
    Convert(ConvertArgs),
    /// The paper's error metric between an original mesh and a reconstruction (mesh or .gim): PSNR from the
    /// symmetric rms surface distance over the original's bounding-box diagonal.
    Psnr {
        original: PathBuf,
        reconstruction: PathBuf,
        /// Area-uniform sample points on each surface.
        #[arg(long, default_value_t = 1_000_000, value_parser = parse_positive)]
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
        /// Picture size, WIDTHxHEIGHT (8 to 8192 each).
        #[arg(long, default_value = "512x512", value_parser = parse_picture_size)]
        size: (usize, usize),
        /// Flat shading (default: Gouraud).
        #[arg(long)]
        flat: bool,
    },
    /// Rate-distortion sweep over meshes: bytes, bits per vertex and mesh PSNR per configuration and rate, as CSV,
    /// JSON, SVG and PNG plots, thumbnails and a report.md.
    Rd(RdArgs),
    /// Read a triangle mesh (.obj, .ply, .off, .stl, .gltf, .glb), clean it and check that a geometry image can represent it:
    /// one connected, orientable 2-manifold. Prints faces, genus, boundary loops and what cleaning did.
    Check {
        mesh: PathBuf,
        /// Keep the largest connected component instead of failing on several.
        #[arg(long)]
        largest_component: bool,
        /// Refuse a mesh that needs repair instead of repairing it (and saying what was done).
        #[arg(long)]
        strict: bool,
        /// Also convert at N×N (e.g. 257) and report the parametrization's stretch, flipped parameter triangles
        /// and folded quads; nothing is written.
        #[arg(long, value_name = "N", value_parser = parse_grid_size)]
        convert: Option<usize>,
    },
    /// Write a built-in analytic surface as a lossless .gim, an .exr or a .png.
    Generate {
        surface: ShapeArg,
        /// Grid size n (2^k + 1, e.g. 257).
        #[arg(long, default_value = "257", value_parser = parse_analytic_size)]
        size: usize,
        #[arg(short, long)]
        output: PathBuf,
        /// Also store an m×m 8-bit normal map (in .gim output).
        #[arg(long)]
        normal_map: Option<usize>,
    },
}

/// A built-in analytic surface.
#[derive(Clone, Copy, ValueEnum)]
pub enum ShapeArg {
    Torus,
    Sphere,
    Tube,
}

impl ShapeArg {
    pub fn shape(self) -> Shape {
        match self {
            ShapeArg::Torus => Shape::Torus,
            ShapeArg::Sphere => Shape::Sphere,
            ShapeArg::Tube => Shape::Tube,
        }
    }
}

/// Interior parametrization.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ParamArg {
    /// Geometric-stretch minimizing.
    Stretch,
    /// Also tries a map that bounds the worst-direction stretch, kept where it removes folded quads.
    StretchLinf,
    /// The plain Floater mean-value map, the paper's baseline.
    Floater,
    /// A spherical geometry image: a closed genus-0 surface onto the unfolded octahedron (Praun & Hoppe 2003).
    Spherical,
    /// Stretch, or spherical for a closed genus-0 surface whose octahedral trial maps stretch less.
    Auto,
}

impl ParamArg {
    pub fn method(self) -> ParamMethod {
        match self {
            ParamArg::Stretch => ParamMethod::Stretch,
            ParamArg::StretchLinf => ParamMethod::StretchLinf,
            ParamArg::Floater => ParamMethod::Floater,
            ParamArg::Spherical => ParamMethod::Spherical,
            ParamArg::Auto => ParamMethod::Auto,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            ParamArg::Stretch => "stretch",
            ParamArg::StretchLinf => "stretch-linf",
            ParamArg::Floater => "floater",
            ParamArg::Spherical => "spherical",
            ParamArg::Auto => "auto",
        }
    }
}

/// A count that must be at least 1.
pub fn parse_positive(s: &str) -> std::result::Result<usize, String> {
    match s.parse::<usize>() {
        Ok(v) if v > 0 => Ok(v),
        Ok(_) => Err("must be at least 1".into()),
        Err(_) => Err(format!("{s}: not a whole number")),
    }
}

/// A geometry image size for conversion: 2^k + 1 from 65 to 2049.
pub fn parse_grid_size(s: &str) -> std::result::Result<usize, String> {
    match s.parse::<usize>() {
        Ok(n) if (65..=2049).contains(&n) && (n - 1).is_power_of_two() => Ok(n),
        _ => Err(format!("{s}: use 2^k + 1 between 65 and 2049 (e.g. 257)")),
    }
}

/// An analytic surface's size: 2^k + 1 from 9 to 4097.
fn parse_analytic_size(s: &str) -> std::result::Result<usize, String> {
    match s.parse::<usize>() {
        Ok(n) if (9..=4097).contains(&n) && (n - 1).is_power_of_two() => Ok(n),
        _ => Err(format!("{s}: use 2^k + 1 between 9 and 4097 (e.g. 257)")),
    }
}

/// `--size`: a grid size, or `auto` to let the budget choose.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum GridSize {
    Fixed(usize),
    Auto,
}

fn parse_size_or_auto(s: &str) -> std::result::Result<GridSize, String> {
    if s == "auto" {
        return Ok(GridSize::Auto);
    }
    parse_grid_size(s).map(GridSize::Fixed)
}

fn parse_picture_size(s: &str) -> std::result::Result<(usize, usize), String> {
    let bad = || format!("{s:?}: use WIDTHxHEIGHT, each 8 to 8192, e.g. 512x512");
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let (w, h) = (
        w.trim().parse().map_err(|_| bad())?,
        h.trim().parse().map_err(|_| bad())?,
    );
    if !(8..=8192).contains(&w) || !(8..=8192).contains(&h) {
        return Err(bad());
    }
    Ok((w, h))
}

#[derive(Args)]
#[group(id = "rate", multiple = false)]
pub struct RateArgs {
    /// Whole-file size in bytes (headers and sideband included).
    #[arg(long, group = "rate", value_parser = parse_positive)]
    pub bytes: Option<usize>,
    /// Bits per grid sample (n² samples).
    #[arg(long, group = "rate", allow_negative_numbers = true)]
    pub bpp: Option<f64>,
    /// Reversible 5/3 coding: the decoded 12-bit image equals the input.
    #[arg(long, group = "rate")]
    pub lossless: bool,
    /// Bits per vertex of the original mesh (mesh input only).
    #[arg(long, group = "rate", allow_negative_numbers = true)]
    pub bpv: Option<f64>,
    /// The smallest file whose mesh PSNR (the paper's metric against the input mesh) is at least this (mesh input).
    #[arg(long, group = "rate", allow_negative_numbers = true)]
    pub psnr: Option<f64>,
}

#[derive(Args, Clone)]
pub struct MeshArgs {
    /// Geometry image size n (2^k + 1, 65 to 2049), or `auto` (mesh input): with --psnr the size that reaches the
    /// target in the fewest bytes (129, 257, 513 or 1025), with --bytes or --bpv the one with the best mesh PSNR at
    /// that budget (129, 257 or 513).
    #[arg(long, default_value = "257", value_parser = parse_size_or_auto)]
    pub size: GridSize,
    /// Interior parametrization.
    #[arg(long, value_enum, default_value_t = ParamArg::Auto)]
    pub param: ParamArg,
    /// Keep the largest connected component instead of failing on several.
    #[arg(long)]
    pub largest_component: bool,
    /// Refuse a mesh that needs repair (pinch vertices, non-manifold edges, vertices within 1e-6 of the diagonal)
    /// instead of repairing it.
    #[arg(long)]
    pub strict: bool,
    /// Normal-map resolution (also the base colour image's).
    #[arg(long, default_value_t = 512)]
    pub normal_map_size: usize,
    /// Most steps of the final relaxation of the stretch map toward low stretch and low anisotropy (fewer folded
    /// cells, higher PSNR); 0 skips it (faster conversion), more steps go on toward convergence.
    #[arg(long, default_value_t = gimcodec::convert::ConvertOptions::default().relax_steps)]
    pub relax_steps: usize,
    /// Base colour texture (PNG or JPEG) that the mesh's texture coordinates (OBJ `vt`) point into; without it an
    /// OBJ's own material texture (`mtllib` with `map_Kd`) is used. The colour is resampled on the geometry image's
    /// parametrization and stored beside the normal map.
    #[arg(long, value_name = "FILE")]
    pub texture: Option<PathBuf>,
    /// Leave the mesh's colour out even when it has a texture.
    #[arg(long, conflicts_with = "texture")]
    pub no_colour: bool,
}

impl MeshArgs {
    /// The converter's options at size `n`.
    pub fn convert_options(&self, n: usize) -> gimcodec::convert::ConvertOptions {
        gimcodec::convert::ConvertOptions::default()
            .with_size(n)
            .with_param(self.param.method())
            .with_normal_map(self.normal_map_size)
            .with_relax_steps(self.relax_steps)
            .with_largest_component(self.largest_component)
            .with_repair(!self.strict)
    }
}

#[derive(Args)]
pub struct ConvertArgs {
    pub mesh: PathBuf,
    #[arg(short, long)]
    pub output: PathBuf,
    #[command(flatten)]
    pub mesh_opts: MeshArgs,
}

#[derive(Args)]
pub struct EncodeArgs {
    /// A geometry image (.gim, .exr) or a mesh (.obj, .ply, .off, .stl, .gltf, .glb), which is converted first.
    pub input: PathBuf,
    #[arg(short, long)]
    pub output: PathBuf,
    #[command(flatten)]
    pub rate: RateArgs,
    /// Wavelet levels (default: the fewest that leave a low band of at most 5×5).
    #[arg(long)]
    pub levels: Option<usize>,
    /// Davis-style zeroth-order models per band and plane instead of neighbour/parent/channel contexts.
    #[arg(long)]
    pub no_contexts: bool,
    /// Reconstruction point inside a quantizer bin, 0…1 (0.5 = midpoint). Default: 0.625, and on grids of 257² and
    /// smaller from 0.5 bit per sample of geometry up, 1/16 more per doubling of the rate, to 0.875 at 8; on larger
    /// grids 0.5625
    #[arg(long)]
    pub recon_offset: Option<f64>,
    /// Code detail coefficients as x, y, z instead of in local frames (normal and two tangents).
    #[arg(long)]
    pub no_frames: bool,
    /// Weight of the tangential components in local frames, a multiple of 1/16 in (0, 1]: lower spends fewer bits
    /// on moving samples along the surface. Default: 0.5, or 0.375 when the geometry's budget is 0.75 bit per sample
    /// or more
    #[arg(long)]
    pub tangent_weight: Option<f64>,
    /// Share of a byte budget given to the normal map, if the input has one.
    #[arg(long, default_value_t = 0.25)]
    pub normal_share: f64,
    /// Share of a byte budget given to the base colour image, if the input has one (a texture or vertex colours).
    #[arg(long, default_value_t = 0.25)]
    pub colour_share: f64,
    /// Keep the metadata (source name, face counts, generator) in a file coded to a budget; without it a budgeted
    /// file spends its bytes on geometry only. Lossless and full-stream files always keep it.
    #[arg(long)]
    pub meta: bool,
    #[command(flatten)]
    pub mesh_opts: MeshArgs,
}

impl EncodeArgs {
    /// The coder options the flags ask for, or what is wrong with them.
    pub fn coder(&self) -> Result<CoderOptions> {
        if let Some(d) = self.recon_offset.filter(|d| !(0.0..1.0).contains(d)) {
            bail!("--recon-offset {d} must be in [0, 1)");
        }
        let k = match self.tangent_weight {
            Some(w) => {
                let k = w * 16.0 - 1.0;
                if !(0.0..=15.0).contains(&k) || k.fract() != 0.0 {
                    bail!("--tangent-weight {w} must be a multiple of 1/16 from 0.0625 to 1");
                }
                Some(k as u8)
            }
            None => None,
        };
        let mut c = CoderOptions::default();
        c.levels = self.levels;
        c.contexts = !self.no_contexts;
        c.recon_offset = self.recon_offset.map(|d| (d * 256.0).round() as u8);
        if self.no_frames {
            c.frame_levels = 0;
        }
        c.tangent_weight = k;
        Ok(c)
    }

    /// Encoder options at `rate`, checked.
    pub fn options(&self, rate: Rate) -> Result<EncodeOptions> {
        let mut o = EncodeOptions::at(rate);
        o.coder = self.coder()?;
        o.normal_share = self.normal_share;
        o.colour_share = self.colour_share;
        gimcodec::Encoder::new(o)?;
        Ok(o)
    }

    /// A byte budget from `--bytes` or `--bpv` (given the original's vertex count), if either is set.
    pub fn budget(&self, vertices: Option<usize>) -> Result<Option<usize>> {
        match (self.rate.bytes, self.rate.bpv) {
            (Some(b), _) => Ok(Some(b)),
            (_, Some(bpv)) => {
                if !(bpv.is_finite() && bpv > 0.0) {
                    bail!("--bpv {bpv} must be positive");
                }
                let Some(v) = vertices else {
                    bail!("--bpv needs the original mesh's vertex count: give a mesh, or a .gim whose metadata has source.vertices");
                };
                Ok(Some((bpv * v as f64 / 8.0).floor() as usize))
            }
            _ => Ok(None),
        }
    }
}

#[derive(Args)]
pub struct DecodeArgs {
    pub input: PathBuf,
    #[arg(short, long)]
    pub output: PathBuf,
    /// Leave the cut unfused (the border samples as decoded; the mesh has cracks).
    #[arg(long)]
    pub no_fuse: bool,
    /// Decode only the first N bytes of the file, as a progressive decoder would.
    #[arg(long)]
    pub max_bytes: Option<usize>,
    /// Refuse cut files instead of decoding what is there.
    #[arg(long)]
    pub strict: bool,
    /// Also write the normal map (if the file has one) as a PNG.
    #[arg(long)]
    pub normal_map: Option<PathBuf>,
    /// Mip level to write: 0 is the full n×n grid, level k the ((n−1)/2^k+1)² subsampled one (`info` lists them).
    #[arg(long, default_value_t = 0)]
    pub level: usize,
    /// Also check the decoded mesh's topology (edges, boundary loops, Euler characteristic, genus) and print it.
    #[arg(long)]
    pub topology: bool,
    /// Also print CRC-32s of the level's render buffers (f32 positions, normals, texture coordinates, tangents, u32
    /// indices, the RGBA tangent-space normal map) as the WASM decoder returns them, to check another build against
    /// this one.
    #[arg(long)]
    pub hash: bool,
    /// Refuse files whose decode would need more than this many MiB (geometry, normal map, mesh and export
    /// together, counted from the header before anything is allocated). A 1025² file needs about 200.
    #[arg(long, default_value_t = Limits::default().max_alloc >> 20)]
    pub max_memory: u64,
    /// Refuse geometry images or normal maps larger than N×N.
    #[arg(long, default_value_t = Limits::default().max_n)]
    pub max_n: usize,
}
