//! The measurements of `gimcodec rd`: per (mesh, size, parametrization, coder), dedicated encodes at each target,
//! prefixes of one long encode at the same sizes and the lossless point, each measured with the paper's metric.

use super::RdArgs;
use anyhow::Result;
use gimcodec::evaluate::{evaluate, Sampling};
use gimcodec::image::GeometryImage;
use gimcodec::{decode, encode, DecodeOptions, EncodeInput, EncodeOptions, Mesh, Rate, Sideband};
use std::time::Instant;

/// One measured point.
#[derive(Clone, Debug)]
pub(super) struct Row {
    pub mesh: String,
    pub size: usize,
    pub param: String,
    pub coder: String,
    /// "dedicated" (an encode at this rate), "prefix" (a cut of one long encode) or "lossless".
    pub mode: &'static str,
    pub target: usize,
    pub bytes: usize,
    pub bpv: f64,
    pub psnr: f64,
    pub image_psnr: f64,
    pub encode_s: f64,
    pub decode_s: f64,
}

pub(super) struct Converted {
    pub image: GeometryImage,
    pub sideband: Sideband,
}

impl Converted {
    /// The geometry image with its sideband and nothing else (the normal map would take part of every budget).
    pub fn input(&self) -> EncodeInput<'_> {
        EncodeInput {
            sideband: Some(&self.sideband),
            ..EncodeInput::new(&self.image)
        }
    }
}

/// How well one conversion samples its mesh (issue 10's fold metric).
#[derive(Clone, Debug)]
pub(super) struct ConversionStats {
    pub mesh: String,
    pub size: usize,
    pub param: String,
    /// `disk` or `octahedral` (what `auto` chose).
    pub domain: &'static str,
    pub cut_paths: usize,
    pub stretch_l2: f64,
    pub stretch_linf: f64,
    pub flipped: usize,
    pub folded_quads: usize,
}

impl ConversionStats {
    pub fn fold_percent(&self) -> f64 {
        100.0 * self.folded_quads as f64 / ((self.size - 1) * (self.size - 1)) as f64
    }
}

pub(super) fn config_name(size: usize, param: &str, coder: &str) -> String {
    format!("{size} {param} {coder}")
}

/// The fused full-resolution mesh of `conv` coded at `bytes` (or losslessly), for thumbnails.
pub(super) fn encode_decode(
    conv: &Converted,
    bytes: usize,
    lossless: bool,
    contexts: bool,
) -> Result<Mesh> {
    let input = EncodeInput {
        sideband: Some(&conv.sideband),
        ..EncodeInput::new(&conv.image)
    };
    let mut opts = EncodeOptions::at(if lossless {
        Rate::Lossless
    } else {
        Rate::Bytes(bytes)
    });
    opts.coder.contexts = contexts;
    let file = encode(&input, &opts)?;
    Ok(decode(&file, &DecodeOptions::default())?
        .surface(true)
        .into_level(0)?
        .into_mesh())
}

/// Dedicated encodes at each target, prefixes of one long encode at the same sizes, and the lossless point.
#[allow(clippy::too_many_arguments)]
pub(super) fn sweep(
    a: &RdArgs,
    original: &Mesh,
    vertices: usize,
    name: &str,
    size: usize,
    param: &str,
    coder: &str,
    conv: &Converted,
    targets: &[usize],
) -> Result<Vec<Row>> {
    let contexts = coder == "context";
    // Geometry only: the normal map would take part of every budget and blur the comparison.
    let input = EncodeInput {
        sideband: Some(&conv.sideband),
        ..EncodeInput::new(&conv.image)
    };
    let opts = |rate| {
        let mut o = EncodeOptions::at(rate);
        o.coder.contexts = contexts;
        o
    };
    let max_target = targets.iter().copied().max().unwrap_or(0);
    let long = encode(&input, &opts(Rate::Bytes(max_target.max(1024))))?;
    let mut jobs: Vec<(&'static str, usize)> = targets
        .iter()
        .flat_map(|&t| [("dedicated", t), ("prefix", t)])
        .collect();
    jobs.push(("lossless", 0));
    let measure = |(mode, target): (&'static str, usize)| -> Result<Option<Row>> {
        let t0 = Instant::now();
        let file = match mode {
            "prefix" => long[..target.min(long.len())].to_vec(),
            "lossless" => encode(&input, &opts(Rate::Lossless))?,
            _ => match encode(&input, &opts(Rate::Bytes(target))) {
                Ok(f) => f,
                Err(gimcodec::Error::BudgetTooSmall { .. }) => return Ok(None), // below the fixed overhead
                Err(e) => return Err(e.into()),
            },
        };
        let encode_s = t0.elapsed().as_secs_f64();
        let sampling = Sampling::new(a.samples, 1);
        let e = match evaluate(original, &conv.image, &file, sampling) {
            Ok(e) => e,
            Err(gimcodec::Error::Format(_)) if mode == "prefix" => return Ok(None), // a cut inside the header
            Err(e) => return Err(e.into()),
        };
        Ok(Some(Row {
            mesh: name.to_string(),
            size,
            param: param.to_string(),
            coder: coder.to_string(),
            mode,
            target,
            bytes: file.len(),
            bpv: file.len() as f64 * 8.0 / vertices as f64,
            psnr: e.mesh_psnr,
            image_psnr: e.image_psnr,
            encode_s,
            decode_s: e.decode_seconds,
        }))
    };
    let results: Vec<Result<Option<Row>>> = if a.jobs <= 1 {
        jobs.iter().map(|&j| measure(j)).collect()
    } else {
        let next = std::sync::atomic::AtomicUsize::new(0);
        let slots: Vec<std::sync::Mutex<Option<Result<Option<Row>>>>> =
            jobs.iter().map(|_| std::sync::Mutex::new(None)).collect();
        std::thread::scope(|s| {
            for _ in 0..a.jobs {
                s.spawn(|| loop {
                    let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    if k >= jobs.len() {
                        break;
                    }
                    let r = measure(jobs[k]);
                    *slots[k].lock().expect("result slot") = Some(r);
                });
            }
        });
        slots
            .into_iter()
            .map(|m| m.into_inner().expect("result slot").expect("every job ran"))
            .collect()
    };
    let mut rows = Vec::new();
    for r in results {
        if let Some(row) = r? {
            rows.push(row);
        }
    }
    // A prefix only means something next to a dedicated encode of the same size (below the fixed overhead there is
    // none).
    let dedicated: Vec<usize> = rows
        .iter()
        .filter(|r| r.mode == "dedicated")
        .map(|r| r.target)
        .collect();
    rows.retain(|r| r.mode != "prefix" || dedicated.contains(&r.target));
    Ok(rows)
}
