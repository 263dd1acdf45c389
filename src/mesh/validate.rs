//! Validation before any work: finite coordinates, edge- and vertex-manifold, one component (or the largest),
//! orientable (and oriented consistently, outward for closed meshes); then boundary loops, Euler characteristic and
//! genus.

use super::{Mesh, MeshError};

/// A mesh that passed validation, consistently oriented, with its topology.
#[derive(Debug, Clone, PartialEq)]
pub struct Validated {
    pub mesh: Mesh,
    pub vertices: usize,
    pub edges: usize,
    pub faces: usize,
    pub boundary_loops: usize,
    pub euler: i64,
    pub genus: i64,
    /// Faces whose winding was reversed to make the orientation consistent (and outward when closed).
    pub flipped_faces: usize,
    /// Triangles of the components that `largest_component` dropped.
    pub dropped_faces: usize,
}

struct UnionFind(Vec<u32>);

impl UnionFind {
    fn new(n: usize) -> Self {
        UnionFind((0..n as u32).collect())
    }
    fn find(&mut self, mut x: u32) -> u32 {
        while self.0[x as usize] != x {
            let p = self.0[self.0[x as usize] as usize];
            self.0[x as usize] = p;
            x = p;
        }
        x
    }
    fn union(&mut self, a: u32, b: u32) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            self.0[ra.max(rb) as usize] = ra.min(rb);
        }
    }
}

/// Undirected edges, each with the faces that use it: (a, b) with a < b, face, and the position of the edge in it.
pub(super) fn edge_groups(mesh: &Mesh) -> Vec<(u32, u32, u32, u8)> {
    let mut e = Vec::with_capacity(mesh.triangles.len() * 3);
    for (f, t) in mesh.triangles.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            e.push((a.min(b), a.max(b), f as u32, k as u8));
        }
    }
    e.sort_unstable();
    e
}

/// What validation does with a mesh of several connected components.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Parts {
    /// Refuse it.
    One,
    /// Keep the largest.
    Largest,
    /// Keep every one, each validated on its own.
    All,
}

pub fn validate(mesh: &Mesh, largest_component: bool) -> Result<Validated, MeshError> {
    let parts = if largest_component {
        Parts::Largest
    } else {
        Parts::One
    };
    let mut v = validate_inner(mesh, parts)?;
    Ok(v.swap_remove(0))
}

/// Validates a mesh of one or more connected components: each component becomes its own `Validated` (vertices
/// renumbered in their original order), the largest first (ties in order of their first face). The checks that do
/// not depend on components (finite coordinates, edge- and vertex-manifold) apply to the whole mesh first.
pub fn validate_parts(mesh: &Mesh) -> Result<Vec<Validated>, MeshError> {
    validate_inner(mesh, Parts::All)
}

/// The sub-mesh of the faces `keep` selects: only the vertices they use, renumbered in their original order; no
/// welding, which would undo a repair's split of a pinch vertex whose fans are both in this component.
fn sub_mesh(mesh: &Mesh, keep: impl Fn(usize) -> bool) -> Mesh {
    let kept: Vec<[u32; 3]> = (0..mesh.triangles.len())
        .filter(|&f| keep(f))
        .map(|f| mesh.triangles[f])
        .collect();
    let mut index = vec![u32::MAX; mesh.positions.len()];
    for t in &kept {
        for &v in t {
            index[v as usize] = 0;
        }
    }
    let mut sub = Mesh::default();
    for (v, i) in index.iter_mut().enumerate() {
        if *i == 0 {
            *i = sub.positions.len() as u32;
            sub.positions.push(mesh.positions[v]);
        }
    }
    sub.triangles = kept.iter().map(|t| t.map(|v| index[v as usize])).collect();
    sub
}

fn validate_inner(mesh: &Mesh, parts: Parts) -> Result<Vec<Validated>, MeshError> {
    if mesh.triangles.is_empty() {
        return Err(MeshError::Empty);
    }
    let bad: Vec<usize> = (0..mesh.positions.len())
        .filter(|&i| !mesh.positions[i].iter().all(|c| c.is_finite()))
        .collect();
    if let Some(&first_vertex) = bad.first() {
        return Err(MeshError::NonFinite {
            count: bad.len(),
            first_vertex,
        });
    }
    let edges = edge_groups(mesh);
    // Edge-manifold: no edge in more than two faces.
    let mut non_manifold = 0;
    let mut first_edge = None;
    let mut pairs: Vec<(u32, u8, u32, u8)> = Vec::new();
    let mut i = 0;
    let mut nedges = 0;
    let mut boundary_edges = 0;
    while i < edges.len() {
        let mut j = i;
        while j < edges.len() && edges[j].0 == edges[i].0 && edges[j].1 == edges[i].1 {
            j += 1;
        }
        nedges += 1;
        match j - i {
            1 => boundary_edges += 1,
            2 => pairs.push((edges[i].2, edges[i].3, edges[i + 1].2, edges[i + 1].3)),
            _ => {
                non_manifold += 1;
                first_edge.get_or_insert((edges[i].0, edges[i].1));
            }
        }
        i = j;
    }
    if let Some(first_edge) = first_edge {
        return Err(MeshError::NonManifoldEdge {
            count: non_manifold,
            first_edge,
        });
    }
    // Vertex-manifold: the corners around each vertex, joined across shared edges, form one fan.
    let nf = mesh.triangles.len();
    let mut corners = UnionFind::new(3 * nf);
    let corner = |t: &[u32; 3], f: u32, v: u32| {
        3 * f + t.iter().position(|&x| x == v).expect("vertex in face") as u32
    };
    for &(f, kf, g, _) in &pairs {
        let t = mesh.triangles[f as usize];
        let (a, b) = (t[kf as usize], t[(kf as usize + 1) % 3]);
        let (tf, tg) = (&mesh.triangles[f as usize], &mesh.triangles[g as usize]);
        corners.union(corner(tf, f, a), corner(tg, g, a));
        corners.union(corner(tf, f, b), corner(tg, g, b));
    }
    let nv = mesh.positions.len();
    let mut fan: Vec<u32> = vec![u32::MAX; nv];
    let mut pinched: Vec<u32> = Vec::new();
    for (f, t) in mesh.triangles.iter().enumerate() {
        for (k, &v) in t.iter().enumerate() {
            let r = corners.find(3 * f as u32 + k as u32);
            if fan[v as usize] == u32::MAX {
                fan[v as usize] = r;
            } else if fan[v as usize] != r && pinched.last() != Some(&v) && !pinched.contains(&v) {
                pinched.push(v);
            }
        }
    }
    if !pinched.is_empty() {
        pinched.sort_unstable();
        return Err(MeshError::NonManifoldVertex {
            count: pinched.len(),
            first_vertex: pinched[0],
        });
    }
    // Components over faces.
    let mut comp = UnionFind::new(nf);
    for &(f, _, g, _) in &pairs {
        comp.union(f, g);
    }
    let mut sizes: std::collections::HashMap<u32, usize> = std::collections::HashMap::new();
    for f in 0..nf as u32 {
        *sizes.entry(comp.find(f)).or_default() += 1;
    }
    if sizes.len() > 1 {
        let mut list: Vec<(usize, u32)> = sizes.iter().map(|(&r, &s)| (s, r)).collect();
        list.sort_unstable_by(|a, b| b.cmp(a));
        if parts == Parts::One {
            return Err(MeshError::Components {
                count: list.len(),
                sizes: list.iter().map(|x| x.0).collect(),
            });
        }
        let roots: Vec<u32> = (0..nf as u32).map(|f| comp.find(f)).collect();
        if parts == Parts::All {
            // Largest first; equal sizes in order of their first face (the union-find root is the smallest face).
            list.sort_unstable_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)));
            return list
                .iter()
                .map(|&(_, r)| {
                    let sub = sub_mesh(mesh, |f| roots[f] == r);
                    validate_inner(&sub, Parts::One).map(|mut v| v.swap_remove(0))
                })
                .collect();
        }
        let keep = list[0].1;
        let sub = sub_mesh(mesh, |f| roots[f] == keep);
        let mut v = validate_inner(&sub, Parts::One)?.swap_remove(0);
        v.dropped_faces = nf - sub.triangles.len();
        return Ok(vec![v]);
    }
    // Orientation: neighbours across an edge must traverse it in opposite directions.
    let dir = |f: u32, k: u8| {
        let t = mesh.triangles[f as usize];
        (t[k as usize], t[(k as usize + 1) % 3])
    };
    let mut adj: Vec<Vec<(u32, bool)>> = vec![Vec::new(); nf];
    for &(f, kf, g, kg) in &pairs {
        // `same` means both faces run the edge the same way: one of them must be flipped relative to the other.
        let same = dir(f, kf) == dir(g, kg);
        adj[f as usize].push((g, same));
        adj[g as usize].push((f, same));
    }
    let mut flip: Vec<Option<bool>> = vec![None; nf];
    flip[0] = Some(false);
    let mut stack = vec![0u32];
    while let Some(f) = stack.pop() {
        let ff = flip[f as usize].expect("visited faces have a flip");
        for &(g, same) in &adj[f as usize] {
            let want = ff ^ same;
            match flip[g as usize] {
                None => {
                    flip[g as usize] = Some(want);
                    stack.push(g);
                }
                Some(have) if have != want => {
                    return Err(MeshError::NonOrientable {
                        first_face: g as usize,
                    })
                }
                _ => {}
            }
        }
    }
    let mut out = mesh.clone();
    let mut flipped = 0;
    for (t, fl) in out.triangles.iter_mut().zip(&flip) {
        if fl == &Some(true) {
            t.swap(1, 2);
            flipped += 1;
        }
    }
    let used = fan.iter().filter(|&&r| r != u32::MAX).count();
    // Boundary loops: each boundary vertex of a manifold mesh has one outgoing boundary half-edge.
    let mut next = std::collections::HashMap::new();
    {
        let oriented = edge_groups(&out);
        let mut i = 0;
        while i < oriented.len() {
            let mut j = i;
            while j < oriented.len()
                && oriented[j].0 == oriented[i].0
                && oriented[j].1 == oriented[i].1
            {
                j += 1;
            }
            if j - i == 1 {
                let t = out.triangles[oriented[i].2 as usize];
                let k = oriented[i].3 as usize;
                next.insert(t[k], t[(k + 1) % 3]);
            }
            i = j;
        }
    }
    let mut loops = 0;
    let mut visited = std::collections::HashSet::new();
    let mut starts: Vec<u32> = next.keys().copied().collect();
    starts.sort_unstable();
    for s in starts {
        if visited.contains(&s) {
            continue;
        }
        loops += 1;
        let mut v = s;
        while visited.insert(v) {
            match next.get(&v) {
                Some(&w) => v = w,
                None => break,
            }
        }
    }
    let euler = used as i64 - nedges as i64 + nf as i64;
    let genus2 = 2 - euler - loops as i64;
    if boundary_edges == 0 && out.signed_volume() < 0.0 {
        for t in out.triangles.iter_mut() {
            t.swap(1, 2);
        }
        flipped = nf - flipped;
    }
    Ok(vec![Validated {
        mesh: out,
        vertices: used,
        edges: nedges,
        faces: nf,
        boundary_loops: loops,
        euler,
        genus: genus2 / 2,
        flipped_faces: flipped,
        dropped_faces: 0,
    }])
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::mesh::tetrahedron as tetra;

    #[test]
    fn tetrahedron_is_a_sphere() {
        let v = validate(&tetra(), false).unwrap();
        assert_eq!(
            (v.vertices, v.edges, v.faces, v.boundary_loops, v.genus),
            (4, 6, 4, 0, 0)
        );
        assert!(v.mesh.signed_volume() > 0.0);
    }

    #[test]
    fn inconsistent_and_inward_windings_are_fixed() {
        let mut m = tetra();
        m.triangles[1].swap(1, 2);
        let v = validate(&m, false).unwrap();
        assert!(v.mesh.signed_volume() > 0.0);
        assert_eq!(validate(&v.mesh, false).unwrap().flipped_faces, 0);
        let mut inward = tetra();
        inward.triangles.iter_mut().for_each(|t| t.swap(1, 2));
        assert!(validate(&inward, false).unwrap().mesh.signed_volume() > 0.0);
    }

    #[test]
    fn problems_are_named() {
        let mut m = tetra();
        m.triangles.push([0, 1, 2]);
        m.triangles.push([0, 1, 2]);
        assert!(matches!(
            validate(&m, false),
            Err(MeshError::NonManifoldEdge { .. })
        ));
        // Two tetrahedra sharing one vertex: a pinch.
        let mut two = tetra();
        two.positions
            .extend([[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]]);
        two.triangles
            .extend([[0, 4, 5], [0, 6, 4], [0, 5, 6], [4, 6, 5]]);
        assert!(matches!(
            validate(&two, false),
            Err(MeshError::NonManifoldVertex {
                count: 1,
                first_vertex: 0
            })
        ));
        let mut apart = tetra();
        let off: Vec<[f64; 3]> = tetra()
            .positions
            .iter()
            .map(|p| [p[0] + 5.0, p[1], p[2]])
            .collect();
        apart.positions.extend(off);
        apart
            .triangles
            .extend(tetra().triangles.iter().map(|t| t.map(|v| v + 4)));
        apart.triangles.push([4, 5, 6]);
        apart.triangles.pop();
        assert!(matches!(
            validate(&apart, false),
            Err(MeshError::Components { count: 2, .. })
        ));
        assert_eq!(validate(&apart, true).unwrap().dropped_faces, 4);
        let mut nan = tetra();
        nan.positions[2][1] = f64::NAN;
        assert!(matches!(
            validate(&nan, false),
            Err(MeshError::NonFinite {
                count: 1,
                first_vertex: 2
            })
        ));
    }
}
