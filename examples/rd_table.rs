//! Rate-distortion table of the analytic surfaces: file bytes against image-domain PSNR, contexts on and off.
//! `cargo run --release --example rd_table [n]`

use gimcodec::analytic::Shape;
use gimcodec::image::image_psnr;
use gimcodec::CoderOptions;
use gimcodec::{decode, encode, DecodeOptions, EncodeInput, EncodeOptions, Rate};

fn main() -> gimcodec::Result<()> {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(257);
    println!(
        "{:<7} {:>6} {:>8} {:>14} {:>14} {:>8}",
        "surface", "n", "bytes", "PSNR contexts", "PSNR plain", "gain"
    );
    for s in Shape::ALL {
        let (image, sideband) = s.geometry_image(n)?;
        let input = EncodeInput {
            sideband: Some(&sideband),
            ..EncodeInput::new(&image)
        };
        for bytes in [300usize, 600, 1200, 2400, 4800, 9600] {
            let psnr = |contexts| -> gimcodec::Result<f64> {
                let opts = EncodeOptions::at(Rate::Bytes(bytes))
                    .with_coder(CoderOptions::default().with_contexts(contexts));
                let d = decode(&encode(&input, &opts)?, &DecodeOptions::default())?;
                Ok(image_psnr(&image.grid, &d.image.grid))
            };
            let (on, off) = (psnr(true)?, psnr(false)?);
            println!(
                "{:<7} {:>6} {:>8} {:>11.2} dB {:>11.2} dB {:>+6.2}",
                s.name(),
                n,
                bytes,
                on,
                off,
                on - off
            );
        }
        let lossless = |contexts| {
            let opts = EncodeOptions::at(Rate::Lossless)
                .with_coder(CoderOptions::default().with_contexts(contexts));
            encode(&input, &opts).map(|b| b.len())
        };
        println!(
            "{:<7} {:>6} lossless: {} bytes with contexts, {} plain",
            s.name(),
            n,
            lossless(true)?,
            lossless(false)?
        );
    }
    // How close `--bytes` lands to its budget, over a sweep of budgets on the sphere.
    let (image, sideband) = Shape::Sphere.geometry_image(n)?;
    let input = EncodeInput {
        sideband: Some(&sideband),
        ..EncodeInput::new(&image)
    };
    let (mut worst_gap, mut worst_ratio, mut count) = (0usize, 1.0f64, 0);
    for budget in (200..30_000).step_by(373) {
        let len = encode(&input, &EncodeOptions::at(Rate::Bytes(budget)))?.len();
        assert!(len <= budget);
        worst_gap = worst_gap.max(budget - len);
        worst_ratio = worst_ratio.min(len as f64 / budget as f64);
        count += 1;
    }
    println!("--bytes on sphere {n}: {count} budgets from 200 to 30000, all within budget, worst shortfall {worst_gap} bytes (size/budget ≥ {worst_ratio:.4})");
    Ok(())
}
