//! The slowest files a decoder can be handed: a valid header with 32 bit planes, contexts on, and one segment that
//! claims 2³²−1 decisions over a zero payload. Zeros decode as a run of 1-decisions whose models grow ever more
//! certain, so almost no bytes are consumed and the scan runs through every plane of every coefficient — the worst
//! case of the O(planes · 3n²) bound that `Limits::max_n` controls. Prints seconds per n.
//!
//! `cargo bench --features benchmarks --bench hostile`

use gimcodec::container::{write_file, FileParts, GeometryHeader};
use gimcodec::image::Frame;
use gimcodec::stream::{Filter, Segment, StreamParams};
use gimcodec::{decode, DecodeOptions};
use std::time::Instant;

fn hostile(n: usize, payload: usize) -> Vec<u8> {
    let header = GeometryHeader {
        version: gimcodec::container::FORMAT_VERSION,
        stream: StreamParams {
            n,
            bit_depth: 16,
            filter: Filter::Cdf97,
            levels: gimcodec::wavelet::default_levels(n),
            planes: 32,
            step: 1.0 / 16.0,
            recon_offset: 96,
            contexts: true,
            // Frames on every level: each level's approximation is computed once.
            frame_levels: gimcodec::wavelet::default_levels(n) as u8,
            tangent_weight: 7,
        },
        frame: Frame {
            origin: [0.0; 3],
            scale: 1.0,
        },
        sideband: None,
        extra_charts: Vec::new(),
    };
    let segment = (
        0,
        Segment {
            decisions: u32::MAX,
            payload: vec![0; payload],
        },
    );
    write_file(&FileParts {
        header,
        metadata: &[],
        geometry: std::slice::from_ref(&segment),
        attributes: &[],
    })
}

fn main() {
    println!("{:>6} {:>10} {:>9}  result", "n", "file B", "seconds");
    for n in [129usize, 257, 513, 1025] {
        let file = hostile(n, 4096);
        let start = Instant::now();
        let r = decode(&file, &DecodeOptions::default());
        let secs = start.elapsed().as_secs_f64();
        let what = match &r {
            Ok(d) => format!("decoded, {} decisions", d.stats.decisions),
            Err(e) => format!("error after the whole scan: {e}"),
        };
        println!("{n:>6} {:>10} {secs:>9.3}  {what}", file.len());
    }
}
