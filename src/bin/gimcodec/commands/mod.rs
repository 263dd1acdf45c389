//! One module per subcommand, each a few dozen lines over library calls, and what several of them share: reading
//! what `encode` codes, converting a mesh with a progress bar, writing meshes.

pub mod convert;
pub mod decode;
pub mod demo;
pub mod encode;
pub mod generate;
pub mod info;
pub mod psnr;

use crate::cli::MeshArgs;
use crate::output::{extension, read_input, write_atomic_with};
use anyhow::{Context, Result};
use gimcodec::convert::{convert_file, ConvertedMesh};
use gimcodec::image::GeometryImage;
use gimcodec::{export, DecodeOptions, EncodeInput, Mesh, SampleGrid, Sideband};
use std::path::Path;

/// A geometry image and what travels with it, read from .gim or .exr or converted from a mesh.
pub struct Source {
    pub image: GeometryImage,
    pub sideband: Option<Sideband>,
    pub normal_map: Option<SampleGrid>,
    pub colour_map: Option<SampleGrid>,
    pub metadata: Vec<(String, String)>,
    /// The original mesh's vertex count, when known (for `--bpv`).
    pub vertices: Option<usize>,
}

impl Source {
    /// The metadata a file of this source carries: its own with the generator recorded when `meta` is set,
    /// none otherwise (at a few hundred bytes metadata would be half the file).
    pub fn metadata(&self, meta: bool) -> Vec<(String, String)> {
        if !meta {
            return Vec::new();
        }
        let mut m = self.metadata.clone();
        m.retain(|(k, _)| k != "generator");
        m.push((
            "generator".into(),
            format!("gimcodec {}", env!("CARGO_PKG_VERSION")),
        ));
        m
    }

    /// What to encode, with `metadata`.
    pub fn input<'a>(&'a self, metadata: &'a [(String, String)]) -> EncodeInput<'a> {
        EncodeInput {
            image: &self.image,
            sideband: self.sideband.as_ref(),
            normal_map: self.normal_map.as_ref(),
            colour_map: self.colour_map.as_ref(),
            metadata,
        }
    }

    fn from_conversion(c: ConvertedMesh) -> Source {
        let metadata = c.metadata();
        let vertices = Some(c.original.vertices);
        let c = c.conversion;
        Source {
            image: c.image,
            sideband: Some(c.sideband),
            normal_map: Some(c.normal_map),
            colour_map: c.colour_map,
            metadata,
            vertices,
        }
    }
}

/// Whether a path names a mesh file rather than a geometry image.
pub fn is_mesh(path: &Path) -> bool {
    gimcodec::mesh::MeshFormat::from_path(path).is_some()
}

/// Reads what `encode` codes: a .gim (its normal map decoded only when `normal_map` says it will be coded), an
/// .exr, or a mesh converted at `n`.
pub fn read_source(path: &Path, mesh: &MeshArgs, n: usize, normal_map: bool) -> Result<Source> {
    if is_mesh(path) {
        return Ok(Source::from_conversion(convert_mesh(path, mesh, n)?));
    }
    let ext = extension(path, &["gim", "exr", "obj", "ply", "off", "stl"])?;
    let bytes = read_input(path)?;
    if ext == "exr" {
        let (image, sideband) =
            export::read_exr(&bytes).with_context(|| format!("reading {}", path.display()))?;
        return Ok(Source {
            image,
            sideband,
            normal_map: None,
            colour_map: None,
            metadata: Vec::new(),
            vertices: None,
        });
    }
    let opts = DecodeOptions::default().with_normal_map(normal_map);
    let d =
        gimcodec::decode(&bytes, &opts).with_context(|| format!("decoding {}", path.display()))?;
    if d.truncated {
        eprintln!(
            "gimcodec: warning: {} is cut short; re-encoding what it holds",
            path.display()
        );
    }
    let vertices = d.meta("source.vertices").and_then(|v| v.parse().ok());
    Ok(Source {
        image: d.image,
        sideband: d.sideband,
        normal_map: d.normal_map,
        colour_map: d.colour_map,
        metadata: d.metadata,
        vertices,
    })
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

/// Converts a mesh file at `n` with a progress bar and prints what the conversion did and cost.
pub fn convert_mesh(path: &Path, o: &MeshArgs, n: usize) -> Result<ConvertedMesh> {
    let bar = stage_bar();
    let c = convert_file(path, &o.convert_options(n), &mut |stage, f| {
        bar.set_message(stage.to_string());
        bar.set_position((f * 100.0) as u64);
    })
    .with_context(|| format!("converting {}", path.display()))?;
    bar.finish_and_clear();
    let (v, r) = (&c.original, &c.cleaning);
    if c.repair.changed() {
        eprintln!("{}: repaired: {}", path.display(), c.repair.summary());
    }
    eprintln!(
        "{}: {} faces{}, genus {}, {} boundary loops, {} cut-paths ({}), {}, remesh PSNR {:.2} dB, {:.2} s{}",
        path.display(),
        v.faces,
        match c.conversion.subdivisions {
            0 => String::new(),
            k => format!(
                " (coarse: parametrized after {k} midpoint subdivision{}, {} faces)",
                if k == 1 { "" } else { "s" },
                v.faces << (2 * k)
            ),
        },
        v.genus,
        v.boundary_loops,
        c.conversion.cut_paths,
        c.conversion.sideband.label_string(),
        conversion_quality(&c),
        c.remesh_psnr,
        c.seconds,
        if r.welded + r.degenerate + r.duplicate + r.unreferenced > 0 {
            format!(
                " (cleaning: {} welded, {} degenerate, {} duplicate faces, {} unreferenced vertices dropped)",
                r.welded, r.degenerate, r.duplicate, r.unreferenced
            )
        } else {
            String::new()
        }
    );
    Ok(c)
}

/// Stretch, flipped parameter triangles and folded quads of a conversion, as `convert` and `check` print them.
pub fn conversion_quality(c: &ConvertedMesh) -> String {
    let n = c.conversion.image.n();
    let s = &c.conversion.stretch;
    format!(
        "stretch efficiency {:.3} (L2 {:.3}, L∞ {:.1}, {} flipped triangles), {} folded quads ({:.2} %)",
        s.efficiency,
        s.l2,
        s.linf,
        s.flipped,
        c.folded_quads,
        100.0 * c.folded_quads as f64 / ((n - 1) * (n - 1)) as f64
    )
}

/// The cleaned mesh of a mesh file.
pub fn load_mesh(path: &Path) -> Result<Mesh> {
    let raw = gimcodec::mesh::load(path).with_context(|| format!("reading {}", path.display()))?;
    Ok(gimcodec::mesh::clean(&raw).0)
}

/// A mesh from a mesh file, or the fused reconstruction of a .gim (with its metadata).
pub fn load_any_mesh(path: &Path) -> Result<(Mesh, Vec<(String, String)>)> {
    if is_mesh(path) {
        return Ok((load_mesh(path)?, Vec::new()));
    }
    extension(path, &["gim", "obj", "ply", "off", "stl"])?;
    let d = gimcodec::decode(&read_input(path)?, &DecodeOptions::default())
        .with_context(|| format!("decoding {}", path.display()))?;
    let mesh = d.surface(true).into_level(0)?.into_mesh();
    Ok((mesh, d.metadata))
}

/// Writes a mesh as .obj or .ply (by `ext`) to `path`, streamed and atomic.
pub fn write_mesh(path: &Path, mesh: &Mesh, ext: &str) -> Result<()> {
    write_atomic_with(path, |w| match ext {
        "obj" => export::write_obj(mesh, w),
        _ => export::write_ply(mesh, w),
    })
}

/// A PSNR as the CLI prints it.
pub fn fmt_db(v: f64) -> String {
    if v.is_infinite() {
        "∞ (exact)".into()
    } else {
        format!("{v:.2} dB")
    }
}
