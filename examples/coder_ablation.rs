//! Coder ablation at equal whole-file bytes, with the paper's metric: each configuration of the coefficient coder
//! (levels, reconstruction offset, contexts, pass structure) on the same lossless geometry images.
//!
//! `cargo run --release --example coder_ablation -- MESH=LOSSLESS.gim...` where each argument pairs an original
//! mesh with its lossless conversion (`gimcodec convert MESH -o LOSSLESS.gim`, or `.exr` to compare builds whose
//! bitstreams differ). Prints fused mesh PSNR per
//! configuration and rate, and each configuration's mean difference from the default. `--default-only` runs just
//! the default, to compare two builds of the coder.

use gimcodec::evaluate::{evaluate, Sampling};
use gimcodec::CoderOptions;
use gimcodec::{decode, encode, DecodeOptions, EncodeInput, EncodeOptions, Rate};

const RATES_BPS: [f64; 6] = [0.05, 0.1, 0.25, 0.5, 1.0, 2.0];

fn configs() -> Vec<(&'static str, CoderOptions)> {
    let d = CoderOptions::default();
    let with = |f: &dyn Fn(&mut CoderOptions)| {
        let mut c = d;
        f(&mut c);
        c
    };
    vec![
        ("default", d),
        ("x y z", with(&|c| c.frame_levels = 0)),
        ("frames 3", with(&|c| c.frame_levels = 3)),
        ("tangent .375", with(&|c| c.tangent_weight = Some(5))),
        ("tangent .75", with(&|c| c.tangent_weight = Some(11))),
        ("recon 0.5", with(&|c| c.recon_offset = Some(128))),
        ("recon 0.625", with(&|c| c.recon_offset = Some(160))),
        ("recon 0.75", with(&|c| c.recon_offset = Some(192))),
        ("levels 5", with(&|c| c.levels = Some(5))),
        ("contexts off", with(&|c| c.contexts = false)),
    ]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let samples = 200_000;
    let mut configs = configs();
    // `--default-only`: just the default configuration (to compare builds of the coder); `--only NAME,NAME`: the
    // default and those.
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut meshes = Vec::new();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--default-only" => configs.truncate(1),
            "--only" => {
                let names: Vec<&str> = it.next().ok_or("--only NAME,NAME")?.split(',').collect();
                configs.retain(|(n, _)| *n == "default" || names.contains(n));
            }
            _ => meshes.push(a.clone()),
        }
    }
    let mut gains = vec![Vec::new(); configs.len()];
    for arg in &meshes {
        let (mesh, gim) = arg.split_once('=').ok_or("MESH=LOSSLESS.gim")?;
        let original = gimcodec::mesh::clean(&gimcodec::mesh::load(std::path::Path::new(mesh))?).0;
        // An .exr source holds the same image and sideband independently of the coder's bitstream, so that two
        // builds whose streams differ can be compared on one set of conversions.
        let bytes = std::fs::read(gim)?;
        let (image, sideband) = if gim.ends_with(".exr") {
            gimcodec::export::read_exr(&bytes)?
        } else {
            let d = decode(&bytes, &DecodeOptions::default())?;
            (d.image, d.sideband)
        };
        let n = image.n();
        let input = EncodeInput {
            sideband: sideband.as_ref(),
            ..EncodeInput::new(&image)
        };
        println!("\n{mesh} ({n}²): fused mesh PSNR, dB");
        print!("{:<14}", "config");
        for r in RATES_BPS {
            print!(" {:>8}", format!("{r} b/s"));
        }
        println!();
        let mut base = Vec::new();
        for (k, (name, coder)) in configs.iter().enumerate() {
            print!("{name:<14}");
            for (i, r) in RATES_BPS.iter().enumerate() {
                let opts = EncodeOptions::at(Rate::Bpp(*r))
                    .with_coder(*coder)
                    .with_normal_share(0.0);
                let file = encode(&input, &opts)?;
                let sampling = Sampling::new(samples, 3);
                let db = evaluate(&original, &image, &file, sampling)?.mesh_psnr;
                if k == 0 {
                    base.push(db);
                } else {
                    gains[k].push(db - base[i]);
                }
                print!(" {db:>8.2}");
            }
            println!();
        }
    }
    println!("\nmean difference from the default over all meshes and rates:");
    for (k, (name, _)) in configs.iter().enumerate().skip(1) {
        let g = &gains[k];
        println!(
            "{name:<14} {:+.2} dB",
            g.iter().sum::<f64>() / g.len().max(1) as f64
        );
    }
    Ok(())
}
