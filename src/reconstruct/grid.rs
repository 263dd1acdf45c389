//! Geometry image → triangle mesh (paper §4; `spec/gim.md` §9): each 2×2 quad becomes two triangles split along
//! its shorter diagonal, and fused border samples become one vertex, so a closed surface comes out watertight.

use crate::mesh::Mesh;

#[inline]
fn dist2(a: [f64; 3], b: [f64; 3]) -> f64 {
    let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
}

/// Triangulates an n×n grid of positions. `fuse_map[k]` is the grid index that sample k becomes (see
/// `Sideband::fuse_map`); without it every sample is its own vertex.
pub fn remesh(n: usize, positions: &[[f64; 3]], fuse_map: Option<&[usize]>) -> Mesh {
    let triangles = grid_triangles(n, positions, fuse_map);
    weld(n, positions, fuse_map, &triangles)
}

/// The mesh of `grid_triangles`' triangles (grid-sample indices) with fused samples welded into one vertex.
pub fn weld(
    n: usize,
    positions: &[[f64; 3]],
    fuse_map: Option<&[usize]>,
    triangles: &[[u32; 3]],
) -> Mesh {
    weld_owned(n, positions.to_vec(), fuse_map, triangles.to_vec())
}

/// `weld` reusing the caller's buffers: the kept positions are compacted and the triangles renumbered in place.
pub fn weld_owned(
    n: usize,
    mut positions: Vec<[f64; 3]>,
    fuse_map: Option<&[usize]>,
    mut triangles: Vec<[u32; 3]>,
) -> Mesh {
    assert_eq!(positions.len(), n * n, "remesh needs n×n positions");
    let target = |k: usize| fuse_map.map_or(k, |m| m[k]);
    let mut vertex_of = vec![u32::MAX; n * n];
    let mut kept = 0;
    for k in 0..n * n {
        if target(k) == k {
            vertex_of[k] = kept as u32;
            // kept ≤ k: the compaction never overwrites a position still to be read.
            positions[kept] = positions[k];
            kept += 1;
        }
    }
    positions.truncate(kept);
    for k in 0..n * n {
        vertex_of[k] = vertex_of[target(k)];
    }
    for t in &mut triangles {
        *t = t.map(|k| vertex_of[k as usize]);
    }
    Mesh {
        positions,
        triangles,
    }
}

/// The triangles of `remesh`, as indices of grid samples (j·n + i) rather than of fused vertices: what a renderer
/// that keeps one vertex per sample (for per-sample texture coordinates) draws. Winding is the same for every
/// triangle: counter-clockwise in the (i, j) plane.
pub fn grid_triangles(
    n: usize,
    positions: &[[f64; 3]],
    fuse_map: Option<&[usize]>,
) -> Vec<[u32; 3]> {
    assert_eq!(positions.len(), n * n, "remesh needs n×n positions");
    let target = |k: usize| fuse_map.map_or(k, |m| m[k]);
    // Fold points: border samples whose two border neighbours fuse into one vertex (valence-1 cut-nodes). The quads
    // beside a fold are split along the diagonal through it, or their two triangles at the fold coincide.
    let mut fold = vec![false; n * n];
    // The square's corners too: two corners glued together (a corner inside a cut-path, its mate another corner)
    // would otherwise give two copies of the triangle that cuts the corner off.
    for k in [0, n - 1, (n - 1) * n, n * n - 1] {
        fold[k] = true;
    }
    if let Some(m) = fuse_map {
        let per = 4 * (n as u64 - 1);
        let at = |t: u64| {
            let (i, j) = crate::sideband::border_point(n, t);
            j * n + i
        };
        for t in 0..per {
            let (prev, here, next) = (at((t + per - 1) % per), at(t), at((t + 1) % per));
            if m[prev] == m[next] && m[here] != m[prev] {
                fold[here] = true;
            }
        }
    }
    // Only triangles of the border ring of quads get here: about 8(n − 1) of them.
    let mut seen = TriangleSet::with_capacity(if fuse_map.is_some() { 8 * n } else { 0 });
    let mut out = Vec::with_capacity(2 * (n - 1) * (n - 1));
    for j in 0..n - 1 {
        let (row0, row1) = (
            &positions[j * n..(j + 1) * n],
            &positions[(j + 1) * n..(j + 2) * n],
        );
        // Fusing and folds touch border samples only: the quads off the border (rows and columns 1 to n − 3) need
        // neither check, and are the tight loop.
        let interior = if j > 0 && j + 2 < n { 1..n - 2 } else { 0..0 };
        let mut i = 0;
        while i < n - 1 {
            if interior.contains(&i) {
                for i in interior.clone() {
                    let main = dist2(row0[i], row1[i + 1]) <= dist2(row0[i + 1], row1[i]);
                    let (k00, k01) = ((j * n + i) as u32, ((j + 1) * n + i) as u32);
                    let (k10, k11) = (k00 + 1, k01 + 1);
                    // The split as selects, not a branch: which diagonal is shorter is data, and mispredicted it
                    // cost more than the two triangles.
                    let (a, b) = if main { (k11, k00) } else { (k01, k10) };
                    out.push([k00, k10, a]);
                    out.push([b, k11, k01]);
                }
                i = interior.end;
                continue;
            }
            let (k00, k10, k01, k11) = (
                j * n + i,
                j * n + i + 1,
                (j + 1) * n + i,
                (j + 1) * n + i + 1,
            );
            let main_diagonal = if fold[k00] || fold[k11] {
                true
            } else if fold[k10] || fold[k01] {
                false
            } else {
                dist2(positions[k00], positions[k11]) <= dist2(positions[k10], positions[k01])
            };
            let tris = if main_diagonal {
                [[k00, k10, k11], [k00, k11, k01]]
            } else {
                [[k00, k10, k01], [k10, k11, k01]]
            };
            for t in tris {
                let v = t.map(target);
                if v[0] == v[1] || v[1] == v[2] || v[0] == v[2] {
                    continue;
                }
                // Only triangles with a fused corner can repeat one already made.
                if fuse_map.is_some() && t.iter().any(|&k| target(k) != k || is_border(n, k)) {
                    let mut key = v;
                    key.sort_unstable();
                    if !seen.insert(key.map(|k| k as u32)) {
                        continue;
                    }
                }
                out.push(t.map(|k| k as u32));
            }
            i += 1;
        }
    }
    out
}

/// The sorted corner triples of the triangles made so far at fused corners: open addressing with linear probing over
/// a table kept at most half full. Not std's HashSet, whose hashing and tables were 2 KB of the WebAssembly decoder
/// for a set of about 8(n − 1) keys.
struct TriangleSet {
    slots: Vec<[u32; 3]>,
    len: usize,
}

impl TriangleSet {
    const EMPTY: [u32; 3] = [u32::MAX; 3];

    fn with_capacity(keys: usize) -> Self {
        TriangleSet {
            slots: vec![Self::EMPTY; (2 * keys).max(2).next_power_of_two()],
            len: 0,
        }
    }

    /// Adds `key`; false if it was already there.
    fn insert(&mut self, key: [u32; 3]) -> bool {
        if 2 * (self.len + 1) > self.slots.len() {
            let grown = vec![Self::EMPTY; 2 * self.slots.len()];
            let old = std::mem::replace(&mut self.slots, grown);
            for k in old.into_iter().filter(|&k| k != Self::EMPTY) {
                *self.probe(k) = k;
            }
        }
        let slot = self.probe(key);
        if *slot == key {
            return false;
        }
        *slot = key;
        self.len += 1;
        true
    }

    /// The slot that holds `key`, or the empty one where it would go.
    fn probe(&mut self, key: [u32; 3]) -> &mut [u32; 3] {
        let h = (u64::from(key[0]) << 42 ^ u64::from(key[1]) << 21 ^ u64::from(key[2]))
            .wrapping_mul(0x9E37_79B9_7F4A_7C15);
        let mask = self.slots.len() - 1;
        let mut at = (h >> (64 - self.slots.len().trailing_zeros())) as usize;
        while self.slots[at] != key && self.slots[at] != Self::EMPTY {
            at = (at + 1) & mask;
        }
        &mut self.slots[at]
    }
}

fn is_border(n: usize, k: usize) -> bool {
    let (i, j) = (k % n, k / n);
    i == 0 || j == 0 || i == n - 1 || j == n - 1
}

#[cfg(test)]
mod tests {
    use super::TriangleSet;

    #[test]
    fn triangle_set_finds_every_repeat_and_grows_past_its_capacity() {
        let mut set = TriangleSet::with_capacity(4);
        let key = |k: u32| [k, k.wrapping_mul(7919) % 1000, k / 3];
        for k in 0..500 {
            assert!(set.insert(key(k)), "{k} is new");
        }
        for k in 0..500 {
            assert!(!set.insert(key(k)), "{k} is a repeat");
        }
        assert_eq!(set.len, 500);
        assert!(set.slots.len() >= 1000);
    }
}
