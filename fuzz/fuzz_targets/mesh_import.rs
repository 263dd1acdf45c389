#![no_main]
//! Any bytes as an OBJ, PLY, OFF or STL file (the first byte picks the format): parsing, cleaning and validation
//! return a mesh or an error, never a panic.

use gimcodec::mesh::{clean, read_mesh, validate, MeshFormat};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&pick, rest)) = data.split_first() else { return };
    let format = [MeshFormat::Obj, MeshFormat::Ply, MeshFormat::Off, MeshFormat::Stl][usize::from(pick % 4)];
    if let Ok(mesh) = read_mesh(rest, format) {
        if mesh.positions.len() > 100_000 || mesh.triangles.len() > 100_000 {
            return;
        }
        let (m, _) = clean(&mesh);
        let _ = validate(&m, pick & 0x80 != 0);
    }
});
