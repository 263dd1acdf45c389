//! Image files: the geometry image as a 16-bit RGB PNG (the paper's Figure 1), normal maps as PNG, and the float
//! geometry image with its sideband as OpenEXR, which `encode` reads back.

use anyhow::{bail, Context, Result};
use exr::prelude::*;
use gimcodec::image::{max_sample, Frame, GeometryImage, SampleGrid};
use gimcodec::Sideband;
use std::io::Cursor;

/// A grid as a PNG: 16-bit channels when `bit_depth` > 8, else 8-bit; values scaled to the full range.
pub fn grid_png(grid: &SampleGrid) -> Result<Vec<u8>> {
    use image::ImageEncoder;
    let n = grid.n as u32;
    let max = f64::from(max_sample(grid.bit_depth));
    let mut out = Vec::new();
    let enc = image::codecs::png::PngEncoder::new(&mut out);
    if grid.bit_depth > 8 {
        let data: Vec<u8> = grid
            .samples
            .iter()
            .flatten()
            .flat_map(|&v| ((f64::from(v) / max * 65535.0).round() as u16).to_ne_bytes())
            .collect();
        enc.write_image(&data, n, n, image::ExtendedColorType::Rgb16)?;
    } else {
        let data: Vec<u8> = grid
            .samples
            .iter()
            .flatten()
            .map(|&v| (f64::from(v) / max * 255.0).round() as u8)
            .collect();
        enc.write_image(&data, n, n, image::ExtendedColorType::Rgb8)?;
    }
    Ok(out)
}

const SIDEBAND_ATTR: &str = "gimSideband";
const FRAME_ATTR: &str = "gimFrame";

/// World positions as float X, Y, Z channels, with the sideband (hex) and the 12-bit frame as attributes.
pub fn write_exr(
    n: usize,
    positions: &[[f64; 3]],
    frame: &Frame,
    sideband: Option<&Sideband>,
) -> Result<Vec<u8>> {
    let chan = |c: usize, name: &str| {
        AnyChannel::new(
            name,
            FlatSamples::F32(positions.iter().map(|p| p[c] as f32).collect()),
        )
    };
    let mut attrs = LayerAttributes::named("geometry");
    if let Some(s) = sideband {
        let hex: String = s.pack().iter().map(|b| format!("{b:02x}")).collect();
        attrs.other.insert(
            Text::from(SIDEBAND_ATTR),
            AttributeValue::Text(Text::from(hex.as_str())),
        );
    }
    let f = format!(
        "{:?} {:?} {:?} {:?}",
        frame.origin[0], frame.origin[1], frame.origin[2], frame.scale
    );
    attrs.other.insert(
        Text::from(FRAME_ATTR),
        AttributeValue::Text(Text::from(f.as_str())),
    );
    let layer = Layer::new(
        (n, n),
        attrs,
        Encoding::SMALL_LOSSLESS,
        AnyChannels::sort(SmallVec::from_vec(vec![
            chan(0, "X"),
            chan(1, "Y"),
            chan(2, "Z"),
        ])),
    );
    let mut buf = Cursor::new(Vec::new());
    Image::from_layer(layer)
        .write()
        .to_buffered(&mut buf)
        .context("cannot encode the EXR image")?;
    Ok(buf.into_inner())
}

/// Reads an EXR written by `write_exr` (or any square EXR with X, Y, Z channels).
pub fn read_exr(bytes: &[u8]) -> Result<(GeometryImage, Option<Sideband>)> {
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_buffered(Cursor::new(bytes))
        .context("not a readable OpenEXR file")?;
    let layer = &image.layer_data;
    let (w, h) = (layer.size.x(), layer.size.y());
    if w != h || w < 2 {
        bail!("the EXR image is {w}×{h}; a geometry image must be square and at least 2×2");
    }
    let n = w;
    let channel = |name: &str| -> Result<Vec<f32>> {
        let c = layer
            .channel_data
            .list
            .iter()
            .find(|c| c.name.to_string().eq_ignore_ascii_case(name))
            .with_context(|| format!("the EXR image has no {name} channel"))?;
        Ok(c.sample_data.values_as_f32().collect())
    };
    let (x, y, z) = (channel("X")?, channel("Y")?, channel("Z")?);
    let positions: Vec<[f64; 3]> = (0..n * n)
        .map(|k| [x[k], y[k], z[k]].map(f64::from))
        .collect();
    let text = |key: &str| match layer.attributes.other.get(&Text::from(key)) {
        Some(AttributeValue::Text(t)) => Some(t.to_string()),
        _ => None,
    };
    let sideband = match text(SIDEBAND_ATTR) {
        Some(hex) => {
            let bytes = (0..hex.len() / 2)
                .map(|i| u8::from_str_radix(hex.get(2 * i..2 * i + 2).unwrap_or("zz"), 16))
                .collect::<std::result::Result<Vec<u8>, _>>()
                .context("the EXR sideband attribute is not hex")?;
            Some(Sideband::unpack(&bytes, n).context("the EXR sideband attribute is invalid")?)
        }
        None => None,
    };
    let frame = match text(FRAME_ATTR) {
        Some(f) => {
            let v: Vec<f64> = f
                .split_whitespace()
                .filter_map(|s| s.parse().ok())
                .collect();
            let frame = match v.as_slice() {
                [a, b, c, s] => Frame {
                    origin: [*a, *b, *c],
                    scale: *s,
                },
                _ => bail!("the EXR frame attribute {f:?} is not four numbers"),
            };
            frame.validate().map_err(anyhow::Error::msg)?;
            Some(frame)
        }
        None => None,
    };
    let image = match frame {
        Some(frame) => {
            let samples = positions.iter().map(|&p| frame.quantize(p, 12)).collect();
            GeometryImage {
                grid: SampleGrid::new(n, 12, samples)?,
                frame,
            }
        }
        None => GeometryImage::from_positions(n, &positions, 12)?,
    };
    Ok((image, sideband))
}

/// An RGB8 picture as a PNG.
pub fn picture_png(p: &gimcodec::render::Picture) -> Result<Vec<u8>> {
    use image::ImageEncoder;
    let mut out = Vec::new();
    image::codecs::png::PngEncoder::new(&mut out).write_image(
        &p.rgb,
        p.width as u32,
        p.height as u32,
        image::ExtendedColorType::Rgb8,
    )?;
    Ok(out)
}
