//! Shared by the test binaries: analytic surfaces coded at a rate, their decoded surfaces, and the real meshes of
//! `corpus/meshes` (a missing one fails the test that asked for it).
#![allow(dead_code)] // each test binary uses part of it

pub mod peak;

use gimcodec::analytic::Shape;
use gimcodec::{
    decode, encode, CoderOptions, DecodeOptions, EncodeInput, EncodeOptions, Rate, Surface,
};
use std::path::PathBuf;

/// The `.gim` file of analytic surface `s` at n×n, with its sideband, coded at `rate`.
pub fn coded(s: Shape, n: usize, rate: Rate) -> Vec<u8> {
    coded_with(s, n, rate, CoderOptions::default())
}

/// `coded` with other coder options.
pub fn coded_with(s: Shape, n: usize, rate: Rate, coder: CoderOptions) -> Vec<u8> {
    let (image, sideband) = s.geometry_image(n).unwrap();
    let input = EncodeInput {
        sideband: Some(&sideband),
        ..EncodeInput::new(&image)
    };
    encode(&input, &EncodeOptions::at(rate).with_coder(coder)).unwrap()
}

/// The path of a real test mesh in `corpus/meshes` (`name` may name a subfolder, as `bad/cow.obj`); panics when the
/// file is not there, so no test passes on missing data.
pub fn corpus_mesh_path(name: &str) -> PathBuf {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("corpus/meshes")
        .join(name);
    assert!(
        p.is_file(),
        "{} is missing (corpus/meshes belongs to the repository)",
        p.display()
    );
    p
}

/// A corpus mesh read, cleaned and validated.
#[cfg(feature = "convert")]
pub fn corpus_mesh(name: &str) -> gimcodec::mesh::Validated {
    let raw =
        gimcodec::mesh::load(&corpus_mesh_path(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
    let (mesh, _) = gimcodec::mesh::clean(&raw);
    gimcodec::mesh::validate(&mesh, false).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// That file decoded and fused.
pub fn coded_surface(s: Shape, n: usize, rate: Rate) -> Surface {
    decode(&coded(s, n, rate), &DecodeOptions::default())
        .unwrap()
        .into()
}
