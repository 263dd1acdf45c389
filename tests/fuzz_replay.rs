//! Replays every fuzz corpus (`fuzz/corpus/TARGET/`) and every kept finding (`tests/fuzz_findings/TARGET/`)
//! through the same checks the cargo-fuzz targets run, on stable Rust and without the fuzzer: each input as it is,
//! and with its chunk CRCs made valid, as the fuzzers (which let every CRC pass) saw it.
#![cfg(feature = "convert")]

#[path = "../fuzz/checks.rs"]
mod checks;

use std::path::Path;

type Check = fn(&[u8]);

const TARGETS: [(&str, Check); 6] = [
    ("parse", checks::parse),
    ("decode", checks::decode),
    ("chunked_decode", checks::chunked_decode),
    ("sideband", checks::sideband),
    ("roundtrip", checks::roundtrip),
    ("mesh_import", checks::mesh_import),
];

fn files(dir: &Path) -> Vec<std::path::PathBuf> {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut v: Vec<_> = rd
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .collect();
    v.sort();
    v
}

/// The fuzzers run with every CRC passing (`cfg(fuzzing)`); this gives an input's chunks correct CRCs, so that the
/// replay, with CRCs checked, reaches the same code the fuzzer did.
fn with_valid_crcs(file: &[u8]) -> Vec<u8> {
    use gimcodec::container::chunk::{chunk_at, crc, END, SIGNATURE};
    let mut out = file.to_vec();
    let mut pos = SIGNATURE.len();
    while let Ok(Some(c)) = chunk_at(file, pos, 0) {
        if !c.complete || c.ty == END {
            break;
        }
        let end = pos + c.size - 4;
        let fixed = crc(&file[pos..end]);
        out[end..end + 4].copy_from_slice(&fixed.to_le_bytes());
        pos += c.size;
    }
    out
}

/// The input as the fuzzer saw it: for the `.gim` targets, with its CRCs made valid.
fn as_fuzzed(target: &str, data: &[u8]) -> Vec<u8> {
    match target {
        "parse" | "decode" => with_valid_crcs(data),
        "chunked_decode" if data.len() > 2 => {
            let mut v = data[..2].to_vec();
            v.extend(with_valid_crcs(&data[2..]));
            v
        }
        _ => data.to_vec(),
    }
}

fn replay(root: &str) -> usize {
    let base = Path::new(env!("CARGO_MANIFEST_DIR")).join(root);
    let mut total = 0;
    let mut failures = Vec::new();
    for (target, check) in TARGETS {
        for f in files(&base.join(target)) {
            let data = std::fs::read(&f).unwrap();
            let fuzzed = as_fuzzed(target, &data);
            for input in [&data, &fuzzed] {
                if std::panic::catch_unwind(|| check(input)).is_err() {
                    failures.push(f.display().to_string());
                }
            }
            total += 1;
        }
    }
    assert!(
        failures.is_empty(),
        "{} inputs fail: {failures:?}",
        failures.len()
    );
    total
}

#[test]
fn fuzz_corpora_replay_cleanly() {
    let n = replay("fuzz/corpus");
    eprintln!("replayed {n} corpus inputs");
    assert!(n > 100, "the committed corpora are missing ({n} inputs)");
}

#[test]
fn fuzz_findings_stay_fixed() {
    let n = replay("tests/fuzz_findings");
    eprintln!("replayed {n} findings");
    // tests/fuzz_findings/README.md lists four; a replay of none would pass on a missing folder.
    assert!(
        n >= 4,
        "only {n} fuzz findings found in tests/fuzz_findings"
    );
}

#[test]
#[ignore = "debugging aid: GIM_REPLAY=path cargo test --test fuzz_replay one -- --ignored --nocapture"]
fn one() {
    let p = std::env::var("GIM_REPLAY").unwrap();
    let data = std::fs::read(&p).unwrap();
    checks::chunked_decode(&as_fuzzed("chunked_decode", &data));
}
