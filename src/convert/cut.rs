//! Cutting a mesh open into a disk (paper §3.2): the initial cut from peeling triangles in order of geodesic
//! distance from a seed, trimmed of dangling trees; shortest paths that augment a cut; and opening a cut into a
//! disk whose boundary loop is split into cut-paths and their mates.

use super::topo::{dist, Topo, NONE};
use std::cmp::Ordering;
use std::collections::BinaryHeap;

#[derive(Clone, Copy, PartialEq)]
struct Item(f64, u32);
impl Eq for Item {}
impl PartialOrd for Item {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Item {
    fn cmp(&self, o: &Self) -> Ordering {
        // Min-heap on distance, ties by index, so the order is deterministic.
        o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
    }
}

fn centroid(t: &Topo, f: usize) -> [f64; 3] {
    let [a, b, c] = t.faces[f].map(|v| t.positions[v as usize]);
    [0, 1, 2].map(|k| (a[k] + b[k] + c[k]) / 3.0)
}

/// The initial cut: every edge not crossed by a geodesic spanning tree of the faces grown from `seed`, with dangling
/// trees trimmed away (original boundary edges always stay), its paths straightened (`straighten`, `reattach`). For
/// a closed genus-0 surface nothing is left, and two adjacent edges at `seed`'s first vertex are used.
pub fn initial_cut(t: &Topo, seed: usize) -> Vec<bool> {
    let mut cut = grown_tree_cut(t, seed);
    trim(t, &mut cut);
    straighten(t, &mut cut, 2);
    reattach(t, &mut cut);
    if !cut.iter().any(|&c| c) {
        let v = t.faces[seed][0];
        let nb = t.neighbours(v);
        if nb.len() >= 2 {
            cut[nb[0].1 as usize] = true;
            cut[nb[1].1 as usize] = true;
        }
    }
    cut
}

/// Every edge not crossed by the geodesic spanning tree of the faces grown from `seed`.
fn grown_tree_cut(t: &Topo, seed: usize) -> Vec<bool> {
    let nf = t.faces.len();
    let mut best = vec![f64::INFINITY; nf];
    let mut done = vec![false; nf];
    let mut crossed = vec![false; t.edges.len()];
    let mut via = vec![NONE; nf];
    best[seed] = 0.0;
    let mut heap = BinaryHeap::new();
    heap.push(Item(0.0, seed as u32));
    while let Some(Item(d, f)) = heap.pop() {
        let f = f as usize;
        if done[f] {
            continue;
        }
        done[f] = true;
        if via[f] != NONE {
            crossed[t.edge_of[via[f] as usize] as usize] = true;
        }
        let cf = centroid(t, f);
        for k in 0..3 {
            let h = 3 * f + k;
            let g = t.twin[h];
            if g == NONE {
                continue;
            }
            let gf = (g / 3) as usize;
            if done[gf] {
                continue;
            }
            let nd = d + dist(cf, centroid(t, gf));
            if nd < best[gf] {
                best[gf] = nd;
                via[gf] = h as u32;
                heap.push(Item(nd, gf as u32));
            }
        }
    }
    crossed.iter().map(|c| !c).collect()
}

/// Removes dangling cut edges (an endpoint of cut-valence 1) until none is left; original boundary edges stay.
pub fn trim(t: &Topo, cut: &mut [bool]) {
    let mut valence = vec![0u32; t.nv()];
    for (e, &c) in cut.iter().enumerate() {
        if c {
            valence[t.edges[e][0] as usize] += 1;
            valence[t.edges[e][1] as usize] += 1;
        }
    }
    let mut stack: Vec<u32> = (0..t.nv() as u32)
        .filter(|&v| valence[v as usize] == 1)
        .collect();
    while let Some(v) = stack.pop() {
        if valence[v as usize] != 1 {
            continue;
        }
        let Some(&(w, e)) = t.neighbours(v).iter().find(|&&(_, e)| cut[e as usize]) else {
            continue;
        };
        if t.on_boundary[e as usize] {
            continue;
        }
        cut[e as usize] = false;
        valence[v as usize] -= 1;
        valence[w as usize] -= 1;
        if valence[w as usize] == 1 {
            stack.push(w);
        }
    }
}

/// Shortest surface path (along edges) from `from` to any vertex touched by the cut; its edges are returned.
pub fn path_to_cut(t: &Topo, cut: &[bool], from: u32) -> Vec<u32> {
    let mut on_cut = vec![false; t.nv()];
    for (e, &c) in cut.iter().enumerate() {
        if c {
            on_cut[t.edges[e][0] as usize] = true;
            on_cut[t.edges[e][1] as usize] = true;
        }
    }
    if on_cut[from as usize] {
        return Vec::new();
    }
    let (_, via, reached) = grow(t, from, |v| on_cut[v as usize]);
    let Some(v) = reached else {
        return Vec::new();
    };
    let mut path = Vec::new();
    let mut u = v;
    while u != from {
        let e = via[u as usize];
        path.push(e);
        let [a, b] = t.edges[e as usize];
        u = if a == u { b } else { a };
    }
    path
}

/// Dijkstra along edges from `from`, settling vertices nearest first until `stop` accepts one (returned) or every
/// reachable one is settled: the distances (infinite where none leads) and the edge each vertex was reached by.
fn grow(
    t: &Topo,
    from: u32,
    mut stop: impl FnMut(u32) -> bool,
) -> (Vec<f64>, Vec<u32>, Option<u32>) {
    let mut best = vec![f64::INFINITY; t.nv()];
    let mut via = vec![NONE; t.nv()];
    best[from as usize] = 0.0;
    let mut heap = BinaryHeap::new();
    heap.push(Item(0.0, from));
    while let Some(Item(d, v)) = heap.pop() {
        if d > best[v as usize] {
            continue;
        }
        if stop(v) {
            return (best, via, Some(v));
        }
        for &(w, e) in t.neighbours(v) {
            let nd = d + t.edge_len(e);
            if nd < best[w as usize] {
                best[w as usize] = nd;
                via[w as usize] = e;
                heap.push(Item(nd, w));
            }
        }
    }
    (best, via, None)
}

/// One cut-path on the disk's boundary loop: loop positions `start..=start+len` (mod the loop length).
#[derive(Debug, Clone, PartialEq)]
pub struct LoopPath {
    pub start: usize,
    pub len: usize,
    /// Index of the mate path, or `None` for an original boundary.
    pub mate: Option<usize>,
    /// Surface length.
    pub length: f64,
}

/// The mesh cut open into a disk.
#[derive(Debug, Clone)]
pub struct Disk {
    pub positions: Vec<[f64; 3]>,
    /// Original vertex of each disk vertex.
    pub orig: Vec<u32>,
    pub faces: Vec<[u32; 3]>,
    /// The boundary loop, disk vertices in order (interior on the left).
    pub boundary: Vec<u32>,
    /// Cut-paths along the loop, in loop order, starting at loop position 0 (a cut-node).
    pub paths: Vec<LoopPath>,
    /// Cut along the four lower edges of an octahedron (`octahedral`): the square map gives each of the eight
    /// cut-paths half a side, the south pole on the corners (a spherical geometry image).
    pub octahedral: bool,
}

/// Why a cut does not open the mesh into a disk.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NotADisk(pub String);

/// Opens the mesh along `cut`: disk vertices are the wedges of corners around each vertex between cut edges.
pub fn open(t: &Topo, cut: &[bool]) -> Result<Disk, NotADisk> {
    let nf = t.faces.len();
    let mut parent: Vec<u32> = (0..3 * nf as u32).collect();
    fn find(p: &mut [u32], mut x: u32) -> u32 {
        while p[x as usize] != x {
            let q = p[p[x as usize] as usize];
            p[x as usize] = q;
            x = q;
        }
        x
    }
    for h in 0..3 * nf as u32 {
        let g = t.twin[h as usize];
        if g == NONE || g < h || cut[t.edge_of[h as usize] as usize] {
            continue;
        }
        // h: a→b in face f; g: b→a in face f'. Corner of a in f is h; corner of a in f' is next(g).
        let next = |x: u32| 3 * (x / 3) + (x % 3 + 1) % 3;
        for (x, y) in [(h, next(g)), (next(h), g)] {
            let (rx, ry) = (find(&mut parent, x), find(&mut parent, y));
            if rx != ry {
                parent[rx.max(ry) as usize] = rx.min(ry);
            }
        }
    }
    let mut id = vec![NONE; 3 * nf];
    let mut disk = Disk {
        positions: Vec::new(),
        orig: Vec::new(),
        faces: vec![[0; 3]; nf],
        boundary: Vec::new(),
        paths: Vec::new(),
        octahedral: false,
    };
    for c in 0..3 * nf as u32 {
        let r = find(&mut parent, c) as usize;
        if id[r] == NONE {
            id[r] = disk.positions.len() as u32;
            let v = t.faces[(c / 3) as usize][(c % 3) as usize];
            disk.positions.push(t.positions[v as usize]);
            disk.orig.push(v);
        }
        disk.faces[(c / 3) as usize][(c % 3) as usize] = id[r];
    }
    // Boundary half-edges: original boundary or cut edges.
    let mut out_of: std::collections::HashMap<u32, u32> = std::collections::HashMap::new();
    let mut nb = 0;
    for h in 0..3 * nf as u32 {
        if t.twin[h as usize] == NONE || cut[t.edge_of[h as usize] as usize] {
            let f = (h / 3) as usize;
            let (a, b) = (
                disk.faces[f][(h % 3) as usize],
                disk.faces[f][((h + 1) % 3) as usize],
            );
            if out_of.insert(a, b).is_some() {
                return Err(NotADisk(format!(
                    "disk vertex {a} has two outgoing boundary edges"
                )));
            }
            nb += 1;
        }
    }
    if nb == 0 {
        return Err(NotADisk("the cut is empty: the surface is closed".into()));
    }
    let start = *out_of.keys().min().expect("non-empty");
    let mut v = start;
    loop {
        disk.boundary.push(v);
        v = *out_of
            .get(&v)
            .ok_or_else(|| NotADisk("the boundary does not close".into()))?;
        if v == start {
            break;
        }
        if disk.boundary.len() > nb {
            return Err(NotADisk("the boundary loop does not close".into()));
        }
    }
    if disk.boundary.len() != nb {
        return Err(NotADisk(format!(
            "the boundary has {} loops, not one",
            1 + (nb > disk.boundary.len()) as usize
        )));
    }
    let nedges = {
        let mut e: Vec<(u32, u32)> = disk
            .faces
            .iter()
            .flat_map(|f| (0..3).map(move |k| (f[k].min(f[(k + 1) % 3]), f[k].max(f[(k + 1) % 3]))))
            .collect();
        e.sort_unstable();
        e.dedup();
        e.len()
    };
    let euler = disk.positions.len() as i64 - nedges as i64 + nf as i64;
    if euler != 1 {
        return Err(NotADisk(format!(
            "the opened mesh has Euler characteristic {euler}, not 1"
        )));
    }
    split_paths(t, cut, &mut disk)?;
    Ok(disk)
}

/// Splits the boundary loop at cut-nodes (original vertices whose valence in the cut is not 2) into paths, rotates the
/// loop so it starts at a cut-node, and pairs each cut-path with its mate.
fn split_paths(t: &Topo, cut: &[bool], disk: &mut Disk) -> Result<(), NotADisk> {
    let mut valence = vec![0u32; t.nv()];
    for (e, &c) in cut.iter().enumerate() {
        if c || t.on_boundary[e] {
            valence[t.edges[e][0] as usize] += 1;
            valence[t.edges[e][1] as usize] += 1;
        }
    }
    let m = disk.boundary.len();
    let node_at = |d: &Disk, k: usize| valence[d.orig[d.boundary[k] as usize] as usize] != 2;
    if let Some(first) = (0..m).find(|&k| node_at(disk, k)) {
        disk.boundary.rotate_left(first);
    }
    let nodes: Vec<usize> = (0..m).filter(|&k| node_at(disk, k)).collect();
    let orig_at = |k: usize| disk.orig[disk.boundary[k % m] as usize];
    let edge_between = |a: u32, b: u32| -> Option<u32> {
        t.neighbours(a)
            .iter()
            .find(|&&(w, _)| w == b)
            .map(|&(_, e)| e)
    };
    let starts: Vec<usize> = if nodes.is_empty() { vec![0] } else { nodes };
    let mut paths = Vec::new();
    for (i, &s) in starts.iter().enumerate() {
        let end = if i + 1 < starts.len() {
            starts[i + 1]
        } else {
            m + starts[0]
        };
        let len = end - s;
        let mut length = 0.0;
        for k in s..end {
            length += dist(
                disk.positions[disk.boundary[k % m] as usize],
                disk.positions[disk.boundary[(k + 1) % m] as usize],
            );
        }
        paths.push(LoopPath {
            start: s,
            len,
            mate: None,
            length,
        });
    }
    // Mates: a cut-path's mate runs over the same original edges in reverse; key each path by its first edge.
    let mut by_edge: std::collections::HashMap<u32, usize> = std::collections::HashMap::new();
    for i in 0..paths.len() {
        let p = paths[i].clone();
        let e = edge_between(orig_at(p.start), orig_at(p.start + 1))
            .ok_or_else(|| NotADisk("a boundary step is not a mesh edge".into()))?;
        if t.on_boundary[e as usize] {
            continue;
        }
        let last = edge_between(orig_at(p.start + p.len - 1), orig_at(p.start + p.len))
            .ok_or_else(|| NotADisk("a boundary step is not a mesh edge".into()))?;
        if let Some(&j) = by_edge.get(&last) {
            paths[i].mate = Some(j);
            paths[j].mate = Some(i);
        } else {
            by_edge.insert(e, i);
        }
    }
    if let Some(p) = paths.iter().position(|p| {
        p.mate.is_none() && {
            let e = edge_between(orig_at(p.start), orig_at(p.start + 1));
            e.is_some_and(|e| !t.on_boundary[e as usize])
        }
    }) {
        return Err(NotADisk(format!("cut-path {p} has no mate")));
    }
    for (i, p) in paths.iter().enumerate() {
        if let Some(j) = p.mate {
            if paths[j].len != p.len {
                return Err(NotADisk(format!(
                    "cut-paths {i} and {j} are mates of different lengths"
                )));
            }
        }
    }
    disk.paths = paths;
    Ok(())
}

impl Disk {
    /// Splits every edge of cut-paths shorter than `min_len` edges at its midpoint (mates split identically, so they
    /// stay mates), until each has at least `min_len`: the square's corners then find path vertices to sit on.
    /// `normals` gets the new vertices' normals (the mean of the edge's ends).
    pub fn refine_short_paths(&mut self, min_len: usize, normals: &mut Vec<[f64; 3]>) {
        loop {
            let short: Vec<bool> = self.paths.iter().map(|p| p.len < min_len).collect();
            if !short.iter().any(|&s| s) {
                return;
            }
            let m = self.boundary.len();
            // Which loop edges (q → q+1) to split.
            let mut split_edge = vec![false; m];
            for (p, &s) in self.paths.iter().zip(&short) {
                if s {
                    for k in 0..p.len {
                        split_edge[(p.start + k) % m] = true;
                    }
                }
            }
            // The one disk triangle on each split boundary edge gets the midpoint.
            let mut mid_of = std::collections::HashMap::new();
            let mut new_loop = Vec::with_capacity(2 * m);
            let mut new_index = vec![0usize; m + 1];
            for q in 0..m {
                new_index[q] = new_loop.len();
                let (a, b) = (self.boundary[q], self.boundary[(q + 1) % m]);
                new_loop.push(a);
                if split_edge[q] {
                    let id = self.positions.len() as u32;
                    let (pa, pb) = (self.positions[a as usize], self.positions[b as usize]);
                    self.positions
                        .push([0, 1, 2].map(|k| 0.5 * (pa[k] + pb[k])));
                    self.orig.push(NONE);
                    let (na, nb) = (normals[a as usize], normals[b as usize]);
                    normals.push([0, 1, 2].map(|k| 0.5 * (na[k] + nb[k])));
                    mid_of.insert((a, b), id);
                    new_loop.push(id);
                }
            }
            new_index[m] = new_loop.len();
            let mut faces = Vec::with_capacity(self.faces.len() + mid_of.len());
            for &f in &self.faces {
                let hit = (0..3).find_map(|k| mid_of.get(&(f[k], f[(k + 1) % 3])).map(|&x| (k, x)));
                match hit {
                    Some((k, x)) => {
                        let (a, b, c) = (f[k], f[(k + 1) % 3], f[(k + 2) % 3]);
                        faces.push([a, x, c]);
                        faces.push([x, b, c]);
                    }
                    None => faces.push(f),
                }
            }
            self.faces = faces;
            for p in self.paths.iter_mut() {
                let end = p.start + p.len;
                let new_start = new_index[p.start];
                // The end index may wrap past the loop's end.
                let new_end = if end <= m {
                    new_index[end]
                } else {
                    new_index[m] + new_index[end - m]
                };
                p.start = new_start;
                p.len = new_end - new_start;
            }
            self.boundary = new_loop;
        }
    }
}

/// Straightens every cut-path (a chain of cut edges between cut-nodes) by a shortest path between its ends that stays
/// within `rings` edge-rings of the original chain and touches the rest of the cut only at its ends (paper §3.2).
/// A replacement that would not open the mesh into a disk is not taken.
pub fn straighten(t: &Topo, cut: &mut [bool], rings: usize) {
    let chains = cut_chains(t, cut);
    for chain in chains {
        if chain.len() < 3 || chain.iter().any(|&e| t.on_boundary[e as usize]) {
            continue;
        }
        // The chain's vertices, in order, and its end nodes.
        let verts = chain_vertices(t, &chain);
        let (from, to) = (verts[0], *verts.last().expect("non-empty"));
        // Chains that join mesh boundaries are left as grown: straightening them measured worse (the bunny's base).
        let touches_boundary = |v: u32| {
            t.neighbours(v)
                .iter()
                .any(|&(_, e)| t.on_boundary[e as usize])
        };
        if from == to || touches_boundary(from) || touches_boundary(to) {
            continue;
        }
        // Band: vertices within `rings` rings of the chain.
        let mut band: std::collections::HashMap<u32, usize> =
            verts.iter().map(|&v| (v, 0)).collect();
        let mut frontier: Vec<u32> = verts.clone();
        for r in 1..=rings {
            let mut next = Vec::new();
            for &v in &frontier {
                for &(w, _) in t.neighbours(v) {
                    if let std::collections::hash_map::Entry::Vacant(e) = band.entry(w) {
                        e.insert(r);
                        next.push(w);
                    }
                }
            }
            frontier = next;
        }
        // Vertices the rest of the cut uses are off limits (except the chain's own ends).
        let mut others = std::collections::HashSet::new();
        for (e, &c) in cut.iter().enumerate() {
            if c && !chain.contains(&(e as u32)) {
                others.insert(t.edges[e][0]);
                others.insert(t.edges[e][1]);
            }
        }
        let allowed =
            |v: u32| band.contains_key(&v) && (v == from || v == to || !others.contains(&v));
        let Some(path) = shortest_path(t, from, to, &allowed) else {
            continue;
        };
        replace_if_shorter(t, cut, &chain, &path);
    }
}

/// Replaces `chain` by `path` in `cut` when the path is shorter and the cut still opens the mesh into a disk; says
/// whether it did.
fn replace_if_shorter(t: &Topo, cut: &mut [bool], chain: &[u32], path: &[u32]) -> bool {
    let length = |edges: &[u32]| edges.iter().map(|&e| t.edge_len(e)).sum::<f64>();
    if path.is_empty() || length(path) >= length(chain) - 1e-12 {
        return false;
    }
    let mut trial = cut.to_vec();
    for &e in chain {
        trial[e as usize] = false;
    }
    for &e in path {
        trial[e as usize] = true;
    }
    if open(t, &trial).is_err() {
        return false;
    }
    cut.copy_from_slice(&trial);
    true
}

/// Replaces each cut-path that ends on a mesh boundary by the shortest path from anywhere on that boundary loop to
/// its other end (or to anywhere on the other end's loop), touching the rest of the cut only there. The paths that
/// the face tree leaves between holes wander (the bunny's base: 19 paths, a third shorter in all once reattached),
/// and the thin strips of surface between a wandering path and a rim are spread over whole regions of the square by
/// a few long parametric slivers, which fold the grid cells over them (the bunny at 257²: 882 → 502 folded quads,
/// +0.34 … +1.31 dB at every rate). A replacement that is not shorter, or would not open the mesh into a disk, is not
/// taken.
pub fn reattach(t: &Topo, cut: &mut [bool]) {
    let rim = |v: u32| {
        t.neighbours(v)
            .iter()
            .any(|&(_, e)| t.on_boundary[e as usize])
    };
    // The boundary loop through a rim vertex: its vertices, walking boundary edges.
    let loop_of = |v: u32| -> std::collections::HashSet<u32> {
        let mut seen = std::collections::HashSet::from([v]);
        let mut stack = vec![v];
        while let Some(u) = stack.pop() {
            for &(w, e) in t.neighbours(u) {
                if t.on_boundary[e as usize] && seen.insert(w) {
                    stack.push(w);
                }
            }
        }
        seen
    };
    // Cut edges at each vertex, kept up to date as paths are replaced.
    let mut degree = vec![0u32; t.nv()];
    for (e, _) in cut.iter().enumerate().filter(|(_, &c)| c) {
        for v in t.edges[e] {
            degree[v as usize] += 1;
        }
    }
    for chain in cut_chains(t, cut) {
        if chain
            .iter()
            .any(|&e| !cut[e as usize] || t.on_boundary[e as usize])
        {
            continue;
        }
        let verts = chain_vertices(t, &chain);
        let (from, to) = (verts[0], *verts.last().expect("non-empty"));
        if from == to || !(rim(from) || rim(to)) {
            continue;
        }
        let sources = if rim(from) {
            loop_of(from)
        } else {
            [from].into()
        };
        let targets = if rim(to) { loop_of(to) } else { [to].into() };
        if sources.iter().any(|v| targets.contains(v)) {
            continue;
        }
        // A vertex is on the rest of the cut when more cut edges meet there than this chain brings.
        let mut own: std::collections::HashMap<u32, u32> = std::collections::HashMap::new();
        for &e in &chain {
            for v in t.edges[e as usize] {
                *own.entry(v).or_insert(0) += 1;
            }
        }
        let on_others = |v: u32| degree[v as usize] > own.get(&v).copied().unwrap_or(0);
        // Multi-source Dijkstra from the source loop, through vertices off the rest of the cut, to the first target.
        let mut best: std::collections::HashMap<u32, (f64, u32)> = std::collections::HashMap::new();
        let mut heap = BinaryHeap::new();
        for &v in &sources {
            best.insert(v, (0.0, NONE));
            heap.push(Item(0.0, v));
        }
        let mut reached = None;
        while let Some(Item(d, v)) = heap.pop() {
            if d > best[&v].0 {
                continue;
            }
            if targets.contains(&v) {
                reached = Some(v);
                break;
            }
            for &(w, e) in t.neighbours(v) {
                if t.on_boundary[e as usize]
                    || (!targets.contains(&w) && !sources.contains(&w) && on_others(w))
                {
                    continue;
                }
                let nd = d + t.edge_len(e);
                if best.get(&w).is_none_or(|&(bd, _)| nd < bd) {
                    best.insert(w, (nd, e));
                    heap.push(Item(nd, w));
                }
            }
        }
        let Some(end) = reached else {
            continue;
        };
        let mut path = Vec::new();
        let mut u = end;
        while best[&u].1 != NONE {
            let e = best[&u].1;
            path.push(e);
            let [a, b] = t.edges[e as usize];
            u = if a == u { b } else { a };
        }
        if replace_if_shorter(t, cut, &chain, &path) {
            for (edges, step) in [(&chain, -1i32), (&path, 1)] {
                for &e in edges.iter() {
                    for v in t.edges[e as usize] {
                        degree[v as usize] = degree[v as usize].wrapping_add_signed(step);
                    }
                }
            }
        }
    }
}

/// The cut's chains of edges between cut-nodes (vertices of cut-valence ≠ 2); closed loops without nodes are left out.
fn cut_chains(t: &Topo, cut: &[bool]) -> Vec<Vec<u32>> {
    let mut valence = vec![0u32; t.nv()];
    for (e, &c) in cut.iter().enumerate() {
        if c {
            valence[t.edges[e][0] as usize] += 1;
            valence[t.edges[e][1] as usize] += 1;
        }
    }
    let mut used = vec![false; cut.len()];
    let mut chains = Vec::new();
    for v in 0..t.nv() as u32 {
        if valence[v as usize] == 0 || valence[v as usize] == 2 {
            continue;
        }
        for &(w0, e0) in t.neighbours(v) {
            if !cut[e0 as usize] || used[e0 as usize] {
                continue;
            }
            let mut chain = vec![e0];
            used[e0 as usize] = true;
            let mut at = w0;
            while valence[at as usize] == 2 {
                let Some(&(w, e)) = t
                    .neighbours(at)
                    .iter()
                    .find(|&&(_, e)| cut[e as usize] && !used[e as usize])
                else {
                    break;
                };
                used[e as usize] = true;
                chain.push(e);
                at = w;
            }
            chains.push(chain);
        }
    }
    chains
}

fn chain_vertices(t: &Topo, chain: &[u32]) -> Vec<u32> {
    let [a, b] = t.edges[chain[0] as usize];
    let start = if chain.len() > 1 {
        let [c, d] = t.edges[chain[1] as usize];
        if a == c || a == d {
            b
        } else {
            a
        }
    } else {
        a
    };
    let mut verts = vec![start];
    let mut at = start;
    for &e in chain {
        let [x, y] = t.edges[e as usize];
        at = if x == at { y } else { x };
        verts.push(at);
    }
    verts
}

/// Distance along edges from `from` to every vertex (infinite where none leads).
pub fn edge_distances(t: &Topo, from: u32) -> Vec<f64> {
    grow(t, from, |_| false).0
}

/// Shortest path along edges from `from` to `to` through vertices `allowed` admits (`to` must be admitted too),
/// never along an original boundary edge except into `to`; its edges, from `to` back to `from`.
pub fn shortest_path(
    t: &Topo,
    from: u32,
    to: u32,
    allowed: &dyn Fn(u32) -> bool,
) -> Option<Vec<u32>> {
    let mut best: std::collections::HashMap<u32, (f64, u32)> = std::collections::HashMap::new();
    best.insert(from, (0.0, NONE));
    let mut heap = BinaryHeap::new();
    heap.push(Item(0.0, from));
    while let Some(Item(d, v)) = heap.pop() {
        if d > best[&v].0 {
            continue;
        }
        if v == to {
            let mut path = Vec::new();
            let mut u = to;
            while u != from {
                let e = best[&u].1;
                path.push(e);
                let [a, b] = t.edges[e as usize];
                u = if a == u { b } else { a };
            }
            return Some(path);
        }
        for &(w, e) in t.neighbours(v) {
            if !allowed(w) || (w != to && t.on_boundary[e as usize]) {
                continue;
            }
            let nd = d + t.edge_len(e);
            if best.get(&w).is_none_or(|&(bd, _)| nd < bd) {
                best.insert(w, (nd, e));
                heap.push(Item(nd, w));
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bunny() -> Topo {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("corpus/meshes/stanford-bunny.obj");
        let (mesh, _) = crate::mesh::clean(&crate::mesh::load(&path).expect("corpus bunny"));
        Topo::new(mesh.positions, mesh.triangles)
    }

    fn length(t: &Topo, cut: &[bool]) -> f64 {
        (0..cut.len())
            .filter(|&e| cut[e] && !t.on_boundary[e])
            .map(|e| t.edge_len(e as u32))
            .sum()
    }

    /// On the bunny (five holes): reattaching the paths between holes shortens the grown cut by a lot, the cut still
    /// opens the mesh into a disk, and a reattached cut is a fixed point (no path can leave its loop shorter).
    #[test]
    fn reattached_paths_leave_boundaries_the_short_way() {
        let t = bunny();
        for seed in [0, t.faces.len() / 2] {
            let cut = initial_cut(&t, seed);
            open(&t, &cut).expect("a disk");
            let mut again = cut.clone();
            reattach(&t, &mut again);
            assert_eq!(again, cut, "seed {seed}: reattach is not a fixed point");
            // The same cut before reattaching.
            let mut grown = cut_before_reattach(&t, seed);
            let (before, after) = (length(&t, &grown), length(&t, &cut));
            assert!(
                after < 0.85 * before,
                "seed {seed}: cut length {before:.4} → {after:.4}"
            );
            reattach(&t, &mut grown);
            assert_eq!(grown, cut);
        }
    }

    fn cut_before_reattach(t: &Topo, seed: usize) -> Vec<bool> {
        let mut cut = grown_tree_cut(t, seed);
        trim(t, &mut cut);
        straighten(t, &mut cut, 2);
        cut
    }
}
