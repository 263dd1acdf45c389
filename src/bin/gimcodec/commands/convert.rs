//! `gimcodec convert`: a mesh to a lossless geometry image (.gim with its normal map and metadata, .exr, .png);
//! `gimcodec check`: whether a mesh can become one, and optionally what converting it would cost.

use super::{conversion_quality, convert_mesh, Source};
use crate::cli::{ConvertArgs, GridSize, MeshArgs};
use crate::output::{extension, refuse_overwriting_input, write_atomic};
use anyhow::{bail, Context, Result};
use gimcodec::{encode, export, EncodeOptions, Rate};
use std::path::Path;

pub fn run(a: ConvertArgs) -> Result<()> {
    let ext = extension(&a.output, &["gim", "exr", "png"])?;
    refuse_overwriting_input(&a.output, &[&a.mesh])?;
    let normals = a.output.with_extension("normals.png");
    refuse_overwriting_input(&normals, &[&a.mesh])?;
    let colour = a.output.with_extension("colour.png");
    refuse_overwriting_input(&colour, &[&a.mesh])?;
    let GridSize::Fixed(n) = a.mesh_opts.size else {
        bail!("convert needs a --size (2^k + 1, e.g. 257); auto is for encode with a budget or --psnr");
    };
    if ext != "gim" && !a.mesh_opts.largest_component {
        // Known before converting: EXR and PNG hold one geometry image, so a mesh of several parts cannot go there.
        let raw = gimcodec::mesh::load(&a.mesh)
            .with_context(|| format!("reading {}", a.mesh.display()))?;
        let (mesh, _) = gimcodec::mesh::clean(&raw);
        let mesh = if a.mesh_opts.strict {
            mesh
        } else {
            gimcodec::mesh::repair(&mesh).0
        };
        if let Ok(parts) = gimcodec::mesh::validate_parts(&mesh) {
            if parts.len() > 1 {
                bail!(
                    "{} has {} parts, one chart each: write a .gim ({} holds one geometry image), or pass --largest-component",
                    a.mesh.display(),
                    parts.len(),
                    ext.to_uppercase()
                );
            }
        }
    }
    let src = Source::from_conversion(convert_mesh(&a.mesh, &a.mesh_opts, n)?);
    let charts = src.chart_inputs();
    let bytes = match ext.as_str() {
        "exr" => export::write_exr(
            n,
            &src.image.positions(),
            &src.image.frame,
            src.sideband.as_ref(),
        )?,
        "png" => export::grid_png(&src.image.grid)?,
        _ => encode(
            &src.input(&src.metadata(true), &charts),
            &EncodeOptions::at(Rate::Lossless),
        )?,
    };
    write_atomic(&a.output, &bytes)?;
    // The normal map also goes out as a picture beside the output (it is inside the .gim as well, for one chart).
    if let Some(nm) = src.normal_map.as_ref().filter(|_| charts.is_empty()) {
        write_atomic(&normals, &export::grid_png(nm)?)?;
        eprintln!("normal map: {} ({}×{})", normals.display(), nm.n(), nm.n());
    }
    if let Some(cm) = src.colour_map.as_ref().filter(|_| charts.is_empty()) {
        write_atomic(&colour, &export::grid_png(cm)?)?;
        eprintln!("base colour: {} ({}×{})", colour.display(), cm.n(), cm.n());
    }
    eprintln!("{}: {} bytes", a.output.display(), bytes.len());
    Ok(())
}

pub fn check(
    path: &Path,
    largest_component: bool,
    strict: bool,
    convert_size: Option<usize>,
) -> Result<()> {
    let start = std::time::Instant::now();
    let raw = gimcodec::mesh::load(path).with_context(|| format!("reading {}", path.display()))?;
    let (mesh, r) = gimcodec::mesh::clean(&raw);
    let (mesh, repair) = if strict {
        (mesh, gimcodec::mesh::RepairReport::default())
    } else {
        gimcodec::mesh::repair(&mesh)
    };
    let parts = if largest_component {
        vec![gimcodec::mesh::validate(&mesh, true)]
    } else {
        gimcodec::mesh::validate_parts(&mesh).map(|p| p.into_iter().map(Ok).collect())?
    }
    .into_iter()
    .collect::<Result<Vec<_>, _>>()
    .with_context(|| format!("checking {}", path.display()))?;
    let v = &parts[0];
    if parts.len() == 1 {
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
    } else {
        outln!(
            "{}: {} faces, {} vertices in {} parts (connected components), one chart each",
            path.display(),
            parts.iter().map(|p| p.faces).sum::<usize>(),
            parts.iter().map(|p| p.vertices).sum::<usize>(),
            parts.len()
        );
        const SHOWN: usize = 12;
        for (k, p) in parts.iter().enumerate().take(SHOWN) {
            outln!(
                "  part {k}: {} faces, {} vertices, genus {}, {} boundary loops, Euler characteristic {}",
                p.faces,
                p.vertices,
                p.genus,
                p.boundary_loops,
                p.euler
            );
        }
        if parts.len() > SHOWN {
            outln!(
                "  … {} more parts, {} faces in all",
                parts.len() - SHOWN,
                parts[SHOWN..].iter().map(|p| p.faces).sum::<usize>()
            );
        }
    }
    outln!(
        "  cleaning: {} welded, {} unreferenced and {} degenerate dropped, {} duplicate faces dropped, {} zero-area faces kept",
        r.welded,
        r.unreferenced,
        r.degenerate,
        r.duplicate,
        r.zero_area
    );
    if !strict {
        outln!("  repair: {}", repair.summary());
    }
    outln!(
        "  orientation: {} faces flipped{}; {:.2} s",
        parts.iter().map(|p| p.flipped_faces).sum::<usize>(),
        if v.dropped_faces > 0 {
            format!("; {} faces of smaller components dropped", v.dropped_faces)
        } else {
            String::new()
        },
        start.elapsed().as_secs_f64()
    );
    if let Some(size) = convert_size {
        let opts = MeshArgs {
            size: GridSize::Fixed(size),
            param: crate::cli::ParamArg::Auto,
            largest_component,
            strict,
            normal_map_size: 64,
            relax_steps: gimcodec::convert::ConvertOptions::default().relax_steps,
            texture: None,
            no_colour: true,
        };
        let c =
            gimcodec::convert::convert_mesh("", &raw, &opts.convert_options(size), &mut |_, _| {})
                .with_context(|| format!("converting {}", path.display()))?;
        outln!(
            "  conversion at {size}×{size}: {}{} cut-paths, {}; {:.2} s{}",
            if c.conversion.octahedral {
                "spherical (octahedral cut), "
            } else {
                ""
            },
            c.conversion.cut_paths,
            conversion_quality(&c),
            c.seconds,
            if c.extra_parts.is_empty() {
                String::new()
            } else {
                format!(" (chart 0; {} charts in all)", c.chart_count())
            }
        );
    }
    Ok(())
}
