//! `gimcodec encode`: a geometry image or a mesh to a .gim at a rate; with `--size auto` the grid size that measures
//! best at a budget; with `--psnr` the smallest file that reaches a mesh PSNR.

use super::{convert_mesh, fmt_db, is_mesh, read_source, Source};
use crate::cli::{EncodeArgs, GridSize};
use crate::output::{extension, refuse_overwriting_input, write_atomic};
use anyhow::{bail, Result};
use gimcodec::evaluate::{evaluate, smallest_reaching, Sampling};
use gimcodec::image::image_psnr;
use gimcodec::{decode, encode, encode_and_reconstruct, DecodeOptions, Rate};

/// The metric's samples each way for the searches: enough to rank sizes and budgets to about 0.05 dB.
const SEARCH_SAMPLING: Sampling = Sampling::new(100_000, 1);

pub fn run(a: EncodeArgs) -> Result<()> {
    extension(&a.output, &["gim"])?;
    refuse_overwriting_input(&a.output, &[&a.input])?;
    // Every option is checked before a mesh is read or converted.
    a.options(a.rate.bpp.map_or(Rate::Full, Rate::Bpp))?;
    if let Some(bpv) = a.rate.bpv {
        if !(bpv.is_finite() && bpv > 0.0) {
            bail!("--bpv {bpv} must be positive");
        }
    }
    if let Some(db) = a.rate.psnr {
        return to_psnr(&a, db);
    }
    let n = match a.mesh_opts.size {
        GridSize::Auto => return best_size(&a),
        GridSize::Fixed(n) => n,
    };
    // A budget with no share for the normal map leaves it out, so it need not be decoded.
    let budgeted = a.rate.bytes.is_some() || a.rate.bpp.is_some() || a.rate.bpv.is_some();
    let mut src = read_source(
        &a.input,
        &a.mesh_opts,
        n,
        !(budgeted && a.normal_share == 0.0),
    )?;
    if budgeted && a.colour_share == 0.0 {
        src.colour_map = None;
    }
    let rate = match (a.budget(src.vertices)?, a.rate.bpp, a.rate.lossless) {
        (Some(b), ..) => Rate::Bytes(b),
        (_, Some(r), _) => Rate::Bpp(r),
        (_, _, true) => Rate::Lossless,
        _ => Rate::Full,
    };
    // Lossless and full-stream files keep the metadata; a budgeted one only when asked.
    let meta = src.metadata(a.meta || matches!(rate, Rate::Lossless | Rate::Full));
    let start = std::time::Instant::now();
    let charts = src.chart_inputs();
    let file = encode_and_reconstruct(&src.input(&meta, &charts), &a.options(rate)?)?;
    let secs = start.elapsed().as_secs_f64();
    let bytes = file.bytes;
    write_atomic(&a.output, &bytes)?;
    let n = src.image.n();
    // The image's quality from what the encoder reconstructed; a decode only where the colour's is reported too, or
    // for several charts.
    let (decoded, colour) = match (file.decoded, &src.colour_map) {
        (Some(grid), None) => (grid, String::new()),
        _ => {
            let opts = DecodeOptions::default()
                .with_normal_map(false)
                .with_colour_map(src.colour_map.is_some());
            let check = decode(&bytes, &opts)?;
            let colour = match (&src.colour_map, &check.colour_map) {
                (Some(a), Some(b)) => format!(", base colour PSNR {}", fmt_db(image_psnr(a, b))),
                (Some(_), None) => {
                    ", base colour left out (its share of the budget is too small)".into()
                }
                _ => String::new(),
            };
            (check.image.grid, colour)
        }
    };
    let samples = n * n
        + src
            .extra_charts
            .iter()
            .map(|c| c.0.n().pow(2))
            .sum::<usize>();
    let size = if src.extra_charts.is_empty() {
        format!("{n}×{n}, image PSNR")
    } else {
        format!(
            "{} charts ({n}×{n} and smaller), chart 0 image PSNR",
            1 + src.extra_charts.len()
        )
    };
    eprintln!(
        "{}: {} bytes, {:.4} bits/sample, {size} {}{colour}, {:.3} s",
        a.output.display(),
        bytes.len(),
        bytes.len() as f64 * 8.0 / samples as f64,
        fmt_db(image_psnr(&src.image.grid, &decoded)),
        secs
    );
    Ok(())
}

/// `--size auto` with `--bytes` or `--bpv`: converts at 129², 257² and 513², encodes each at the budget and keeps the
/// one with the best mesh PSNR against the input (small budgets favour small grids).
fn best_size(a: &EncodeArgs) -> Result<()> {
    if !is_mesh(&a.input) {
        bail!("--size auto needs the original mesh as input, to measure each size against it");
    }
    if a.rate.bytes.is_none() && a.rate.bpv.is_none() {
        bail!("--size auto needs a budget: --bytes N, --bpv R or --psnr DB");
    }
    let mut best: Option<(usize, f64, Vec<u8>)> = None;
    for n in [129usize, 257, 513] {
        let c = convert_mesh(&a.input, &a.mesh_opts, n)?;
        let original = c.original_mesh();
        let src = Source::from_conversion(c);
        let budget = a.budget(src.vertices)?.expect("--bytes or --bpv is set");
        let meta = src.metadata(a.meta);
        let charts = src.chart_inputs();
        let file = encode(&src.input(&meta, &charts), &a.options(Rate::Bytes(budget))?)?;
        let e = evaluate(&original, &src.image, &file, SEARCH_SAMPLING)?;
        eprintln!(
            "size {n}: {} bytes, mesh PSNR {:.2} dB",
            file.len(),
            e.mesh_psnr
        );
        if best.as_ref().is_none_or(|b| e.mesh_psnr > b.1) {
            best = Some((n, e.mesh_psnr, file));
        }
    }
    let (n, db, bytes) = best.expect("three sizes were tried");
    write_atomic(&a.output, &bytes)?;
    eprintln!(
        "{}: {} bytes at {n}×{n}, mesh PSNR {db:.2} dB (the best of 129, 257 and 513)",
        a.output.display(),
        bytes.len()
    );
    Ok(())
}

/// `--psnr DB [--size auto]`: the smallest file that reaches DB by the paper's metric, at one size or the smallest
/// over 129, 257, 513 and 1025.
fn to_psnr(a: &EncodeArgs, db: f64) -> Result<()> {
    if !is_mesh(&a.input) {
        bail!("--psnr needs the original mesh as input, to measure against it");
    }
    if !db.is_finite() {
        bail!("--psnr {db} must be a number of dB");
    }
    let sizes = match a.mesh_opts.size {
        GridSize::Auto => vec![129, 257, 513, 1025],
        GridSize::Fixed(n) => vec![n],
    };
    let opts = a.options(Rate::Full)?;
    let mut best: Option<(usize, f64, Vec<u8>)> = None;
    for n in sizes {
        let c = convert_mesh(&a.input, &a.mesh_opts, n)?;
        let original = c.original_mesh();
        let src = Source::from_conversion(c);
        let meta = src.metadata(a.meta);
        let charts = src.chart_inputs();
        match smallest_reaching(
            &original,
            &src.input(&meta, &charts),
            &opts,
            db,
            SEARCH_SAMPLING,
        )? {
            Some(r) => {
                let (len, reached) = (r.file.len(), r.evaluation.mesh_psnr);
                eprintln!("size {n}: {len} bytes reach {reached:.2} dB");
                if best.as_ref().is_none_or(|b| len < b.2.len()) {
                    best = Some((n, reached, r.file));
                }
            }
            None => eprintln!("size {n}: not even the lossless {n}×{n} image reaches {db} dB"),
        }
    }
    let Some((n, reached, bytes)) = best else {
        bail!("no size reaches {db} dB even losslessly; try --size auto or a lower target");
    };
    write_atomic(&a.output, &bytes)?;
    eprintln!(
        "{}: {} bytes at {n}×{n}, mesh PSNR {reached:.2} dB (target {db} dB)",
        a.output.display(),
        bytes.len()
    );
    Ok(())
}
