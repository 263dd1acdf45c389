//! Files measured against the meshes they came from with the paper's metric (PSNR of the symmetric rms surface
//! distance over the original's bounding-box diagonal), and the search built on it: the smallest file that reaches
//! a PSNR. `gimcodec encode --psnr`, `gimcodec rd`, the demo and the examples all measure through here.

use crate::decode::{decode, DecodeOptions};
use crate::encode::{encode, EncodeInput, EncodeOptions, Rate};
use crate::error::{param, Error, Result};
use crate::image::{image_psnr, GeometryImage};
use crate::mesh::Mesh;
use crate::metric::surface_distance;
use std::time::Instant;

/// How the metric samples the surfaces: area-uniform points on each, `samples` each way, from `seed`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub struct Sampling {
    pub samples: usize,
    pub seed: u64,
}

impl Sampling {
    pub const fn new(samples: usize, seed: u64) -> Self {
        Sampling { samples, seed }
    }
}

impl Default for Sampling {
    /// 200,000 points each way: PSNR to about ±0.02 dB on the corpus.
    fn default() -> Self {
        Sampling {
            samples: 200_000,
            seed: 1,
        }
    }
}

/// One file measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Evaluation {
    /// Bytes of the file (or prefix) measured.
    pub bytes: usize,
    /// The paper's PSNR of the fused full-resolution mesh against the original, in dB.
    pub mesh_psnr: f64,
    /// PSNR of the decoded 12-bit samples against the encoded ones.
    pub image_psnr: f64,
    /// The bytes were a cut file (a prefix of a longer one).
    pub truncated: bool,
    /// Seconds spent decoding (the file to samples, before the mesh and the metric).
    pub decode_seconds: f64,
}

/// Decodes `file` (whole or any prefix that holds the header), fuses the cut, remeshes the full-resolution grid and
/// measures it against `original`; `source` is the image that was encoded.
pub fn evaluate(
    original: &Mesh,
    source: &GeometryImage,
    file: &[u8],
    sampling: Sampling,
) -> Result<Evaluation> {
    if sampling.samples == 0 {
        return param("the metric needs at least one sample");
    }
    let start = Instant::now();
    let opts = DecodeOptions {
        normal_map: false,
        ..Default::default()
    };
    let d = decode(file, &opts)?;
    let decode_seconds = start.elapsed().as_secs_f64();
    if d.image.n() != source.n() {
        return param(format!(
            "the file holds a {0}×{0} image, the source is {1}×{1}",
            d.image.n(),
            source.n()
        ));
    }
    let image_psnr = image_psnr(&source.grid, &d.image.grid);
    let mesh = d.mesh(true, 0)?;
    let mesh_psnr = surface_distance(original, &mesh, sampling.samples, sampling.seed).psnr();
    Ok(Evaluation {
        bytes: file.len(),
        mesh_psnr,
        image_psnr,
        truncated: d.truncated,
        decode_seconds,
    })
}

/// A file found by [`smallest_reaching`], with its measurement.
#[derive(Debug, Clone)]
pub struct Reached {
    pub file: Vec<u8>,
    pub evaluation: Evaluation,
}

/// The smallest file of `input` coded with `opts` (whose rate is ignored) whose mesh reaches `target_db` against
/// `original`, within about 1 % of its size; `None` when not even the lossless file reaches it.
///
/// The embedded stream does the searching: prefixes of one full-stream encode (geometry only) are decoded to find
/// the shortest that reaches the target, which costs a decode and a measurement per step but no encode; the budget
/// that prefix implies (with the normal map's share added back) is then encoded, and adjusted by a few dedicated
/// encodes, since a file closed at a budget is not byte for byte a prefix.
pub fn smallest_reaching(
    original: &Mesh,
    input: &EncodeInput<'_>,
    opts: &EncodeOptions,
    target_db: f64,
    sampling: Sampling,
) -> Result<Option<Reached>> {
    if !target_db.is_finite() {
        return param(format!("a target of {target_db} dB"));
    }
    let at = |rate: Rate, input: &EncodeInput<'_>| encode(input, &EncodeOptions { rate, ..*opts });
    let measure = |file: Vec<u8>| -> Result<Reached> {
        let evaluation = evaluate(original, input.image, &file, sampling)?;
        Ok(Reached { file, evaluation })
    };
    let geometry_only = EncodeInput {
        normal_map: None,
        ..*input
    };
    let full = at(Rate::Full, &geometry_only)?;
    let reaches = |r: &Reached| r.evaluation.mesh_psnr >= target_db;
    // Shortest reaching prefix: the full stream reaches it, so search [lo, hi] with hi always reaching.
    let whole = measure(full.clone())?;
    if !reaches(&whole) {
        let lossless = measure(at(Rate::Lossless, input)?)?;
        return Ok(reaches(&lossless).then_some(lossless));
    }
    let (mut lo, mut hi) = (16usize.min(full.len()), full.len());
    while hi > lo + hi / 200 {
        let mid = (lo + hi) / 2;
        // A prefix cut inside the header does not decode: too short.
        match measure(full[..mid].to_vec()) {
            Ok(r) if reaches(&r) => hi = mid,
            Ok(_) | Err(Error::Format(_)) => lo = mid + 1,
            Err(e) => return Err(e),
        }
    }
    // The normal map takes its share of a budget (the encoder leaves it out when the share cannot hold a segment).
    let share = if input.normal_map.is_some() {
        opts.normal_share
    } else {
        0.0
    };
    let mut high = (hi as f64 / (1.0 - share)).ceil() as usize;
    let mut best = loop {
        match at(Rate::Bytes(high), input) {
            Ok(f) => {
                let r = measure(f)?;
                if reaches(&r) {
                    break r;
                }
            }
            Err(Error::BudgetTooSmall { .. }) => {}
            Err(e) => return Err(e),
        }
        if high >= full.len() + full.len() / 2 {
            // The full stream reached the target; a budget this large holds all of it.
            let r = measure(at(Rate::Full, input)?)?;
            return Ok(reaches(&r).then_some(r));
        }
        high += high / 50 + 1;
    };
    // Down from there by dedicated encodes: a prefix and a closed file of one size differ by a few bytes.
    let mut low = hi - hi / 50;
    while high > low + high / 100 {
        let mid = (low + high) / 2;
        match at(Rate::Bytes(mid), input) {
            Ok(f) => {
                let r = measure(f)?;
                if reaches(&r) {
                    high = mid;
                    if r.file.len() < best.file.len() {
                        best = r;
                    }
                } else {
                    low = mid + 1;
                }
            }
            Err(Error::BudgetTooSmall { .. }) => low = mid + 1,
            Err(e) => return Err(e),
        }
    }
    Ok(Some(best))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analytic::Shape;
    use crate::reconstruct::remesh;

    #[test]
    fn the_smallest_file_reaching_a_psnr_reaches_it_and_a_smaller_one_does_not() {
        let (image, sideband) = Shape::Torus.geometry_image(129).unwrap();
        // The lossless image's own mesh as the original, as for a converted mesh.
        let original = remesh(129, &image.positions(), Some(&sideband.fuse_map()));
        let input = EncodeInput {
            sideband: Some(&sideband),
            ..EncodeInput::new(&image)
        };
        let sampling = Sampling {
            samples: 20_000,
            seed: 3,
        };
        let opts = EncodeOptions::default();
        let target = 60.0;
        let found = smallest_reaching(&original, &input, &opts, target, sampling)
            .unwrap()
            .expect("a torus reaches 60 dB well below lossless");
        assert!(found.evaluation.mesh_psnr >= target);
        assert_eq!(found.evaluation.bytes, found.file.len());
        assert!(!found.evaluation.truncated);
        // About 2 % smaller no longer reaches it (the search's tolerance is 1 %).
        let smaller = encode(
            &input,
            &EncodeOptions {
                rate: Rate::Bytes(found.file.len() * 97 / 100),
                ..opts
            },
        )
        .unwrap();
        let e = evaluate(&original, &image, &smaller, sampling).unwrap();
        assert!(
            e.mesh_psnr < target,
            "{} bytes still reach {}",
            smaller.len(),
            e.mesh_psnr
        );
        // Out of reach: against a slightly larger torus not even the lossless file gets to 120 dB.
        let mut larger = original.clone();
        for p in &mut larger.positions {
            *p = p.map(|c| c * 1.001);
        }
        assert!(smallest_reaching(&larger, &input, &opts, 120.0, sampling)
            .unwrap()
            .is_none());
    }

    #[test]
    fn evaluate_measures_prefixes_and_refuses_bad_sampling() {
        let (image, sideband) = Shape::Sphere.geometry_image(65).unwrap();
        let original = remesh(65, &image.positions(), Some(&sideband.fuse_map()));
        let input = EncodeInput {
            sideband: Some(&sideband),
            ..EncodeInput::new(&image)
        };
        let file = encode(&input, &EncodeOptions::at(Rate::Bytes(3000))).unwrap();
        let s = Sampling {
            samples: 10_000,
            seed: 1,
        };
        let whole = evaluate(&original, &image, &file, s).unwrap();
        let half = evaluate(&original, &image, &file[..1500], s).unwrap();
        assert!(half.truncated && !whole.truncated);
        assert!(whole.mesh_psnr > half.mesh_psnr + 3.0);
        assert!(whole.image_psnr > half.image_psnr);
        assert!(evaluate(
            &original,
            &image,
            &file,
            Sampling {
                samples: 0,
                seed: 1
            }
        )
        .is_err());
    }
}
