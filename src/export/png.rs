//! PNG pictures: a geometry image as 16-bit RGB (the paper's Figure 1), a normal map as 8-bit RGB, a rendered
//! picture.

use crate::error::{Error, Result};
use crate::image::{max_sample, SampleGrid};
use crate::render::Picture;
use image::ImageEncoder;

fn png_error(e: image::ImageError) -> Error {
    Error::Picture(format!("cannot encode the PNG: {e}"))
}

/// A grid as a PNG: 16-bit channels when `bit_depth` > 8, else 8-bit; values scaled to the full range.
pub fn grid_png(grid: &SampleGrid) -> Result<Vec<u8>> {
    let n = grid.n() as u32;
    let max = f64::from(max_sample(grid.bit_depth()));
    let mut out = Vec::new();
    let enc = image::codecs::png::PngEncoder::new(&mut out);
    if grid.bit_depth() > 8 {
        let data: Vec<u8> = grid
            .samples()
            .iter()
            .flatten()
            .flat_map(|&v| ((f64::from(v) / max * 65535.0).round() as u16).to_ne_bytes())
            .collect();
        enc.write_image(&data, n, n, image::ExtendedColorType::Rgb16)
            .map_err(png_error)?;
    } else {
        let data: Vec<u8> = grid
            .samples()
            .iter()
            .flatten()
            .map(|&v| (f64::from(v) / max * 255.0).round() as u8)
            .collect();
        enc.write_image(&data, n, n, image::ExtendedColorType::Rgb8)
            .map_err(png_error)?;
    }
    Ok(out)
}

/// An RGB8 picture as a PNG.
pub fn picture_png(p: &Picture) -> Result<Vec<u8>> {
    rgb8_png(&p.rgb, p.width, p.height)
}

/// Row-major RGB8 pixels as a PNG.
pub(crate) fn rgb8_png(rgb: &[u8], width: usize, height: usize) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    image::codecs::png::PngEncoder::new(&mut out)
        .write_image(
            rgb,
            width as u32,
            height as u32,
            image::ExtendedColorType::Rgb8,
        )
        .map_err(png_error)?;
    Ok(out)
}
