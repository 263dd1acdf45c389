//! `gimcodec decode`: a .gim (whole or cut) to a mesh, a glTF asset, an EXR or a PNG, at any mip level.

use super::write_mesh;
use crate::cli::DecodeArgs;
use crate::output::{
    extension, read_input, refuse_overwriting_input, write_atomic, write_atomic_with,
};
use anyhow::{Context, Result};
use gimcodec::export::{self, Gltf};
use gimcodec::{decode, DecodeOptions, Limits};

pub fn run(a: DecodeArgs) -> Result<()> {
    let ext = extension(
        &a.output,
        &["obj", "ply", "glb", "gltf", "exr", "png", "rawl"],
    )?;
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
    let wants_normal_map =
        matches!(ext.as_str(), "glb" | "gltf") || a.normal_map.is_some() || a.hash;
    let d = decode(
        &bytes,
        &DecodeOptions::default()
            .with_strict(a.strict)
            .with_normal_map(wants_normal_map)
            // The base colour goes into glTF (a texture) and PLY (vertex colours) only.
            .with_colour_map(matches!(ext.as_str(), "glb" | "gltf" | "ply"))
            .with_limits(Limits::new(a.max_n, a.max_memory.saturating_mul(1 << 20))),
    )
    .with_context(|| format!("decoding {}", a.input.display()))?;
    for w in &d.warnings {
        eprintln!("gimcodec: warning: {w}");
    }
    if d.chart_count() > 1 {
        return write_charts(&a, &ext, d, bytes.len());
    }
    if d.sideband.is_none() && !a.no_fuse {
        eprintln!("gimcodec: note: the file has no sideband, so the cut cannot be fused");
    }
    // What is printed and written besides the level, kept before the decoded samples go to the surface.
    let (normal_map, colour_map, frame, stats, truncated) = (
        d.normal_map.clone(),
        d.colour_map.clone(),
        d.image.frame,
        d.stats,
        d.truncated,
    );
    let surface = d.into_surface(!a.no_fuse);
    // The images (.exr, .png, .rawl) of level 0 are the surface's own samples and positions: no triangles needed.
    if a.level == 0 && matches!(ext.as_str(), "exr" | "png" | "rawl") && !a.hash {
        let out = image_file(
            &ext,
            surface.positions(),
            &frame,
            surface.sideband(),
            &surface.image().grid,
        )?;
        write_atomic(&a.output, &out)?;
        write_normal_map(&a, normal_map.as_ref())?;
        print_decoded(&a, bytes.len(), truncated, stats);
        return Ok(());
    }
    let level = surface.into_level(a.level)?;
    if a.level > 0 {
        eprintln!("level {}: {}×{} samples", a.level, level.n(), level.n());
    }
    if a.hash {
        outln!("{}", level.render_buffers(normal_map.as_ref())?.hash_line());
    }
    let out = match ext.as_str() {
        "glb" | "gltf" => {
            let asset = Gltf::with_colour(&level, normal_map.as_ref(), colour_map.as_ref())?;
            eprintln!(
                "glTF: {} vertices, {} triangles{}{}",
                level.vertex_count(),
                level.index_count() / 3,
                match &normal_map {
                    Some(m) => format!(", {0}×{0} tangent-space normal texture", m.n()),
                    None => ", no normal map in the file so no normal texture".into(),
                },
                match &colour_map {
                    Some(m) => format!(", {0}×{0} base colour texture", m.n()),
                    None => String::new(),
                }
            );
            if ext == "glb" {
                write_atomic_with(&a.output, |w| asset.write_glb(w))?;
                None
            } else {
                Some(asset.to_gltf_json().into_bytes())
            }
        }
        "obj" | "ply" => {
            // PLY carries the base colour as vertex colours, one per welded vertex (kept samples in raster order).
            let colours = colour_map.as_ref().filter(|_| ext == "ply").map(|cm| {
                level
                    .vertex_colours(cm)
                    .into_iter()
                    .enumerate()
                    .filter(|&(k, _)| level.fused_vertex(k) == k)
                    .map(|(_, c)| c)
                    .collect::<Vec<_>>()
            });
            let mesh = level.into_mesh();
            print_mesh(&mesh, a.topology, "");
            match &colours {
                Some(c) => {
                    write_atomic_with(&a.output, |w| export::write_ply_coloured(&mesh, Some(c), w))?
                }
                None => write_mesh(&a.output, &mesh, &ext)?,
            }
            None
        }
        _ => Some(image_file(
            &ext,
            level.positions(),
            &frame,
            level.sideband(),
            &level.image().grid,
        )?),
    };
    if let Some(out) = out {
        write_atomic(&a.output, &out)?;
    }
    write_normal_map(&a, normal_map.as_ref())?;
    print_decoded(&a, bytes.len(), truncated, stats);
    Ok(())
}

/// The bytes of an image output (.exr, .rawl, else .png) of a surface or level.
fn image_file(
    ext: &str,
    positions: &[[f64; 3]],
    frame: &gimcodec::Frame,
    sideband: Option<&gimcodec::Sideband>,
    grid: &gimcodec::SampleGrid,
) -> Result<Vec<u8>> {
    Ok(match ext {
        "exr" => export::write_exr(grid.n(), positions, frame, sideband)?,
        "rawl" => export::planar_rawl(grid),
        _ => export::grid_png(grid)?,
    })
}

/// `--normal-map`: the file's normal map as a PNG, or a note that it has none.
fn write_normal_map(a: &DecodeArgs, normal_map: Option<&gimcodec::SampleGrid>) -> Result<()> {
    if let Some(p) = &a.normal_map {
        match normal_map {
            Some(nm) => write_atomic(p, &export::grid_png(nm)?)?,
            None => eprintln!(
                "gimcodec: note: the file has no normal map; {} not written",
                p.display()
            ),
        }
    }
    Ok(())
}

/// A file of several charts (one per part of a mesh) to one mesh holding every part.
fn write_charts(a: &DecodeArgs, ext: &str, d: gimcodec::Decoded, read: usize) -> Result<()> {
    if !matches!(ext, "obj" | "ply" | "glb" | "gltf") {
        anyhow::bail!(
            "{} holds {} charts (one per part of a mesh): decode it to .obj, .ply, .glb or .gltf; {} output takes one chart",
            a.input.display(),
            d.chart_count(),
            ext
        );
    }
    if matches!(ext, "glb" | "gltf") {
        let (charts, truncated, stats) = (d.chart_count(), d.truncated, d.stats);
        let b = d.render_buffers(a.level)?;
        let asset = Gltf::from_render_buffers(
            &b,
            &format!("{charts} geometry image charts, level {}", a.level),
        )?;
        eprintln!(
            "glTF: {} vertices, {} triangles in {charts} charts (no textures: files of several charts carry none)",
            b.positions.len() / 3,
            b.indices.len() / 3
        );
        if ext == "glb" {
            write_atomic_with(&a.output, |w| asset.write_glb(w))?;
        } else {
            write_atomic(&a.output, asset.to_gltf_json().as_bytes())?;
        }
        print_decoded(a, read, truncated, stats);
        return Ok(());
    }
    let mesh = d.mesh(!a.no_fuse, a.level)?;
    if a.hash {
        outln!("{}", d.clone().render_buffers(a.level)?.hash_line());
    }
    print_mesh(
        &mesh,
        a.topology,
        &format!(" in {} charts", d.chart_count()),
    );
    write_mesh(&a.output, &mesh, ext)?;
    print_decoded(a, read, d.truncated, d.stats);
    Ok(())
}

/// The decoded mesh's size (and its topology with `--topology`); `parts` follows the triangle count.
fn print_mesh(mesh: &gimcodec::Mesh, topology: bool, parts: &str) {
    if topology {
        let t = mesh.topology();
        eprintln!(
            "mesh: {} vertices, {} triangles{parts}, {} boundary edges, {} boundary loops, Euler characteristic {}{}",
            t.vertices,
            t.faces,
            t.boundary_edges,
            t.boundary_loops,
            t.euler,
            // The genus of a union of parts says nothing: each part has its own.
            t.genus()
                .filter(|_| parts.is_empty())
                .map(|g| format!(", genus {g}"))
                .unwrap_or_default()
        );
    } else {
        eprintln!(
            "mesh: {} vertices, {} triangles{parts}",
            mesh.positions.len(),
            mesh.triangles.len()
        );
    }
}

/// What was decoded: bytes read of the file, whether it was cut, decisions.
fn print_decoded(
    a: &DecodeArgs,
    read: usize,
    truncated: bool,
    stats: gimcodec::decode::StreamStats,
) {
    eprintln!(
        "{}: decoded {} of {} bytes{}, {} decisions{}",
        a.output.display(),
        read,
        std::fs::metadata(&a.input).map(|m| m.len()).unwrap_or(0),
        if truncated {
            " (cut file: progressive decode)"
        } else {
            ""
        },
        stats.decisions,
        if stats.complete {
            ", every bit plane"
        } else {
            ""
        }
    );
}
