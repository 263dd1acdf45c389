#![no_main]
//! Arbitrary small geometry images: lossless encoding decodes to the same samples, and a byte budget is never
//! exceeded.

use gimcodec::codec::{decode, encode, DecodeOptions, EncodeInput, EncodeOptions, Rate};
use gimcodec::image::{Frame, GeometryImage, SampleGrid};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if data.len() < 4 {
        return;
    }
    let n = 2 + usize::from(data[0] % 31);
    let bits = 1 + data[1] % 12;
    let max = (1u32 << bits) - 1;
    let body = &data[4..];
    let samples: Vec<[u16; 3]> = (0..n * n)
        .map(|k| [0, 1, 2].map(|c| u16::from(*body.get(3 * k + c).unwrap_or(&0)) % (max as u16 + 1)))
        .collect();
    let image = GeometryImage { grid: SampleGrid::new(n, bits, samples).unwrap(), frame: Frame { origin: [0.0; 3], scale: 1.0 } };
    let input = EncodeInput::new(&image);
    let lossless = encode(&input, &EncodeOptions { rate: Rate::Lossless, ..Default::default() }).unwrap();
    assert_eq!(decode(&lossless, &DecodeOptions::default()).unwrap().image.grid, image.grid);
    let budget = 120 + usize::from(u16::from_le_bytes([data[2], data[3]]) % 4000);
    if let Ok(f) = encode(&input, &EncodeOptions { rate: Rate::Bytes(budget), ..Default::default() }) {
        assert!(f.len() <= budget);
        decode(&f, &DecodeOptions::default()).unwrap();
    }
});
