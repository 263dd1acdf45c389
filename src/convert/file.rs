//! A mesh file all the way to a geometry image, as `gimcodec convert` does it: read, clean, check, convert, and
//! measure what the conversion cost, with the metadata (`spec/gim.md` §4) a lossless file records.

use super::{convert_in_frame, ColourSource, Conversion, ConvertOptions, Progress};
use crate::error::Result;
use crate::image::Frame;
use crate::mesh::{
    clean, load, repair, validate, validate_parts, CleanReport, Mesh, RepairReport, Validated,
};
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
    /// The cleaned, repaired, checked original (of a mesh of several parts, the largest part: chart 0).
    pub original: Validated,
    pub conversion: Conversion,
    /// The paper's PSNR of the lossless image's fused mesh (every chart) against the original (every part),
    /// 200,000 samples each way.
    pub remesh_psnr: f64,
    /// Grid cells where the sampled surface doubles back (`metric::folded_quads`), in chart 0.
    pub folded_quads: usize,
    /// Seconds, reading included.
    pub seconds: f64,
    /// The other connected components of a mesh of several, largest first, each converted to its own chart in
    /// chart 0's frame (§2.1): charts 1 … C − 1.
    pub extra_parts: Vec<ConvertedPart>,
}

/// A further part of a mesh of several connected components, converted to its own chart.
#[derive(Debug, Clone)]
pub struct ConvertedPart {
    pub original: Validated,
    pub conversion: Conversion,
    pub folded_quads: usize,
}

/// The geometry image size of a part when the largest part gets `n`: `share` is the part's area over the largest
/// part's area, or its faces over the largest part's faces where that is more (a small, finely detailed part needs
/// more samples than its area gives it). The same share of samples, rounded to the nearest 2^k + 1 on a log scale,
/// at least 17 and at most `n`.
pub fn chart_size(n: usize, share: f64) -> usize {
    let ideal = (n - 1) as f64 * share.max(0.0).sqrt();
    let k = ideal.max(1.0).log2().round().max(4.0) as u32;
    ((1usize << k) + 1).min(n)
}

impl ConvertedMesh {
    /// C: one chart per part.
    pub fn chart_count(&self) -> usize {
        1 + self.extra_parts.len()
    }

    /// Every part of the original, one after another (what coded files of it are measured against).
    pub fn original_mesh(&self) -> Mesh {
        if self.extra_parts.is_empty() {
            return self.original.mesh.clone();
        }
        let parts: Vec<Mesh> = std::iter::once(&self.original)
            .chain(self.extra_parts.iter().map(|p| &p.original))
            .map(|v| v.mesh.clone())
            .collect();
        Mesh::concat(&parts)
    }

    /// Faces and vertices of every part together.
    pub fn totals(&self) -> (usize, usize) {
        std::iter::once(&self.original)
            .chain(self.extra_parts.iter().map(|p| &p.original))
            .fold((0, 0), |(f, v), o| (f + o.faces, v + o.vertices))
    }

    /// The metadata a lossless file of this conversion carries: the source's name and topology, and the
    /// conversion's quality.
    pub fn metadata(&self) -> Vec<(String, String)> {
        let (v, c) = (&self.original, &self.conversion);
        let (faces, vertices) = self.totals();
        // Per part, comma-separated, when there are several.
        let each = |f: fn(&Validated) -> i64| {
            std::iter::once(v)
                .chain(self.extra_parts.iter().map(|p| &p.original))
                .map(|o| f(o).to_string())
                .collect::<Vec<_>>()
                .join(",")
        };
        let each_chart = |f: &dyn Fn(&Conversion, usize) -> String| {
            std::iter::once((c, self.folded_quads))
                .chain(
                    self.extra_parts
                        .iter()
                        .map(|p| (&p.conversion, p.folded_quads)),
                )
                .map(|(c, folds)| f(c, folds))
                .collect::<Vec<_>>()
                .join(",")
        };
        [
            ("source", self.source.clone()),
            ("source.faces", faces.to_string()),
            ("source.vertices", vertices.to_string()),
            ("source.genus", each(|o| o.genus)),
            ("source.boundary_loops", each(|o| o.boundary_loops as i64)),
            ("source.euler", each(|o| o.euler)),
            ("remesh.psnr_db", format!("{:.2}", self.remesh_psnr)),
            (
                "remesh.stretch_efficiency",
                each_chart(&|c, _| format!("{:.4}", c.stretch.efficiency)),
            ),
            ("remesh.folded_quads", each_chart(&|_, f| f.to_string())),
            (
                "param.stretch_l2",
                each_chart(&|c, _| format!("{:.4}", c.stretch.l2)),
            ),
            (
                "param.stretch_linf",
                each_chart(&|c, _| format!("{:.4}", c.stretch.linf)),
            ),
            (
                "param.flipped_triangles",
                each_chart(&|c, _| c.stretch.flipped.to_string()),
            ),
            ("param.domain", each_chart(&|c, _| c.domain().to_string())),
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
        .chain(
            (self.chart_count() > 1)
                .then(|| ("source.parts".to_string(), self.chart_count().to_string())),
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
    // Each stage's mesh is dropped once the next has its own copy (a 1M-face mesh is 26 MB a copy, and the peak of
    // a conversion comes later, with these still held).
    let (mesh, cleaning) = clean(raw);
    let (mesh, repaired) = if opts.repair {
        let repaired = repair(&mesh);
        drop(mesh);
        repaired
    } else {
        (mesh, RepairReport::default())
    };
    let parts = if opts.largest_component {
        vec![validate(&mesh, true)?]
    } else {
        validate_parts(&mesh)?
    };
    drop(mesh);
    if parts.len() == 1 {
        let original = parts.into_iter().next().expect("one part");
        let conversion = convert_in_frame(&original, colour, None, opts, progress)?;
        let n = conversion.image.n();
        let positions = conversion.image.positions();
        let lossless = remesh(n, &positions, Some(&conversion.sideband.fuse_map()));
        let remesh_psnr = surface_distance(&original.mesh, &lossless, REMESH_SAMPLES, 1).psnr();
        let folded_quads = folded_quads(n, &positions);
        return Ok(ConvertedMesh {
            source: source.to_string(),
            cleaning,
            repair: repaired,
            original,
            conversion,
            remesh_psnr,
            folded_quads,
            seconds: start.elapsed().as_secs_f64(),
            extra_parts: Vec::new(),
        });
    }
    // Several parts: one chart each, all in the frame of the whole mesh, sized for the same area per sample.
    let all: Vec<[f64; 3]> = parts
        .iter()
        .flat_map(|p| p.mesh.positions.iter().copied())
        .collect();
    let frame = Frame::fit(&all, 12)?;
    let areas: Vec<f64> = parts
        .iter()
        .map(|p| crate::metric::surface_area(&p.mesh))
        .collect();
    let largest = areas.iter().copied().fold(0.0, f64::max);
    let faces: usize = parts.iter().map(|p| p.faces).sum();
    let most_faces = parts[0].faces as f64;
    let mut converted = Vec::with_capacity(parts.len());
    let mut done = 0;
    for (p, &area) in parts.into_iter().zip(&areas) {
        let by_area = if largest > 0.0 { area / largest } else { 1.0 };
        let size = chart_size(opts.size, by_area.max(p.faces as f64 / most_faces));
        let popts = ConvertOptions { size, ..*opts };
        let (lo, share) = (done as f64 / faces as f64, p.faces as f64 / faces as f64);
        let conversion = convert_in_frame(&p, None, Some(frame), &popts, &mut |stage, f| {
            progress(stage, lo + share * f)
        })?;
        done += p.faces;
        let n = conversion.image.n();
        let folded = folded_quads(n, &conversion.image.positions());
        converted.push(ConvertedPart {
            original: p,
            conversion,
            folded_quads: folded,
        });
    }
    let lossless: Vec<Mesh> = converted
        .iter()
        .map(|c| {
            let n = c.conversion.image.n();
            remesh(
                n,
                &c.conversion.image.positions(),
                Some(&c.conversion.sideband.fuse_map()),
            )
        })
        .collect();
    let mut converted = converted.into_iter();
    let first = converted.next().expect("several parts");
    let mut c = ConvertedMesh {
        source: source.to_string(),
        cleaning,
        repair: repaired,
        original: first.original,
        conversion: first.conversion,
        remesh_psnr: 0.0,
        folded_quads: first.folded_quads,
        seconds: 0.0,
        extra_parts: converted.collect(),
    };
    c.remesh_psnr = surface_distance(
        &c.original_mesh(),
        &Mesh::concat(&lossless),
        REMESH_SAMPLES,
        1,
    )
    .psnr();
    c.seconds = start.elapsed().as_secs_f64();
    Ok(c)
}
