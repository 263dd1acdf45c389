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

/// Wavefront OBJ: `v x y z` with each coordinate the shortest decimal that reads back as the same binary32 (the
/// precision PLY carries, far finer than the 12-bit samples), then `f a b c` with 1-based indices.
pub fn write_obj<W: Write>(mesh: &Mesh, mut w: W) -> io::Result<()> {
    writeln!(w, "# gimcodec {}", env!("CARGO_PKG_VERSION"))?;
    let mut buf = Vec::new();
    write_staged(&mut w, &mesh.positions, &mut buf, |buf, _, p| {
        buf.push(b'v');
        for &x in p {
            buf.push(b' ');
            push_f32(buf, x as f32);
        }
        buf.push(b'\n');
    })?;
    write_staged(&mut w, &mesh.triangles, &mut buf, |buf, _, t| {
        buf.push(b'f');
        for &v in t {
            buf.push(b' ');
            push_u64(buf, u64::from(v) + 1);
        }
        buf.push(b'\n');
    })?;
    w.flush()
}

/// Writes one record per item, `put(buf, index, item)` appending it, through `buf` a few thousand records at a
/// time: no copy of the whole body in memory, and no formatting or write call per record through the writer (one
/// per line was most of the time of a decode to .obj, one per field a third of a decode to .ply).
fn write_staged<W: Write, T>(
    w: &mut W,
    items: &[T],
    buf: &mut Vec<u8>,
    put: impl Fn(&mut Vec<u8>, usize, &T),
) -> io::Result<()> {
    const RECORDS: usize = 4096;
    for (k, chunk) in items.chunks(RECORDS).enumerate() {
        buf.clear();
        for (v, item) in chunk.iter().enumerate() {
            put(buf, k * RECORDS + v, item);
        }
        w.write_all(buf)?;
    }
    Ok(())
}

/// Appends `v` in decimal.
fn push_u64(buf: &mut Vec<u8>, mut v: u64) {
    let mut digits = [0u8; 20];
    let mut k = digits.len();
    loop {
        k -= 1;
        digits[k] = b'0' + (v % 10) as u8;
        v /= 10;
        if v == 0 {
            break;
        }
    }
    buf.extend_from_slice(&digits[k..]);
}

/// Appends `x` as the shortest decimal that reads back as `x` (an exponent where it is very small or large, as
/// `strtod` and every OBJ reader parse).
fn push_f32(buf: &mut Vec<u8>, x: f32) {
    if x.is_finite() {
        buf.extend_from_slice(ryu::Buffer::new().format_finite(x).as_bytes());
    } else {
        // Positions are finite; an overflow to infinity still writes something readers reject loudly.
        buf.extend_from_slice(if x.is_nan() {
            b"nan"
        } else if x > 0.0 {
            b"inf"
        } else {
            b"-inf"
        });
    }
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
    let mut buf = Vec::new();
    // binary32 like Draco's and most tools' PLY: 24 significant bits, far finer than the 12-bit samples.
    write_staged(&mut w, &mesh.positions, &mut buf, |buf, k, p| {
        let mut rec = [0u8; 15];
        for (c, &x) in p.iter().enumerate() {
            rec[4 * c..4 * c + 4].copy_from_slice(&(x as f32).to_le_bytes());
        }
        // Each record is assembled whole and appended once.
        match colours {
            Some(colours) => {
                rec[12..].copy_from_slice(&colours[k]);
                buf.extend_from_slice(&rec);
            }
            None => buf.extend_from_slice(&rec[..12]),
        }
    })?;
    write_staged(&mut w, &mesh.triangles, &mut buf, |buf, _, t| {
        let mut rec = [3u8; 13];
        for (c, &v) in t.iter().enumerate() {
            rec[1 + 4 * c..5 + 4 * c].copy_from_slice(&v.to_le_bytes());
        }
        buf.extend_from_slice(&rec);
    })?;
    w.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every coordinate reads back as the binary32 PLY would carry, with std's parser (what readers use), across
    /// magnitudes that need an exponent; indices are 1-based.
    #[test]
    fn obj_coordinates_read_back_as_their_binary32() {
        let values = [
            0.0, -0.0, 1.0, -2.5, 0.1, 1e-7, -3.4e-12, 123456.79, 6.02e23, 0.17881198,
        ];
        let positions: Vec<[f64; 3]> = values
            .chunks(2)
            .map(|v| [v[0], v[1], v[0] * 3.0 + v[1]])
            .collect();
        let mesh = Mesh {
            triangles: vec![[0, 1, 2], [2, 3, 4]],
            positions,
        };
        let mut out = Vec::new();
        write_obj(&mesh, &mut out).unwrap();
        let text = String::from_utf8(out).unwrap();
        let mut lines = text.lines().skip(1);
        for p in &mesh.positions {
            let line = lines.next().unwrap();
            let got: Vec<f32> = line
                .strip_prefix("v ")
                .unwrap()
                .split(' ')
                .map(|s| s.parse().unwrap())
                .collect();
            let want: Vec<f32> = p.iter().map(|&x| x as f32).collect();
            assert_eq!(
                got.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                want.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                "{line}"
            );
        }
        assert_eq!(lines.next(), Some("f 1 2 3"));
        assert_eq!(lines.next(), Some("f 3 4 5"));
        assert_eq!(lines.next(), None);
    }

    #[test]
    fn decimal_indices() {
        for v in [0u64, 7, 10, 99, 1000, 4_294_967_296, u64::MAX] {
            let mut b = Vec::new();
            push_u64(&mut b, v);
            assert_eq!(String::from_utf8(b).unwrap(), v.to_string());
        }
    }
}
