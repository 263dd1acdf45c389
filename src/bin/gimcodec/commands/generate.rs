//! `gimcodec generate`: a built-in analytic surface as a lossless .gim, an .exr or a .png.

use crate::cli::ShapeArg;
use crate::output::{extension, write_atomic};
use anyhow::Result;
use gimcodec::{encode, export, EncodeInput, EncodeOptions, Rate};
use std::path::Path;

pub fn run(surface: ShapeArg, n: usize, output: &Path, normal_map: Option<usize>) -> Result<()> {
    let s = surface.shape();
    let ext = extension(output, &["gim", "exr", "png"])?;
    let (image, sideband) = s.geometry_image(n)?;
    let bytes = match ext.as_str() {
        "exr" => export::write_exr(n, &image.positions(), &image.frame, Some(&sideband))?,
        "png" => export::grid_png(&image.grid)?,
        _ => {
            let nm = normal_map.map(|m| s.normal_map(m, 8)).transpose()?;
            let meta = super::demo::surface_metadata(s);
            let input = EncodeInput {
                sideband: Some(&sideband),
                normal_map: nm.as_ref(),
                metadata: &meta,
                ..EncodeInput::new(&image)
            };
            encode(&input, &EncodeOptions::at(Rate::Lossless))?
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
