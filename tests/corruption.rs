//! A corruption sweep over the conformance files: every truncation, and thousands of bit flips, byte insertions
//! and deletions. Each decode must return an image or an error — the test fails on any panic.

use gimcodec::codec::{decode, DecodeOptions};
use gimcodec::container::Limits;
use std::path::Path;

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

fn opts() -> DecodeOptions {
    DecodeOptions {
        limits: Limits {
            max_n: 1025,
            max_alloc: 64 << 20,
        },
        ..Default::default()
    }
}

#[test]
fn every_truncation_decodes_or_errors() {
    let mut ok = 0;
    let mut err = 0;
    for (name, bytes) in files() {
        for cut in 0..bytes.len() {
            match decode(&bytes[..cut], &opts()) {
                Ok(d) => {
                    // (x_trailing_data cut at its valid length is a whole, valid file.)
                    assert!(
                        d.truncated || name.starts_with("x_"),
                        "{name} cut at {cut} is not reported as cut"
                    );
                    ok += 1;
                }
                Err(_) => err += 1,
            }
        }
    }
    eprintln!("truncations: {ok} decoded, {err} errors, 0 panics");
    assert!(ok > 0 && err > 0);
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
    let (mut ok, mut err, mut tried) = (0, 0, 0);
    for (_, bytes) in files() {
        for _ in 0..1500 {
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
            tried += 1;
            match decode(&b, &opts()) {
                Ok(_) => ok += 1,
                Err(_) => err += 1,
            }
        }
    }
    eprintln!("mutations: {tried} tried, {ok} decoded, {err} errors, 0 panics");
    assert!(
        err > tried / 2,
        "most corruptions must be caught by CRCs and validation"
    );
}
