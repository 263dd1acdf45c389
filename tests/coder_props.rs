//! Property tests of the coder on arbitrary small images of any size n ≥ 2 (not only 2^k + 1): lossless is exact,
//! a budget is never exceeded, a prefix never decodes to more than the whole, and what the encoder says a file decodes
//! to is what it decodes to.

use gimcodec::image::{image_psnr, Frame, GeometryImage, SampleGrid};
use gimcodec::CoderOptions;
use gimcodec::{
    decode, encode, encode_and_reconstruct, DecodeOptions, EncodeInput, EncodeOptions, Rate,
};
use proptest::prelude::*;

fn arb_image() -> impl Strategy<Value = GeometryImage> {
    (2usize..24, 1u8..=12, any::<bool>()).prop_flat_map(|(n, bits, smooth)| {
        let max = (1u32 << bits) - 1;
        prop::collection::vec(prop::array::uniform3(0..=max as u16), n * n).prop_map(
            move |mut samples| {
                if smooth {
                    // Smooth ramps plus a little noise, like a geometry image.
                    for (k, s) in samples.iter_mut().enumerate() {
                        let (i, j) = ((k % n) as u32, (k / n) as u32);
                        for c in 0..3 {
                            let ramp = (i * (c as u32 + 1) * 37 + j * 53) % (max + 1);
                            s[c] = ((ramp + u32::from(s[c]) / 64).min(max)) as u16;
                        }
                    }
                }
                GeometryImage {
                    grid: SampleGrid::new(n, bits, samples).unwrap(),
                    frame: Frame {
                        origin: [0.0; 3],
                        scale: 1.0,
                    },
                    fine: None,
                }
            },
        )
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn lossless_round_trip_is_exact(image in arb_image(), contexts in any::<bool>()) {
        let opts = EncodeOptions::at(Rate::Lossless).with_coder(CoderOptions::default().with_contexts(contexts));
        let bytes = encode(&EncodeInput::new(&image), &opts).unwrap();
        let d = decode(&bytes, &DecodeOptions::default().with_strict(true)).unwrap();
        prop_assert_eq!(&d.image.grid, &image.grid);
    }

    #[test]
    fn budgets_hold_and_prefixes_degrade_gracefully(image in arb_image(), budget in 120usize..1500) {
        let opts = EncodeOptions::at(Rate::Bytes(budget));
        let bytes = encode(&EncodeInput::new(&image), &opts).unwrap();
        prop_assert!(bytes.len() <= budget);
        let full = decode(&bytes, &DecodeOptions::default()).unwrap();
        // Two thirds of the file, but at least signature and HEAD chunk: a tiny image's file is little more than
        // its header.
        let head = &gimcodec::container::chunk::split_chunks(&bytes).unwrap()[0];
        let cut = (bytes.len() * 2 / 3).max(head.offset + head.size);
        let half = decode(&bytes[..cut], &DecodeOptions::default()).unwrap();
        prop_assert!(half.stats.decisions <= full.stats.decisions);
        // Gracefully: the prefix is an image of the same grid, no better than the whole file (an embedded stream's
        // later decisions refine, they do not undo).
        prop_assert_eq!(half.image.n(), image.n());
        let (p_half, p_full) = (image_psnr(&image.grid, &half.image.grid), image_psnr(&image.grid, &full.image.grid));
        prop_assert!(p_half <= p_full + 0.5, "prefix {} dB, whole {} dB", p_half, p_full);
    }

    /// The samples `encode_and_reconstruct` finds from the encoder's state are the decoder's, at a budget that cuts
    /// the stream anywhere (mid-plane, mid-block, between a significance and its sign), with and without contexts
    /// and local frames, lossy and lossless; and the bytes are `encode`'s.
    #[test]
    fn the_encoders_reconstruction_is_the_decoded_image(
        image in arb_image(),
        budget in 100usize..3000,
        contexts in any::<bool>(),
        frames in any::<bool>(),
        rate in 0u8..4,
    ) {
        let coder = CoderOptions::default()
            .with_contexts(contexts)
            .with_frame_levels(if frames { 2 } else { 0 });
        let rate = match rate {
            0 => Rate::Bytes(budget),
            1 => Rate::Bpp(budget as f64 / 1000.0),
            2 => Rate::Lossless,
            _ => Rate::Full,
        };
        let opts = EncodeOptions::at(rate).with_coder(coder);
        let input = EncodeInput::new(&image);
        let file = match encode_and_reconstruct(&input, &opts) {
            Ok(f) => f,
            // A budget below a tiny image's fixed cost.
            Err(gimcodec::Error::BudgetTooSmall { .. }) => return Ok(()),
            Err(e) => panic!("{e}"),
        };
        prop_assert_eq!(&file.bytes, &encode(&input, &opts).unwrap());
        let d = decode(&file.bytes, &DecodeOptions::default().with_strict(true)).unwrap();
        prop_assert_eq!(file.decoded.as_ref(), Some(&d.image.grid));
    }
}
