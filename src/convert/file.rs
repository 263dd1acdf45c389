//! A mesh file all the way to a geometry image, as `gimcodec convert` does it: read, clean, check, convert, and
//! measure what the conversion cost, with the metadata (`spec/gim.md` §4) a lossless file records.

use super::{convert_coloured, ColourSource, Conversion, ConvertOptions, Progress};
use crate::error::Result;
use crate::mesh::{clean, load, repair, validate, CleanReport, Mesh, RepairReport, Validated};
use crate::metric::{folded_quads, surface_distance};
use crate::reconstruct::remesh;
use std::path::Path;
use std::time::Instant;

/// Surface samples each way for the lossless conversion's PSNR.
const REMESH_SAMPLES: usize = 200_000;

/// A mesh converted, with what the converter measured of it.
#[derive(Debug, Clone)]
pub struct ConvertedMesh {
    /// What the metadata records as `source` (the file name).
    pub source: String,
    pub cleaning: CleanReport,
    /// What repair changed (nothing when `ConvertOptions::repair` is off).
    pub repair: RepairReport,
    /// The cleaned, repaired, checked original: what coded files of it are measured against.
    pub original: Validated,
    pub conversion: Conversion,
    /// The paper's PSNR of the lossless image's fused mesh against the original (200,000 samples each way).
    pub remesh_psnr: f64,
    /// Grid cells where the sampled surface doubles back (`metric::folded_quads`).
    pub folded_quads: usize,
    /// Seconds, reading included.
    pub seconds: f64,
}

impl ConvertedMesh {
    /// The metadata a lossless file of this conversion carries: the source's name and topology, and the
    /// conversion's quality.
    pub fn metadata(&self) -> Vec<(String, String)> {
        let (v, c) = (&self.original, &self.conversion);
        [
            ("source", self.source.clone()),
            ("source.faces", v.faces.to_string()),
            ("source.vertices", v.vertices.to_string()),
            ("source.genus", v.genus.to_string()),
            ("source.boundary_loops", v.boundary_loops.to_string()),
            ("source.euler", v.euler.to_string()),
            ("remesh.psnr_db", format!("{:.2}", self.remesh_psnr)),
            (
                "remesh.stretch_efficiency",
                format!("{:.4}", c.stretch.efficiency),
            ),
            ("remesh.folded_quads", self.folded_quads.to_string()),
            ("param.stretch_l2", format!("{:.4}", c.stretch.l2)),
            ("param.stretch_linf", format!("{:.4}", c.stretch.linf)),
            ("param.flipped_triangles", c.stretch.flipped.to_string()),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .chain(
            self.repair
                .changed()
                .then(|| ("source.repaired".to_string(), self.repair.summary())),
        )
        .chain(
            (c.subdivisions > 0)
                .then(|| ("param.subdivisions".to_string(), c.subdivisions.to_string())),
        )
        .collect()
    }
}

/// Reads a mesh file (OBJ, PLY, OFF, STL) and converts it with `opts`.
pub fn convert_file(
    path: &Path,
    opts: &ConvertOptions,
    progress: Progress<'_>,
) -> Result<ConvertedMesh> {
    let start = Instant::now();
    let raw = load(path)?;
    let name = path
        .file_name()
        .map(|f| f.to_string_lossy().to_string())
        .unwrap_or_default();
    let mut c = convert_mesh(&name, &raw, opts, progress)?;
    c.seconds = start.elapsed().as_secs_f64();
    Ok(c)
}

/// Cleans, repairs (unless `opts.repair` is off), checks (keeping the largest component when
/// `opts.largest_component` says so) and converts `raw`.
pub fn convert_mesh(
    source: &str,
    raw: &Mesh,
    opts: &ConvertOptions,
    progress: Progress<'_>,
) -> Result<ConvertedMesh> {
    convert_mesh_coloured(source, raw, None, opts, progress)
}

/// `convert_mesh` with a base colour image from `colour` (whose mesh is `raw` as read, with its texture or vertex
/// colours).
pub fn convert_mesh_coloured(
    source: &str,
    raw: &Mesh,
    colour: Option<&ColourSource>,
    opts: &ConvertOptions,
    progress: Progress<'_>,
) -> Result<ConvertedMesh> {
    let start = Instant::now();
    let (mesh, cleaning) = clean(raw);
    let (mesh, repaired) = if opts.repair {
        repair(&mesh)
    } else {
        (mesh, RepairReport::default())
    };
    let original = validate(&mesh, opts.largest_component)?;
    let conversion = convert_coloured(&original, colour, opts, progress)?;
    let n = conversion.image.n();
    let positions = conversion.image.positions();
    let lossless = remesh(n, &positions, Some(&conversion.sideband.fuse_map()));
    let remesh_psnr = surface_distance(&original.mesh, &lossless, REMESH_SAMPLES, 1).psnr();
    let folded_quads = folded_quads(n, &positions);
    Ok(ConvertedMesh {
        source: source.to_string(),
        cleaning,
        repair: repaired,
        original,
        conversion,
        remesh_psnr,
        folded_quads,
        seconds: start.elapsed().as_secs_f64(),
    })
}
