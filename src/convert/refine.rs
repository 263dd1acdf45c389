//! Refinement of coarse meshes before cutting. A mesh of a few large triangles leaves the parametrization nothing to
//! place: with no interior vertices the map is fixed by the boundary alone, whole corners of the square lie outside
//! every parametric triangle (a single triangle covers half the square, the rest is filled by copying samples), and
//! the surface metric of such a degenerate remesh takes seconds. Midpoint subdivision keeps the surface exactly (each
//! triangle is split into four coplanar ones) and gives the map vertices to move: a single triangle goes from 85.5
//! to 91.6 dB of lossless PSNR and from 9.5 to 0.3 s, a 12-triangle box from 74.7 to 77.9 dB (257², this machine).

use crate::mesh::Mesh;

/// Meshes with fewer faces are subdivided until they have at least this many. More is not better: the box above
/// gives 77.9 dB at 192 faces and 76.2 dB at 768, a triangle 91.6 dB at 64 and 88.8 dB at 256.
pub const MIN_FACES: usize = 64;

/// `mesh` subdivided (1 → 4 at edge midpoints, orientation kept) until it has at least `MIN_FACES` faces, and how many
/// times; `None` when it has enough already.
pub fn refine_coarse(mesh: &Mesh) -> Option<(Mesh, usize)> {
    if mesh.triangles.is_empty() || mesh.triangles.len() >= MIN_FACES {
        return None;
    }
    let mut m = mesh.subdivided();
    let mut times = 1;
    while m.triangles.len() < MIN_FACES {
        m = m.subdivided();
        times += 1;
    }
    Some((m, times))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_triangle_becomes_64_coplanar_ones_with_the_same_area() {
        let tri = Mesh {
            positions: vec![[5.0, 5.0, 5.0], [6.0, 5.0, 5.0], [5.0, 6.0, 5.5]],
            triangles: vec![[0, 1, 2]],
        };
        let (m, times) = refine_coarse(&tri).expect("one face is coarse");
        assert_eq!((times, m.triangles.len()), (3, 64));
        // Vertices: (2^k + 1)(2^k + 2)/2 for k = 3.
        assert_eq!(m.positions.len(), 45);
        let area = |m: &Mesh| -> f64 {
            m.triangles
                .iter()
                .map(|t| {
                    let [a, b, c] = t.map(|v| m.positions[v as usize]);
                    let (u, w) = (
                        [0, 1, 2].map(|k| b[k] - a[k]),
                        [0, 1, 2].map(|k| c[k] - a[k]),
                    );
                    let x = [
                        u[1] * w[2] - u[2] * w[1],
                        u[2] * w[0] - u[0] * w[2],
                        u[0] * w[1] - u[1] * w[0],
                    ];
                    // Same orientation as the original: the normal keeps its sign.
                    assert!(x[2] > 0.0);
                    0.5 * (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt()
                })
                .sum()
        };
        assert!((area(&m) - area(&tri)).abs() < 1e-12);
        assert!(refine_coarse(&m).is_none());
    }
}
