//! `gimcodec psnr`: the paper's metric between an original and a reconstruction; `gimcodec render`: a thumbnail.

use super::{fmt_db, is_mesh, load_any_mesh};
use crate::json::obj;
use crate::output::{extension, read_input, refuse_overwriting_input, write_atomic};
use anyhow::{bail, Context, Result};
use gimcodec::render::{render as draw, render_coloured, Shading};
use gimcodec::Mesh;
use std::path::Path;

pub fn run(original: &Path, recon: &Path, samples: usize, seed: u64, json: bool) -> Result<()> {
    let (a, _) = load_any_mesh(original)?;
    let (b, meta) = load_any_mesh(recon)?;
    if a.triangles.is_empty() || b.triangles.is_empty() {
        bail!("both surfaces need triangles");
    }
    warn_if_other_source(&a, &meta);
    let d = gimcodec::metric::surface_distance(&a, &b, samples, seed);
    if json {
        let v = obj([
            ("psnr_db", d.psnr().into()),
            ("rms", d.rms().into()),
            ("rms_original_to_recon", d.rms_ab.into()),
            ("rms_recon_to_original", d.rms_ba.into()),
            ("hausdorff", d.hausdorff.into()),
            ("diagonal", d.diagonal.into()),
            ("samples", d.samples.into()),
        ]);
        outln!("{}", v.compact());
        return Ok(());
    }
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
    Ok(())
}

/// A .gim records the faces and vertices of the mesh it was converted from: comparing it with another mesh is most
/// likely a mistake, so say so (the metric is computed anyway).
fn warn_if_other_source(original: &Mesh, meta: &[(String, String)]) {
    let get = |k: &str| {
        meta.iter()
            .find(|(key, _)| key == k)
            .and_then(|(_, v)| v.parse::<usize>().ok())
    };
    // A repaired source has other counts than the file it came from; nothing to compare then.
    let repaired = meta.iter().any(|(k, _)| k == "source.repaired");
    let (Some(faces), Some(vertices), false) =
        (get("source.faces"), get("source.vertices"), repaired)
    else {
        return;
    };
    let used = {
        let mut seen = vec![false; original.positions.len()];
        original
            .triangles
            .iter()
            .flatten()
            .for_each(|&v| seen[v as usize] = true);
        seen.iter().filter(|&&s| s).count()
    };
    if faces != original.triangles.len() || vertices != used {
        eprintln!(
            "gimcodec: warning: the .gim was converted from a mesh of {faces} faces and {vertices} vertices; the \
             original given has {} faces and {used} vertices",
            original.triangles.len()
        );
    }
}

pub fn render(input: &Path, output: &Path, (w, h): (usize, usize), flat: bool) -> Result<()> {
    extension(output, &["png"])?;
    refuse_overwriting_input(output, &[input])?;
    let shading = if flat {
        Shading::Flat
    } else {
        Shading::Gouraud
    };
    // A .gim with a base colour image renders in its colours (one per welded vertex, as PLY output has them).
    let coloured = if is_mesh(input) {
        None
    } else {
        let d = gimcodec::decode(&read_input(input)?, &gimcodec::DecodeOptions::default())
            .with_context(|| format!("decoding {}", input.display()))?;
        let colour_map = d.colour_map.clone();
        let level = d.surface(true).into_level(0)?;
        colour_map.map(|cm| {
            let colours: Vec<[u8; 3]> = level
                .vertex_colours(&cm)
                .into_iter()
                .enumerate()
                .filter(|&(k, _)| level.fused_vertex(k) == k)
                .map(|(_, c)| c)
                .collect();
            (level.into_mesh(), colours)
        })
    };
    let pic = match &coloured {
        Some((mesh, colours)) => render_coloured(mesh, Some(colours), w, h, shading),
        None => draw(&load_any_mesh(input)?.0, w, h, shading),
    };
    let mesh_triangles = coloured.as_ref().map(|c| c.0.triangles.len());
    write_atomic(output, &gimcodec::export::picture_png(&pic)?)?;
    eprintln!(
        "{}: {} triangles rendered at {w}×{h}",
        output.display(),
        match mesh_triangles {
            Some(t) => format!("{t}"),
            None => "the mesh's".into(),
        }
    );
    Ok(())
}
