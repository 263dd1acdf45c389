//! Procedural test meshes: a blocky genus-g solid (the boundary of a voxel slab with g holes, smoothed), for the
//! demo and the tests, where a real high-genus surface with nothing to download is needed.

use crate::mesh::{clean, Mesh};

/// The surface of a w×h×d voxel slab with `holes` square holes through it, Laplacian-smoothed `smooth` times.
pub fn holed_slab(holes: usize, cells: usize, smooth: usize) -> Mesh {
    let (w, h, d) = (holes * (2 * cells) + cells, 3 * cells, cells.max(2));
    let filled = |x: i64, y: i64, z: i64| -> bool {
        if x < 0 || y < 0 || z < 0 || x >= w as i64 || y >= h as i64 || z >= d as i64 {
            return false;
        }
        let (x, y) = (x as usize, y as usize);
        // Holes: cells×cells squares at x in [c(2k+1), c(2k+2)), y in [c, 2c).
        let in_hole = (0..holes).any(|k| x >= cells * (2 * k + 1) && x < cells * (2 * k + 2))
            && y >= cells
            && y < 2 * cells;
        !in_hole
    };
    let mut mesh = Mesh::default();
    let dirs: [([i64; 3], [[i64; 3]; 4]); 6] = [
        ([1, 0, 0], [[1, 0, 0], [1, 1, 0], [1, 1, 1], [1, 0, 1]]),
        ([-1, 0, 0], [[0, 0, 0], [0, 0, 1], [0, 1, 1], [0, 1, 0]]),
        ([0, 1, 0], [[0, 1, 0], [0, 1, 1], [1, 1, 1], [1, 1, 0]]),
        ([0, -1, 0], [[0, 0, 0], [1, 0, 0], [1, 0, 1], [0, 0, 1]]),
        ([0, 0, 1], [[0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]]),
        ([0, 0, -1], [[0, 0, 0], [0, 1, 0], [1, 1, 0], [1, 0, 0]]),
    ];
    for x in 0..w as i64 {
        for y in 0..h as i64 {
            for z in 0..d as i64 {
                if !filled(x, y, z) {
                    continue;
                }
                for (n, quad) in &dirs {
                    if filled(x + n[0], y + n[1], z + n[2]) {
                        continue;
                    }
                    let base = mesh.positions.len() as u32;
                    for c in quad {
                        mesh.positions.push([
                            (x + c[0]) as f64,
                            (y + c[1]) as f64,
                            (z + c[2]) as f64,
                        ]);
                    }
                    mesh.triangles.push([base, base + 1, base + 2]);
                    mesh.triangles.push([base, base + 2, base + 3]);
                }
            }
        }
    }
    let (mut mesh, _) = clean(&mesh);
    // Umbrella smoothing rounds the voxel steps off; it keeps the connectivity, so the topology stays.
    let nv = mesh.positions.len();
    let mut nb: Vec<Vec<u32>> = vec![Vec::new(); nv];
    for t in &mesh.triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            if !nb[a as usize].contains(&b) {
                nb[a as usize].push(b);
                nb[b as usize].push(a);
            }
        }
    }
    for _ in 0..smooth {
        let old = mesh.positions.clone();
        for v in 0..nv {
            let mut avg = [0.0; 3];
            for &u in &nb[v] {
                for k in 0..3 {
                    avg[k] += old[u as usize][k];
                }
            }
            let c = nb[v].len().max(1) as f64;
            mesh.positions[v] = [0, 1, 2].map(|k| 0.5 * old[v][k] + 0.5 * avg[k] / c);
        }
    }
    let scale = 1.0 / w as f64;
    for p in mesh.positions.iter_mut() {
        *p = p.map(|c| c * scale);
    }
    mesh
}
