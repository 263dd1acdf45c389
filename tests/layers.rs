//! The library's modules form layers without circles (README, "Layout"): each top-level module of `src/` may import
//! only the modules listed for it here. A new import that breaks a layer fails this test instead of slowly turning
//! the tree back into a knot. Test modules (`#[cfg(test)]` to the end of a file) may use anything.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Module → the modules it may import. Foundations first.
const LAYERS: &[(&str, &[&str])] = &[
    ("error", &[]),
    ("crc", &[]),
    ("wavelet", &[]),
    ("entropy", &[]),
    ("limits", &["error"]),
    ("image", &["crc", "error"]),
    ("mesh", &["error"]),
    ("sideband", &["error"]),
    ("stream", &["error", "wavelet"]),
    (
        "reconstruct",
        &["crc", "error", "image", "mesh", "sideband"],
    ),
    ("render", &["mesh"]),
    // The way in.
    ("metric", &["mesh"]),
    (
        "convert",
        &[
            "error",
            "image",
            "mesh",
            "metric",
            "reconstruct",
            "sideband",
        ],
    ),
    ("coder", &["entropy", "error", "image", "stream", "wavelet"]),
    (
        "container",
        &["crc", "error", "image", "limits", "sideband", "stream"],
    ),
    (
        "encode",
        &[
            "coder",
            "container",
            "error",
            "image",
            "sideband",
            "stream",
            "wavelet",
        ],
    ),
    // The way out.
    (
        "decode",
        &[
            "coder",
            "container",
            "error",
            "image",
            "limits",
            "reconstruct",
            "sideband",
            "stream",
        ],
    ),
    (
        "export",
        &[
            "error",
            "image",
            "mesh",
            "reconstruct",
            "render",
            "sideband",
        ],
    ),
    (
        "evaluate",
        &["decode", "encode", "error", "image", "mesh", "metric"],
    ),
    // Beside the pipeline.
    ("analytic", &["error", "image", "sideband"]),
];

fn rust_files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The crate-level modules a source file names as `crate::m`, outside its test module.
fn imports(text: &str) -> BTreeSet<String> {
    let code = text.split("#[cfg(test)]").next().unwrap();
    let mut found = BTreeSet::new();
    for (at, _) in code.match_indices("crate::") {
        let rest = &code[at + 7..];
        let name: String = rest
            .chars()
            .take_while(|c| c.is_ascii_lowercase() || *c == '_')
            .collect();
        // `crate::Error`, `crate::Result`: root re-exports of `error`.
        let name = if name.is_empty() && rest.starts_with(['E', 'R']) {
            "error".to_string()
        } else if rest.starts_with('{') {
            // `use crate::{a, b}` would hide its modules from this check.
            "{grouped import: one `use crate::m` per module}".to_string()
        } else {
            name
        };
        if !name.is_empty() {
            found.insert(name);
        }
    }
    found
}

#[test]
fn modules_import_only_the_layers_below_them() {
    let table: BTreeMap<&str, BTreeSet<&str>> = LAYERS
        .iter()
        .map(|(m, deps)| (*m, deps.iter().copied().collect()))
        .collect();
    let mut files = Vec::new();
    rust_files(Path::new("src"), &mut files);
    let mut checked = 0;
    let mut wrong = Vec::new();
    for f in files {
        let rel = f.strip_prefix("src").unwrap();
        let first = rel
            .components()
            .next()
            .unwrap()
            .as_os_str()
            .to_string_lossy();
        let module = first.trim_end_matches(".rs").to_string();
        if module == "lib" || module == "bin" {
            continue;
        }
        let Some(allowed) = table.get(module.as_str()) else {
            panic!("src/{module} is not in the layer table of tests/layers.rs (and the README)");
        };
        checked += 1;
        for dep in imports(&std::fs::read_to_string(&f).unwrap()) {
            if dep != module && !allowed.contains(dep.as_str()) {
                wrong.push(format!("{} imports crate::{dep}", f.display()));
            }
        }
    }
    assert!(checked >= 30, "only {checked} source files found");
    assert!(
        wrong.is_empty(),
        "imports across layers:\n{}",
        wrong.join("\n")
    );
}

#[test]
fn the_layer_table_has_no_circles() {
    // Every module's allowed imports come before it in LAYERS, so the table is a topological order.
    let mut seen = BTreeSet::new();
    for (m, deps) in LAYERS {
        for d in *deps {
            assert!(seen.contains(d), "{m} may import {d}, which comes after it");
        }
        seen.insert(*m);
    }
}
