//! Shared by several test binaries: an analytic surface coded at a rate, and its decoded surface.
#![allow(dead_code)] // each test binary uses part of it

pub mod peak;

use gimcodec::analytic::Shape;
use gimcodec::{decode, encode, DecodeOptions, EncodeInput, EncodeOptions, Rate, Surface};

/// The `.gim` file of analytic surface `s` at n×n, with its sideband, coded at `rate`.
pub fn coded(s: Shape, n: usize, rate: Rate) -> Vec<u8> {
    let (image, sideband) = s.geometry_image(n).unwrap();
    let input = EncodeInput {
        sideband: Some(&sideband),
        ..EncodeInput::new(&image)
    };
    encode(&input, &EncodeOptions::at(rate)).unwrap()
}

/// That file decoded and fused.
pub fn coded_surface(s: Shape, n: usize, rate: Rate) -> Surface {
    decode(&coded(s, n, rate), &DecodeOptions::default())
        .unwrap()
        .into()
}
