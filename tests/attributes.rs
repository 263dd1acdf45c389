//! Attribute images beside the geometry (`spec/gim.md` §8): a base colour image travels with a normal map, each in
//! its own group with its own share of the budget, and damage to one never touches the geometry or the other.

use gimcodec::analytic::Shape;
use gimcodec::image::{image_psnr, SampleGrid};
use gimcodec::{decode, encode, DecodeOptions, EncodeInput, EncodeOptions, Rate};

/// A colour ramp with a bright spot and fine noise: something a coder has to spend bits on.
fn colour_ramp(m: usize) -> SampleGrid {
    let mut seed = 12345u64;
    let samples = (0..m * m)
        .map(|k| {
            let (u, v) = (
                (k % m) as f64 / (m - 1) as f64,
                (k / m) as f64 / (m - 1) as f64,
            );
            let spot = (-((u - 0.3).powi(2) + (v - 0.6).powi(2)) * 40.0).exp();
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let noise = ((seed >> 40) % 48) as f64;
            [200.0 * u + noise, 200.0 * v + noise, 200.0 * spot + noise]
                .map(|c| c.round().clamp(0.0, 255.0) as u16)
        })
        .collect();
    SampleGrid::new(m, 8, samples).unwrap()
}

fn coded(rate: Rate) -> (Vec<u8>, SampleGrid, SampleGrid) {
    let (image, sideband) = Shape::Torus.geometry_image(65).unwrap();
    let normals = Shape::Torus.normal_map(64, 8).unwrap();
    let colour = colour_ramp(64);
    let input = EncodeInput {
        sideband: Some(&sideband),
        normal_map: Some(&normals),
        colour_map: Some(&colour),
        ..EncodeInput::new(&image)
    };
    let mut opts = EncodeOptions::at(rate);
    opts.coder.segment_bytes = 256;
    (encode(&input, &opts).unwrap(), normals, colour)
}

/// Offsets of the chunks of one type, from the container's own parse.
fn chunks_of(bytes: &[u8], ty: &str) -> Vec<(usize, usize)> {
    let f = gimcodec::container::parse(bytes, false, &Default::default()).unwrap();
    f.chunks
        .iter()
        .filter(|c| c.ty == ty)
        .map(|c| (c.offset, c.length as usize))
        .collect()
}

#[test]
fn lossless_colour_comes_back_exactly_beside_the_normal_map() {
    let (bytes, normals, colour) = coded(Rate::Lossless);
    let d = decode(&bytes, &DecodeOptions::default().with_strict(true)).unwrap();
    assert_eq!(d.normal_map.as_ref(), Some(&normals));
    assert_eq!(d.colour_map.as_ref(), Some(&colour));
    assert!(d.warnings.is_empty(), "{:?}", d.warnings);
    // Asked not to, the decoder leaves it out and the rest is the same.
    let without = decode(&bytes, &DecodeOptions::default().with_colour_map(false)).unwrap();
    assert!(without.colour_map.is_none());
    assert_eq!(without.image.grid, d.image.grid);
    assert_eq!(without.normal_map, d.normal_map);
}

#[test]
fn a_budget_gives_the_colour_its_share_and_more_bytes_more_quality() {
    let mut last = 0.0;
    for budget in [2000, 4000, 8000] {
        let (bytes, _, colour) = coded(Rate::Bytes(budget));
        assert!(bytes.len() <= budget, "{} > {budget}", bytes.len());
        let ndat: usize = chunks_of(&bytes, "nDAT").iter().map(|c| c.1).sum();
        let d = decode(&bytes, &DecodeOptions::default()).unwrap();
        let got = d.colour_map.expect("the colour has its share");
        let psnr = image_psnr(&colour, &got);
        eprintln!("{budget} bytes: attribute data {ndat} B, colour {psnr:.2} dB");
        // A quarter of the data each for normals and colour by default.
        assert!(ndat > budget * 4 / 10 && ndat < budget * 6 / 10, "{ndat}");
        assert!(psnr > last, "{psnr:.2} after {last:.2}");
        last = psnr;
    }
    assert!(last > 25.0, "{last:.2} dB at 8 KB");
}

#[test]
fn damage_to_the_colour_stream_drops_the_colour_alone() {
    let (bytes, normals, _) = coded(Rate::Lossless);
    let good = decode(&bytes, &DecodeOptions::default()).unwrap();
    // The colour is the second attribute group: its nDATs follow the second nHDR.
    let groups = chunks_of(&bytes, "nHDR");
    assert_eq!(groups.len(), 2);
    let (colour_data, _) = chunks_of(&bytes, "nDAT")
        .into_iter()
        .find(|c| c.0 > groups[1].0)
        .expect("a colour segment");
    let mut bad = bytes.clone();
    bad[colour_data + 4] ^= 0x40;
    let d = decode(&bad, &DecodeOptions::default()).unwrap();
    assert!(d.colour_map.is_none());
    assert_eq!(d.normal_map.as_ref(), Some(&normals));
    assert_eq!(d.image.grid, good.image.grid);
    assert!(
        d.warnings
            .iter()
            .any(|w| w.contains("dropped the base colour image")),
        "{:?}",
        d.warnings
    );
    // Cut inside the colour group: geometry and normals whole, the colour a prefix of itself.
    let cut = &bytes[..colour_data + 40];
    let d = decode(cut, &DecodeOptions::default()).unwrap();
    assert!(d.truncated);
    assert_eq!(d.image.grid, good.image.grid);
    assert_eq!(d.normal_map.as_ref(), Some(&normals));
    assert!(d.colour_map.is_some());
}

#[test]
fn colour_images_are_8_bit() {
    let (image, _) = Shape::Sphere.geometry_image(33).unwrap();
    let deep = SampleGrid::new(2, 10, vec![[0; 3]; 4]).unwrap();
    let input = EncodeInput {
        colour_map: Some(&deep),
        ..EncodeInput::new(&image)
    };
    let e = encode(&input, &EncodeOptions::at(Rate::Lossless)).unwrap_err();
    assert!(e.to_string().contains("8-bit"), "{e}");
    let bad_shares = EncodeOptions::at(Rate::Bytes(4000))
        .with_normal_share(0.5)
        .with_colour_share(0.5);
    let colour = colour_ramp(8);
    let input = EncodeInput {
        colour_map: Some(&colour),
        ..EncodeInput::new(&image)
    };
    assert!(encode(&input, &bad_shares).is_err());
}
