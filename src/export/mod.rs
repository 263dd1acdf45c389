//! Writing what was decoded: meshes as Wavefront OBJ and binary little-endian PLY; with feature `gltf` a mip level
//! with its normal map as glTF 2.0; with `png` geometry images, normal maps and rendered pictures as PNG; with
//! `exr` the float geometry image and its sideband as OpenEXR (and reading it back); the samples as raw planar
//! 16-bit words, for image codecs to compare with.

#[cfg(feature = "exr")]
mod exr;
#[cfg(feature = "gltf")]
mod gltf;
#[cfg(feature = "png")]
mod png;

#[cfg(feature = "exr")]
pub use exr::{read_exr, write_exr};
#[cfg(feature = "gltf")]
pub use gltf::Gltf;
#[cfg(feature = "png")]
pub use png::{grid_png, picture_png};

use crate::image::SampleGrid;
use crate::mesh::Mesh;
use std::io::{self, Write};

/// The samples as raw planar 16-bit little-endian words, all of x, then y, then z, row by row: what
/// `opj_compress -i image.rawl -F n,n,3,12,u` reads (`.raw` would be big-endian).
pub fn planar_rawl(grid: &SampleGrid) -> Vec<u8> {
    let mut b = Vec::with_capacity(grid.samples().len() * 6);
    for c in 0..3 {
        for s in grid.samples() {
            b.extend_from_slice(&s[c].to_le_bytes());
        }
    }
    b
}

pub fn write_obj<W: Write>(mesh: &Mesh, mut w: W) -> io::Result<()> {
    writeln!(w, "# gimcodec {}", env!("CARGO_PKG_VERSION"))?;
    for p in &mesh.positions {
        writeln!(w, "v {} {} {}", p[0], p[1], p[2])?;
    }
    for t in &mesh.triangles {
        writeln!(w, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1)?;
    }
    w.flush()
}

pub fn write_ply<W: Write>(mesh: &Mesh, w: W) -> io::Result<()> {
    write_ply_coloured(mesh, None, w)
}

/// `write_ply` with an sRGB colour per vertex (`red`, `green`, `blue` as uchar properties, as MeshLab and Blender
/// read them). `colours` must have one entry per vertex.
pub fn write_ply_coloured<W: Write>(
    mesh: &Mesh,
    colours: Option<&[[u8; 3]]>,
    mut w: W,
) -> io::Result<()> {
    if colours.is_some_and(|c| c.len() != mesh.positions.len()) {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            "one colour per vertex is needed",
        ));
    }
    write!(
        w,
        "ply\nformat binary_little_endian 1.0\ncomment gimcodec {}\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\n{}element face {}\nproperty list uchar uint vertex_indices\nend_header\n",
        env!("CARGO_PKG_VERSION"),
        mesh.positions.len(),
        if colours.is_some() {
            "property uchar red\nproperty uchar green\nproperty uchar blue\n"
        } else {
            ""
        },
        mesh.triangles.len()
    )?;
    // Records go out through a small staging buffer, a few thousand at a time: no copy of the whole body in memory,
    // and each record is assembled whole and appended once (appending field by field was a third of the time).
    const RECORDS: usize = 4096;
    let mut buf = Vec::with_capacity(RECORDS * 16);
    // binary32 like Draco's and most tools' PLY: 24 significant bits, far finer than the 12-bit samples.
    for (k, chunk) in mesh.positions.chunks(RECORDS).enumerate() {
        buf.clear();
        for (v, p) in chunk.iter().enumerate() {
            let mut rec = [0u8; 15];
            for (c, &x) in p.iter().enumerate() {
                rec[4 * c..4 * c + 4].copy_from_slice(&(x as f32).to_le_bytes());
            }
            match colours {
                Some(colours) => {
                    rec[12..].copy_from_slice(&colours[k * RECORDS + v]);
                    buf.extend_from_slice(&rec);
                }
                None => buf.extend_from_slice(&rec[..12]),
            }
        }
        w.write_all(&buf)?;
    }
    for chunk in mesh.triangles.chunks(RECORDS) {
        buf.clear();
        for t in chunk {
            let mut rec = [3u8; 13];
            for (c, &v) in t.iter().enumerate() {
                rec[1 + 4 * c..5 + 4 * c].copy_from_slice(&v.to_le_bytes());
            }
            buf.extend_from_slice(&rec);
        }
        w.write_all(&buf)?;
    }
    w.flush()
}
