//! `gimcodec demo`: the built-in analytic surfaces through the whole codec, with a table of rate and quality.

use super::{fmt_db, write_mesh};
use crate::output::write_atomic;
use anyhow::{Context, Result};
use gimcodec::analytic::Shape;
use gimcodec::evaluate::{evaluate, Sampling};
use gimcodec::export::grid_png;
use gimcodec::image::image_psnr;
use gimcodec::{decode, encode, DecodeOptions, EncodeInput, EncodeOptions, Rate};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::Path;

const SIZES: [usize; 3] = [65, 129, 257];
const BPP: [f64; 5] = [0.05, 0.1, 0.2, 0.5, 1.0];

pub fn surface_metadata(s: Shape) -> Vec<(String, String)> {
    let (g, b) = s.topology();
    vec![
        (
            "generator".into(),
            format!("gimcodec {}", env!("CARGO_PKG_VERSION")),
        ),
        ("source".into(), format!("analytic {}", s.name())),
        ("source.genus".into(), g.to_string()),
        ("source.boundary_loops".into(), b.to_string()),
    ]
}

pub fn run(out: &Path) -> Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let total = (Shape::ALL.len() * SIZES.len() * (BPP.len() + 1)) as u64;
    let bar = ProgressBar::new(total).with_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} {msg}")
            .expect("valid progress template"),
    );
    let mut rows = Vec::new();
    for s in Shape::ALL {
        // Only the source name: at 0.05 bits/sample every byte of metadata is a byte less of geometry.
        let meta = vec![("source".to_string(), format!("analytic {}", s.name()))];
        for n in SIZES {
            let (image, sideband) = s.geometry_image(n)?;
            let input = EncodeInput {
                sideband: Some(&sideband),
                metadata: &meta,
                ..EncodeInput::new(&image)
            };
            let rates: Vec<(String, Rate)> = BPP
                .iter()
                .map(|&r| (format!("{r}bpp"), Rate::Bpp(r)))
                .chain([("lossless".to_string(), Rate::Lossless)])
                .collect();
            for (label, rate) in rates {
                bar.set_message(format!("{} {n} {label}", s.name()));
                let mut measured = Vec::new();
                for contexts in [true, false] {
                    let mut opts = EncodeOptions::at(rate);
                    opts.coder.contexts = contexts;
                    let bytes = match encode(&input, &opts) {
                        Ok(b) => b,
                        // A budget below the fixed overhead at this size: leave the row out.
                        Err(gimcodec::Error::BudgetTooSmall { .. }) => break,
                        Err(e) => return Err(e.into()),
                    };
                    let d = decode(&bytes, &DecodeOptions::default())?;
                    let psnr = image_psnr(&image.grid, &d.image.grid);
                    if contexts {
                        let stem = format!("{}-{n}-{label}", s.name());
                        write_atomic(&out.join(format!("{stem}.gim")), &bytes)?;
                        if n == 257 && (label == "0.1bpp" || label == "lossless") {
                            let mesh = d.surface(true).into_level(0)?.into_mesh();
                            write_mesh(&out.join(format!("{stem}.ply")), &mesh, "ply")?;
                        }
                        if n == 257 && label == "0.05bpp" {
                            write_atomic(
                                &out.join(format!("{stem}.png")),
                                &grid_png(&d.image.grid)?,
                            )?;
                        }
                    }
                    measured.push((bytes.len(), psnr));
                }
                if measured.len() == 2 {
                    rows.push((s.name(), n, label, measured[0], measured[1]));
                }
                bar.inc(1);
            }
            if n == 257 {
                write_atomic(
                    &out.join(format!("{}-257.png", s.name())),
                    &grid_png(&image.grid)?,
                )?;
                let nm = s.normal_map(512, 8)?;
                write_atomic(
                    &out.join(format!("{}-normals-512.png", s.name())),
                    &grid_png(&nm)?,
                )?;
            }
        }
    }
    bar.finish_and_clear();
    outln!(
        "{:<7} {:>4} {:>9} {:>8} {:>10} {:>14} {:>8} {:>14}",
        "surface",
        "n",
        "rate",
        "bytes",
        "bits/samp",
        "PSNR contexts",
        "bytes",
        "PSNR plain"
    );
    for (name, n, label, (b1, p1), (b0, p0)) in rows {
        outln!(
            "{:<7} {:>4} {:>9} {:>8} {:>10.4} {:>14} {:>8} {:>14}",
            name,
            n,
            label,
            b1,
            b1 as f64 * 8.0 / (n * n) as f64,
            fmt_db(p1),
            b0,
            fmt_db(p0)
        );
    }
    outln!(
        "\nimage-domain PSNR = 20·log10(4095 / rms sample error); files in {}",
        out.display()
    );
    mesh_demo(out)?;
    Ok(())
}

/// The whole pipeline on a built-in mesh: a procedural genus-2 solid, converted, coded at several rates and measured
/// with the paper's surface metric.
fn mesh_demo(out: &Path) -> Result<()> {
    let mesh = gimcodec::convert::holed_slab(2, 8, 12);
    let v = gimcodec::mesh::validate(&mesh, false)?;
    let n = 257;
    let start = std::time::Instant::now();
    let c = gimcodec::convert::convert(
        &v,
        &gimcodec::convert::ConvertOptions::default().with_size(n),
        &mut |_, _| {},
    )?;
    let secs = start.elapsed().as_secs_f64();
    outln!(
        "\nbuilt-in mesh: genus-2 slab, {} faces → {n}×{n} geometry image, {} cut-paths ({}), stretch efficiency {:.3}, converted in {:.2} s",
        v.faces,
        c.cut_paths,
        c.sideband.label_string(),
        c.stretch.efficiency,
        secs
    );
    let vertices = v.vertices;
    let meta = vec![
        ("source".to_string(), "built-in genus-2 slab".to_string()),
        ("source.vertices".to_string(), vertices.to_string()),
    ];
    let input = EncodeInput {
        sideband: Some(&c.sideband),
        metadata: &meta,
        ..EncodeInput::new(&c.image)
    };
    outln!(
        "{:>10} {:>8} {:>10} {:>12}",
        "rate",
        "bytes",
        "bits/vert",
        "mesh PSNR"
    );
    for (label, rate) in [
        ("1 KB", Rate::Bytes(1000)),
        ("4 KB", Rate::Bytes(4000)),
        ("16 KB", Rate::Bytes(16000)),
        ("lossless", Rate::Lossless),
    ] {
        let bytes = match encode(&input, &EncodeOptions::at(rate)) {
            Ok(b) => b,
            Err(gimcodec::Error::BudgetTooSmall { .. }) => continue,
            Err(e) => return Err(e.into()),
        };
        let psnr = evaluate(&v.mesh, &c.image, &bytes, Sampling::default())?.mesh_psnr;
        outln!(
            "{:>10} {:>8} {:>10.2} {:>12}",
            label,
            bytes.len(),
            bytes.len() as f64 * 8.0 / vertices as f64,
            fmt_db(psnr)
        );
        let stem = format!("slab-genus2-{}", label.replace(' ', ""));
        write_atomic(&out.join(format!("{stem}.gim")), &bytes)?;
        if label == "4 KB" || label == "lossless" {
            let m = decode(&bytes, &DecodeOptions::default())?
                .surface(true)
                .into_level(0)?
                .into_mesh();
            write_mesh(&out.join(format!("{stem}.ply")), &m, "ply")?;
        }
    }
    write_mesh(&out.join("slab-genus2-original.ply"), &v.mesh, "ply")?;
    write_atomic(&out.join("slab-genus2-257.png"), &grid_png(&c.image.grid)?)?;
    outln!("mesh PSNR = 20·log10(bbox diagonal / symmetric rms surface distance), 2·10^5 samples each way");
    Ok(())
}
