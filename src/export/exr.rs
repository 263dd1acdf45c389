//! OpenEXR: the float geometry image (world positions as X, Y, Z channels) with its sideband and 12-bit frame as
//! attributes, which `read_exr` (and `gimcodec encode`) read back.

use crate::error::{Error, Result};
use crate::image::{Frame, GeometryImage, SampleGrid};
use crate::sideband::Sideband;
use exr::prelude::*;
use std::io::Cursor;

fn bad(msg: impl Into<String>) -> Error {
    Error::Picture(msg.into())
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
    // The frame goes with the image's attributes and the sideband with the layer's: the exr crate keeps each set in
    // a HashMap and writes it in the map's order, so two custom attributes in one set would come out in a different
    // order from run to run.
    let mut image = Image::from_layer(layer);
    image.attributes.other.insert(
        Text::from(FRAME_ATTR),
        AttributeValue::Text(Text::from(f.as_str())),
    );
    let mut buf = Cursor::new(Vec::new());
    image
        .write()
        .to_buffered(&mut buf)
        .map_err(|e| bad(format!("cannot encode the EXR image: {e}")))?;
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
        .map_err(|e| bad(format!("not a readable OpenEXR file: {e}")))?;
    let layer = &image.layer_data;
    let (w, h) = (layer.size.x(), layer.size.y());
    if w != h || w < 2 {
        return Err(bad(format!(
            "the EXR image is {w}×{h}; a geometry image must be square and at least 2×2"
        )));
    }
    let n = w;
    let channel = |name: &str| {
        layer
            .channel_data
            .list
            .iter()
            .find(|c| c.name.to_string().eq_ignore_ascii_case(name))
            .ok_or_else(|| bad(format!("the EXR image has no {name} channel")))
            .and_then(|c| match c.sample_data.len() {
                len if len == n * n => Ok(&c.sample_data),
                len => Err(bad(format!(
                    "the EXR image's {name} channel holds {len} samples, not {n}×{n} (a subsampled channel?)"
                ))),
            })
    };
    // Float channels as they are (what `write_exr` writes), others converted: reading each sample through the
    // storage's type match was a tenth of an encode from .exr.
    fn floats(c: &FlatSamples) -> std::borrow::Cow<'_, [f32]> {
        match c {
            FlatSamples::F32(v) => std::borrow::Cow::Borrowed(v.as_slice()),
            other => std::borrow::Cow::Owned(other.values_as_f32().collect()),
        }
    }
    let (x, y, z) = (
        floats(channel("X")?),
        floats(channel("Y")?),
        floats(channel("Z")?),
    );
    // The points one at a time, straight from the channels: copies of them were half the memory the read touched.
    let points = || {
        x.iter()
            .zip(y.iter())
            .zip(z.iter())
            .map(|((&x, &y), &z)| [x, y, z].map(f64::from))
    };
    // Either set: gimcodec before 0.2 wrote both attributes with the layer.
    let text = |key: &str| {
        let key = Text::from(key);
        match layer
            .attributes
            .other
            .get(&key)
            .or(image.attributes.other.get(&key))
        {
            Some(AttributeValue::Text(t)) => Some(t.to_string()),
            _ => None,
        }
    };
    let sideband = match text(SIDEBAND_ATTR) {
        Some(hex) => {
            let bytes = (0..hex.len() / 2)
                .map(|i| u8::from_str_radix(hex.get(2 * i..2 * i + 2).unwrap_or("zz"), 16))
                .collect::<std::result::Result<Vec<u8>, _>>()
                .map_err(|_| bad("the EXR sideband attribute is not hex"))?;
            Some(
                Sideband::unpack(&bytes, n)
                    .map_err(|e| bad(format!("the EXR sideband attribute is invalid: {e}")))?,
            )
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
                _ => {
                    return Err(bad(format!(
                        "the EXR frame attribute {f:?} is not four numbers"
                    )))
                }
            };
            frame
                .validate()
                .map_err(|e| bad(format!("the EXR frame attribute: {e}")))?;
            Some(frame)
        }
        None => None,
    };
    let image = match frame {
        Some(frame) => {
            let samples = points().map(|p| frame.quantize(p, 12)).collect();
            GeometryImage {
                grid: SampleGrid::new(n, 12, samples)?,
                frame,
                fine: None,
            }
        }
        None => GeometryImage::from_positions(n, &points().collect::<Vec<_>>(), 12)?,
    };
    Ok((image, sideband))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analytic::Shape;

    #[test]
    fn the_same_image_always_writes_the_same_bytes_and_reads_back() {
        let (image, sideband) = Shape::Torus.geometry_image(17).unwrap();
        let write = || write_exr(17, &image.positions(), &image.frame, Some(&sideband)).unwrap();
        let first = write();
        // Attribute order once depended on a HashMap's random seed: eight writes would have differed.
        for _ in 0..7 {
            assert!(write() == first);
        }
        let (back, sb) = read_exr(&first).unwrap();
        assert_eq!(back, image);
        assert_eq!(sb.as_ref(), Some(&sideband));
    }

    /// A half-float EXR (another tool's) is read too, through the conversion the float channels skip.
    #[test]
    fn half_float_channels_are_read() {
        let n = 9;
        let value = |k: usize, c: usize| (k * 3 + c) as f32 / 64.0;
        let chan = |c: usize, name: &str| {
            AnyChannel::new(
                name,
                FlatSamples::F16((0..n * n).map(|k| f16::from_f32(value(k, c))).collect()),
            )
        };
        let layer = Layer::new(
            (n, n),
            LayerAttributes::named("geometry"),
            Encoding::UNCOMPRESSED,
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
            .unwrap();
        let (image, sideband) = read_exr(&buf.into_inner()).unwrap();
        assert!(sideband.is_none());
        assert_eq!(image.n(), n);
        // Multiples of 1/64 below 4 are exact in half floats; 12-bit quantization keeps them within a step.
        let step = image.frame.scale;
        for (k, p) in image.positions().iter().enumerate() {
            for c in 0..3 {
                assert!(
                    (p[c] - f64::from(value(k, c))).abs() <= step,
                    "sample {k}, channel {c}"
                );
            }
        }
    }
}
