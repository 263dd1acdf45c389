//! Replays every fuzz corpus (`fuzz/corpus/TARGET/`) and every kept finding (`tests/fuzz_findings/TARGET/`)
//! through the same checks the cargo-fuzz targets run, on stable Rust and without the fuzzer.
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

fn replay(root: &str) -> usize {
    let base = Path::new(env!("CARGO_MANIFEST_DIR")).join(root);
    let mut total = 0;
    let mut failures = Vec::new();
    for (target, check) in TARGETS {
        for f in files(&base.join(target)) {
            let data = std::fs::read(&f).unwrap();
            if std::panic::catch_unwind(|| check(&data)).is_err() {
                failures.push(f.display().to_string());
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
}
