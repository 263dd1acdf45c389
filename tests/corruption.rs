//! A corruption sweep over the conformance files: every truncation, and thousands of bit flips, byte insertions
//! and deletions. Each decode must return an image or a clear error, never panic, and stay under a memory bound
//! (a counting allocator tracks this thread's peak live bytes); the incremental decoder, fed the same bytes in
//! pieces, must agree with the whole-file decoder. Counts and the slowest decode are printed.

use gimcodec::decode::Decoder;
use gimcodec::Limits;
use gimcodec::{decode, DecodeOptions, Decoded};
use std::path::Path;
use std::time::{Duration, Instant};

mod common;
use common::peak::{self, peak_during};

#[global_allocator]
static GLOBAL: peak::Tracking = peak::Tracking;

fn files() -> Vec<(String, Vec<u8>)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("corpus/conformance");
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "gim"))
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().to_string(),
                std::fs::read(&p).unwrap(),
            )
        })
        .filter(|(_, b)| b.len() <= 4096)
        .collect();
    v.sort();
    v
}

const MAX_ALLOC: u64 = 64 << 20;

fn opts() -> DecodeOptions {
    DecodeOptions::default().with_limits(Limits::new(1025, MAX_ALLOC))
}

#[derive(Default)]
struct Tally {
    tried: usize,
    decoded: usize,
    errors: usize,
    panics: Vec<String>,
    peak: usize,
    slowest: Duration,
}

impl Tally {
    /// Decodes `bytes` under a panic guard, measuring time and this thread's peak live heap.
    fn decode(&mut self, what: &str, bytes: &[u8]) -> Option<gimcodec::Result<Decoded>> {
        self.tried += 1;
        let start = Instant::now();
        let (r, peak) = peak_during(|| std::panic::catch_unwind(|| decode(bytes, &opts())));
        self.slowest = self.slowest.max(start.elapsed());
        self.peak = self.peak.max(peak);
        assert!(
            peak as u64 <= MAX_ALLOC + 16 * bytes.len() as u64,
            "{what}: {peak} bytes live at once, over the {MAX_ALLOC}-byte limit"
        );
        match r {
            Ok(r) => {
                if r.is_ok() {
                    self.decoded += 1;
                } else {
                    self.errors += 1;
                }
                Some(r)
            }
            Err(_) => {
                self.panics.push(what.to_string());
                None
            }
        }
    }

    fn report(&self, name: &str) {
        eprintln!(
            "{name}: {} inputs, {} decoded, {} errors, {} panics; peak heap {:.1} MB, slowest decode {:.1} ms",
            self.tried,
            self.decoded,
            self.errors,
            self.panics.len(),
            self.peak as f64 / 1e6,
            self.slowest.as_secs_f64() * 1e3
        );
        assert!(self.panics.is_empty(), "panics on: {:?}", self.panics);
    }
}

/// The incremental decoder, fed in 37-byte pieces, must give what the whole-file decoder gave.
fn agrees_in_pieces(what: &str, bytes: &[u8], whole: &gimcodec::Result<Decoded>) {
    let mut d = Decoder::new(opts());
    let fed = bytes.chunks(37).try_for_each(|p| d.feed(p).map(|_| ()));
    let pieces = fed.and_then(|()| d.decode());
    match (whole, &pieces) {
        (Ok(a), Ok(b)) => assert!(
            a.image.grid == b.image.grid && a.stats == b.stats,
            "{what}: pieces differ"
        ),
        (Err(a), Err(b)) => assert_eq!(a.to_string(), b.to_string(), "{what}"),
        _ => panic!(
            "{what}: whole {:?}, pieces {:?}",
            whole.is_ok(),
            pieces.is_ok()
        ),
    }
}

#[test]
fn every_truncation_decodes_or_errors() {
    let mut t = Tally::default();
    for (name, bytes) in files() {
        for cut in 0..bytes.len() {
            let what = format!("{name} cut at {cut}");
            let Some(r) = t.decode(&what, &bytes[..cut]) else {
                continue;
            };
            if let Ok(d) = &r {
                // (x_trailing_data cut at its valid length is a whole, valid file.)
                assert!(
                    d.truncated || name.starts_with("x_"),
                    "{what} is not reported as cut"
                );
            }
            if cut % 5 == 0 {
                agrees_in_pieces(&what, &bytes[..cut], &r);
            }
        }
    }
    t.report("truncations");
    assert!(t.decoded > 0 && t.errors > 0);
}

#[test]
fn random_mutations_decode_or_error() {
    let mut s = 0x9E3779B97F4A7C15u64;
    let mut rnd = |m: usize| {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s % m as u64) as usize
    };
    let mut t = Tally::default();
    for (name, bytes) in files() {
        for k in 0..1500 {
            let mut b = bytes.clone();
            for _ in 0..1 + rnd(3) {
                match rnd(3) {
                    0 => {
                        let i = rnd(b.len());
                        b[i] ^= 1 << rnd(8);
                    }
                    1 => {
                        let i = rnd(b.len() + 1);
                        b.insert(i, rnd(256) as u8);
                    }
                    _ if b.len() > 1 => {
                        let i = rnd(b.len());
                        b.remove(i);
                    }
                    _ => {}
                }
            }
            let what = format!("{name} mutation {k}");
            let Some(r) = t.decode(&what, &b) else {
                continue;
            };
            if k % 10 == 0 {
                agrees_in_pieces(&what, &b, &r);
            }
        }
    }
    t.report("mutations");
    assert!(
        t.errors > t.tried / 2,
        "most corruptions must be caught by CRCs and validation"
    );
}

#[test]
fn headers_claiming_enormous_sizes_are_refused_before_allocating() {
    let bytes = std::fs::read(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("corpus/conformance/x_huge_n.gim"),
    )
    .unwrap();
    let mut t = Tally::default();
    for limits in [Limits::default(), opts().limits] {
        let (r, peak) =
            peak_during(|| decode(&bytes, &DecodeOptions::default().with_limits(limits)));
        let e = r.unwrap_err();
        assert!(matches!(e, gimcodec::Error::LimitsExceeded(_)), "{e}");
        assert!(peak < 1 << 20, "{peak} bytes allocated before refusing");
        t.tried += 1;
        t.errors += 1;
    }
    // Every n from the format's largest down: refused or decoded, never more than the limit allocated.
    let mut file = bytes.clone();
    for n in [65537u32, 16385, 8193, 4097, 2049, 1025] {
        gimcodec_patch_n(&mut file, n);
        let _ = t.decode(&format!("n = {n}"), &file);
    }
    t.report("huge headers");
}

/// Rewrites the HEAD's n (the sideband dropped, as it is for another n) and fixes the chunk's CRC.
fn gimcodec_patch_n(file: &mut Vec<u8>, n: u32) {
    use gimcodec::container::chunk::{split_chunks, write_chunk, HEAD, SIGNATURE};
    let head = split_chunks(file).unwrap()[0];
    let mut h = gimcodec::container::GeometryHeader::parse(head.data).unwrap();
    h.stream.n = n as usize;
    h.sideband = None;
    let mut out = SIGNATURE.to_vec();
    write_chunk(&mut out, HEAD, &h.to_bytes());
    out.extend_from_slice(&file[head.offset + head.size..]);
    *file = out;
}
